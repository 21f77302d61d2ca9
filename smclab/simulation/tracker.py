"""Which runs of a simulation are still going, and how the others ended."""

from __future__ import annotations

import numpy as np

from .result import RunStatus

__all__ = ["RunTracker"]


class RunTracker:
    """The status of every run, and the runs still active.

    The simulator works on the active runs only: its arrays hold them in the
    order of :attr:`index`, and a run is addressed by its position there
    (its *slot*) while the loop runs, by its number in the batch in the result.

    Parameters
    ----------
    n_runs : int
    single : bool
        One run (arrays without a runs axis) rather than a batch.

    Attributes
    ----------
    index : ndarray of int
        Batch number of each active run, in slot order.
    """

    def __init__(self, n_runs, single):
        self.single = single
        self.index = np.arange(n_runs)
        self._statuses = [RunStatus()] * n_runs

    @property
    def n_active(self) -> int:
        return self.index.size

    @property
    def all_active(self) -> bool:
        return self.index.size == len(self._statuses)

    def stop(self, mask, t, code, reason_of):
        """Stop the active runs where `mask` holds.

        Parameters
        ----------
        mask : bool or ndarray of bool
            One per active run (slot order).
        t : float
            When they stopped.
        code : str
            A :class:`RunStatus` code.
        reason_of : callable
            ``reason_of(slot) -> str``, what happened to the run in that slot.

        Returns
        -------
        ndarray of int
            The slots stopped (they stay active until :meth:`drop`).
        """
        slots = np.flatnonzero(np.atleast_1d(mask))
        for s in slots:
            self._statuses[self.index[s]] = RunStatus(code, float(t), reason_of(s))
        return slots

    def drop(self, slots):
        """Forget the runs in `slots`; return the slots kept, for the caller's arrays."""
        keep = np.setdiff1d(np.arange(self.index.size), slots, assume_unique=True)
        self.index = self.index[keep]
        return keep

    @property
    def status(self):
        """One :class:`RunStatus` for a single run, a list for a batch."""
        return self._statuses[0] if self.single else list(self._statuses)
