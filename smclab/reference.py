"""Reference signals ``r_d(t)`` with the derivatives tracking laws need.

A law tracking ``r_d`` through the phase variables needs ``r_d``, its first
``n - 1`` derivatives (the tracking errors ``e_i = xi_i - r_d^(i-1)``) and the
n-th (feed-forward). The thesis' laws (4.53), (5.43)-(5.49) subtract ``r_d``
from ``xi_1`` only; a plain number or function of ``t`` given as a reference
reproduces that (its derivatives are taken as zero). The classes here also
supply exact derivatives.
"""

from __future__ import annotations

import math

import numpy as np

from . import validation

__all__ = ["Reference", "Constant", "Piecewise", "Sinusoid", "FunctionReference",
           "as_reference"]


class Reference:
    """Base class: ``derivatives(t, n)`` returns ``[r, r', ..., r^(n)]``."""

    def derivatives(self, t, n):
        raise NotImplementedError

    def __call__(self, t):
        """The reference value at time(s) ``t``."""
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return self.derivatives(float(t), 0)[0]
        return np.array([self.derivatives(float(ti), 0)[0] for ti in t])


class Constant(Reference):
    """A set point ``r_d(t) = value``."""

    def __init__(self, value):
        self.value = validation.scalar("Constant", "value", value, rule="finite")

    def derivatives(self, t, n):
        return [self.value] + [0.0] * n

    def __call__(self, t):
        return np.full(np.shape(t), self.value) if np.ndim(t) else self.value

    def __repr__(self):
        return f"Constant({self.value:g})"


class Piecewise(Reference):
    """Piecewise-constant reference, e.g. the square wave (4.55).

    Parameters
    ----------
    times : sequence of float
        Increasing switching times; ``levels[i]`` holds from ``times[i]``
        until ``times[i + 1]`` (the last one forever). ``times[0]`` is the
        start; before it the first level holds.
    levels : sequence of float
        One level per switching time.
    """

    def __init__(self, times, levels):
        self.times = np.asarray(times, dtype=float)
        self.levels = np.asarray(levels, dtype=float)
        if self.times.ndim != 1 or self.times.shape != self.levels.shape or not len(self.times):
            raise ValueError(f"Piecewise: times {list(self.times)} and levels "
                             f"{list(self.levels)} must be 1-D and of equal, nonzero length")
        if np.any(np.diff(self.times) <= 0):
            raise ValueError(f"Piecewise: times {list(self.times)} must increase strictly")
        if not (np.all(np.isfinite(self.times)) and np.all(np.isfinite(self.levels))):
            raise ValueError("Piecewise: times and levels must be finite")

    def _index(self, t):
        return np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, None)

    def derivatives(self, t, n):
        return [float(self.levels[self._index(t)])] + [0.0] * n

    def __call__(self, t):
        return self.levels[self._index(np.asarray(t, dtype=float))]

    def __repr__(self):
        return f"Piecewise(times={self.times.tolist()}, levels={self.levels.tolist()})"


class Sinusoid(Reference):
    """``r_d(t) = offset + amplitude sin(omega t + phase)`` with exact derivatives."""

    def __init__(self, amplitude, omega, offset=0.0, phase=0.0):
        for name, value in (("amplitude", amplitude), ("omega", omega), ("offset", offset),
                            ("phase", phase)):
            setattr(self, name, validation.scalar("Sinusoid", name, value, rule="finite"))

    def derivatives(self, t, n):
        arg = self.omega * t + self.phase
        out = [self.offset + self.amplitude * math.sin(arg)]
        for k in range(1, n + 1):
            out.append(self.amplitude * self.omega ** k * math.sin(arg + k * math.pi / 2))
        return out

    def __call__(self, t):
        return self.offset + self.amplitude * np.sin(self.omega * np.asarray(t) + self.phase)

    def __repr__(self):
        return (f"Sinusoid(amplitude={self.amplitude:g}, omega={self.omega:g}, "
                f"offset={self.offset:g}, phase={self.phase:g})")


class FunctionReference(Reference):
    """A function of time whose derivatives are taken as zero, as the thesis does."""

    def __init__(self, fn):
        if not callable(fn):
            raise TypeError(f"reference must be a number, a callable or a Reference, "
                            f"got {type(fn).__name__}")
        self.fn = fn

    def derivatives(self, t, n):
        return [float(self.fn(t))] + [0.0] * n

    def __repr__(self):
        return f"FunctionReference({getattr(self.fn, '__name__', self.fn)!r})"


def as_reference(ref) -> Reference:
    """A :class:`Reference` from a number, a function of ``t`` or a Reference."""
    if isinstance(ref, Reference):
        return ref
    if isinstance(ref, (int, float, np.integer, np.floating)):
        return Constant(ref)
    return FunctionReference(ref)

