"""Printed results that read the same on every CPU.

A sliding-mode loop switches on the sign of a variable that sits at zero, so it
amplifies the last bits of its arithmetic: another CPU (another libm, BLAS kernel or
SIMD width) gives a trajectory that differs after a while, and a figure of its
steady state (a chattering index, a sigma band) may differ in its second digit. A
notebook prints such a figure from a small ensemble of runs whose initial states
differ in their last bits, and shows whether the ensemble agrees at the printed
precision:

>>> import numpy as np
>>> ulp_ensemble([0.28, 0.0], n=3)[0] - 0.28
array([-5.55111512e-17,  0.00000000e+00,  5.55111512e-17])
>>> agreed([0.1213, 0.1209, 0.1211], "{:.2f}")
'0.12'
>>> agreed([4.1e3, 4.5e3, 4.8e3], "{:.2g}")
'≈4.5e+03'

A figure that the ensemble agrees on is printed as it is, and nbval compares it
exactly; one it does not agree on is printed as the ensemble's median after
:data:`APPROX`, and ``notebooks/nbval_sanitize.cfg`` hides its digits from nbval
(the chapter's tests check it within a stated tolerance instead).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

__all__ = ["APPROX", "agreed", "agreed_row", "bound", "median_figures", "ulp_ensemble"]

#: Marks a printed figure whose last digit the ensemble does not agree on.
APPROX = "≈"


def ulp_ensemble(x0, n: int = 7):
    """`n` copies of the initial state `x0`, the k-th moved by ``k - n // 2`` ulps.

    Parameters
    ----------
    x0 : array_like, shape (n_states,)
        One initial state.
    n : int, optional
        Size of the ensemble, odd so that its middle run (index ``n // 2``) starts
        at `x0` exactly; default 7.

    Returns
    -------
    numpy.ndarray, shape (n_states, n)
        The states as columns, as :func:`smclab.simulate` takes a batch. Every
        non-zero entry is moved by whole units in its last place; a zero stays zero.
    """
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim != 1:
        raise ValueError(
            f"ulp_ensemble: x0 must be one state of shape (n_states,), got shape {x0.shape}"
        )
    if not (isinstance(n, (int, np.integer)) and n >= 1 and n % 2 == 1):
        raise ValueError(f"ulp_ensemble: n = {n!r} must be a positive odd integer")
    k = np.arange(n) - n // 2
    return x0[:, None] + k[None, :] * np.where(x0 != 0.0, np.spacing(np.abs(x0)), 0.0)[:, None]


def agreed(values: Sequence[float], fmt: str | Callable[[float], str]) -> str:
    """`values` as `fmt` prints them if that text holds, else their median after ``≈``.

    The text holds if every value prints it and so does every number within three
    times the values' spread (at least a relative 1e-9) of the smallest and the
    largest. Another CPU gives another ensemble, with a spread of the same order: a
    figure whose ensemble lies next to a rounding boundary, or on one, could print
    otherwise there, and one whose spread is a sizeable part of the last digit
    (from a seventh of it on) is marked whatever its value, so that the mark does
    not come and go with the CPU.

    Parameters
    ----------
    values : sequence of float
        One figure measured on each run of an ensemble (:func:`ulp_ensemble`);
        ``inf`` is allowed (for example "never settles").
    fmt : str or callable
        A format string with one field (``"{:.2g}"``) or a function of one float.

    Returns
    -------
    str
        The common text, or :data:`APPROX` followed by the median in that format.
    """
    show = fmt.format if isinstance(fmt, str) else fmt
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        raise ValueError("agreed: values is empty; pass one figure per run of the ensemble")
    texts = {show(v) for v in values}
    lo, hi = float(np.min(values)), float(np.max(values))
    if np.isfinite(lo) and np.isfinite(hi):
        margin = max(3.0 * (hi - lo), 1e-9 * max(abs(lo), abs(hi)))
        texts |= {show(lo - margin), show(hi + margin)}
    if len(texts) == 1:
        return texts.pop()
    return APPROX + show(float(np.median(values)))


def agreed_row(runs, columns) -> str:
    """One table row: each column's figure over an ensemble's runs by :func:`agreed`, aligned.

    Parameters
    ----------
    runs : mapping or sequence of mappings
        The figures of one run (``{"J": 71.1, ...}``) or of each run of an ensemble.
    columns : sequence of tuples
        ``(key, fmt, width)`` or ``(key, fmt, width, scale)`` for each column:
        the figure ``scale * run[key]`` is printed with `fmt` (see :func:`agreed`)
        right-aligned in `width` characters.

    Returns
    -------
    str
        The cells joined by single spaces.
    """
    runs = [runs] if isinstance(runs, Mapping) else list(runs)
    cells = []
    for key, fmt, width, *scale in columns:
        factor = scale[0] if scale else 1.0
        cells.append(f"{agreed([factor * run[key] for run in runs], fmt):>{width}s}")
    return " ".join(cells)


def median_figures(runs: Sequence[Mapping]) -> dict:
    """The median over an ensemble's runs of each numeric figure (others from the first run).

    Parameters
    ----------
    runs : sequence of mappings
        The figures of each run, with the same keys.

    Returns
    -------
    dict
        The same keys; a number is the median of its values over the runs, anything
        else (a status string) the first run's value.
    """
    if not runs:
        raise ValueError("median_figures: runs is empty")
    first = runs[0]
    return {
        key: float(np.median([run[key] for run in runs]))
        if isinstance(value, (int, float, np.number)) and not isinstance(value, bool)
        else value
        for key, value in first.items()
    }


def bound(value: float, limit: float, fmt: str = "{:.1e}") -> str:
    """A round-off figure: ``"below <limit>"`` if ``|value| < limit``, else `value` in `fmt`.

    Parameters
    ----------
    value : float
        A difference expected to be round-off (two computations of one quantity).
    limit : float
        The bound it is printed against, far above round-off (e.g. ``1e-12``).
    fmt : str, optional
        How a value at or above the bound is printed.

    Returns
    -------
    str
    """
    return f"below {limit:.0e}" if abs(value) < limit else fmt.format(value)
