"""Reading gain maps: the Hurwitz boundary of a gain, Pareto fronts, growth rates, robustness.

A gain map is a :func:`smclab.sweep` over two gains of one law; this module holds
what turns its Dataset into the design answers of notebook 07, beside the one
specification and margin of :mod:`smclab.robustness`: where a gain takes its polynomial
out of the Hurwitz region (:func:`hurwitz_boundary`, from the polynomial alone), the
non-dominated points of two costs (:func:`pareto_front`), the growth rate of a run's
error envelope (:func:`envelope_rate`), which on a sliding surface is the surface
polynomial's slowest root, and robustness maps: one point's runs over plants perturbed
at a grid of uncertainty levels (:func:`perturbation_sweep`, one sweep over a ``level``
axis), the counts meeting a specification level by level up to the one where they are
shown below a threshold (:func:`level_counts`) and their grid margins
(:func:`count_margins`).

Kept as aliases for notebook 07 and older code: :func:`MapSpecification` (a
:meth:`smclab.robustness.Specification.on_metrics` of settling time, steady-state error
and peak input), :func:`grid_margin` (:func:`smclab.robustness.margin` with
``scale="grid"``) and :class:`GridMargin` (:class:`smclab.robustness.GridMargin`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from . import validation
from .robustness import GridMargin, Proportion, Specification, margin, proportion

__all__ = [
    "MapSpecification",
    "hurwitz_determinant",
    "hurwitz_boundary",
    "pareto_front",
    "envelope_rate",
    "perturbation_sweep",
    "level_counts",
    "count_margins",
    "GridMargin",
    "grid_margin",
]


def MapSpecification(settling_time, steady_state_error, max_abs_u, margin=0.02):
    """Alias: the :class:`~smclab.robustness.Specification` of a design map.

    :meth:`Specification.on_metrics(settling_time=..., steady_state_error=...,
    max_abs_u=..., margin=...) <smclab.robustness.Specification.on_metrics>`, the name
    notebook 07 calls.

    Parameters
    ----------
    settling_time : float
        Largest settling time (s) into the sweep's settling band.
    steady_state_error : float
        Largest mean |r_d - y| over the steady-state window, in the output's unit.
    max_abs_u : float
        Largest |u| over the run, in the input's unit.
    margin : float, default 0.02
        Relative distance to a bound within which a point is marginal.

    Returns
    -------
    Specification

    Raises
    ------
    ValueError
        If a bound is not positive or `margin` is not in [0, 1).
    """
    return Specification.on_metrics(
        margin,
        settling_time=settling_time,
        steady_state_error=steady_state_error,
        max_abs_u=max_abs_u,
    )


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


def perturbation_sweep(plant, law, levels, *, n_draws, seed, parameters=("m", "J_1"), **kwargs):
    """One law's sweep over plants perturbed at each of a grid of uncertainty levels.

    At level ``l`` each run's plant has each of `parameters` multiplied by a factor
    log-uniform on ``[1/l, l]``, and, if the disturbance is a
    :class:`~smclab.disturbances.Sinusoid` with a nonzero amplitude, its amplitude
    too: the uncertainties are scaled together. The same seed at every level gives
    every run the same uniform numbers, so run ``i`` at level ``l`` has the factors
    ``l ** u_i`` (common random numbers: the levels differ in the level only). The
    controller keeps the nominal plant (:func:`smclab.sweep`'s default). It is one
    :func:`smclab.sweep` over the grid ``{"level": levels}`` with ``("factor", nominal)``
    draws, in this process, one chunk (one simulate call) per level: the function is
    meant to be one task of a larger computation (a Dask task, say).

    Parameters
    ----------
    plant : Model
        The nominal plant.
    law : Law
        The law at the point studied.
    levels : sequence of float
        The uncertainty levels, each above 1, increasing.
    n_draws : int
        Perturbed plants per level.
    seed : int
        Seed of the draws (:func:`smclab.sweep`).
    parameters : sequence of str, default ("m", "J_1")
        The plant's parameters that are perturbed (the ball mass and the beam's
        moment of inertia).
    **kwargs
        The other arguments of :func:`smclab.sweep` (``x0``, ``t_final``, ``Ts``,
        ``disturbance``, ``sensor``, ``window``, ``grid``, ...); not ``draws``,
        ``n_draws``, ``seed``, ``client`` or ``scheduler``.

    Returns
    -------
    xarray.Dataset
        Its first dimension ``level``, then ``draw``.

    Raises
    ------
    ValueError
        If a level is not above 1, the levels do not increase, or `kwargs` hold an
        argument this function sets.
    """
    from .disturbances import Sinusoid
    from .sweeps import sweep

    levels = validation.array("perturbation_sweep", "levels", levels, rule="finite")
    if levels.ndim != 1 or np.any(levels <= 1) or np.any(np.diff(levels) <= 0):
        raise ValueError(
            f"perturbation_sweep: levels = {levels.tolist()} must be above 1 and increase"
        )
    taken = sorted({"draws", "n_draws", "seed", "client", "scheduler"} & set(kwargs))
    if taken:
        raise ValueError(f"perturbation_sweep: {taken} are set by the function; leave them out")
    nominal = {name: float(getattr(plant.params, name)) for name in parameters}
    d = kwargs.get("disturbance")
    if isinstance(d, Sinusoid) and np.all(np.asarray(d.values()[0]) != 0):
        nominal["disturbance.amplitude"] = float(d.values()[0])
    grid = {"level": levels, **kwargs.pop("grid", {})}
    return sweep(
        plant,
        law,
        grid=grid,
        draws={k: ("factor", v) for k, v in nominal.items()},
        n_draws=n_draws,
        seed=seed,
        scheduler="synchronous",
        chunk_size=int(n_draws),
        **{"progress": False, **kwargs},
    )


def level_counts(
    plant, law, spec, levels, *, n_draws, seed, threshold=0.95, confidence=0.95, **kwargs
):
    """The runs meeting `spec` at each level, up to the first level where they are shown too few.

    The levels are run one after the other (:func:`perturbation_sweep`); after a level
    at which even the count that includes the marginal runs has its interval's upper
    end below `threshold`, the fraction is shown to be below it there, and
    :func:`grid_margin` cannot depend on the levels after it: they are not run.

    Parameters
    ----------
    plant, law
        As :func:`perturbation_sweep`.
    spec : MapSpecification
        What each run must meet.
    levels : sequence of float
        The uncertainty levels, above 1, increasing.
    n_draws, seed
        As :func:`perturbation_sweep`.
    threshold : float, default 0.95
        The fraction the margin is about.
    confidence : float, default 0.95
        Of the Clopper-Pearson intervals (:func:`smclab.robustness.proportion`).
    **kwargs
        As :func:`perturbation_sweep`.

    Returns
    -------
    dict
        ``nominal`` (the counts, 0 or 1, of the one run on the nominal plant, run
        first: if it fails even with the marginal runs, no level is run),
        ``levels`` (those run), ``tight`` and ``loose`` (:meth:`MapSpecification.counts`
        at each, lists of int), ``n`` (`n_draws`) and ``status`` (how many runs ended
        how, over the levels run).

    Raises
    ------
    ValueError
        If `kwargs` hold a ``grid`` (one point and one condition per call), or as
        :func:`perturbation_sweep`.
    """
    from .sweeps import sweep

    if "grid" in kwargs:
        raise ValueError("level_counts: no grid; one point, one condition per call")
    levels = [float(v) for v in levels]
    out = {"levels": [], "tight": [], "loose": [], "n": int(n_draws), "status": {}}
    sweep_kwargs = {k: v for k, v in kwargs.items() if k != "progress"}
    nominal = sweep(plant, law, scheduler="synchronous", progress=False, **sweep_kwargs)
    tight, loose = spec.counts(nominal)
    out["nominal"] = {"tight": int(tight.sum()), "loose": int(loose.sum())}
    if not out["nominal"]["loose"]:
        return out
    for level in levels:
        ds = perturbation_sweep(plant, law, [level], n_draws=n_draws, seed=seed, **sweep_kwargs)
        tight, loose = spec.counts(ds)
        out["levels"].append(level)
        out["tight"].append(int(tight.sum()))
        out["loose"].append(int(loose.sum()))
        for code in np.unique(ds.status.values):
            out["status"][str(code)] = out["status"].get(str(code), 0) + int(
                (ds.status.values == code).sum()
            )
        if proportion(out["loose"][-1], n_draws, confidence).high < threshold:
            break
    return out


def count_margins(counts, levels, threshold=0.95, confidence=0.95):
    """The grid margins of a :func:`level_counts` result: from the clear runs, from all.

    The grid is the nominal plant (level 1, one run: a fraction of 0 or 1, exact)
    followed by `levels`; levels that were not run (past the one where the fraction
    was shown below `threshold`, or all of them after a nominal failure) cannot
    change the margin and are left out.

    Parameters
    ----------
    counts : dict
        A :func:`level_counts` result.
    levels : sequence of float
        The levels it was given.
    threshold, confidence : float, default 0.95

    Returns
    -------
    tight, loose : GridMargin
        From the runs that meet the specification clear of its margin, and from
        those that meet it or are marginal.
    """
    grid = [1.0, *[float(v) for v in levels]]
    out = []
    for which in ("tight", "loose"):
        k0 = float(counts["nominal"][which])
        props = [Proportion(int(k0), 1, k0, k0, k0, float(confidence), "nominal")]
        props += [proportion(k, counts["n"], confidence) for k in counts[which]]
        out.append(grid_margin(grid[: len(props)], props, threshold, grid=grid))
    return tuple(out)


def grid_margin(levels, proportions, threshold=0.95, grid=None):
    """Alias: :func:`smclab.robustness.margin` with ``scale="grid"``, the last level of a grid
    up to which a fraction stays at or above `threshold`.

    Parameters
    ----------
    levels, proportions, threshold, grid
        As :func:`smclab.robustness.margin`.

    Returns
    -------
    GridMargin

    Examples
    --------
    >>> ps = [proportion(80, 80), proportion(78, 80), proportion(60, 80)]
    >>> grid_margin([1.1, 1.5, 2.0], ps).text()
    '1.5 (1.1-1.5)'
    """
    return margin(levels, proportions, threshold, scale="grid", grid=grid)
