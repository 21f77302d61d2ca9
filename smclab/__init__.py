"""smclab: sliding-mode control of underactuated systems, after the thesis
*Robust Control of Under-actuated Systems via Sliding Modes*.

The package holds what the chapter notebooks share: plant models, their
input-output (canonical) form, the sliding-mode laws, a sampled-data
simulator, metrics and plots. The public names are importable from here::

    import smclab
    plant = smclab.BallBeam()
    law = smclab.ISMC.from_poles(c=(1.2, 1.2, 0.11), poles=[-2, -3, -4, -5], K=5,
                                 reference=0.22)
    res = smclab.simulate(plant, law, [0.4, 0, 0, 0], t_final=15.0, Ts=1e-3)
"""

from . import metrics, plots, sensors
from .data import DataFileError
from .laws import (FOSMC, FTSMC, ISMC, CascadeISMC, CascadeModel, Law, PolePlacement,
                   SmoothSuperTwisting, SuperTwisting, chain_of_integrators, place_gains)
from .models import BallBeam, InertiaWheelPendulum, Integrator, Model, Pendulum
from .normal_form import NormalForm
from .params import BallBeamParams, InertiaWheelParams, PendulumParams
from .reference import Constant, Piecewise, Sinusoid
from .simulate import RunStatus, SimulationError, SimulationResult, simulate

__version__ = "0.1.0"

__all__ = [
    "BallBeam", "Pendulum", "InertiaWheelPendulum", "Integrator", "Model",
    "BallBeamParams", "PendulumParams", "InertiaWheelParams", "DataFileError",
    "NormalForm",
    "Law", "FOSMC", "SuperTwisting", "SmoothSuperTwisting", "ISMC", "FTSMC",
    "PolePlacement", "place_gains", "chain_of_integrators", "CascadeISMC", "CascadeModel",
    "metrics", "plots", "sensors",
    "Constant", "Piecewise", "Sinusoid",
    "simulate", "SimulationResult", "RunStatus", "SimulationError",
]
