"""Sweeps at scale: a closed loop over a grid of gains and a cloud of perturbed plants.

``smclab.sweep(plant, law, grid=..., draws=..., n_draws=..., seed=..., x0=...,
t_final=...)`` returns an :class:`xarray.Dataset` of metrics (grid axes x
draw), computed chunk by chunk as Dask tasks on every core here or on a Dask
cluster, and written chunk by chunk to a zarr store if asked, so that an
interrupted sweep resumes where it stopped. See ``docs/sweeps.md``.

The rooms:

* :mod:`~smclab.sweeps.spec` - the arguments checked into a
  :class:`~smclab.sweeps.spec.SweepSpec`, the names that can be swept, the
  seeded draws and the order in which the runs are computed;
* :mod:`~smclab.sweeps.chunk` - one chunk: batched simulate calls reduced to metrics;
* :mod:`~smclab.sweeps.store` - the zarr store, chunk by chunk;
* :mod:`~smclab.sweeps.engine` - :func:`sweep`: Dask, the progress bar, the Dataset;
* :mod:`~smclab.sweeps.benchmark` - ``python -m smclab.sweeps.benchmark``.

:func:`smclab.sweep` is :func:`~smclab.sweeps.engine.sweep` (as :func:`smclab.simulate`
stands beside :mod:`smclab.simulation`): the function the docs and notebook 07 call, while
this package holds its parts (``smclab.sweeps.local_cluster``, ``smclab.sweeps.spec``, ...).
"""

from .engine import local_cluster, sweep, trajectories
from .spec import Noise
from .store import StoreMismatch

__all__ = ["sweep", "trajectories", "local_cluster", "Noise", "StoreMismatch"]
