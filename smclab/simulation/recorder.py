"""The recorded samples of a simulation, and the sums that need every sample.

Buffers are time-major (sample first), so that recording a sample writes one
contiguous block per signal; the result's arrays are views with the time axis
last, as python-control's. Buffers start as NaN: a run that stops is not
written again, so nothing is masked, at any sample.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Recorder"]


class Recorder:
    """Buffers for the recorded samples of the plant, controller and law states.

    Parameters
    ----------
    plan : Plan
    n_xi : int or None
        Number of canonical variables (the relative degree) to record; None
        not to record them (without a sensor they are a function of ``x``,
        which :attr:`SimulationResult.xi` evaluates when asked).
    law_state : dict of str -> ndarray
        The law's internal states at the first sample (names and shapes).
    disturbance : bool
        Whether to record the disturbance.

    Notes
    -----
    With ``record_every = m > 1`` the recorder also keeps the input of every
    sample between two recorded ones, and adds up ``int u^2 dt`` (the held
    input: ``sum u_k^2 (t_(k+1) - t_k)``) and the total variation ``sum |u_k -
    u_(k-1)|`` of each run over them; it records their running values with the
    other signals, so that the energy and the chattering index of a decimated
    result are those of every sample.
    """

    def __init__(self, plan, n_xi, law_state, disturbance):
        self.every = plan.record_every
        n_rec = plan.n_steps // self.every + 1
        shape = plan.runs_shape
        self.t = plan.t0 + plan.Ts * self.every * np.arange(n_rec)
        self.signals = {
            "x": _unrecorded((n_rec, plan.plant.n_states) + shape),
            "u": _unrecorded((n_rec,) + shape),
            "sigma": _unrecorded((n_rec,) + shape),
        }
        if n_xi is not None:
            self.signals["xi"] = _unrecorded((n_rec, n_xi) + shape)
        if disturbance:
            self.signals["d"] = _unrecorded((n_rec,) + shape)
        self.law = {name: _unrecorded((n_rec,) + shape) for name in law_state}
        self.written = -1  # the last recorded sample
        self._sums = None
        if self.every > 1:
            for name in ("u_energy", "u_variation"):
                self.signals[name] = _unrecorded((n_rec,) + shape)
            self._sums = {
                "u_energy": np.zeros(shape),
                "u_variation": np.zeros(shape),
                "inputs": np.empty((self.every,) + shape),
            }
            # t_(k+1) - t_k, computed as the sample times are (t0 + k Ts): what the
            # full-rate energy's np.diff(t) gives
            k = np.arange(plan.n_steps + 1)
            self._dt = np.diff(plan.t0 + k * plan.Ts).reshape((-1,) + (1,) * len(shape))

    def due(self, k):
        """Whether sample `k` is one to record."""
        return k % self.every == 0

    def accumulate(self, k, u):
        """Fold the input of sample `k` (of the active runs) into the running sums.

        At a recorded sample the sums grow by the ``m`` inputs since the last
        one: the energy up to ``t_k``, the variation up to ``u_k``.
        """
        sums = self._sums
        if sums is None:
            return
        i, inputs = k % self.every, sums["inputs"]
        if i == 0 and k > 0:
            steps = np.abs(np.diff(inputs, axis=0)).sum(0) + np.abs(u - inputs[-1])
            sums["u_variation"] = sums["u_variation"] + steps
            sums["u_energy"] = sums["u_energy"] + (inputs**2 * self._dt[k - self.every : k]).sum(0)
        inputs[i] = u

    def record(self, k, slots, values, law_state):
        """Record sample `k` of the active runs (`k` must be :meth:`due`).

        Parameters
        ----------
        k : int
            Sample number.
        slots : ndarray of int or None
            Batch numbers of the active runs, in the order of the values;
            None when every run is active.
        values : dict
            ``x, xi, u, sigma`` (and ``d``) of the active runs.
        law_state : dict
            The law's internal states of the active runs.
        """
        if self._sums is not None:
            values = {
                **values,
                "u_energy": self._sums["u_energy"],
                "u_variation": self._sums["u_variation"],
            }
        j = self.written = k // self.every
        for buffers, source in ((self.signals, values), (self.law, law_state)):
            if slots is None:
                for name, buffer in buffers.items():
                    buffer[j] = source[name]
            else:
                for name, buffer in buffers.items():
                    buffer[j][..., slots] = source[name]

    def stop(self, runs, k_first, law_from=None):
        """NaN for batch runs `runs` from sample `k_first` on (the law's states from `law_from`).

        `runs` is None for a single run. The buffers start as NaN and a stopped
        run is not recorded again, so only what is already recorded is cleared:
        the sample of a run stopped after its input was recorded (a singular
        canonical form).
        """
        law_from = k_first if law_from is None else law_from
        end = self.written + 1
        for buffers, k in ((self.signals, k_first), (self.law, law_from)):
            j = -(-k // self.every)  # first recorded sample >= k
            if j >= end:
                continue
            for buffer in buffers.values():
                if runs is None:
                    buffer[j:end] = np.nan
                else:
                    buffer[j:end, ..., runs] = np.nan

    def take(self, keep):
        """Keep the running sums of the slots `keep` only (the others have stopped)."""
        if self._sums is not None:
            self._sums = {k: v[..., keep] for k, v in self._sums.items()}

    def arrays(self):
        """The recorded signals with time as the last axis (views of the buffers)."""

        def last(buffer):
            return np.moveaxis(buffer, 0, -1)

        out = {name: last(b) for name, b in self.signals.items()}
        out["law_states"] = {name: last(b) for name, b in self.law.items()}
        return out


def _unrecorded(shape):
    """A buffer of NaN, its memory written now rather than sample by sample.

    Besides marking what is never recorded (the samples after a run stops),
    writing the whole buffer at once takes its pages while the memory the
    previous simulation freed is still there to reuse. On a virtual machine
    that hands free memory back to its host (free page reporting, as on the CI
    machine), buffers touched a sample at a time through a run of several
    seconds find that memory gone and fault every page back in from the host,
    which costs more than filling the buffer once (see the benchmark's
    recording rows, with and without huge pages).
    """
    return np.full(shape, np.nan)
