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
``smclab.sweep(...)`` is :func:`smclab.sweep.sweep(...) <sweep>`. (A function
and a subpackage of one name cannot both be the attribute: importing
``smclab.sweep.spec`` would rebind it to the package.)
"""

import sys
import types

from .engine import local_cluster, sweep, trajectories
from .spec import law_knobs
from .store import StoreMismatch

__all__ = ["sweep", "trajectories", "local_cluster", "law_knobs", "StoreMismatch"]


class _CallableModule(types.ModuleType):
    """``smclab.sweep(...)`` calls :func:`sweep` even where the name is this package."""

    def __call__(self, *args, **kwargs):
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
