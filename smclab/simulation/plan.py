"""Every argument of :func:`smclab.simulate` checked once, into a frozen :class:`Plan`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..disturbances import Pulse
from ..laws.base import Controller
from ..models.base import Model
from ..normal_form import CanonicalModel

__all__ = ["Plan", "Window", "make_plan"]

_OWNER = "simulate"


@dataclass(frozen=True)
class Window:
    """A disturbance's pulse (:class:`~smclab.disturbances.Pulse`) in sample periods: plain
    data that both backends read.

    Over period ``k`` (from ``t0 + k Ts`` to the next sample) the matched disturbance is
    `shifted` where ``first <= k < stop``, the plan's ``disturbance`` elsewhere.

    Attributes
    ----------
    shifted : ndarray, Sinusoid or callable
        The disturbance inside the window (:meth:`Pulse.shifted
        <smclab.disturbances.Pulse.shifted>`), the same kind as the plan's.
    first, stop : int or ndarray of int, shape (N,)
        The window's periods, for every run or one pair per run.
    """

    shifted: object
    first: object
    stop: object

    def on(self, k):
        """Whether period `k` is in the window: a bool, or one per run."""
        return (self.first <= k) & (k < self.stop)


@dataclass(frozen=True)
class Plan:
    """What a simulation will do, every argument checked.

    Attributes
    ----------
    plant : Model
    law : Law or StateLaw
    model : CanonicalModel
        The controller's model (the plant unless another was given).
    x0 : ndarray
        Initial state(s), shape ``(n,)`` or ``(n, N)`` (repeated over the runs
        of a plant with batched parameters).
    Ts, t0 : float
    n_steps, substeps, record_every : int
    u_max : float or None
    divergence_bound : float
    gamma_min : float or None
        None: ``1e-6 min |gamma|`` at the first sample.
    disturbance : None, ndarray, Sinusoid or callable
        The matched disturbance ``delta`` as given: a value (a number or one
        per run, as a float array), a :class:`~smclab.disturbances.Sinusoid`
        (data that either backend reads) or any function of t (the numpy
        backend only). For a :class:`~smclab.disturbances.Pulse`, its base
        (zero for none), the disturbance outside its window.
    state_disturbance : None, ndarray or callable
        ``w``, added to the plant's state derivatives: a float array of shape
        ``(n,)`` or ``(n, N)``, or a function of t returning either.
    sensor : object or None
    progress, raise_on_failure : bool
    window : Window or None
        A :class:`~smclab.disturbances.Pulse`'s window and the disturbance inside it.
    """

    plant: Model
    law: Controller
    model: CanonicalModel
    x0: np.ndarray
    Ts: float
    t0: float
    n_steps: int
    substeps: int
    record_every: int
    u_max: float | None
    divergence_bound: float
    gamma_min: float | None
    disturbance: object
    state_disturbance: object
    sensor: object
    progress: bool
    raise_on_failure: bool
    window: Window | None = None

    @property
    def single(self) -> bool:
        """Whether this is one run (``x0`` of shape ``(n,)``)."""
        return self.x0.ndim == 1

    @property
    def runs_shape(self) -> tuple:
        """``()`` for one run, ``(N,)`` for a batch."""
        return self.x0.shape[1:]

    @property
    def n_runs(self) -> int:
        return 1 if self.single else self.x0.shape[1]


def make_plan(
    plant,
    law,
    x0,
    t_final,
    Ts,
    *,
    substeps,
    disturbance,
    controller_model,
    sensor,
    u_max,
    record_every,
    t0,
    divergence_bound,
    gamma_min,
    progress,
    raise_on_failure,
    state_disturbance=None,
) -> Plan:
    """Check the arguments of :func:`smclab.simulate` and return the :class:`Plan`.

    Parameters
    ----------
    plant, law, x0, t_final, Ts, substeps, disturbance, controller_model, sensor, u_max,
    record_every, t0, divergence_bound, gamma_min, progress, raise_on_failure,
    state_disturbance
        As for :func:`smclab.simulate`.

    Returns
    -------
    Plan

    Raises
    ------
    TypeError, ValueError
        Naming the argument, its value and the rule it breaks.
    """
    model = _models(plant, law, controller_model)
    Ts = validation.scalar(_OWNER, "Ts", Ts)
    law.check_sample_period(Ts)
    n_steps = _samples(validation.scalar(_OWNER, "t_final", t_final), Ts)
    record_every = validation.count(_OWNER, "record_every", record_every)
    if n_steps % record_every:
        raise ValueError(
            f"simulate: record_every = {record_every} must divide the number "
            f"of samples t_final/Ts = {n_steps}"
        )
    x = _initial_state(plant, x0)
    t0 = validation.scalar(_OWNER, "t0", t0, rule="finite")
    disturbance, window = _pulse(disturbance, x.shape[1:], t0, Ts)
    return Plan(
        plant=plant,
        law=law,
        model=model,
        x0=x,
        Ts=Ts,
        t0=t0,
        n_steps=n_steps,
        substeps=validation.count(_OWNER, "substeps", substeps),
        record_every=record_every,
        u_max=None if u_max is None else validation.scalar(_OWNER, "u_max", u_max),
        divergence_bound=validation.scalar(_OWNER, "divergence_bound", divergence_bound),
        gamma_min=None
        if gamma_min is None
        else validation.scalar(_OWNER, "gamma_min", gamma_min, rule="nonnegative"),
        disturbance=_disturbance(disturbance, x.shape[1:]),
        state_disturbance=_state_disturbance(state_disturbance, x.shape),
        sensor=_sensor(sensor, Ts),
        progress=bool(progress),
        raise_on_failure=bool(raise_on_failure),
        window=window,
    )


def _models(plant, law, controller_model):
    if not isinstance(plant, Model):
        raise TypeError(f"simulate: plant must be an smclab Model, got {type(plant).__name__}")
    if not isinstance(law, Controller):
        raise TypeError(
            f"simulate: law must be an smclab Law or StateLaw, got {type(law).__name__}"
        )
    model = plant if controller_model is None else controller_model
    if not isinstance(model, CanonicalModel):
        raise TypeError(
            f"simulate: controller_model must be an smclab Model or CascadeModel, "
            f"got {type(model).__name__}"
        )
    law.check_model(model.normal_form)
    return model


def _samples(t_final, Ts):
    n_steps = int(round(t_final / Ts))
    if abs(n_steps * Ts - t_final) > 1e-9 * max(1.0, t_final):
        raise ValueError(
            f"simulate: t_final = {t_final:g} s must be a whole number of "
            f"sample periods Ts = {Ts:g} s"
        )
    return n_steps


def _initial_state(plant, x0):
    x = np.array(x0, dtype=float)
    n = plant.n_states
    if x.ndim not in (1, 2) or x.shape[0] != n:
        raise ValueError(
            f"simulate: x0 must have shape ({n},) or ({n}, N) for "
            f"{type(plant).__name__} with states {plant.state_names}, "
            f"got shape {x.shape}"
        )
    if not np.all(np.isfinite(x)):
        raise ValueError(f"simulate: x0 = {x0!r} must be finite")
    batch = plant.params.batch_size
    if batch is not None:
        if x.ndim == 1:
            x = np.repeat(x[:, None], batch, axis=1)
        elif x.shape[1] != batch:
            raise ValueError(
                f"simulate: the plant's parameters are batched over {batch} "
                f"runs but x0 has {x.shape[1]}"
            )
    for c, bad, value in plant.domain_violations(x):
        i = int(np.argmax(np.atleast_1d(bad)))
        raise ValueError(
            f"simulate: x0 is outside the model's domain: "
            f"{c.message(np.asarray(value).reshape(-1)[i])}"
        )
    return x


def _pulse(d, runs_shape, t0, Ts):
    """``(disturbance, window)``: a :class:`~smclab.disturbances.Pulse` as its base and
    :class:`Window`, any other disturbance checked as it is and no window."""
    if not isinstance(d, Pulse):
        return _disturbance(d, runs_shape), None
    base = _disturbance(0.0 if d.base is None else d.base, runs_shape)
    first, stop = d.periods(t0, Ts)
    for name, value in (("value", d.value), ("start", first), ("stop", stop)):
        if np.shape(value) not in ((), runs_shape):
            raise ValueError(
                f"simulate: the pulse's {name} must be a number or have shape {runs_shape} "
                f"(one per run), got shape {np.shape(value)}"
            )
    return base, Window(_disturbance(d.shifted(), runs_shape), first, stop)


def _disturbance(d, runs_shape):
    return _time_function(
        d,
        "the disturbance",
        ((), runs_shape),
        f"a number or have shape {runs_shape} (one value per run)",
    )


def _state_disturbance(w, x_shape):
    return _time_function(
        w,
        "state_disturbance",
        ((x_shape[0],), x_shape),
        f"finite, of shape ({x_shape[0]},) (the same for every run) or "
        f"{x_shape} (one column per run)",
        finite=True,
    )


def _time_function(value, name, shapes, rule, finite=False):
    """``value`` (a constant as a float array, a function of t as it is), its value at t = 0
    checked against `shapes`."""
    if value is None:
        return None
    value = value if callable(value) else np.asarray(value, dtype=float)
    probe = np.asarray(value(0.0) if callable(value) else value, dtype=float)
    if probe.shape not in shapes or (finite and not np.all(np.isfinite(probe))):
        raise ValueError(f"simulate: {name} must be {rule}, got shape {probe.shape}")
    return value


def _sensor(sensor, Ts):
    if sensor is None:
        return None
    if not (
        callable(getattr(sensor, "initial_state", None))
        and callable(getattr(sensor, "measure", None))
    ):
        raise TypeError(
            f"simulate: sensor must have initial_state(t, x) and "
            f"measure(t, state, x) (see smclab.sensors), got {type(sensor).__name__}"
        )
    check = getattr(sensor, "check_period", None)
    if callable(check):
        try:
            check(Ts)
        except ValueError as err:
            raise ValueError(f"simulate: sensor {sensor!r}: {err}") from None
    return sensor
