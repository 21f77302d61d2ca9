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

__all__ = [
    "Reference",
    "Constant",
    "Piecewise",
    "Sinusoid",
    "FunctionReference",
    "as_reference",
    "sinusoid",
]


def sinusoid(t, amplitude, omega, offset, phase):
    """``offset + amplitude sin(omega t + phase)``, the formula of :class:`Sinusoid`.

    For arrays (all samples or all runs) or numbers (one); the compiled
    backend compiles this function for a sinusoidal disturbance.

    Parameters
    ----------
    t : float or ndarray
        Time(s).
    amplitude, omega, offset, phase : float or ndarray
        The sinusoid's values (one per run of a batch, if arrays).

    Returns
    -------
    float or ndarray
    """
    return offset + amplitude * np.sin(omega * t + phase)


class Reference:
    """Base class: ``derivatives(t, n)`` returns ``[r, r', ..., r^(n)]``.

    ``t`` is one time (a list of ``n + 1`` numbers comes back) or an array of
    times, for which a subclass answers with one array call: an array of shape
    ``(n + 1, t.size)``, what the compiled backend tabulates before its loop.
    """

    def derivatives(self, t, n):
        """``[r, r', ..., r^(n)]`` at time(s) `t`.

        Parameters
        ----------
        t : float or ndarray
            One time, or a 1-D array of times.
        n : int
            The highest derivative.

        Returns
        -------
        list of float or ndarray
            ``n + 1`` numbers for one time; shape ``(n + 1, t.size)`` for an array.
        """
        raise NotImplementedError

    def __call__(self, t):
        """The reference value at time(s) ``t``."""
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return self.derivatives(float(t), 0)[0]
        return np.asarray(self.derivatives(t.reshape(-1), 0)[0]).reshape(t.shape)


def _is_array(t):
    """Whether `t` is an array of times (a 1-D array), not one time; cheap for a float."""
    return isinstance(t, np.ndarray) and t.ndim > 0


def _zeros_above(value, t, n):
    """``[value, 0, ..., 0]`` (n zeros) at time(s) `t`: a list, or ``(n + 1, t.size)``."""
    if not _is_array(t):
        return [value] + [0.0] * n
    out = np.zeros((n + 1, np.size(t)))
    out[0] = value
    return out


class Constant(Reference):
    """A set point ``r_d(t) = value``.

    Parameters
    ----------
    value : float
        The set point, finite.
    """

    def __init__(self, value):
        self.value = validation.scalar("Constant", "value", value, rule="finite")

    def derivatives(self, t, n):
        return _zeros_above(self.value, t, n)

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
            raise ValueError(
                f"Piecewise: times {list(self.times)} and levels "
                f"{list(self.levels)} must be 1-D and of equal, nonzero length"
            )
        if np.any(np.diff(self.times) <= 0):
            raise ValueError(f"Piecewise: times {list(self.times)} must increase strictly")
        if not (np.all(np.isfinite(self.times)) and np.all(np.isfinite(self.levels))):
            raise ValueError("Piecewise: times and levels must be finite")

    def _index(self, t):
        return np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, None)

    def derivatives(self, t, n):
        level = self.levels[self._index(t)]
        return _zeros_above(level if _is_array(t) else float(level), t, n)

    def __call__(self, t):
        return self.levels[self._index(np.asarray(t, dtype=float))]

    def __repr__(self):
        return f"Piecewise(times={self.times.tolist()}, levels={self.levels.tolist()})"


class Sinusoid(Reference):
    """``offset + amplitude sin(omega t + phase)``: a reference with exact derivatives, or a
    matched disturbance.

    As a disturbance (``simulate(..., disturbance=Sinusoid(...))``) it is data
    that both backends read, and each value may be one per run of a batch; as
    a reference its values are numbers.

    Parameters
    ----------
    amplitude, omega : float or array_like of shape (N,)
    offset, phase : float or array_like of shape (N,), default 0
        Finite; one value for every run, or (a disturbance) one per run.

    Raises
    ------
    ValueError
        If a value is not finite or not a number or a 1-D array.

    Examples
    --------
    >>> d = Sinusoid(0.5, 2.0, offset=0.3)
    >>> round(float(d(0.0)), 6)
    0.3
    """

    def __init__(self, amplitude, omega, offset=0.0, phase=0.0):
        for name, value in (
            ("amplitude", amplitude),
            ("omega", omega),
            ("offset", offset),
            ("phase", phase),
        ):
            v = np.asarray(value, dtype=float) if not isinstance(value, str) else None
            if v is None or v.ndim > 1 or not np.all(np.isfinite(v)):
                raise ValueError(
                    f"Sinusoid: {name} = {value!r} must be a finite number or a "
                    "1-D array of finite numbers (one per run)"
                )
            setattr(self, name, v if v.ndim else float(v))

    @property
    def per_run(self) -> bool:
        """Whether some value is one per run (an array): a disturbance, not a reference."""
        return any(np.ndim(v) for v in self.values())

    def values(self):
        """``(amplitude, omega, offset, phase)``."""
        return self.amplitude, self.omega, self.offset, self.phase

    def derivatives(self, t, n):
        if _is_array(t):
            arg = self.omega * np.asarray(t, dtype=float) + self.phase
            out = np.empty((n + 1, arg.size))
            out[0] = self.offset + self.amplitude * np.sin(arg)
            for k in range(1, n + 1):
                out[k] = self.amplitude * self.omega**k * np.sin(arg + k * math.pi / 2)
            return out
        arg = self.omega * t + self.phase
        out = [self.offset + self.amplitude * math.sin(arg)]
        for k in range(1, n + 1):
            out.append(self.amplitude * self.omega**k * math.sin(arg + k * math.pi / 2))
        return out

    def __call__(self, t):
        return sinusoid(t, *self.values())

    def __repr__(self):
        if self.per_run:
            return (
                f"Sinusoid(amplitude={self.amplitude!r}, omega={self.omega!r}, "
                f"offset={self.offset!r}, phase={self.phase!r})"
            )
        return (
            f"Sinusoid(amplitude={self.amplitude:g}, omega={self.omega:g}, "
            f"offset={self.offset:g}, phase={self.phase:g})"
        )


class FunctionReference(Reference):
    """A function of time whose derivatives are taken as zero, as the thesis does.

    Parameters
    ----------
    fn : callable
        ``fn(t) -> float`` for one time. It is called once per time (also for
        an array of times): nothing says it accepts arrays.
    """

    def __init__(self, fn):
        if not callable(fn):
            raise TypeError(
                f"reference must be a number, a callable or a Reference, got {type(fn).__name__}"
            )
        self.fn = fn

    def derivatives(self, t, n):
        if _is_array(t):
            values = np.array([float(self.fn(ti)) for ti in np.asarray(t, dtype=float).tolist()])
            return _zeros_above(values, t, n)
        return [float(self.fn(t))] + [0.0] * n

    def __repr__(self):
        return f"FunctionReference({getattr(self.fn, '__name__', self.fn)!r})"


def as_reference(ref) -> Reference:
    """A :class:`Reference` from a number, a function of ``t`` or a Reference.

    Parameters
    ----------
    ref : float, callable or Reference
        The reference.

    Returns
    -------
    Reference

    Raises
    ------
    ValueError
        For a :class:`Sinusoid` with one value per run (a disturbance's).
    """
    if isinstance(ref, Sinusoid) and ref.per_run:
        raise ValueError(
            f"reference = {ref!r} has one value per run; a reference's "
            "values must be numbers (one-per-run values are for a disturbance)"
        )
    if isinstance(ref, Reference):
        return ref
    if isinstance(ref, (int, float, np.integer, np.floating)):
        return Constant(ref)
    return FunctionReference(ref)
