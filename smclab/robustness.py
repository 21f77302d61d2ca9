"""Robustness measured: the fraction of perturbed runs that meets a stated specification.

A claim that a law is "robust" is a statement about a family of plants, so it is
measured on one: draw the plants, run the law on each, count the runs that meet a
specification stated beforehand, and give the count with its binomial confidence
interval. The *margin* is the uncertainty level at which that fraction falls below a
threshold (95 %), found on a grid of levels, with the interval that the confidence
intervals of the fractions give it.

The pieces, each usable alone:

* :class:`Specification` - what a run must do: finish, and keep each of its
  :class:`Criterion` (a metric of :data:`smclab.metrics.METRICS` or one's own, such as
  :func:`band_time` and :func:`window_error`, with a bound in the metric's unit) within
  its bound. One type judges a sweep's Dataset and a simulation's result alike
  (:meth:`Specification.met`, :meth:`~Specification.slack`,
  :meth:`~Specification.marginal`, :meth:`~Specification.counts`,
  :meth:`~Specification.judge`); :meth:`Specification.tracking` is a band held from a
  deadline on and a final error, :meth:`Specification.on_metrics` bounds on the metrics a
  sweep keeps (a design map's, :mod:`smclab.design_maps`);
* :func:`proportion` - ``k`` of ``n`` with its Clopper-Pearson interval, from
  :meth:`scipy.stats.binomtest(k, n).proportion_ci <scipy.stats.binomtest>`;
* :func:`margin` - the level at which a sequence of proportions falls below the
  threshold, and its interval: interpolated between the levels (:class:`Margin`) or as a
  level of the grid (``scale="grid"``, :class:`GridMargin`);
* :class:`Draws` - the random numbers of a Monte Carlo, one independent stream each for
  the plant's parameters, the scenario (initial state, disturbance) and the measurement
  noise (:meth:`numpy.random.SeedSequence.spawn`). Run ``i`` takes its numbers from its
  own child sequence, so what it receives depends on the seed and ``i`` only: not on
  the number of runs, nor on how the runs are cut into simulate calls. The noise, which
  :class:`smclab.sensors.GaussianNoise` draws for a whole simulate call, is drawn per
  block of runs (:attr:`Draws.block`), each block with its own child seed: any grouping
  of whole blocks gives the same runs;
* :func:`perturbed` - a parameter set whose named parameters are off by log-uniform
  factors within ``[1/level, level]``;
* :func:`run_batch` - one law on a batch of runs, judged: a :func:`smclab.sweep` whose
  draws are the batch's runs (given values of the initial states, the parameters, the
  disturbance; the noise per block, :class:`smclab.sweeps.Noise`), measured with the
  specification's metrics: what the margin's levels each need;
* :func:`run_with_pulse` - the same with an extra matched disturbance during the first
  seconds only (a disturbance in the reaching phase): one run each, its disturbance a
  :class:`smclab.disturbances.Pulse`.

A sweep takes the same inputs: perturbation levels as a grid axis over ``("factor",
nominal)`` draws, given draws (``("values", ...)``), a :class:`~smclab.disturbances.Pulse`
as its disturbance, the noise per block (:class:`smclab.sweeps.Noise`), and a
specification's measures as its metrics (see ``docs/sweeps.md``).

Example: the fraction of 20 runs of FOSMC whose ball mass is off by up to x/÷ 3 that
settle into +-3.6 mm within 10 s and stay there:

>>> import numpy as np, smclab
>>> from smclab.gains import gain_set
>>> plant = smclab.BallBeam()
>>> law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=0.22)
>>> draws = Draws(seed=1, n_runs=20, n_plant=1)
>>> spec = Specification.tracking(band=3.6e-3, deadline=10.0, window=5.0, max_error=1e-3)
>>> params = perturbed(plant.params, ["m"], 3.0, draws.plant())
>>> x0 = np.tile([[0.35], [0.0], [0.0], [0.0]], 20)
>>> outcome = run_batch(plant, law, spec, 0.22, x0, params=params, Ts=1e-3)
>>> outcome.proportion.k, outcome.proportion.n
(20, 20)
>>> round(outcome.proportion.low, 3)
0.832
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import validation
from .metric_registry import Metric, Response

__all__ = [
    "Specification",
    "Criterion",
    "band_time",
    "window_error",
    "Judgement",
    "Proportion",
    "proportion",
    "Margin",
    "GridMargin",
    "margin",
    "Draws",
    "perturbed",
    "run_batch",
    "run_with_pulse",
]


# -- the specification --------------------------------------------------------------------
def band_time(band):
    """The metric "time into ``|y - target| <= band`` for good", for a :class:`Criterion`.

    Parameters
    ----------
    band : float
        Half-width of the band, in the output's unit (absolute: the same for every run).

    Returns
    -------
    Metric
        ``band_time`` (s): the first sample time from which every sample to the end is in
        the band, ``inf`` if the last one is not.
    """
    band = validation.scalar("band_time", "band", band)

    def first_time_in(r):
        outside = np.abs(np.atleast_2d(r.y) - r.target) > band
        n = r.t.size
        last = np.where(outside.any(-1), n - 1 - np.argmax(outside[:, ::-1], -1), -1)
        return np.where(last < n - 1, r.t[np.minimum(last + 1, n - 1)], np.inf)

    return Metric(
        "band_time",
        "s",
        "time into the band",
        f"first time from which |y - target| stays within {band:g} (the output's unit; "
        "inf if never)",
        first_time_in,
        {"batch", "sweep"},
    )


def window_error(window):
    """The metric "mean ``|y - target|`` over the last `window` seconds", for a :class:`Criterion`.

    Parameters
    ----------
    window : float
        Length (s) of the final window.

    Returns
    -------
    Metric
        ``window_error``, in the output's unit; computed one run at a time (a mean).
    """
    window = validation.scalar("window_error", "window", window)

    def mean_error(r):
        e = np.abs(r.y - r.target)
        return np.mean(e[..., r.t >= r.t[-1] - window], axis=-1)

    return Metric(
        "window_error",
        "{y}",
        "final mean error",
        f"mean |y - target| over the last {window:g} s",
        mean_error,
        {"batch", "sweep"},
        per_run=True,
    )


@dataclass(frozen=True)
class Criterion:
    """An upper bound on one metric of a run: ``metric <= bound``, in the metric's unit.

    Attributes
    ----------
    metric : Metric
        A registry entry (:data:`smclab.metrics.METRICS`) or a measure of one's own
        (:func:`band_time`, :func:`window_error`).
    bound : float
        The largest value that meets it, positive, in :attr:`units`.
    """

    metric: Metric
    bound: float

    def __post_init__(self):
        if not isinstance(self.metric, Metric):
            raise TypeError(f"Criterion: metric = {self.metric!r} must be a Metric")
        bound = validation.scalar("Criterion", f"bound of {self.metric.name}", self.bound)
        object.__setattr__(self, "bound", bound)

    @property
    def name(self):
        """The metric's name."""
        return self.metric.name

    @property
    def units(self):
        """The bound's unit: the metric's, in the signals' units (``"s"``, ``"{y}"``, ...)."""
        return self.metric.units


@dataclass(frozen=True)
class Judgement:
    """Runs measured against a :class:`Specification`.

    Attributes
    ----------
    met : ndarray of bool, shape (N,)
        Whether each run meets the specification.
    ok : ndarray of bool
        Whether each run finished (kept its domain); a run that stopped does not meet it.
    values : dict of str -> ndarray
        Each criterion's metric, by name (NaN for a stopped run).
    slack : ndarray
        :meth:`Specification.slack`: by how much each run clears the nearest bound, as a
        fraction of it, negative for a run that fails it (``-inf`` if it stopped). A run
        with a small ``|slack|`` could fall on the other side with another CPU's
        rounding; see :meth:`borderline`.
    proportion : Proportion
        ``met.sum()`` of ``N``, with its interval.
    """

    met: np.ndarray
    ok: np.ndarray
    values: dict
    slack: np.ndarray
    proportion: Proportion

    def borderline(self, tolerance=0.02):
        """The number of runs whose slack is within `tolerance` of zero.

        Parameters
        ----------
        tolerance : float, default 0.02
            A fraction of the bounds (2 % of a deadline, of an error bound).

        Returns
        -------
        int
        """
        return int(np.sum(np.abs(self.slack) <= tolerance))


@dataclass(frozen=True)
class Specification:
    """What a run must do: finish, and keep each of a few metrics within a bound.

    A run meets it if the simulator did not stop it (the ball stayed on the beam, nothing
    diverged) and each criterion's metric is at most its bound. The same specification
    judges a sweep's Dataset (its variables are the metrics; give the sweep
    ``metrics=spec.measures()`` for measures outside the registry) and a simulation's
    result (measured with :func:`smclab.metrics.measure`), with the same numbers.

    Two kinds are built by name: :meth:`on_metrics`, bounds on registry metrics
    (settling time into the 2 % band, steady-state error, peak input: a design map's), and
    :meth:`tracking`, a band held from a deadline on and a final mean error (a Monte Carlo
    margin's).

    Attributes
    ----------
    criteria : tuple of Criterion
    margin : float, default 0.02
        Relative distance to a bound within which a run is *marginal* (:meth:`marginal`):
        sampled switching loops differ in their last bits from one CPU to another, so a run
        that close may pass on one machine and fail on the next.
    horizon : float or None
        The length (s) the runs must have, for criteria that need it (:meth:`tracking`).
    parameters : tuple of (str, float)
        What the measures were built with (a tracking specification's ``deadline``,
        ``band``, ``window``, ``max_error``), readable as attributes.

    Each criterion's bound is an attribute too, by its metric's name
    (``spec.settling_time``).

    Examples
    --------
    >>> spec = Specification.from_nominal(3.2, band=3.6e-3, factor=1.5, floor=10.0,
    ...                                   window=5.0, max_error=1e-3)
    >>> spec.deadline, spec.horizon, [c.name for c in spec.criteria]
    (10.0, 15.0, ['band_time', 'window_error'])
    >>> Specification.on_metrics(settling_time=5.0, max_abs_u=50.0).settling_time
    5.0
    """

    criteria: tuple
    margin: float = 0.02
    horizon: float | None = None
    parameters: tuple = ()

    def __post_init__(self):
        criteria = tuple(self.criteria)
        if not criteria or not all(isinstance(c, Criterion) for c in criteria):
            raise ValueError(f"Specification: criteria = {criteria!r} must be Criterion objects")
        names = [c.name for c in criteria]
        if len(set(names)) != len(names):
            raise ValueError(f"Specification: criteria {names} bound a metric more than once")
        object.__setattr__(self, "criteria", criteria)
        m = validation.scalar("Specification", "margin", self.margin, rule="nonnegative")
        if m >= 1:
            raise ValueError(f"Specification: margin = {m:g} must be below 1")
        object.__setattr__(self, "parameters", tuple(self.parameters))

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        for key, value in self.__dict__.get("parameters", ()):
            if key == name:
                return value
        for c in self.__dict__.get("criteria", ()):
            if c.name == name:
                return c.bound
        raise AttributeError(f"Specification has no parameter or criterion {name!r}")

    # -- the two kinds -------------------------------------------------------------------
    @classmethod
    def on_metrics(cls, margin=0.02, **bounds):
        """Bounds on metrics of :data:`smclab.metrics.METRICS` that a sweep keeps.

        Parameters
        ----------
        margin : float, default 0.02
        **bounds : float
            ``name=bound``, e.g. ``settling_time=5.0`` (s), ``steady_state_error=1e-3``
            (the output's unit), ``max_abs_u=50.0`` (the input's).

        Returns
        -------
        Specification
        """
        from . import metrics

        chosen = metrics.METRICS.select("Specification.on_metrics", bounds, "sweep")
        criteria = [Criterion(m, bound) for m, bound in zip(chosen, bounds.values())]
        return cls(tuple(criteria), margin)

    @classmethod
    def tracking(cls, band, deadline, window=5.0, max_error=None, margin=0.02):
        """Settle into an absolute band by a deadline and stay there; end within an error.

        A run meets it if it is inside ``|y - target| <= band`` from `deadline` to its end
        (:func:`band_time`), and has a mean ``|y - target|`` of at most `max_error` over its
        last `window` seconds (:func:`window_error`). Runs last :attr:`horizon` =
        ``deadline + window`` seconds.

        Parameters
        ----------
        band : float
            Half-width of the band, in the output's unit (absolute, the same for every run
            whatever its initial state).
        deadline : float
            Time (s) by which the run must be in the band for good.
        window : float, default 5.0
            Length (s) of the final window over which the error is averaged.
        max_error : float or None
            Bound on that mean error; None: no bound.
        margin : float, default 0.02

        Returns
        -------
        Specification
        """
        names = ("band", "deadline", "window")
        for name, value in zip(names, (band, deadline, window)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"Specification: {name} = {value!r} must be a positive number")
        if max_error is not None and not max_error > 0:
            raise ValueError(f"Specification: max_error = {max_error!r} must be positive")
        criteria = [Criterion(band_time(band), deadline)]
        if max_error is not None:
            criteria.append(Criterion(window_error(window), max_error))
        parameters = (("band", band), ("deadline", deadline), ("window", window))
        parameters += (("max_error", max_error),)
        return cls(tuple(criteria), margin, deadline + window, parameters)

    @classmethod
    def from_nominal(
        cls,
        nominal_settling_time,
        *,
        band,
        factor=1.5,
        floor=10.0,
        window=5.0,
        max_error=None,
        step=None,
    ):
        """The :meth:`tracking` specification that asks a law to keep its nominal speed.

        Parameters
        ----------
        nominal_settling_time : float
            The law's settling time (into `band`) on the nominal plant; ``inf`` (it
            never settles) gives the floor.
        band : float
            As :meth:`tracking`.
        factor : float, default 1.5
            The deadline is ``factor * nominal_settling_time`` ...
        floor : float, default 10.0
            ... and at least `floor` seconds.
        window, max_error
            As :meth:`tracking`.
        step : float, optional
            Round the deadline up to a whole number of `step` seconds (a whole number
            of recorded samples, so that a run can last exactly the horizon).

        Returns
        -------
        Specification
        """
        nominal = float(nominal_settling_time)
        deadline = floor if not math.isfinite(nominal) else max(floor, factor * nominal)
        if step is not None:
            deadline = round(math.ceil(deadline / step - 1e-9) * step, 9)
        return cls.tracking(band, float(deadline), window, max_error)

    # -- judging -------------------------------------------------------------------------
    def measures(self):
        """The criteria's metrics, for ``smclab.sweep(..., metrics=spec.measures())``.

        Returns
        -------
        tuple of Metric
        """
        return tuple(c.metric for c in self.criteria)

    def _values(self, source, target=None):
        """``(values, ok)``: each criterion's metric by name and whether each run finished,
        read from a sweep's Dataset or measured on a result."""
        if hasattr(source, "data_vars"):
            missing = [c.name for c in self.criteria if c.name not in source.data_vars]
            if missing:
                raise ValueError(
                    f"Specification: the Dataset has no {missing}; sweep with "
                    "metrics=spec.measures() (and the registry metrics it needs)"
                )
            return {c.name: source[c.name] for c in self.criteria}, source["status"] == "ok"
        from .metrics import measure

        if self.horizon is not None and source.t[-1] < self.horizon - 0.5 * _step(source.t) - 1e-9:
            raise ValueError(
                f"Specification: the runs end at {source.t[-1]:g} s, before the horizon "
                f"{self.horizon:g} s (deadline {self.deadline:g} s + window {self.window:g} s)"
            )
        if isinstance(source, Response):  # arrays of finished runs
            values = measure(source, self.measures())
            ok = np.ones(np.shape(np.atleast_2d(source.y))[0], dtype=bool)
        else:
            values = measure(source, self.measures(), target=target)
            ok = np.atleast_1d(np.asarray(source.ok, dtype=bool))
        return {name: np.atleast_1d(np.asarray(v, dtype=float)) for name, v in values.items()}, ok

    def slack(self, source, target=None):
        """By how much each run clears the nearest bound, as a fraction of it.

        Parameters
        ----------
        source : xarray.Dataset or SimulationResult
            A :func:`smclab.sweep` result (its ``status`` and the criteria's metrics), or a
            simulation (one run or a batch).
        target : float, optional
            The set point of a result (default its reference's final value).

        Returns
        -------
        xarray.DataArray or ndarray of float
            ``min((bound - value) / bound)`` over the criteria: at least 0 for a run that
            meets the specification, ``-inf`` for one that did not finish.
        """
        return self._slack(*self._values(source, target))

    def _slack(self, values, ok):
        slack = None
        with np.errstate(invalid="ignore"):
            for c in self.criteria:
                s = (c.bound - values[c.name]) / c.bound
                slack = s if slack is None else np.minimum(slack, s)
        return _where(ok & (slack == slack), slack, -np.inf)  # NaN: a metric it lacks

    def met(self, source, target=None):
        """Whether each run finished with every criterion's metric within its bound.

        Parameters
        ----------
        source, target
            As :meth:`slack`.

        Returns
        -------
        xarray.DataArray or ndarray of bool
            False for runs that stopped or were invalid.
        """
        return self.slack(source, target) >= 0

    def marginal(self, source, target=None):
        """Runs whose verdict a relative change of :attr:`margin` in one metric could flip.

        Parameters
        ----------
        source, target
            As :meth:`slack`.

        Returns
        -------
        xarray.DataArray or ndarray of bool
            True where a finished run has every ``value / bound`` within ``1 + margin``
            and some ``value / bound`` above ``1 - margin``.
        """
        values, ok = self._values(source, target)
        worst = None
        for c in self.criteria:
            r = values[c.name] / c.bound
            worst = r if worst is None else np.maximum(worst, r)
        worst = _where(ok, worst, np.nan)
        return (worst <= 1 + self.margin) & ~(worst <= 1 - self.margin)

    def counts(self, source, dim="draw"):
        """How many runs along `dim` meet the specification, clear of the margin and at all.

        Parameters
        ----------
        source : xarray.Dataset
            As for :meth:`slack`.
        dim : str, default "draw"
            The dimension counted over (the perturbed plants).

        Returns
        -------
        tight, loose : xarray.DataArray of int
            The runs that meet it and are not marginal, and those that meet it or are
            marginal: a count a CPU's rounding cannot move lies between the two, and where
            they are equal it cannot move at all.
        """
        met, marginal = self.met(source), self.marginal(source)
        return (met & ~marginal).sum(dim), (met | marginal).sum(dim)

    def judge(self, source, target=None, confidence=0.95):
        """Measure runs against the specification: each run's verdict, values and slack,
        and the fraction that meets it.

        Parameters
        ----------
        source : SimulationResult, Response or xarray.Dataset
            A simulation (one run or a batch), the arrays of finished runs
            (:class:`~smclab.metric_registry.Response`) or a sweep's Dataset (its runs
            flattened).
        target : float, optional
            The set point of a result (default its reference's final value).
        confidence : float, default 0.95
            Of the interval of :attr:`Judgement.proportion`.

        Returns
        -------
        Judgement
        """
        values, ok = self._values(source, target)
        slack = self._slack(values, ok)
        flat = {name: np.ravel(np.asarray(v, dtype=float)) for name, v in values.items()}
        slack, ok = np.ravel(np.asarray(slack)), np.ravel(np.asarray(ok))
        met = ok & (slack >= 0)
        return Judgement(met, ok, flat, slack, proportion_of(met, confidence))

    def judge_result(self, result, target, confidence=0.95):
        """:meth:`judge` of a result at the set point `target`, `target` required (the
        name kept from the former tracking specification).

        Parameters
        ----------
        result : SimulationResult
        target : float
        confidence : float, default 0.95

        Returns
        -------
        Judgement
        """
        return self.judge(result, target, confidence)

    def as_dict(self):
        """The bounds by metric name, the parameters and the margin (for JSON results).

        Returns
        -------
        dict
        """
        return {
            **{c.name: c.bound for c in self.criteria},
            **dict(self.parameters),
            "margin": self.margin,
        }


def _step(t):
    return t[-1] - t[-2] if np.size(t) > 1 else 0.0


def _where(condition, value, other):
    """`value` where `condition`, else `other`: xarray's ``where`` for a DataArray."""
    if hasattr(value, "where"):
        return value.where(condition, other)
    return np.where(condition, value, other)


# -- proportions and their intervals ------------------------------------------------------
@dataclass(frozen=True)
class Proportion:
    """``k`` successes in ``n`` trials, with a confidence interval for the probability.

    Attributes
    ----------
    k, n : int
    estimate : float
        ``k / n``.
    low, high : float
        The interval's ends.
    confidence : float
        Its confidence level.
    method : str
        As :meth:`scipy.stats._result_classes.BinomTestResult.proportion_ci` names it
        (``"exact"``: Clopper-Pearson).
    """

    k: int
    n: int
    estimate: float
    low: float
    high: float
    confidence: float
    method: str = "exact"

    def text(self, percent=True):
        """``"58/60 (97 %, 88-100 %)"``: the count, the estimate and the interval.

        Parameters
        ----------
        percent : bool, default True
            Estimate and interval in percent (rounded to whole ones), else as fractions
            to two decimals.

        Returns
        -------
        str
        """
        if percent:
            return (
                f"{self.k}/{self.n} ({100 * self.estimate:.0f} %, "
                f"{100 * self.low:.0f}-{100 * self.high:.0f} %)"
            )
        return f"{self.k}/{self.n} ({self.estimate:.2f}, {self.low:.2f}-{self.high:.2f})"


def proportion(k, n, confidence=0.95, method="exact"):
    """``k`` of ``n`` with its binomial confidence interval.

    The interval is scipy's, ``scipy.stats.binomtest(k, n).proportion_ci(confidence,
    method)``: with the default ``"exact"`` the Clopper-Pearson interval, which covers
    the true probability with at least the stated confidence for every ``n``. With all
    ``n`` runs successful its lower end is ``(1 - confidence) / 2`` to the power ``1/n``
    (0.955 for 80 runs at 95 %): fewer than 72 runs cannot show a probability above
    95 % at that confidence.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Trials, at least 1.
    confidence : float, default 0.95
        Two-sided confidence level, in (0, 1).
    method : {"exact", "wilson", "wilsoncc"}, default "exact"
        Passed to scipy.

    Returns
    -------
    Proportion

    Examples
    --------
    >>> p = proportion(0, 20)
    >>> p.estimate, p.low, round(p.high, 4)
    (0.0, 0.0, 0.1684)
    """
    from scipy.stats import binomtest  # on first use: `import smclab` stays light

    k, n = int(k), int(n)
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"proportion: k = {k}, n = {n} must satisfy 0 <= k <= n, n >= 1")
    if not 0 < confidence < 1:
        raise ValueError(f"proportion: confidence = {confidence!r} must lie in (0, 1)")
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method=method)
    return Proportion(k, n, k / n, float(ci.low), float(ci.high), float(confidence), method)


def proportion_of(met, confidence=0.95, method="exact"):
    """:func:`proportion` of a boolean array: its ``True`` entries of its size.

    Parameters
    ----------
    met : array_like of bool
    confidence : float, default 0.95
    method : str, default "exact"

    Returns
    -------
    Proportion
    """
    met = np.asarray(met, dtype=bool).ravel()
    return proportion(int(met.sum()), met.size, confidence, method)


# -- the margin ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Margin:
    """The uncertainty level at which a fraction falls below a threshold.

    Attributes
    ----------
    level : float
        Where the estimated fraction first falls below `threshold`, interpolated
        between the grid's levels (in ``log(level)`` for ``scale="log"``).
    low : float
        The same for the intervals' lower ends: below it the fraction is shown to be
        above the threshold at every level of the grid (with the intervals'
        confidence, level by level); at the first level if even there it is not.
    high : float
        The same for the upper ends: beyond it the fraction is shown to be below.
    threshold : float
    below_grid, beyond_grid : bool
        The estimate is below the threshold at the first level already (the margin is
        at most the first level), or never falls below it (at least the last).
    low_below_grid, high_beyond_grid : bool
        The same for the interval's ends: ``low`` is at most, ``high`` at least, the
        value given.
    levels : tuple of float
    proportions : tuple of Proportion
    """

    level: float
    low: float
    high: float
    threshold: float
    below_grid: bool
    beyond_grid: bool
    low_below_grid: bool
    high_beyond_grid: bool
    levels: tuple = field(repr=False)
    proportions: tuple = field(repr=False)

    def text(self, fmt="{:.2g}"):
        """``"3.1 (2.4-4.6)"``, with ``<=`` and ``>=`` where an end lies off the grid.

        Parameters
        ----------
        fmt : str, default "{:.2g}"
            Format of each level.

        Returns
        -------
        str
        """

        def mark(value, below, beyond):
            return ("<=" if below else ">=" if beyond else "") + fmt.format(value)

        return (
            f"{mark(self.level, self.below_grid, self.beyond_grid)} "
            f"({mark(self.low, self.low_below_grid, False)}-"
            f"{mark(self.high, False, self.high_beyond_grid)})"
        )


def _crossing(levels, values, threshold, scale):
    """``(level, below_grid, beyond_grid)`` where `values` first fall below `threshold`."""
    x = np.log(levels) if scale == "log" else np.asarray(levels, dtype=float)
    below = np.flatnonzero(np.asarray(values) < threshold)
    if below.size == 0:
        return float(levels[-1]), False, True
    j = int(below[0])
    if j == 0:
        return float(levels[0]), True, False
    a, b = values[j - 1], values[j]
    xc = x[j - 1] + (a - threshold) / (a - b) * (x[j] - x[j - 1])
    return float(np.exp(xc) if scale == "log" else xc), False, False


def margin(levels, proportions, threshold=0.95, scale="linear", grid=None):
    """The level at which the fraction meeting a specification falls below `threshold`.

    The fraction is taken at each level of a grid. With ``scale="linear"`` or ``"log"``
    the margin is where its estimate first drops below the threshold, interpolated
    linearly (in the level or in its logarithm) between that level and the one before;
    the same rule on the intervals' lower ends gives the margin's lower end, on their
    upper ends its upper end: ``low <= level <= high`` (a :class:`Margin`). With
    ``scale="grid"`` it is the last level of the grid before that drop (a
    :class:`GridMargin`): a run more or fewer moves it only where it moves a fraction
    across the threshold.

    Parameters
    ----------
    levels : sequence of float
        The uncertainty levels, increasing.
    proportions : sequence of Proportion
        The fraction at each level (:func:`proportion`, :attr:`Judgement.proportion`).
    threshold : float, default 0.95
    scale : {"linear", "log", "grid"}, default "linear"
    grid : sequence of float, optional
        For ``scale="grid"``: the whole grid, when `levels` are only its first levels (the
        others not run, being past a level where the fraction is already below): a
        fraction that never falls below on `levels` is then "beyond" only if `levels` is
        the whole grid.

    Returns
    -------
    Margin or GridMargin

    Raises
    ------
    ValueError
        If there is not one proportion per level, the levels do not increase, or `scale`
        is not one of the three (``"log"`` needs positive levels).

    Examples
    --------
    >>> ps = [proportion(80, 80), proportion(78, 80), proportion(60, 80)]
    >>> m = margin([1.0, 2.0, 4.0], ps)
    >>> round(m.level, 2), round(m.low, 2), round(m.high, 2)
    (2.22, 1.12, 2.6)
    >>> m.text()
    '2.2 (1.1-2.6)'
    >>> margin([1.1, 1.5, 2.0], ps, scale="grid").text()
    '1.5 (1.1-1.5)'
    """
    levels = np.asarray(levels, dtype=float)
    proportions = tuple(proportions)
    if levels.ndim != 1 or levels.size != len(proportions) or levels.size == 0:
        raise ValueError(
            f"margin: {levels.size} levels for {len(proportions)} proportions; give one each"
        )
    if np.any(np.diff(levels) <= 0):
        raise ValueError(f"margin: levels {levels.tolist()} must increase")
    if scale == "grid":
        return _grid_margin(levels, proportions, threshold, grid)
    if scale not in ("linear", "log") or (scale == "log" and np.any(levels <= 0)):
        raise ValueError(
            f"margin: scale = {scale!r} must be 'linear', 'log' (positive levels) or 'grid'"
        )
    est, below, beyond = _crossing(levels, [p.estimate for p in proportions], threshold, scale)
    low, low_below, _ = _crossing(levels, [p.low for p in proportions], threshold, scale)
    high, _, high_beyond = _crossing(levels, [p.high for p in proportions], threshold, scale)
    return Margin(
        est,
        low,
        high,
        float(threshold),
        below,
        beyond,
        low_below,
        high_beyond,
        tuple(levels.tolist()),
        proportions,
    )


@dataclass(frozen=True)
class GridMargin:
    """The last level of a grid at which a fraction is still at or above a threshold
    (:func:`margin` with ``scale="grid"``).

    Attributes
    ----------
    level : float or None
        The level before the first one at which the estimated fraction falls below
        the threshold; None if it is below at the first level already; the last level
        if it never falls below (then `beyond` is True).
    low : float or None
        The same for the intervals' lower ends: up to it the fraction is shown to be
        at or above the threshold at every level (at the intervals' confidence).
    high : float or None
        The same for the upper ends: past the level after it, the fraction is shown
        to be below the threshold.
    threshold : float
    beyond, low_beyond, high_beyond : bool
        Whether the estimate, the lower ends, the upper ends never fall below.
    """

    level: float | None
    low: float | None
    high: float | None
    threshold: float
    beyond: bool
    low_beyond: bool
    high_beyond: bool

    def text(self, fmt="{:g}", first=None):
        """``"1.5 (1.25-2)"``: the margin and its interval, as levels of the grid.

        ``"<1.1"`` where the fraction is below the threshold at the first level
        (`first`), ``">=3"`` where it never falls below up to the last.

        Parameters
        ----------
        fmt : str, default "{:g}"
            Format of a level.
        first : float, optional
            The grid's first level (for the ``"<"`` form); default ``"the first"``.

        Returns
        -------
        str
        """

        def one(value, beyond):
            if value is None:
                return "<" + (fmt.format(first) if first is not None else "the first")
            return (">=" if beyond else "") + fmt.format(value)

        return (
            f"{one(self.level, self.beyond)} "
            f"({one(self.low, self.low_beyond)}-{one(self.high, self.high_beyond)})"
        )

    def as_dict(self):
        """The margin's fields by name (for JSON results).

        Returns
        -------
        dict
        """
        return {
            "level": self.level,
            "low": self.low,
            "high": self.high,
            "threshold": self.threshold,
            "beyond_grid": self.beyond,
            "low_beyond_grid": self.low_beyond,
            "high_beyond_grid": self.high_beyond,
        }


def _grid_margin(levels, proportions, threshold, grid):
    """:func:`margin`'s ``scale="grid"``: the levels and proportions already checked."""
    whole = levels.size == (levels.size if grid is None else len(grid))

    def last(values):
        below = np.flatnonzero(np.asarray(values) < threshold)
        if below.size == 0:
            return float(levels[-1]), whole
        j = int(below[0])
        return (None if j == 0 else float(levels[j - 1])), False

    est, beyond = last([p.estimate for p in proportions])
    low, low_beyond = last([p.low for p in proportions])
    high, high_beyond = last([p.high for p in proportions])
    return GridMargin(est, low, high, float(threshold), beyond, low_beyond, high_beyond)


# -- the random numbers of a Monte Carlo -----------------------------------------------------
@dataclass(frozen=True)
class Draws:
    """Independent random numbers for the runs of a Monte Carlo, by stream and by run.

    ``numpy.random.SeedSequence(seed).spawn(3)`` gives one child per stream: the
    plant's parameters, the scenario (initial states, disturbances), the noise. Run
    ``i`` of a stream draws from that child's ``i``-th child (``spawn_key + (i,)``,
    what ``child.spawn`` would give it), and noise block ``b`` from the noise child's
    ``b``-th: changing the number of runs or the way they are cut into simulate calls
    changes no run's numbers, and the three streams share nothing.

    Attributes
    ----------
    seed : int
    n_runs : int
    n_plant : int
        Numbers per run of the plant stream (one per perturbed parameter).
    n_scenario : int, default 0
        Numbers per run of the scenario stream.
    block : int, default 20
        Runs per block of the noise stream.

    Examples
    --------
    >>> a, b = Draws(seed=5, n_runs=4, n_plant=2), Draws(seed=5, n_runs=9, n_plant=2)
    >>> bool(np.all(a.plant() == b.plant()[:, :4]))
    True
    """

    seed: int
    n_runs: int
    n_plant: int
    n_scenario: int = 0
    block: int = 20

    STREAMS = ("plant", "scenario", "noise")

    def __post_init__(self):
        for name in ("n_runs", "block"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"Draws: {name} = {getattr(self, name)!r} must be at least 1")

    def child(self, stream):
        """The stream's :class:`numpy.random.SeedSequence`.

        Parameters
        ----------
        stream : {"plant", "scenario", "noise"}

        Returns
        -------
        numpy.random.SeedSequence
        """
        if stream not in self.STREAMS:
            raise ValueError(f"Draws: stream {stream!r} is not one of {self.STREAMS}")
        children = np.random.SeedSequence(self.seed).spawn(len(self.STREAMS))
        return children[self.STREAMS.index(stream)]

    def _uniform(self, stream, size, low, high):
        parent = self.child(stream)
        out = np.empty((size, self.n_runs))
        for i in range(self.n_runs):
            seq = np.random.SeedSequence(parent.entropy, spawn_key=parent.spawn_key + (i,))
            out[:, i] = np.random.default_rng(seq).uniform(low, high, size)
        return out

    def plant(self):
        """Uniform numbers on [-1, 1] for the plant's parameters.

        Returns
        -------
        ndarray, shape (n_plant, n_runs)
        """
        return self._uniform("plant", self.n_plant, -1.0, 1.0)

    def scenario(self):
        """Uniform numbers on [0, 1] for the scenario (map them onto your ranges).

        Returns
        -------
        ndarray, shape (n_scenario, n_runs)
        """
        return self._uniform("scenario", self.n_scenario, 0.0, 1.0)

    def blocks(self):
        """The runs cut into blocks of :attr:`block`, the last one possibly shorter.

        Returns
        -------
        list of slice
        """
        starts = range(0, self.n_runs, self.block)
        return [slice(a, min(a + self.block, self.n_runs)) for a in starts]

    def noise_seed(self, index):
        """The integer seed of noise block `index` (for :class:`smclab.sensors.GaussianNoise`).

        Parameters
        ----------
        index : int

        Returns
        -------
        int
        """
        parent = self.child("noise")
        seq = np.random.SeedSequence(parent.entropy, spawn_key=parent.spawn_key + (int(index),))
        return int(seq.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def perturbed(params, names, level, unit):
    """`params` with each of `names` multiplied by ``level ** unit``: log-uniform errors.

    Parameters
    ----------
    params : ParameterSet
        The nominal parameters (not batched).
    names : sequence of str
        The physical parameters to perturb.
    level : float
        At least 1: each factor lies in ``[1/level, level]``; 1 is the nominal plant.
    unit : ndarray, shape (len(names), N)
        Numbers on [-1, 1], one row per name (:meth:`Draws.plant`); uniform ones give
        factors uniform in ``log``.

    Returns
    -------
    ParameterSet
        Batched: every name an array of N values.
    """
    unit = np.atleast_2d(np.asarray(unit, dtype=float))
    if level < 1 or unit.shape[0] != len(names):
        raise ValueError(
            f"perturbed: level = {level!r} must be at least 1 and unit must have one row per "
            f"name ({len(names)}), got {unit.shape[0]}"
        )
    return params.replace(**{n: getattr(params, n) * level ** unit[j] for j, n in enumerate(names)})


# -- running a batch -----------------------------------------------------------------------
def _given_draws(plant, x0, params, disturbance):
    """The runs of a batch as a sweep's given draws: ``(draws, x0, plant, disturbance)``, the
    per-run values as ``("values", ...)`` of their knobs, the rest as the sweep's own."""
    from .disturbances import Pulse, Sinusoid
    from .sweeps.chunk import with_params

    draws = {}
    for i, name in enumerate(plant.state_names):
        if np.any(x0[i] != x0[i, 0]):
            draws[f"x0.{name}"] = ("values", x0[i])
    if params is not None:
        scalars = {}
        for name, v in params.as_dict(derived=False).items():
            if np.ndim(v) > 0:
                draws[f"plant.{name}"] = ("values", np.asarray(v, dtype=float))
                scalars[name] = float(np.asarray(v).ravel()[0])
        plant = with_params(plant, params.replace(**scalars))
    pulse = disturbance if isinstance(disturbance, Pulse) else None
    base = pulse.base if pulse is not None else disturbance
    if isinstance(base, Sinusoid):
        fields = dict(zip(("amplitude", "omega", "offset", "phase"), base.values()))
        for name, v in fields.items():
            if np.ndim(v) > 0:
                draws[f"disturbance.{name}"] = ("values", np.asarray(v, dtype=float))
                fields[name] = float(np.asarray(v).ravel()[0])
        base = Sinusoid(**fields)
    elif base is not None and np.ndim(base) > 0:
        draws["disturbance"] = ("values", np.asarray(base, dtype=float))
        base = float(np.asarray(base).ravel()[0])
    if pulse is not None:
        window = {}
        for name in ("value", "start", "stop"):
            v = getattr(pulse, name)
            window[name] = float(np.asarray(v).ravel()[0])
            if np.ndim(v) > 0:
                draws[f"pulse.{name}"] = ("values", np.asarray(v, dtype=float))
        base = Pulse(**window, base=base)
    return draws, x0[:, 0], plant, base


def run_batch(
    plant,
    law,
    spec,
    target,
    x0,
    *,
    params=None,
    disturbance=None,
    sensor=None,
    noise=None,
    draws=None,
    confidence=0.95,
    backend="auto",
    **simulate_kwargs,
):
    """One law on a batch of runs for :attr:`Specification.horizon` seconds, judged.

    The controller keeps the nominal `plant` as its model (``controller_model``), each
    run's plant has the parameters of its column of `params`. The batch is a
    :func:`smclab.sweep` in this process over one draw per run, the per-run values given
    (``("values", ...)`` draws of the initial state, the parameters, the disturbance), its
    metrics the specification's (:meth:`Specification.measures`), judged on its Dataset.

    Parameters
    ----------
    plant : Model
        The nominal plant.
    law : Law
    spec : Specification
    target : float
        The set point: the law's constant reference.
    x0 : ndarray, shape (n, N)
        Initial states.
    params : ParameterSet, optional
        Batched parameters of the N plants (:func:`perturbed`); default the nominal ones.
    disturbance : float, ndarray of shape (N,), Sinusoid or Pulse, optional
        Matched input disturbance (per-run values allowed).
    sensor : Sensor, optional
        A deterministic measurement chain (quantiser, differentiators) for every run.
    noise : (std, index), optional
        Gaussian measurement noise (:class:`smclab.sensors.GaussianNoise`): the runs are
        then simulated block by block (``draws.blocks()``), each block with its own seed
        (``draws.noise_seed``, given to the sweep as :class:`smclab.sweeps.Noise`); it is
        added before `sensor`.
    draws : Draws, optional
        Needed with `noise`.
    confidence : float, default 0.95
    backend : {"auto", "numpy", "numba"}, default "auto"
        As :func:`smclab.sweep`.
    **simulate_kwargs
        The sweep's (and :func:`smclab.simulate`'s) ``Ts``, ``u_max``, ``record_every``,
        ``substeps``, ``gamma_min``, ``divergence_bound``.

    Returns
    -------
    Judgement

    Raises
    ------
    ValueError
        If `target` is not the law's reference, or `noise` comes without the Draws of
        these runs.
    """
    from .sweeps import Noise, sweep

    x0 = np.asarray(x0, dtype=float)
    n = x0.shape[1]
    reference = float(law.reference(spec.horizon))
    if reference != float(target):
        raise ValueError(
            f"run_batch: target = {target!r} must be the law's reference at the horizon "
            f"({reference!r}), which the sweep measures |y - target| from"
        )
    sweep_noise = None
    if noise is not None:
        if draws is None or draws.n_runs != n:
            raise ValueError("run_batch: noise needs the Draws of these N runs (draws=...)")
        std, index = noise
        sweep_noise = Noise(
            tuple(np.atleast_1d(np.asarray(std, dtype=float)).tolist()),
            tuple(index),
            seed=draws.seed,
            block=draws.block,
            stream=draws.child("noise").spawn_key,
        )
    given, x_first, run_plant, base = _given_draws(plant, x0, params, disturbance)
    ds = sweep(
        run_plant,
        law,
        draws=given,
        n_draws=n,
        x0=x_first,
        t_final=spec.horizon,
        disturbance=base,
        sensor=sensor,
        noise=sweep_noise,
        controller_model=plant,
        backend=backend,
        metrics=spec.measures(),
        scheduler="synchronous",
        progress=False,
        chunk_size=n,
        **simulate_kwargs,
    )
    return spec.judge(ds, confidence=confidence)


def run_with_pulse(
    plant,
    law,
    spec,
    target,
    x0,
    pulse,
    duration,
    *,
    params=None,
    disturbance=None,
    confidence=0.95,
    backend="auto",
    **simulate_kwargs,
):
    """:func:`run_batch` with an extra matched disturbance `pulse` during ``[0, duration)``.

    One run each, whose disturbance is a :class:`~smclab.disturbances.Pulse`: `disturbance`
    with `pulse` added to its offset over the sample periods that start before
    `duration`, `disturbance` alone after. No sensor: the law sees the exact state.

    Parameters
    ----------
    plant, law, spec, target, x0, params, confidence, backend
        As :func:`run_batch`.
    pulse : float or ndarray of shape (N,)
        The extra disturbance, in the input's unit.
    duration : float
        Its length (s), a whole number of sample periods, shorter than the horizon.
    disturbance : float, ndarray of shape (N,) or Sinusoid, optional
        The disturbance of the whole run.
    **simulate_kwargs
        ``Ts`` and the other arguments of :func:`smclab.simulate` (not ``sensor``).

    Returns
    -------
    Judgement
    """
    from .disturbances import Pulse

    x0 = np.asarray(x0, dtype=float)
    if not 0 < duration < spec.horizon:
        raise ValueError(f"run_with_pulse: duration = {duration!r} must lie in (0, horizon)")
    pulse = np.broadcast_to(np.asarray(pulse, dtype=float), (x0.shape[1],)).copy()
    return run_batch(
        plant,
        law,
        spec,
        target,
        x0,
        params=params,
        disturbance=Pulse(pulse, 0.0, duration, base=disturbance),
        confidence=confidence,
        backend=backend,
        **simulate_kwargs,
    )
