"""The recorded samples of a simulation, and the sums that need every sample.

Buffers are time-major (sample first), so that recording a sample writes one
contiguous block per signal; the result's arrays are views with the time axis
last, as python-control's. A buffer is filled with NaN for a run once, when
the run stops, not masked at every sample.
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
        self.signals = {"x": np.empty((n_rec, plan.plant.n_states) + shape),
                        "u": np.empty((n_rec,) + shape), "sigma": np.empty((n_rec,) + shape)}
        if n_xi is not None:
            self.signals["xi"] = np.empty((n_rec, n_xi) + shape)
        if disturbance:
            self.signals["d"] = np.empty((n_rec,) + shape)
        self.law = {name: np.empty((n_rec,) + shape) for name in law_state}
        self.written = -1          # the last recorded sample
        self._sums = None
        if self.every > 1:
            for name in ("u_energy", "u_variation"):
                self.signals[name] = np.empty((n_rec,) + shape)
            self._sums = {"u_energy": np.zeros(shape), "u_variation": np.zeros(shape),
                          "inputs": np.empty((self.every,) + shape)}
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
            sums["u_energy"] = sums["u_energy"] + (inputs ** 2 * self._dt[k - self.every:k]).sum(0)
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
            values = {**values, "u_energy": self._sums["u_energy"],
                      "u_variation": self._sums["u_variation"]}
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

        Samples not recorded yet are filled for every run at once (one
        contiguous write) when many runs stop together: the runs still active
        overwrite them as they are recorded.
        """
        law_from = k_first if law_from is None else law_from
        fill_all = runs is None or 4 * np.size(runs) >= self.signals["u"][0].size
        unwritten = self.written + 1
        for buffers, k in ((self.signals, k_first), (self.law, law_from)):
            j = -(-k // self.every)                     # first recorded sample >= k
            for buffer in buffers.values():
                if runs is None:
                    buffer[j:] = np.nan
                elif fill_all:
                    buffer[j:unwritten, ..., runs] = np.nan
                    buffer[max(j, unwritten):] = np.nan
                else:
                    buffer[j:, ..., runs] = np.nan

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

