"""Measurement chains for the sampled-data simulator: what the rig's controller sees.

:func:`smclab.simulate` asks a sensor for its initial memory once,
``state = sensor.initial_state(t0, x0)``, and then measures at every sample
instant ``t_k = t0 + k Ts``, ``x_measured, state = sensor.measure(t_k, state,
x_k)``; the law receives the measured state instead of the true one. A sensor
is a description: its memory (the previous sample of a difference, a
differentiator's internal states, the noise generator) lives in that
``state``, which the simulator owns, so one sensor object can serve any
number of simulations. The classes here model the GoogolTech GBB1004 set-up
of thesis Section 4.5:

* :class:`Quantizer` - the ball position read on a grid of the rig's
  resolution (the text states an accuracy of +-1 mm);
* :class:`BackwardDifference` - velocities from the first difference of the
  sampled positions, what Simulink's *Derivative* block computes at a fixed
  step (the thesis' velocity source);
* :class:`LevantDifferentiator` - Levant's first-order robust exact
  differentiator (RED), discretised at the sample period, a better
  velocity source for quantised positions;
* :class:`GaussianNoise` - seeded additive noise, for experiments;
* :class:`Chain` (or ``a >> b``) - stages applied in order, e.g.
  ``Quantizer(1e-3) >> BackwardDifference(2e-3)``.

Every stage works on one run (``x`` of shape ``(n,)``) or a batch
(``(n, N)``), never modifies its input or its state, and is deterministic:
the same calls give the same outputs (the noise stage starts its generator
from its seed in :meth:`Sensor.initial_state`). For a batch, every array in a
state has the runs on its last axis, so that the simulator can drop the runs
that have stopped.

Each stage's per-sample arithmetic is one module-level function
(:func:`quantize`, :func:`add_noise`, :func:`backward_difference`,
:func:`levant_update`), written with numpy ufuncs so that it takes arrays (all
runs at once, as the stages call it) or numbers (one run, as the compiled
backend :mod:`smclab.compiled` calls it): the arithmetic is written once.

References
----------
A. Levant, "Robust exact differentiation via sliding mode technique",
Automatica 34(3), 379-384, 1998.

A. Levant, "Higher-order sliding modes, differentiation and output-feedback
control", International Journal of Control 76(9-10), 924-941, 2003.
"""

from __future__ import annotations

import numbers

import numpy as np

from . import validation

__all__ = [
    "Sensor",
    "ExactState",
    "Quantizer",
    "GaussianNoise",
    "BackwardDifference",
    "LevantDifferentiator",
    "Chain",
    "rig_sensor",
    "quantize",
    "add_noise",
    "backward_difference",
    "levant_update",
    "first_velocity",
]


# -- argument checking ----------------------------------------------------------------
def _pairs(owner, pairs):
    try:
        pairs = tuple((int(p), int(v)) for p, v in pairs)
    except (TypeError, ValueError):
        raise ValueError(
            f"{owner}: pairs = {pairs!r} must be a sequence of "
            "(position index, velocity index) pairs"
        ) from None
    flat = [i for pair in pairs for i in pair]
    if not pairs or min(flat) < 0 or len(set(flat)) != len(flat):
        raise ValueError(
            f"{owner}: pairs = {pairs!r} must be non-empty, with distinct state indices >= 0"
        )
    return pairs


def _state(owner, x, needed):
    x = np.asarray(x, dtype=float)
    if x.ndim not in (1, 2):
        raise ValueError(f"{owner}: the state must have shape (n,) or (n, N), got {x.shape}")
    if needed >= x.shape[0]:
        raise ValueError(
            f"{owner}: uses state index {needed}, but the state has only {x.shape[0]} components"
        )
    return x


# -- the stages' arithmetic: arrays (all runs) or numbers (one run, compiled) ----------
def quantize(value, step):
    """`value` on the grid `step`: ``step * round(value / step)`` (:class:`Quantizer`).

    Parameters
    ----------
    value : float or ndarray
        The reading.
    step : float or ndarray
        The quantisation step, broadcast against `value`.

    Returns
    -------
    float or ndarray
        The nearest multiple of `step` (halves to even, as :func:`numpy.round`).
    """
    return step * np.round(value / step)


def add_noise(value, std, draw):
    """``value + std * draw``, with `draw` standard normal (:class:`GaussianNoise`).

    Parameters
    ----------
    value : float or ndarray
        The reading.
    std : float or ndarray
        Standard deviation of the noise, in the reading's unit.
    draw : float or ndarray
        Standard normal numbers, drawn by the caller so that both backends
        add the same noise.

    Returns
    -------
    float or ndarray
    """
    return value + std * draw


def backward_difference(position, previous, Ts):
    """``(position - previous) / Ts``: the velocity of :class:`BackwardDifference`.

    Parameters
    ----------
    position, previous : float or ndarray
        The position read at this sample and at the one before.
    Ts : float
        Sample period (s).

    Returns
    -------
    float or ndarray
        The velocity estimate.
    """
    return (position - previous) / Ts


def levant_update(z0, z1, reading, Ts, lambda0, lambda1, L):
    """One forward-Euler step of :class:`LevantDifferentiator` on the sample `reading`.

    Parameters
    ----------
    z0, z1 : float or ndarray
        The differentiator's states before the step (position and velocity estimates).
    reading : float or ndarray
        The measured position ``f`` at this sample.
    Ts : float
        Sample period (s), the Euler step.
    lambda0, lambda1 : float
        The gains ``lambda_0`` and ``lambda_1`` of the differentiator.
    L : float or ndarray
        The bound on ``|f''|``.

    Returns
    -------
    z0, z1
        The differentiator's states after the step; ``z1`` is the velocity estimate.
    """
    err = z0 - reading
    s = np.sign(err)
    return z0 + Ts * (z1 - lambda1 * np.sqrt(L * np.abs(err)) * s), z1 - Ts * lambda0 * L * s


def first_velocity(incoming, exact):
    """The velocity a differentiator reports at its first sample, before it has a history.

    Parameters
    ----------
    incoming : float or ndarray
        The velocity the stage receives at that sample.
    exact : bool
        True: pass it on (``initial="exact"``); False: report zero, as Simulink's
        derivative block does (``initial="zero"``).

    Returns
    -------
    float or ndarray
        ``incoming * 1.0`` or ``incoming * 0.0`` (a new value of the same shape).
    """
    return incoming * (1.0 if exact else 0.0)


# -- the stages -------------------------------------------------------------------------
class Sensor:
    """Base class of the measurement stages.

    A stage maps the state it receives at a sample instant to the state the
    next stage (or the controller) sees. Subclasses implement
    :meth:`measure`; stages with memory also :meth:`initial_state`, and
    stages built for one sample period :meth:`check_period`.

    A stage that the compiled loop can run says what it is in its own ``kind``
    and lists in ``arithmetic`` the functions of this module its ``measure``
    calls, which :mod:`smclab.compiled` compiles; a subclass that does not set
    its own ``kind`` runs with the numpy backend only.
    """

    kind = None
    arithmetic = ()

    def initial_state(self, t, x):
        """The stage's memory before the first sample ``t`` (a dict; empty if it has none).

        Parameters
        ----------
        t : float
            Time of the first sample.
        x : ndarray
            The first incoming state, shape ``(n,)`` or ``(n, N)``.
        """
        return {}

    def measure(self, t, state, x):
        """The measured state at sample time ``t``, and the stage's memory after it.

        Parameters
        ----------
        t : float
            Sample time.
        state : dict
            The memory from :meth:`initial_state` or the previous
            :meth:`measure`; not modified.
        x : array_like
            The incoming state, shape ``(n,)`` or ``(n, N)``; not modified.

        Returns
        -------
        x_measured : ndarray
            Same shape as `x`.
        state : dict
            The memory to pass with the next sample.
        """
        raise NotImplementedError

    def check_period(self, Ts):
        """Raise if the stage was built for another sample period than ``Ts``."""

    def __rshift__(self, other):
        """``a >> b``: apply ``a`` first, then ``b``."""
        if not isinstance(other, Sensor):
            return NotImplemented
        return Chain(self, other)


class ExactState(Sensor):
    """The true state, unchanged (what :func:`smclab.simulate` uses without a sensor)."""

    kind = "exact"

    def measure(self, t, state, x):
        return np.array(x, dtype=float), state

    def __repr__(self):
        return "ExactState()"


class Quantizer(Sensor):
    """Round some state components to a grid, as an A/D converter or encoder does.

    ``x_i -> step * round(x_i / step)`` (mid-tread quantiser): the reading
    is a multiple of ``step`` and its error at most ``step / 2``.

    Parameters
    ----------
    step : float or sequence of float
        Grid spacing, in the unit of the state (m for the ball position);
        one value, or one per entry of ``index``.
    index : int or sequence of int, default 0
        The state components to quantise (0: the ball position ``r``).

    Examples
    --------
    >>> q = Quantizer(1e-3)
    >>> y, _ = q.measure(0.0, {}, [0.28049, 0.1, 0.0, 0.0])
    >>> y[0]
    np.float64(0.28)
    """

    kind = "quantizer"

    def __init__(self, step, index=0):
        self.index = validation.indices("Quantizer", "index", index)
        self.step = validation.array("Quantizer", "step", step, length=len(self.index), per="index")

    def measure(self, t, state, x):
        y = _state("Quantizer", x, max(self.index)).copy()
        for i, q in zip(self.index, self.step):
            y[i] = quantize(y[i], q)
        return y, state

    def __repr__(self):
        return f"Quantizer(step={self.step.tolist()}, index={list(self.index)})"


class GaussianNoise(Sensor):
    """Add seeded, zero-mean Gaussian noise to some state components.

    Parameters
    ----------
    std : float or sequence of float
        Standard deviation(s), one or one per entry of ``index``.
    index : int or sequence of int, default 0
    seed : int, default 0
        Seed of the generator, which every simulation starts afresh, so two
        simulations with the same seed see the same noise.

    Notes
    -----
    Each sample draws one value per run of the whole batch for each entry of
    ``index``, in that order, from one generator (numpy's default, PCG64):
    what a run receives depends on the seed, its position in the batch and
    the sample, not on which other runs have stopped.
    """

    kind = "noise"

    def __init__(self, std, index=0, seed=0):
        self.index = validation.indices("GaussianNoise", "index", index)
        self.std = validation.array(
            "GaussianNoise", "std", std, length=len(self.index), per="index", rule="nonnegative"
        )
        if isinstance(seed, bool) or not isinstance(seed, (numbers.Integral, np.integer)):
            raise TypeError(f"GaussianNoise: seed = {seed!r} must be an integer")
        self.seed = int(seed)

    def initial_state(self, t, x):
        shape = np.shape(x)[1:]
        runs = np.arange(shape[0]) if shape else None
        return {"generator": np.random.PCG64(self.seed).state, "shape": shape, "runs": runs}

    def measure(self, t, state, x):
        y = _state("GaussianNoise", x, max(self.index)).copy()
        bits = np.random.PCG64(0)  # any seed: the state is replaced at once
        bits.state = state["generator"]
        rng = np.random.Generator(bits)
        runs = state["runs"]
        everyone = runs is None or runs.size == state["shape"][0]
        for i, s in zip(self.index, self.std):
            noise = rng.standard_normal(state["shape"])
            y[i] = add_noise(y[i], s, noise if everyone else noise[runs])
        return y, {**state, "generator": bits.state}

    def __repr__(self):
        return f"GaussianNoise(std={self.std.tolist()}, index={list(self.index)}, seed={self.seed})"


class _Differentiator(Sensor):
    """What the velocity estimators share: pairs, the sample period, the clock."""

    name = "differentiator"

    def __init__(self, Ts, pairs, initial):
        self.Ts = validation.scalar(self.name, "Ts", Ts)
        self.pairs = _pairs(self.name, pairs)
        self.initial = validation.one_of(self.name, "initial", initial, ("zero", "exact"))

    def check_period(self, Ts):
        if abs(Ts - self.Ts) > 1e-9 * self.Ts:
            raise ValueError(
                f"{self.name}: built for Ts = {self.Ts:g} s, but the controller "
                f"samples every {Ts:g} s; give it the controller's sample period"
            )

    def _tick(self, state, t):
        """Whether ``t`` is the first sample; checks that samples come every Ts."""
        last = state["t"]
        if last is not None:
            dt = t - last
            if abs(dt - self.Ts) > 1e-9 * max(1.0, self.Ts) + 1e-12 * abs(t):
                raise ValueError(
                    f"{self.name}: called at t = {t:.6g} s, {dt:.6g} s after the previous "
                    f"sample, but it was built for Ts = {self.Ts:g} s; give it the "
                    "controller's sample period"
                )
        return last is None

    def _incoming(self, x):
        return _state(self.name, x, max(i for pair in self.pairs for i in pair)).copy()

    def _first_velocity(self, y, v):
        return first_velocity(np.asarray(y[v], dtype=float), self.initial == "exact")


class BackwardDifference(_Differentiator):
    """Velocities from the backward difference of the sampled positions.

    ``v_k = (p_k - p_(k-1)) / Ts`` for each (position, velocity) pair: the
    output of Simulink's Derivative block in a model run at the fixed step
    ``Ts``. On a smooth signal its error is ``Ts/2 max|p''|`` (first order
    in ``Ts``); on a position quantised with step ``q`` it jumps by ``q/Ts``
    whenever the reading changes by one step (0.5 m/s for 1 mm at 2 ms).

    Parameters
    ----------
    Ts : float
        Sample period (s); the sensor must be called every ``Ts``.
    pairs : sequence of (int, int), default ((0, 1), (2, 3))
        (position index, velocity index): which measured velocities replace
        which state components. The default suits the ball and beam
        ``(r, r', beta, beta')``.
    initial : {"zero", "exact"}, default "zero"
        Velocity output at the first sample, when there is no previous
        position: zero (as Simulink's block outputs) or the incoming value.
    """

    name = "BackwardDifference"
    kind = "backward"

    def __init__(self, Ts, pairs=((0, 1), (2, 3)), initial="zero"):
        super().__init__(Ts, pairs, initial)

    def initial_state(self, t, x):
        return {"t": None, "previous": None}

    def measure(self, t, state, x):
        y = self._incoming(x)
        first = self._tick(state, t)
        positions = np.array([y[p] for p, _ in self.pairs])
        for j, (_, v) in enumerate(self.pairs):
            y[v] = (
                self._first_velocity(y, v)
                if first
                else backward_difference(positions[j], state["previous"][j], self.Ts)
            )
        return y, {"t": t, "previous": positions}

    def __repr__(self):
        return f"BackwardDifference(Ts={self.Ts:g}, pairs={list(self.pairs)})"


class LevantDifferentiator(_Differentiator):
    r"""Levant's first-order robust exact differentiator, discretised at ``Ts``.

    For each (position, velocity) pair, with ``f`` the measured position,

    .. math::
        \dot z_0 = z_1 - \lambda_1 L^{1/2} |z_0 - f|^{1/2}\,\mathrm{sign}(z_0 - f),
        \qquad \dot z_1 = -\lambda_0 L\,\mathrm{sign}(z_0 - f),

    integrated with forward Euler over each sample period (Levant 1998,
    Eq. (4); the gains are those recommended in Levant 2003). If
    ``|f''| <= L``, ``z_1`` converges in finite time to ``f'`` exactly in
    continuous time; sampled at ``Ts`` the error is of order ``L Ts``, and
    with a measurement error bounded by ``eps`` (quantisation: ``eps = q/2``)
    of order ``(L eps)^{1/2}`` - far below the ``q/Ts`` jumps of a
    backward difference when ``eps`` is small.

    The velocity reported at ``t_k`` is ``z_1`` after the update that used
    the sample ``f_k``.

    Parameters
    ----------
    Ts : float
        Sample period (s); the sensor must be called every ``Ts``.
    L : float or sequence of float
        Bound on ``|f''|`` for each pair (m/s^2 for the ball, rad/s^2 for
        the beam). Too small and ``z_1`` cannot follow the signal; larger
        values converge faster but pass more noise.
    pairs : sequence of (int, int), default ((0, 1), (2, 3))
        (position index, velocity index), as in :class:`BackwardDifference`.
    lambdas : (float, float), default (1.5, 1.1)
        ``(lambda_1, lambda_0)``; Levant 2003 recommends 1.5 and 1.1.
    initial : {"zero", "exact"}, default "zero"
        ``z_1`` at the first sample: zero or the incoming velocity; ``z_0``
        starts at the first measured position.
    """

    name = "LevantDifferentiator"
    kind = "levant"

    def __init__(self, Ts, L, pairs=((0, 1), (2, 3)), lambdas=(1.5, 1.1), initial="zero"):
        super().__init__(Ts, pairs, initial)
        self.L = validation.array(self.name, "L", L, length=len(self.pairs), per="pair")
        lam = np.asarray(lambdas, dtype=float)
        if lam.shape != (2,) or not np.all(np.isfinite(lam)) or np.any(lam <= 0):
            raise ValueError(f"{self.name}: lambdas = {lambdas!r} must be two positive numbers")
        self.lambdas = (float(lam[0]), float(lam[1]))

    def initial_state(self, t, x):
        return {"t": None, "z": None}

    def measure(self, t, state, x):
        y = self._incoming(x)
        lam1, lam0 = self.lambdas
        z = state["z"]
        if self._tick(state, t):
            z = np.array([[y[p], self._first_velocity(y, v)] for p, v in self.pairs])
        z_new = np.empty_like(z)
        for j, (p, v) in enumerate(self.pairs):
            z_new[j, 0], z_new[j, 1] = levant_update(*z[j], y[p], self.Ts, lam0, lam1, self.L[j])
            y[v] = z_new[j, 1]
        return y, {"t": t, "z": z_new}

    def __repr__(self):
        return (
            f"LevantDifferentiator(Ts={self.Ts:g}, L={self.L.tolist()}, "
            f"pairs={list(self.pairs)}, lambdas={self.lambdas})"
        )


class Chain(Sensor):
    """Stages applied in order: the output of one is the input of the next.

    Its state is the tuple of its stages' states.

    Parameters
    ----------
    *stages : Sensor
        At least one. ``Chain(a, b)`` equals ``a >> b``.

    Examples
    --------
    >>> chain = Quantizer(1e-3) >> BackwardDifference(2e-3)
    >>> state = chain.initial_state(0.0, [0.28, 0.0, 0.0, 0.0])
    >>> y, state = chain.measure(0.0, state, [0.2804, 0.0, 0.0, 0.0])
    >>> [float(v) for v in y]
    [0.28, 0.0, 0.0, 0.0]
    >>> y, state = chain.measure(0.002, state, [0.2807, 0.0, 0.0, 0.0])
    >>> round(float(y[1]), 6)
    0.5
    """

    def __init__(self, *stages):
        if not stages:
            raise ValueError("Chain: give at least one stage")
        flat = []
        for s in stages:
            if not isinstance(s, Sensor):
                raise TypeError(f"Chain: {s!r} is not a Sensor")
            flat.extend(s.stages if isinstance(s, Chain) else [s])
        self.stages = tuple(flat)

    def initial_state(self, t, x):
        return tuple(s.initial_state(t, x) for s in self.stages)

    def measure(self, t, state, x):
        y = np.array(x, dtype=float)
        states = []
        for stage, memory in zip(self.stages, state):
            y, memory = stage.measure(t, memory, y)
            states.append(memory)
        return y, tuple(states)

    def check_period(self, Ts):
        for s in self.stages:
            s.check_period(Ts)

    def __repr__(self):
        return " >> ".join(repr(s) for s in self.stages)


_VELOCITY = ("backward", "levant", "exact")


def rig_sensor(
    velocity="backward",
    *,
    Ts,
    resolution,
    angle_resolution=None,
    L=(1.0, 1.0),
    pairs=((0, 1), (2, 3)),
):
    """The GBB1004's measurement chain: quantised positions, estimated velocities.

    Parameters
    ----------
    velocity : {"backward", "levant", "exact"} or sequence of them
        How each pair's velocity is obtained: ``"backward"``,
        :class:`BackwardDifference` (the thesis' Simulink derivative block);
        ``"levant"``, :class:`LevantDifferentiator`; ``"exact"``, the true
        velocity. One choice for all pairs, or one per pair.
    Ts : float
        Controller sample period (s).
    resolution : float or None
        Ball-position grid (m); 0 or None leaves it exact.
    angle_resolution : float or None
        Beam-angle grid (rad); 0 or None (default) leaves it exact.
    L : float or sequence of float, default (1, 1)
        Levant differentiator's bounds on ``|r''|`` (m/s^2) and
        ``|beta''|`` (rad/s^2), one per pair; used by the "levant" pairs.
    pairs : sequence of (int, int)
        (position, velocity) indices; default the ball and beam's.

    Returns
    -------
    Sensor

    Examples
    --------
    >>> chain = rig_sensor(("levant", "backward"), Ts=2e-3, resolution=1e-3)
    >>> [type(s).__name__ for s in chain.stages]
    ['Quantizer', 'BackwardDifference', 'LevantDifferentiator']
    """
    pairs = _pairs("rig_sensor", pairs)
    kinds = (velocity,) * len(pairs) if isinstance(velocity, str) else tuple(velocity)
    if len(kinds) != len(pairs) or any(k not in _VELOCITY for k in kinds):
        raise ValueError(
            f"rig_sensor: velocity = {velocity!r} must be one of {_VELOCITY} "
            f"or one of them per pair ({len(pairs)})"
        )
    Ls = validation.array("rig_sensor", "L", L, length=len(pairs), per="pair")
    stages = []
    steps = [(pairs[0][0], resolution)]
    if len(pairs) > 1:
        steps.append((pairs[1][0], angle_resolution))
    for index, step in steps:
        if step:
            stages.append(Quantizer(step, index=index))
    for kind, cls in (("backward", BackwardDifference), ("levant", LevantDifferentiator)):
        chosen = [j for j, k in enumerate(kinds) if k == kind]
        if not chosen:
            continue
        sub = tuple(pairs[j] for j in chosen)
        if cls is BackwardDifference:
            stages.append(BackwardDifference(Ts, sub))
        else:
            stages.append(LevantDifferentiator(Ts, Ls[chosen], sub))
    return Chain(*stages) if stages else ExactState()


# What each stage's measure calls at every sample, for the compiled loop (which compiles
# these functions' source): set here, below both the functions and the classes.
Quantizer.arithmetic = (quantize,)
GaussianNoise.arithmetic = (add_noise,)
BackwardDifference.arithmetic = (backward_difference, first_velocity)
LevantDifferentiator.arithmetic = (levant_update, first_velocity)
