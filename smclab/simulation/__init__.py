"""Sampled-data simulation: a digital controller in a loop with a continuous plant.

At each sample instant ``t_k = t0 + k Ts`` the controller measures the state
(through an optional sensor model), evaluates the canonical form of its own
model and its law, and holds the input constant until ``t_(k+1)`` (zero-order
hold). Between samples the plant is integrated with fixed-step fourth-order
Runge-Kutta, ``substeps`` steps per sample, with the matched disturbance
added to the held input at each stage. Everything is vectorised over runs:
``x0`` of shape ``(n, N)`` simulates N runs in one numpy pass.

A run that diverges, leaves its model's domain (the ball off the beam) or
meets a singular canonical form (``gamma = 0``) is stopped there; its status
says when and why, its samples after that instant are NaN, and it costs
nothing afterwards.

The rooms, one job each:

* :mod:`~smclab.simulation.plan` - every argument checked once, into a frozen
  :class:`~smclab.simulation.plan.Plan`;
* :mod:`~smclab.simulation.tracker` - which runs are still going and how the
  others ended (:class:`~smclab.simulation.tracker.RunTracker`);
* :mod:`~smclab.simulation.recorder` - the recorded samples, NaN after a run
  stops, and the sums that need every sample
  (:class:`~smclab.simulation.recorder.Recorder`);
* :mod:`~smclab.simulation.loop` - the numpy backend, the loop itself
  (the compiled one is :mod:`smclab.compiled`);
* :mod:`~smclab.simulation.result` - what comes back
  (:class:`SimulationResult`, :class:`RunStatus`), how both backends word a
  stopped run's reason and build the result.

:func:`smclab.simulate` (:mod:`smclab.simulator`) checks the arguments into a
plan and looks the backend up in its table.
"""

from .result import RunStatus, SimulationError, SimulationResult

__all__ = ["SimulationResult", "RunStatus", "SimulationError"]
