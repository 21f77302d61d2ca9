"""The compiled backend of :func:`smclab.simulate`: ``backend="numba"``.

The same sampled-data loop as the numpy simulator (zero-order hold, RK4
substeps, matched disturbance, the rig's sensors, saturation, per-run status
with the same reasons, per-run plant parameters), generated as Python source
from the models' sympy forms and the laws' own functions
(:mod:`~smclab.compiled.codegen`), compiled by numba and cached on disk
(:mod:`~smclab.compiled.cache`), and run one run after the other
(:mod:`~smclab.compiled.runner`). It returns the same
:class:`~smclab.simulation.result.SimulationResult`.

Importing this package does not import numba; the first compiled simulation does.
"""

from .runner import SUPPORTED, run_compiled

__all__ = ["run_compiled", "SUPPORTED"]
