"""Sweeps at scale: a closed loop over a grid of gains and a cloud of perturbed plants.

``smclab.sweep(plant, law, grid=..., draws=..., n_draws=..., seed=..., x0=...,
t_final=...)`` returns an :class:`xarray.Dataset` of metrics (grid axes x
draw), computed chunk by chunk as Dask tasks on every core here or on a Dask
cluster, and written chunk by chunk to a zarr store if asked, so that an
interrupted sweep resumes where it stopped. See ``docs/sweeps.md``.

The rooms:

* :mod:`~smclab.sweep.spec` - the arguments checked into a
  :class:`~smclab.sweep.spec.SweepSpec`, the names that can be swept, the
  seeded draws and the order in which the runs are computed;
* :mod:`~smclab.sweep.chunk` - one chunk: batched simulate calls reduced to metrics;
* :mod:`~smclab.sweep.store` - the zarr store, chunk by chunk;
* :mod:`~smclab.sweep.engine` - :func:`sweep`: Dask, the progress bar, the Dataset;
* :mod:`~smclab.sweep.benchmark` - ``python -m smclab.sweep.benchmark``.

``smclab.sweep`` is this package, and the package is callable:
``smclab.sweep(...)`` is :func:`smclab.sweep.sweep(...) <sweep>`, the call the docs
and notebook 07 make, while ``smclab.sweep.local_cluster`` and
``smclab.sweep.spec`` are its parts. Python has no callable modules, and a function
and a subpackage of one name cannot both be ``smclab``'s attribute (importing
``smclab.sweep.spec`` binds the package), so the package's class is a subclass of
:class:`types.ModuleType` with ``__call__``, as Python's data model allows a module's
class to be. The plain way, a function ``smclab.sweep`` beside a package of another
name (as ``smclab.simulate`` stands beside ``smclab.simulation``), renames this package.
"""

import sys
import types

from .engine import local_cluster, sweep, trajectories
from .spec import Noise
from .store import StoreMismatch

__all__ = ["sweep", "trajectories", "local_cluster", "Noise", "StoreMismatch"]


class _CallableModule(types.ModuleType):
    """``smclab.sweep(...)`` calls :func:`sweep` even where the name is this package."""

    def __call__(self, *args, **kwargs):
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
