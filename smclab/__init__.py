"""smclab: sliding-mode control of underactuated systems, after the thesis
*Robust Control of Under-actuated Systems via Sliding Modes*.

The package holds what the chapter notebooks share: plant models, their
input-output (canonical) form, the sliding-mode laws, a sampled-data
simulator, metrics and plots. The public names are importable from here::

    import smclab
    from smclab.gains import gain_set

    plant = smclab.BallBeam()                      # (4.44), Table 4.1 from data/
    law = gain_set("4.3").make_law(reference=0.22)  # ISMC with Table 4.3's gains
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
