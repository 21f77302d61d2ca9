"""Reading gain maps: a specification, the Hurwitz boundary of a gain, Pareto fronts, growth rates.

A gain map is a :func:`smclab.sweep` over two gains of one law; this module holds
what turns its Dataset into the design answers of notebook 07: which points meet a
stated :class:`MapSpecification` (and which are too close to a threshold for the
answer to be trusted to the last bit), where a gain takes its polynomial out of
the Hurwitz region (:func:`hurwitz_boundary`, from the polynomial alone), the
non-dominated points of two costs (:func:`pareto_front`), and the growth rate
of a run's error envelope (:func:`envelope_rate`), which on a sliding surface is
the surface polynomial's slowest root.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import validation

__all__ = [
    "MapSpecification",
    "hurwitz_determinant",
    "hurwitz_boundary",
    "pareto_front",
    "envelope_rate",
]


@dataclass(frozen=True)
class MapSpecification:
    """What a closed loop must achieve, judged on a sweep's metrics: settle, track, stay in range.

    The thresholds apply to the metrics :func:`smclab.sweep` keeps for every run;
    :class:`smclab.robustness.Specification` judges trajectories instead (a band
    held from a deadline on), for Monte Carlo margins.

    Parameters
    ----------
    settling_time : float
        Largest settling time (s) into the sweep's settling band.
    steady_state_error : float
        Largest mean |r_d - y| over the steady-state window, in the output's unit.
    max_abs_u : float
        Largest |u| over the run, in the input's unit.
    margin : float, default 0.02
        Relative distance to a threshold within which a point is *marginal*:
        sampled switching loops differ in their last bits from one CPU to
        another, so a point that close may pass on one machine and fail on
        the next.

    Raises
    ------
    ValueError
        If a threshold is not positive or `margin` is not in [0, 1).
    """

    settling_time: float
    steady_state_error: float
    max_abs_u: float
    margin: float = 0.02

    def __post_init__(self):
        for name in ("settling_time", "steady_state_error", "max_abs_u"):
            validation.scalar("MapSpecification", name, getattr(self, name))
        m = validation.scalar("MapSpecification", "margin", self.margin, rule="nonnegative")
        if m >= 1:
            raise ValueError(f"MapSpecification: margin = {m:g} must be below 1")

    def _ratios(self, ds):
        """Each criterion's value over its threshold (NaN where the run did not finish)."""
        ok = ds["status"] == "ok"
        return [
            (ds["settling_time"] / self.settling_time).where(ok),
            (ds["steady_state_error"] / self.steady_state_error).where(ok),
            (ds["max_abs_u"] / self.max_abs_u).where(ok),
        ]

    def met(self, ds):
        """Whether each run of a sweep's Dataset meets the specification.

        Parameters
        ----------
        ds : xarray.Dataset
            A :func:`smclab.sweep` result (``status``, ``settling_time``,
            ``steady_state_error``, ``max_abs_u``).

        Returns
        -------
        xarray.DataArray of bool
            False for runs that stopped or were invalid.
        """
        ratios = self._ratios(ds)
        out = ratios[0] <= 1
        for r in ratios[1:]:
            out = out & (r <= 1)
        return out.fillna(False).astype(bool)

    def marginal(self, ds):
        """Runs whose verdict a relative change of `margin` in one criterion could flip.

        Parameters
        ----------
        ds : xarray.Dataset
            As for :meth:`met`.

        Returns
        -------
        xarray.DataArray of bool
            True where a finished run passes every criterion within ``1 + margin``
            and fails or nearly fails one within ``1 - margin``.
        """
        ratios = self._ratios(ds)
        loose = ratios[0] <= 1 + self.margin
        tight = ratios[0] <= 1 - self.margin
        for r in ratios[1:]:
            loose = loose & (r <= 1 + self.margin)
            tight = tight & (r <= 1 - self.margin)
        return (loose & ~tight).fillna(False).astype(bool)

    def as_dict(self):
        """The thresholds by name (for JSON results).

        Returns
        -------
        dict
        """
        return {
            "settling_time": self.settling_time,
            "steady_state_error": self.steady_state_error,
            "max_abs_u": self.max_abs_u,
            "margin": self.margin,
        }


def hurwitz_determinant(coeffs):
    """The Hurwitz determinant of order n - 1 of a polynomial, highest power first.

    For a polynomial of degree n with positive coefficients, all roots have
    negative real parts exactly while every leading Hurwitz minor is positive;
    where a pair of roots crosses the imaginary axis the minor of order n - 1
    vanishes (for ``s^3 + a2 s^2 + a1 s + a0`` it is ``a2 a1 - a0``).

    Parameters
    ----------
    coeffs : array_like
        ``(a_n, ..., a_0)``, with ``a_n > 0`` and degree at least 2.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the degree is below 2, the leading coefficient is not positive, or an
        entry is not finite.
    """
    a = validation.array("hurwitz_determinant", "coeffs", coeffs, rule="finite")
    n = a.size - 1
    if n < 2 or a[0] <= 0:
        raise ValueError(
            f"hurwitz_determinant: coeffs = {tuple(a.tolist())} must have degree >= 2 "
            "and a positive leading coefficient"
        )
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            k = 2 * (j + 1) - (i + 1)  # Hurwitz matrix entry H[i, j] = a_(2j - i + 1), 1-based
            if 0 <= k <= n:
                H[i, j] = a[k]
    return float(np.linalg.det(H[: n - 1, : n - 1]))


def hurwitz_boundary(coeffs, index, bracket):
    """The value of one coefficient at which the polynomial leaves the Hurwitz region.

    Solves ``hurwitz_determinant = 0`` for coefficient `index` (0 = the leading
    one) inside `bracket`, with every other coefficient as given.

    Parameters
    ----------
    coeffs : array_like
        The polynomial, highest power first.
    index : int
        Which coefficient varies.
    bracket : (float, float)
        Values of that coefficient with the determinant of opposite signs.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the determinant has the same sign at both ends of `bracket`.
    """
    base = validation.array("hurwitz_boundary", "coeffs", coeffs, rule="finite")
    i = validation.count("hurwitz_boundary", "index", index, minimum=0)

    def det(value):
        a = base.copy()
        a[i] = value
        return hurwitz_determinant(a)

    lo, hi = (float(b) for b in bracket)
    if det(lo) * det(hi) > 0:
        raise ValueError(
            f"hurwitz_boundary: bracket = ({lo:g}, {hi:g}) must hold a sign change of the "
            f"Hurwitz determinant; it is {det(lo):.3g} and {det(hi):.3g} at its ends"
        )
    return float(brentq(det, lo, hi, xtol=1e-12 * max(1.0, abs(hi)), rtol=1e-14))


def pareto_front(x, y):
    """The points no other point beats in both costs (both to be minimised).

    Parameters
    ----------
    x, y : array_like
        The two costs, one entry per point; NaN or infinite points are left out.

    Returns
    -------
    ndarray of int
        Indices into the flattened inputs, sorted by increasing `x`.

    Examples
    --------
    >>> pareto_front([1, 2, 3, 2], [3, 1, 0.5, 2]).tolist()
    [0, 1, 2]
    """
    x = np.ravel(np.asarray(x, dtype=float))
    y = np.ravel(np.asarray(y, dtype=float))
    if x.shape != y.shape:
        raise ValueError(
            f"pareto_front: x and y must have the same size, got {x.size} and {y.size}"
        )
    finite = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    order = finite[np.lexsort((y[finite], x[finite]))]  # by x, ties by y
    front, best = [], np.inf
    for i in order:
        if y[i] < best:
            front.append(i)
            best = y[i]
    return np.array(front, dtype=int)


def envelope_rate(t, error, split, t_end=None):
    """Growth rate (1/s) of a run's error envelope between two equal windows.

    ``log(max|e| over [split, t_end]) - log(max|e| over [2 split - t_end, split])``
    divided by the window's length. On a sliding surface the error obeys the
    surface polynomial, so once its fastest modes have died out this is the
    real part of the slowest root, down to the floor that chattering sets.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times.
    error : ndarray, shape (n,) or (N, n)
        The tracking error, one row per run.
    split : float
        Where the first window ends and the second starts (s).
    t_end : float, optional
        End of the second window; default ``t[-1]``.

    Returns
    -------
    float or ndarray
        One rate per run.

    Raises
    ------
    ValueError
        If the first window would start before ``t[0]``.
    """
    t = np.asarray(t, dtype=float)
    e = np.abs(np.asarray(error, dtype=float))
    t_end = float(t[-1] if t_end is None else t_end)
    width = t_end - float(split)
    if split - width < t[0] or width <= 0:
        raise ValueError(
            f"envelope_rate: split = {split:g} must leave two equal windows in "
            f"[{t[0]:g}, {t_end:g}]"
        )
    first = (t >= split - width) & (t < split)
    second = (t >= split) & (t <= t_end)
    return np.log(e[..., second].max(-1) / e[..., first].max(-1)) / width
