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

Submodules load on first use (PEP 562): ``import smclab`` itself imports
nothing heavy, so ``python -m smclab --help`` and a notebook's
``from smclab.report import write_results`` do not pay for python-control,
sympy and matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Public name -> the submodule that defines it.
_EXPORTS = {
    "BallBeam": "models",
    "Pendulum": "models",
    "InertiaWheelPendulum": "models",
    "CartPole": "models",
    "CartPoleParams": "models",
    "Integrator": "models",
    "Model": "models",
    "BallBeamParams": "params",
    "PendulumParams": "params",
    "InertiaWheelParams": "params",
    "DataFileError": "data",
    "NormalForm": "normal_form",
    "CanonicalForm": "normal_form",
    "Law": "laws",
    "FOSMC": "laws",
    "SuperTwisting": "laws",
    "SmoothSuperTwisting": "laws",
    "ISMC": "laws",
    "FTSMC": "laws",
    "PolePlacement": "laws",
    "place_gains": "laws",
    "chain_of_integrators": "laws",
    "CascadeISMC": "laws",
    "CascadeModel": "laws",
    "Constant": "reference",
    "Piecewise": "reference",
    "Sinusoid": "reference",
    "simulate": "simulator",
    "SimulationResult": "simulation",
    "RunStatus": "simulation",
    "SimulationError": "simulation",
}
#: Submodules reachable as attributes of the package (``smclab.metrics``, ...).
_SUBMODULES = (
    "animation",
    "compiled",
    "data",
    "disturbances",
    "explorer",
    "gains",
    "laws",
    "metrics",
    "models",
    "normal_form",
    "params",
    "phase",
    "plots",
    "reference",
    "report",
    "sensors",
    "simulation",
    "simulator",
    "stable",
    "sweep",
    "validation",
)

__all__ = [
    "BallBeam",
    "Pendulum",
    "InertiaWheelPendulum",
    "CartPole",
    "CartPoleParams",
    "Integrator",
    "Model",
    "BallBeamParams",
    "PendulumParams",
    "InertiaWheelParams",
    "DataFileError",
    "NormalForm",
    "CanonicalForm",
    "Law",
    "FOSMC",
    "SuperTwisting",
    "SmoothSuperTwisting",
    "ISMC",
    "FTSMC",
    "PolePlacement",
    "place_gains",
    "chain_of_integrators",
    "CascadeISMC",
    "CascadeModel",
    "metrics",
    "plots",
    "sensors",
    "Constant",
    "Piecewise",
    "Sinusoid",
    "simulate",
    "SimulationResult",
    "RunStatus",
    "SimulationError",
]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # cached: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBMODULES})


if TYPE_CHECKING:  # what the names are, for type checkers and IDEs
    from . import metrics, plots, sensors
    from .data import DataFileError
    from .laws import (
        FOSMC,
        FTSMC,
        ISMC,
        CascadeISMC,
        CascadeModel,
        Law,
        PolePlacement,
        SmoothSuperTwisting,
        SuperTwisting,
        chain_of_integrators,
        place_gains,
    )
    from .models import (
        BallBeam,
        CartPole,
        CartPoleParams,
        InertiaWheelPendulum,
        Integrator,
        Model,
        Pendulum,
    )
    from .normal_form import CanonicalForm, NormalForm
    from .params import BallBeamParams, InertiaWheelParams, PendulumParams
    from .reference import Constant, Piecewise, Sinusoid
    from .simulation import RunStatus, SimulationError, SimulationResult
    from .simulator import simulate
