"""A sweep's specification: every argument of :func:`smclab.sweep` checked once.

A sweep crosses a grid (named axes of values) with ``n_draws`` seeded random
draws. Each name is a *knob* of the closed loop, of one of these kinds:

* ``law``: a gain of the law, by the name :meth:`Law.gains
  <smclab.laws.base.Law.gains>` gives it (the thesis' tables' ``c1``, ``k3``,
  ``alpha``, ``K``, ...);
* ``plant``: a physical parameter of the plant (``m``, ``M``, ``L``, ...);
* ``x0.<state>``: a component of the initial state (``x0.r``);
* ``Ts``, ``u_max``: the sample period and the actuator saturation;
* ``disturbance`` (a constant matched disturbance) or ``disturbance.amplitude``,
  ``disturbance.omega``, ``disturbance.offset``, ``disturbance.phase`` (of a
  :class:`smclab.disturbances.Sinusoid`, also as a Pulse's base);
* ``pulse.value``, ``pulse.start``, ``pulse.stop``: a
  :class:`smclab.disturbances.Pulse` given as ``disturbance=``;
* ``sensor.resolution``, ``sensor.angle_resolution``: the quantiser steps of
  :func:`smclab.sensors.rig_sensor` (``sensor`` given as its keyword arguments);
* ``noise.scale``: a multiple of the measurement noise's standard deviations
  (:class:`Noise`);
* ``level``: an uncertainty level, the spread of the ``("factor", nominal)`` draws
  (see :class:`Draw`): a robustness study is a sweep over level x draw.

A bare name that is both a law gain and a plant parameter must be written
``law.<name>`` or ``plant.<name>``; those prefixes are always accepted.

Plant parameters, initial states, the disturbance and its pulse vary from run to
run within one batched :func:`smclab.simulate` call (and so does the level, if every
name it spreads does); the other knobs need a call of their own (one law object, one
``Ts``, one sensor per call), so the runs are ordered with those axes first (see
:class:`Layout`).

Every random number is seeded by the index of its draw (or of its block of draws, for
the measurement noise), never by a run's place in a chunk or a batch: a sweep's results
do not depend on its chunking.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass

import numpy as np

from .. import metrics as registry_module, validation
from ..disturbances import Pulse, Sinusoid
from ..laws.base import Law
from ..metric_registry import Metric
from ..models.base import Model

__all__ = [
    "Knob",
    "Draw",
    "Noise",
    "block_seed",
    "Layout",
    "SweepSpec",
    "make_spec",
    "DISTRIBUTIONS",
]

_OWNER = "sweep"

#: Knob kinds that one batched simulate call can vary from run to run.
PER_RUN = ("plant", "x0", "disturbance", "pulse")

#: The distributions a draw may follow (see :class:`Draw`).
DISTRIBUTIONS = ("uniform", "normal", "loguniform", "factor", "values")

_SINUSOID_FIELDS = ("amplitude", "omega", "offset", "phase")
_PULSE_FIELDS = ("value", "start", "stop")
_SENSOR_STEPS = ("resolution", "angle_resolution")


@dataclass(frozen=True)
class Knob:
    """One name of the grid or of the draws.

    Attributes
    ----------
    name : str
        As the user wrote it (the Dataset's coordinate or variable name).
    kind : {"law", "plant", "x0", "sim", "disturbance", "pulse", "sensor", "noise", "level"}
    key : str or int
        What it sets: the gain's name in ``law.gains()`` for ``law``, the
        parameter for ``plant``, the state index for ``x0``, ``Ts``/``u_max``,
        the Sinusoid field (or ``"value"``) for ``disturbance``, the Pulse field for
        ``pulse``, the :func:`~smclab.sensors.rig_sensor` argument for ``sensor``,
        ``"scale"`` for ``noise``, ``"level"`` for ``level``.
    varies : bool or None, default None
        Whether runs of one simulate call can differ in it, where the kind does not say
        (the level's: it varies within a call if every name it spreads does).
    """

    name: str
    kind: str
    key: object
    varies: bool | None = None

    @property
    def per_run(self) -> bool:
        """Whether runs of one simulate call can differ in this knob (`varies`, where set:
        the level's, which spreads per-run draws or not)."""
        return self.kind in PER_RUN if self.varies is None else self.varies


@dataclass(frozen=True)
class Draw:
    """A draw of a knob: seeded, ``(distribution, a, b)`` or ``("factor", a)``, or given.

    ``uniform``: on ``[a, b)``; ``normal``: mean ``a``, standard deviation
    ``b``; ``loguniform``: ``exp`` of uniform on ``[log a, log b)``;
    ``factor``: log-uniform on ``[a / level, a level)``, at the uncertainty level
    of the run's grid point (the grid's ``level`` axis), from one uniform number per
    draw: draw ``i`` is the same plant, scaled, at every level (common random
    numbers); ``values``: draw ``i`` takes the ``i``-th of given `values` (from
    another random stream, a design of experiments, ...).

    Attributes
    ----------
    knob : Knob
        What the drawn value sets.
    distribution : str
        One of :data:`DISTRIBUTIONS`.
    a, b : float
        The distribution's two numbers, as above (`a` the nominal value of a
        ``factor``; NaN where unused).
    values : tuple of float or None
        A ``values`` draw's numbers, one per draw.
    """

    knob: Knob
    distribution: str
    a: float
    b: float
    values: tuple | None = None

    def sample(self, rng):
        """The draw's number from `rng`: its value, or for a ``factor`` its uniform number
        on ``[0, 1)`` (:meth:`value` makes the value of it at a level)."""
        if self.distribution == "uniform":
            return rng.uniform(self.a, self.b)
        if self.distribution == "normal":
            return rng.normal(self.a, self.b)
        if self.distribution == "factor":
            return rng.random()
        return math.exp(rng.uniform(math.log(self.a), math.log(self.b)))

    def value(self, number, level=None):
        """The drawn value from the draw's `number` (:meth:`sample`; the value itself for
        every distribution but ``factor``), at uncertainty `level` for a ``factor``.

        A factor's value is ``exp(lo + (hi - lo) u)`` with ``lo, hi = log(a / level),
        log(a level)``: the operations of ``numpy.random.Generator.uniform(lo, hi)``, so
        that it is the loguniform draw on ``[a / level, a level)`` to the last bit.

        Parameters
        ----------
        number : ndarray
            One per run.
        level : ndarray, optional
            One per run (a ``factor`` only).

        Returns
        -------
        ndarray
        """
        if self.distribution != "factor":
            return number
        out = np.empty(np.shape(number))
        for i, (u, level_i) in enumerate(zip(np.ravel(number), np.ravel(level))):
            lo, hi = math.log(self.a / level_i), math.log(self.a * level_i)
            out.flat[i] = math.exp(lo + (hi - lo) * u)
        return out


def block_seed(seed, stream, index):
    """The integer seed of block `index` of a noise stream: the first 63 bits of
    ``numpy.random.SeedSequence(seed, spawn_key=(*stream, index))``.

    Parameters
    ----------
    seed : int or tuple of int
        The entropy.
    stream : tuple of int
        The stream's spawn key (``SeedSequence(seed).spawn(k)[j]`` has ``(j,)``).
    index : int

    Returns
    -------
    int
    """
    seq = np.random.SeedSequence(seed, spawn_key=(*stream, int(index)))
    return int(seq.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class Noise:
    """Gaussian measurement noise for a sweep, seeded per block of draws.

    :class:`smclab.sensors.GaussianNoise` draws its noise for a whole simulate call, by
    each run's place in it. A sweep with noise therefore simulates each block of `block`
    consecutive draws (of one grid point) in a call of its own, block ``b`` with the
    noise seed :func:`block_seed` ``(seed, stream, b)``: draw ``i`` gets the same noise
    at every grid point and whatever the chunking (the chunks hold whole blocks). The
    noise is added to the measured state before the sweep's `sensor`.

    Attributes
    ----------
    std : tuple of float
        Standard deviations, one per entry of `index`.
    index : tuple of int
        The state components it is added to.
    seed : int or tuple of int
    block : int, default 20
        Draws per block.
    stream : tuple of int, default ()
        The noise's spawn key under `seed`: give it one (or a seed) of its own when the
        sweep's draws use the same seed, whose draw ``i`` has ``(i,)``.
    """

    std: tuple
    index: tuple
    seed: object
    block: int = 20
    stream: tuple = ()

    def __post_init__(self):
        std = np.atleast_1d(np.asarray(self.std, dtype=float))
        index = tuple(int(i) for i in np.atleast_1d(self.index))
        if std.ndim != 1 or std.size != len(index) or not np.all(std >= 0):
            raise ValueError(
                f"sweep: noise std = {self.std!r} must be one nonnegative number per entry "
                f"of index = {self.index!r}"
            )
        object.__setattr__(self, "std", tuple(std.tolist()))
        object.__setattr__(self, "index", index)
        object.__setattr__(self, "seed", _seed(self.seed))
        object.__setattr__(self, "block", validation.count(_OWNER, "noise block", self.block))
        object.__setattr__(self, "stream", tuple(int(k) for k in self.stream))

    def stage(self, block, scale=1.0):
        """The :class:`~smclab.sensors.GaussianNoise` of block `block`, its std x `scale`."""
        from ..sensors import GaussianNoise

        seed = block_seed(self.seed, self.stream, block)
        return GaussianNoise(np.asarray(self.std) * scale, index=list(self.index), seed=seed)

    def as_dict(self):
        """The noise as plain data (what a store compares)."""
        return {
            "std": list(self.std),
            "index": list(self.index),
            "seed": self.seed,
            "block": self.block,
            "stream": list(self.stream),
        }


# -- the layout of the runs ---------------------------------------------------------------
@dataclass(frozen=True)
class Layout:
    """Where each run of a sweep is, and in which order the runs are computed.

    The Dataset's dimensions are the grid's axes in the order given, then
    ``draw``. The runs are computed (and stored) in another order, ``order``,
    a permutation of those dimensions: the axes of knobs that need a simulate
    call of their own first (and ``draw`` right after them if such a knob is
    drawn), so that the runs of one call are consecutive and a chunk, a range
    of consecutive runs, needs as few calls as possible.

    Attributes
    ----------
    dims : tuple of str
        The Dataset's dimensions.
    shape : tuple of int
    order : tuple of int
        ``dims[order[0]]`` varies slowest in the computed order.
    n_group_dims : int
        How many of the first dimensions in ``order`` select the simulate call.
    block : int or None
        With measurement noise (:class:`Noise`): the draws of one call, a block of
        consecutive draws of one grid point (``draw`` is then last in ``order``).
    """

    dims: tuple
    shape: tuple
    order: tuple
    n_group_dims: int
    block: int | None = None

    @property
    def n_runs(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def run_shape(self) -> tuple:
        """The shape in the computed order."""
        return tuple(self.shape[i] for i in self.order)

    def positions(self, start, stop):
        """Index of runs ``start:stop`` (computed order) along each Dataset dimension.

        Returns
        -------
        dict of str -> ndarray of int
        """
        idx = np.unravel_index(np.arange(start, stop), self.run_shape)
        return {self.dims[d]: idx[j] for j, d in enumerate(self.order)}

    def groups(self, start, stop):
        """The run ranges ``(a, b)`` within ``start:stop`` that share one simulate call."""
        edges = set()
        if self.n_group_dims:
            size = int(np.prod(self.run_shape[self.n_group_dims :], dtype=np.int64))
            edges.update(range((start // size + 1) * size, stop, size))
        if self.block is not None:
            n_draws = self.shape[-1]
            rows = range(start // n_draws * n_draws, stop, n_draws)
            edges.update(e for r in rows for e in range(r, r + n_draws, self.block))
        bounds = [start, *sorted(e for e in edges if start < e < stop), stop]
        return list(zip(bounds[:-1], bounds[1:]))

    def aligned(self, chunk_size):
        """The largest chunk size up to `chunk_size` whose chunks hold whole blocks: a
        multiple of the block, or of a grid point's draws if the block does not divide
        them (any size without a block)."""
        if self.block is None:
            return chunk_size
        n_draws = self.shape[-1]
        unit = self.block if n_draws % self.block == 0 else n_draws
        return max(unit, chunk_size // unit * unit)

    def to_dataset_order(self, flat):
        """An array over the runs in computed order (runs last) reshaped to :attr:`dims`."""
        arr = np.asarray(flat).reshape(flat.shape[:-1] + self.run_shape)
        lead = flat.ndim - 1
        inverse = np.argsort(self.order)
        return np.transpose(arr, tuple(range(lead)) + tuple(lead + i for i in inverse))


# -- the spec -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepSpec:
    """Everything a chunk of a sweep needs, checked (see :func:`make_spec`).

    The spec is sent to the workers once; a chunk is ``(start, stop)`` in the
    computed order of :attr:`layout`.

    Attributes
    ----------
    plant, law, controller_model, x0, t_final, Ts, substeps, u_max, disturbance, sensor
        The arguments of :func:`smclab.sweep` of the same names, checked.
    noise, record_every
        The same.
    metrics : tuple of Metric
        What each run is reduced to: registry entries or the caller's own measures.
    gamma_min, divergence_bound, backend, window
        The same, with their defaults resolved once for every run.
    grid, knobs, draws, n_draws, seed, drawn
        The grid's axes, what each name sets, the draws, and the drawn numbers (values,
        or a ``factor`` draw's uniform number; see :meth:`Draw.value`).
    layout, chunk_size
        The order of the runs and how many a chunk holds.
    description
        The plain-data description that a store compares against.
    """

    plant: Model
    law: Law
    controller_model: object  # a model, or None: each run's own (perturbed) plant
    x0: np.ndarray
    t_final: float
    Ts: float
    substeps: int
    u_max: object
    disturbance: object
    sensor: object  # a Sensor, a dict of rig_sensor arguments, or None
    noise: Noise | None
    record_every: int
    metrics: tuple  # of Metric
    gamma_min: float
    divergence_bound: float
    backend: str
    window: float | None
    grid: dict  # name -> 1-D float array
    knobs: dict  # name -> Knob (grid and draws)
    draws: tuple  # of Draw
    n_draws: int
    seed: object
    drawn: np.ndarray  # (n_draws, len(draws)) the drawn values
    layout: Layout
    chunk_size: int
    description: dict  # JSON-able: what makes two sweeps the same

    @property
    def n_runs(self) -> int:
        return self.layout.n_runs

    @property
    def n_chunks(self) -> int:
        return -(-self.n_runs // self.chunk_size)

    def chunk(self, i):
        """``(start, stop)`` of chunk `i`."""
        return i * self.chunk_size, min((i + 1) * self.chunk_size, self.n_runs)

    def values(self, start, stop):
        """Each knob's value for runs ``start:stop``: name -> array of shape ``(stop - start,)``."""
        pos = self.layout.positions(start, stop)
        out = {name: values[pos[name]] for name, values in self.grid.items()}
        level = out.get("level")
        for j, d in enumerate(self.draws):
            out[d.knob.name] = d.value(self.drawn[pos["draw"], j], level)
        return out

    def draw_of(self, run):
        """The draw index of run `run` (computed order)."""
        return int(self.layout.positions(run, run + 1)["draw"][0])


def _knob(name, plant, law, disturbance, sensor, noise):
    """The :class:`Knob` called `name`, or a ValueError listing the valid names."""
    gains = law.gains()
    params = [f.name for f in plant.params_class._physical_fields()]
    prefix, _, rest = name.partition(".")
    base = disturbance.base if isinstance(disturbance, Pulse) else disturbance
    if prefix == "law" and rest in gains:
        return Knob(name, "law", rest)
    if prefix == "plant" and rest in params:
        return Knob(name, "plant", rest)
    if prefix == "x0" and rest in plant.state_names:
        return Knob(name, "x0", plant.state_names.index(rest))
    # a field of the disturbance: (its fields, what it must be, the given one, in words)
    described = {
        "disturbance": (_SINUSOID_FIELDS, Sinusoid, base, "a Sinusoid, or a Pulse on one"),
        "pulse": (_PULSE_FIELDS, Pulse, disturbance, "a Pulse"),
    }
    if prefix in described and rest in described[prefix][0]:
        _, kind, given, what = described[prefix]
        if not isinstance(given, kind):
            raise ValueError(
                f"sweep: {name!r} needs disturbance= {what} (smclab.disturbances; its other "
                f"values are kept), got {disturbance!r}"
            )
        return Knob(name, prefix, rest)
    if name == "noise.scale":
        if noise is None:
            raise ValueError("sweep: 'noise.scale' needs noise= a smclab.sweeps.Noise")
        return Knob(name, "noise", "scale")
    if name == "level":
        return Knob(name, "level", "level")
    if prefix == "sensor" and rest in _SENSOR_STEPS:
        if sensor is not None and not isinstance(sensor, dict):
            raise ValueError(
                f"sweep: {name!r} needs sensor= a dict of "
                f"smclab.sensors.rig_sensor arguments, got {sensor!r}"
            )
        return Knob(name, "sensor", rest)
    if name == "disturbance":
        if base is not None and (isinstance(base, Sinusoid) or np.ndim(base) != 0):
            raise ValueError(
                f"sweep: 'disturbance' as a knob is a constant matched "
                f"disturbance; disturbance= must then be None, a number or a Pulse on "
                f"one, got {disturbance!r}"
            )
        return Knob(name, "disturbance", "value")
    if name in ("Ts", "u_max"):
        return Knob(name, "sim", name)
    in_law, in_plant = name in gains, name in params
    if in_law and in_plant:
        raise ValueError(
            f"sweep: {name!r} is both a gain of {law.name} and a parameter of "
            f"{type(plant).__name__}; write 'law.{name}' or 'plant.{name}'"
        )
    if in_law:
        return Knob(name, "law", name)
    if in_plant:
        return Knob(name, "plant", name)
    valid = [
        f"gains of {law.name}: {', '.join(gains)}",
        f"parameters of {type(plant).__name__}: {', '.join(params)}",
        f"initial state: {', '.join('x0.' + s for s in plant.state_names)}",
        "simulation: Ts, u_max",
        "disturbance: disturbance (a constant), "
        + ", ".join("disturbance." + f for f in _SINUSOID_FIELDS)
        + " (a Sinusoid), "
        + ", ".join("pulse." + f for f in _PULSE_FIELDS)
        + " (a Pulse)",
        "sensor: " + ", ".join("sensor." + s for s in _SENSOR_STEPS),
        "noise: noise.scale",
        "uncertainty: level (of the 'factor' draws)",
    ]
    hint = _close(name, [*gains, *params])
    raise ValueError(f"sweep: unknown name {name!r}{hint}; valid names are " + "; ".join(valid))


def _close(name, names):
    import difflib

    match = difflib.get_close_matches(name, names, n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _grid_values(name, values):
    arr = validation.floats(_OWNER, f"grid[{name!r}]", values, "a sequence of numbers")
    if arr.ndim == 0:
        arr = arr[None]
    if arr.ndim != 1:
        raise ValueError(
            f"sweep: grid[{name!r}] must be 1-D (one axis per name), got shape {arr.shape}"
        )
    if arr.size == 0:
        raise ValueError(f"sweep: grid[{name!r}] is empty; an axis needs at least one value")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"sweep: grid[{name!r}] = {values!r} must be finite")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"sweep: grid[{name!r}] = {values!r} repeats a value")
    return arr


def _draw(knob, spec, n_draws):
    if isinstance(spec, (tuple, list)) and len(spec) == 2 and spec[0] == "values":
        values = validation.array(_OWNER, f"draws[{knob.name!r}] values", spec[1], rule="finite")
        if values.ndim != 1 or (n_draws is not None and values.size != n_draws):
            raise ValueError(
                f"sweep: draws[{knob.name!r}] = ('values', ...) must give one value per draw "
                f"(n_draws = {n_draws}), got shape {values.shape}"
            )
        return Draw(knob, "values", math.nan, math.nan, tuple(values.tolist()))
    if isinstance(spec, (tuple, list)) and len(spec) == 2 and spec[0] == "factor":
        a = validation.scalar(_OWNER, f"draws[{knob.name!r}] nominal", spec[1], rule="finite")
        if not a > 0:
            raise ValueError(f"sweep: draws[{knob.name!r}] = {spec!r}: the nominal must be > 0")
        return Draw(knob, "factor", a, math.nan)
    if not isinstance(spec, (tuple, list)) or len(spec) != 3 or spec[0] not in DISTRIBUTIONS:
        raise ValueError(
            f"sweep: draws[{knob.name!r}] = {spec!r} must be (distribution, a, b) "
            f"with distribution one of {list(DISTRIBUTIONS[:3])}, ('factor', nominal) "
            "or ('values', one value per draw)"
        )
    kind = spec[0]
    a = validation.scalar(_OWNER, f"draws[{knob.name!r}] a", spec[1], rule="finite")
    b = validation.scalar(_OWNER, f"draws[{knob.name!r}] b", spec[2], rule="finite")
    if kind == "normal" and not b > 0:
        raise ValueError(
            f"sweep: draws[{knob.name!r}] = {spec!r}: the standard deviation must be positive"
        )
    if kind != "normal" and not a < b:
        raise ValueError(f"sweep: draws[{knob.name!r}] = {spec!r}: needs a < b")
    if kind == "loguniform" and not a > 0:
        raise ValueError(f"sweep: draws[{knob.name!r}] = {spec!r}: loguniform needs a > 0")
    return Draw(knob, kind, a, b)


def draw_values(draws, n_draws, seed):
    """The drawn numbers, ``(n_draws, len(draws))`` (see :meth:`Draw.sample`).

    Draw ``i`` takes its numbers from ``SeedSequence(seed, spawn_key=(i,))``
    (the ``i``-th child of ``SeedSequence(seed).spawn``), one per seeded knob in the
    order of `draws`: they depend on the seed and the draw's index only. A ``values``
    draw takes the given values and no random number.
    """
    out = np.empty((n_draws, len(draws)))
    given = [j for j, d in enumerate(draws) if d.distribution == "values"]
    for j in given:
        out[:, j] = draws[j].values
    seeded = [j for j in range(len(draws)) if j not in given]
    if not seeded:
        return out
    for i in range(n_draws):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
        out[i, seeded] = [draws[j].sample(rng) for j in seeded]
    return out


def _layout(grid, knobs, draws, n_draws, noise):
    dims = (*grid, "draw")
    shape = (*(v.size for v in grid.values()), n_draws)
    group_axes = [i for i, name in enumerate(grid) if not knobs[name].per_run]
    run_axes = [i for i, name in enumerate(grid) if knobs[name].per_run]
    draw_axis = len(grid)
    fixed = [d.knob.name for d in draws if not d.knob.per_run]
    if fixed and noise is not None:
        raise ValueError(
            f"sweep: noise= is drawn per block of draws within one simulate call, but the "
            f"draws of {fixed} need a call each; draw only names that vary within a call"
        )
    if fixed:
        order = (*group_axes, draw_axis, *run_axes)
        n_group = len(group_axes) + 1
    else:
        order = (*group_axes, *run_axes, draw_axis)
        n_group = len(group_axes)
    return Layout(dims, shape, tuple(order), n_group, None if noise is None else noise.block)


def default_chunk_size(n_runs, n_samples):
    """Runs per chunk: about 2e6 samples of runs, at most 1000 runs, at least 16 chunks.

    2e6 run-samples is a few tenths of a second of the compiled loop and about
    128 MB of trajectories (x, u, sigma, ...) while the chunk runs: long enough
    for Dask's cost per task (some ms) not to count, small enough for a worker
    per core. At least 16 chunks, so that small sweeps still spread over the
    cores. It depends on the sweep only (not on the workers), so that a
    restarted sweep finds the same chunks in its store.
    """
    return int(max(1, min(1000, 2_000_000 // n_samples, -(-n_runs // 16))))


def _check_plant_and_law(plant, law):
    if not isinstance(plant, Model):
        raise TypeError(f"sweep: plant must be an smclab Model, got {type(plant).__name__}")
    if not isinstance(law, Law):
        raise TypeError(f"sweep: law must be an smclab Law, got {type(law).__name__}")
    if plant.params.batch_size is not None:
        raise ValueError(
            "sweep: the plant's parameters are batched; give the nominal plant "
            "and sweep its parameters with grid= or draws="
        )


def _check_sensor(sensor):
    """A sweep's results must not depend on its chunking: refuse a sensor with noise."""
    from ..sensors import Chain, GaussianNoise

    stages = sensor.stages if isinstance(sensor, Chain) else (sensor,)
    if any(isinstance(stage, GaussianNoise) for stage in stages):
        raise ValueError(
            "sweep: sensor = "
            f"{sensor!r} adds GaussianNoise, which draws its noise for a whole batch by each "
            "run's position in it, so a sweep's results would depend on its chunk size and "
            "worker count; give the noise as noise=smclab.sweeps.Noise(...), seeded per "
            "block of draws, and the sensor without it"
        )


def _metrics(chosen):
    """The metrics a sweep measures: registry names (applying to a sweep) or Metric objects."""
    registry = registry_module.METRICS  # looked up at each call: the registry may be replaced
    if chosen is None:
        return tuple(registry[n] for n in registry.applying("sweep"))
    if isinstance(chosen, (str, Metric)):
        chosen = [chosen]
    out = []
    for m in chosen:
        if isinstance(m, str):
            m = registry.select(_OWNER, [m], "sweep")[0]
        elif not isinstance(m, Metric):
            raise TypeError(
                f"sweep: metrics must be names of smclab.METRICS or Metric objects, got {m!r}"
            )
        elif m.name in registry and registry[m.name] != m:
            raise ValueError(
                f"sweep: metrics: {m.name!r} is the registry's name of another metric; "
                "give your own measure a name of its own"
            )
        out.append(m)
    names = [m.name for m in out]
    if len(set(names)) != len(names) or not names:
        raise ValueError(f"sweep: metrics = {names} must name at least one metric, each once")
    return tuple(out)


def _check_level(grid, knobs, draws):
    """The level's knob, spreading the ``factor`` draws: per-run if all of them are."""
    factors = [d for d in draws if d.distribution == "factor"]
    if "level" in knobs and "level" not in grid:
        raise ValueError("sweep: 'level' is an axis of grid= (the uncertainty levels), not drawn")
    if factors and "level" not in grid:
        raise ValueError(
            f"sweep: the 'factor' draws of {[d.knob.name for d in factors]} need the "
            "uncertainty levels as grid={'level': [...]}"
        )
    if "level" not in grid:
        return knobs
    if not factors:
        raise ValueError("sweep: grid['level'] spreads the ('factor', nominal) draws; give some")
    if np.any(grid["level"] < 1):
        raise ValueError(f"sweep: grid['level'] = {grid['level'].tolist()} must be at least 1")
    varies = all(d.knob.per_run for d in factors)
    return {**knobs, "level": Knob("level", "level", "level", varies)}


def _check_periods(t_final, Ts, grid, draw_list, record_every):
    """``(t_final, Ts, every sample period of the sweep)``, each a whole divisor of t_final."""
    t_final = validation.scalar(_OWNER, "t_final", t_final)
    Ts = validation.scalar(_OWNER, "Ts", Ts)
    periods = [Ts] + list(grid.get("Ts", []))
    for T in periods:
        n = round(t_final / T)
        if T <= 0 or n < 1 or abs(n * T - t_final) > 1e-9 * max(1.0, t_final):
            raise ValueError(
                f"sweep: t_final = {t_final:g} s must be a whole number of sample "
                f"periods Ts = {T:g} s"
            )
        if n % record_every:
            raise ValueError(
                f"sweep: record_every = {record_every} must divide the number of samples "
                f"t_final/Ts = {n} (Ts = {T:g} s)"
            )
    if any(d.knob.name == "Ts" for d in draw_list):
        raise ValueError(
            "sweep: Ts cannot be drawn (t_final must be a whole number of sample "
            "periods); put it in grid="
        )
    return t_final, Ts, periods


def _initial_state(plant, x0):
    x = np.array(x0, dtype=float)
    if x.shape != (plant.n_states,) or not np.all(np.isfinite(x)):
        raise ValueError(
            f"sweep: x0 = {x0!r} must be one finite initial state of shape "
            f"({plant.n_states},) (states {plant.state_names}); sweep its "
            "components with grid/draws names 'x0.<state>'"
        )
    return x


def _draws_seed(seed, draw_list, noise):
    if any(d.distribution != "values" for d in draw_list) and seed is None:
        raise ValueError(
            "sweep: draws need seed= (an int or a sequence of ints, for "
            "numpy.random.SeedSequence), so that the sweep can be repeated"
        )
    seed = _seed(seed)
    if noise is not None and noise.seed == seed and not noise.stream and draw_list:
        raise ValueError(
            "sweep: noise= has the draws' seed and no stream, so noise block i would share "
            "draw i's random numbers; give the noise a seed or a stream of its own"
        )
    return seed


def make_spec(
    plant,
    law,
    *,
    grid,
    draws,
    n_draws,
    seed,
    x0,
    t_final,
    Ts,
    substeps,
    u_max,
    disturbance,
    sensor,
    controller_model,
    gamma_min,
    divergence_bound,
    backend,
    window,
    chunk_size,
    noise=None,
    record_every=1,
    metrics=None,
) -> SweepSpec:
    """Check the arguments of :func:`smclab.sweep` (see there) into a :class:`SweepSpec`.

    Parameters
    ----------
    plant, law, grid, draws, n_draws, seed, x0, t_final, Ts, substeps, u_max, disturbance, sensor
        As for :func:`smclab.sweep`.
    controller_model, gamma_min, divergence_bound, backend, window, chunk_size
        As for :func:`smclab.sweep`.
    noise, record_every, metrics
        As for :func:`smclab.sweep`.

    Returns
    -------
    SweepSpec

    Raises
    ------
    TypeError, ValueError
        Naming the argument, its value and the rule it breaks.
    """
    _check_plant_and_law(plant, law)
    _check_sensor(sensor)
    if noise is not None and not isinstance(noise, Noise):
        raise TypeError(f"sweep: noise must be a smclab.sweeps.Noise, got {type(noise).__name__}")
    grid = dict(grid or {})
    draws = dict(draws or {})
    both = sorted(set(grid) & set(draws))
    if both:
        raise ValueError(f"sweep: {both} are in both grid and draws; each name is one or the other")
    knobs = {name: _knob(name, plant, law, disturbance, sensor, noise) for name in (*grid, *draws)}
    if "draw" in knobs:
        raise ValueError("sweep: 'draw' is the name of the draws' dimension; it cannot be a knob")
    grid = {name: _grid_values(name, v) for name, v in grid.items()}
    if n_draws is None:
        if draws:
            raise ValueError(f"sweep: draws of {list(draws)} need n_draws, the number of draws")
        n_draws = 1
    n_draws = validation.count(_OWNER, "n_draws", n_draws)
    draw_list = tuple(_draw(knobs[name], spec, n_draws) for name, spec in draws.items())
    knobs = _check_level(grid, knobs, draw_list)
    seed = _draws_seed(seed, draw_list, noise)
    x = _initial_state(plant, x0)
    record_every = validation.count(_OWNER, "record_every", record_every)
    t_final, Ts, periods = _check_periods(t_final, Ts, grid, draw_list, record_every)
    validation.one_of(_OWNER, "backend", backend, ("auto", "numpy", "numba"))
    if controller_model == "plant":
        model = None
    elif controller_model is None:
        model = plant
    else:
        model = controller_model
    gamma_min = _gamma_min(gamma_min, model or plant, law, x)
    layout = _layout(grid, knobs, draw_list, n_draws, noise)
    n_samples = int(round(t_final / min(periods))) + 1
    if chunk_size is None:
        chunk_size = layout.aligned(default_chunk_size(layout.n_runs, n_samples))
    chunk_size = validation.count(_OWNER, "chunk_size", chunk_size)
    if layout.aligned(chunk_size) != chunk_size:
        raise ValueError(
            f"sweep: chunk_size = {chunk_size} must hold whole blocks of noise= (a multiple "
            f"of {layout.aligned(1)})"
        )
    window = None if window is None else validation.scalar(_OWNER, "window", window)
    drawn = draw_values(draw_list, n_draws, seed)
    spec = dict(
        plant=plant,
        law=law,
        controller_model=model,
        x0=x,
        t_final=t_final,
        Ts=Ts,
        substeps=validation.count(_OWNER, "substeps", substeps),
        u_max=None if u_max is None else validation.scalar(_OWNER, "u_max", u_max),
        disturbance=disturbance,
        sensor=sensor,
        noise=noise,
        record_every=record_every,
        metrics=_metrics(metrics),
        gamma_min=gamma_min,
        divergence_bound=validation.scalar(_OWNER, "divergence_bound", divergence_bound),
        backend=backend,
        window=window,
        grid=grid,
        knobs=knobs,
        draws=draw_list,
        n_draws=n_draws,
        seed=seed,
        drawn=drawn,
        layout=layout,
        chunk_size=chunk_size,
    )
    if backend == "auto":
        spec["backend"] = _auto_backend(spec)
    return SweepSpec(**spec, description=_describe(spec, controller_model))


def _seed(seed):
    if seed is None:
        return 0
    if isinstance(seed, numbers.Integral) and seed >= 0:
        return int(seed)
    if (
        isinstance(seed, (tuple, list))
        and seed
        and all(isinstance(s, numbers.Integral) and s >= 0 for s in seed)
    ):
        return tuple(int(s) for s in seed)
    raise ValueError(f"sweep: seed = {seed!r} must be a non-negative int or a sequence of them")


def _auto_backend(spec):
    """``"auto"`` decided once for every run: the compiled loop if it runs the plan of the
    sweep's nominal point (:func:`smclab.compiled.refusal`), whatever the sweep's size.

    A sweep's runs are many and their chunks run one after the other in each worker, which
    loads the compiled loop once; one backend for all keeps the results independent of the
    chunking.
    """
    from ..compiled import refusal
    from ..simulation.plan import make_plan

    sensor = sensor_for(spec["sensor"], spec["Ts"], spec["noise"], 0)
    checked = ("substeps", "u_max", "disturbance", "controller_model", "gamma_min")
    plan = make_plan(
        *(spec[k] for k in ("plant", "law", "x0", "t_final", "Ts")),
        **{k: spec[k] for k in checked},
        sensor=sensor,
        record_every=1,
        t0=0.0,
        divergence_bound=spec["divergence_bound"],
        progress=False,
        raise_on_failure=False,
    )
    return "numba" if refusal(plan) is None else "numpy"


def sensor_for(sensor, Ts, noise=None, block=0, scale=1.0, steps=None):
    """A call's sensor: `sensor` as given, or :func:`~smclab.sensors.rig_sensor` of its
    arguments (with `steps` replacing some), after the noise of `block`, if any.

    Parameters
    ----------
    sensor : Sensor, dict or None
        The sweep's `sensor`.
    Ts : float
        The call's sample period.
    noise : Noise, optional
    block : int, default 0
        The call's block of draws.
    scale : float, default 1.0
        The noise's ``noise.scale``.
    steps : dict, optional
        ``sensor.<step>`` knob values for a dict `sensor`.

    Returns
    -------
    Sensor or None
    """
    if isinstance(sensor, dict):
        from ..sensors import rig_sensor

        sensor = rig_sensor(Ts=Ts, **{**sensor, **(steps or {})})
    if noise is None:
        return sensor
    stage = noise.stage(block, scale)
    return stage if sensor is None else stage >> sensor


def _gamma_min(gamma_min, model, law, x0):
    """One singularity threshold for every run (simulate's default depends on the batch)."""
    if gamma_min is not None:
        return validation.scalar(_OWNER, "gamma_min", gamma_min, rule="nonnegative")
    form = model.normal_form.evaluate(x0)
    return float(1e-6 * abs(float(np.asarray(form.gamma).reshape(-1)[0])))


# -- what makes two sweeps the same --------------------------------------------------------
def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return repr(v)


_CACHED = ("equations", "symbolic", "normal_form", "constraints")


def _model(model):
    if not isinstance(model, Model):
        return repr(model)
    return {
        "class": type(model).__name__,
        "params": model.params.as_dict(derived=False),
        "options": {
            k: v for k, v in vars(model).items() if not k.startswith("_") and k not in _CACHED
        },
    }


def _draw_data(d):
    """A draw as plain data: ``[distribution, a, b]``, a factor's nominal, given values."""
    if d.distribution == "values":
        return ["values", list(d.values)]
    if d.distribution == "factor":
        return ["factor", d.a]
    return [d.distribution, d.a, d.b]


def _describe(spec, controller_model):
    from .. import __version__

    plant, law = spec["plant"], spec["law"]
    d = {
        "smclab": __version__,
        "plant": _model(plant),
        "law": {
            "class": type(law).__name__,
            "gains": law.gains(),
            "reference": repr(law.reference),
            "initial": law.initial,
            "strict": law.strict,
        },
        "controller_model": "each run's plant"
        if controller_model == "plant"
        else _model(spec["controller_model"]),
        "x0": spec["x0"],
        "t_final": spec["t_final"],
        "Ts": spec["Ts"],
        "substeps": spec["substeps"],
        "u_max": spec["u_max"],
        "disturbance": spec["disturbance"],
        "sensor": spec["sensor"],
        "noise": None if spec["noise"] is None else spec["noise"].as_dict(),
        "record_every": spec["record_every"],
        "gamma_min": spec["gamma_min"],
        "divergence_bound": spec["divergence_bound"],
        "backend": spec["backend"],
        "window": spec["window"],
        "grid": spec["grid"],
        "draws": {d.knob.name: _draw_data(d) for d in spec["draws"]},
        "n_draws": spec["n_draws"],
        "seed": spec["seed"],
        "chunk_size": spec["chunk_size"],
        # what each run is reduced to: a store written with other metrics is another sweep's
        "metrics": {m.name: m.as_data() for m in spec["metrics"]},
    }
    return json.loads(json.dumps(_jsonable(d)))
