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

The public names are listed once, as the imports under ``if TYPE_CHECKING:`` at
the end of this file: type checkers and IDEs read them as they are, and
:func:`_exports` reads them from this file's source for :func:`__getattr__` and
``__all__`` (as scientific-python's lazy_loader reads a stub, SPEC 1). A new
law or plant is one line there.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Submodules reachable as attributes of the package (``smclab.metrics``, ...).
_SUBMODULES = (
    "animation",
    "compiled",
    "data",
    "disturbances",
    "explorer",
    "findings",
    "flops",
    "gains",
    "laws",
    "metric_registry",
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
    "sweeps",
    "validation",
)


def _exports():
    """Public name -> the submodule that defines it, from the ``TYPE_CHECKING`` imports below
    (``from . import metrics`` gives ``"metrics" -> None``: the submodule itself). Read on
    the first look-up of a public name (or of ``__all__``), so ``import smclab`` parses nothing.
    """
    global _EXPORTS
    if _EXPORTS is not None:
        return _EXPORTS
    import ast

    with open(__file__, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    block = next(
        node.body
        for node in tree.body
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING"
    )
    _EXPORTS = {
        alias.asname or alias.name: node.module
        for node in block
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    return _EXPORTS


#: Public name -> the submodule that defines it (None: a submodule of the package), once read.
_EXPORTS = None


def __getattr__(name: str):
    if name == "__all__":
        value = list(_exports())
    elif _exports().get(name):
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # cached: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_exports(), *_SUBMODULES})


if TYPE_CHECKING:  # the public names (see the module's docstring), re-exported as "X as X"
    from . import (
        metrics as metrics,
        plots as plots,
        sensors as sensors,
    )
    from .data import (
        DataFileError as DataFileError,
    )
    from .laws import (
        FOSMC as FOSMC,
        FTSMC as FTSMC,
        ISMC as ISMC,
        CascadeISMC as CascadeISMC,
        CascadeModel as CascadeModel,
        Law as Law,
        PolePlacement as PolePlacement,
        SmoothSuperTwisting as SmoothSuperTwisting,
        SuperTwisting as SuperTwisting,
        chain_of_integrators as chain_of_integrators,
        place_gains as place_gains,
    )
    from .models import (
        BallBeam as BallBeam,
        CartPole as CartPole,
        InertiaWheelPendulum as InertiaWheelPendulum,
        Integrator as Integrator,
        Model as Model,
        Pendulum as Pendulum,
    )
    from .normal_form import (
        CanonicalForm as CanonicalForm,
        NormalForm as NormalForm,
    )
    from .params import (
        BallBeamParams as BallBeamParams,
        CartPoleParams as CartPoleParams,
        InertiaWheelParams as InertiaWheelParams,
        PendulumParams as PendulumParams,
    )
    from .reference import (
        Constant as Constant,
        Piecewise as Piecewise,
        Sinusoid as Sinusoid,
    )
    from .simulation import (
        RunStatus as RunStatus,
        SimulationError as SimulationError,
        SimulationResult as SimulationResult,
    )
    from .simulator import (
        simulate as simulate,
    )
    from .sweeps import (
        sweep as sweep,
    )
