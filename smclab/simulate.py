"""Sampled-data simulation: a digital controller in a loop with a continuous plant.

At each sample instant ``t_k = t0 + k Ts`` the controller measures the state
(through an optional sensor model), evaluates the canonical form of its own
model and its law, and holds the input constant until ``t_(k+1)`` (zero-order
hold). Between samples the plant is integrated with fixed-step fourth-order
Runge-Kutta, ``substeps`` steps per sample, with the matched disturbance
added to the held input at each stage. Everything is vectorised over runs:
``x0`` of shape ``(n, N)`` simulates N runs in one numpy pass.

A run that diverges, leaves its model's domain (the ball off the beam) or
meets a singular canonical form (``gamma = 0``) is stopped there; its status
says when and why, and its samples after that instant are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .laws.base import Law
from .models.base import Model

__all__ = ["simulate", "SimulationResult", "RunStatus", "SimulationError"]


class SimulationError(RuntimeError):
    """Raised by :meth:`SimulationResult.check` when some run did not finish."""


@dataclass(frozen=True)
class RunStatus:
    """How one run ended.

    Attributes
    ----------
    code : {"ok", "diverged", "left domain", "singular"}
    t : float or None
        Time at which the run was stopped (None if it finished).
    reason : str
        What happened, with the offending value.
    """

    code: str = "ok"
    t: float | None = None
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.code == "ok"

    def __str__(self):
        return "ok" if self.ok else f"{self.code} at t = {self.t:.4f} s: {self.reason}"


@dataclass
class SimulationResult:
    """Time response of a sampled-data simulation.

    Shapes follow python-control: one run gives ``x`` of shape ``(n, n_t)``
    and ``u``, ``sigma`` of shape ``(n_t,)``; a batch of N runs inserts a runs
    axis after the state axis, ``x`` of shape ``(n, N, n_t)`` and ``u`` of
    shape ``(N, n_t)``.

    Attributes
    ----------
    t : ndarray
        Recorded sample times.
    x : ndarray
        Plant states.
    u : ndarray
        Controller output held from each sample to the next (the disturbance
        is not included).
    sigma : ndarray
        Sliding variable as the controller computed it.
    xi : ndarray
        Canonical (phase) variables from the controller's measurements.
    reference : ndarray
        ``r_d(t)``, shape ``(n_t,)``.
    disturbance : ndarray or None
        The matched input disturbance at the sample times.
    states : dict of ndarray
        The law's internal states (z, omega, ...) at the sample times.
    status : RunStatus or list of RunStatus
        One per run.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    sigma: np.ndarray
    xi: np.ndarray
    reference: np.ndarray
    disturbance: np.ndarray | None
    states: dict
    status: object
    plant: Model = field(repr=False)
    law: Law = field(repr=False)
    Ts: float = 0.0

    @property
    def n_runs(self):
        """Number of runs, or None for a single run."""
        return None if isinstance(self.status, RunStatus) else len(self.status)

    @property
    def ok(self):
        """Whether each run finished (bool, or bool array for a batch)."""
        if self.n_runs is None:
            return self.status.ok
        return np.array([s.ok for s in self.status])

    @property
    def y(self):
        """The plant output (e.g. the ball position)."""
        return self.plant.output(self.x, self.plant.params)

    def run(self, i):
        """Run ``i`` of a batch as a single-run result."""
        if self.n_runs is None:
            raise IndexError("run(i) needs a batch result; this is a single run")
        return SimulationResult(
            t=self.t, x=self.x[:, i], u=self.u[i], sigma=self.sigma[i], xi=self.xi[:, i],
            reference=self.reference,
            disturbance=None if self.disturbance is None else self.disturbance[i],
            states={k: v[i] for k, v in self.states.items()}, status=self.status[i],
            plant=self.plant, law=self.law, Ts=self.Ts)

    def summary(self) -> str:
        """One line per run that did not finish, or 'all N runs finished'."""
        statuses = [self.status] if self.n_runs is None else self.status
        bad = [(i, s) for i, s in enumerate(statuses) if not s.ok]
        if not bad:
            return f"all {len(statuses)} run(s) finished"
        lines = [f"{len(bad)} of {len(statuses)} run(s) stopped:"]
        lines += [f"  run {i}: {s}" for i, s in bad[:20]]
        if len(bad) > 20:
            lines.append(f"  ... and {len(bad) - 20} more")
        return "\n".join(lines)

    def check(self):
        """Raise :class:`SimulationError` if any run was stopped; return self."""
        if not np.all(self.ok):
            raise SimulationError(self.summary())
        return self

    def to_timeresponse(self):
        """The result as a :class:`control.TimeResponseData`.

        Outputs are the plant output and sigma; inputs the controller output;
        states the plant states. A batch becomes a multi-trace response.
        """
        import control

        outputs = np.stack([self.y, self.sigma])
        inputs = self.u[None]
        multi = self.n_runs is not None
        return control.TimeResponseData(
            self.t, outputs, states=self.x, inputs=inputs,
            output_labels=[self.plant.output_name, "sigma"],
            state_labels=list(self.plant.state_names),
            input_labels=[self.plant.input_name], multi_trace=multi,
            sysname=f"{type(self.plant).__name__} + {self.law.name}",
            success=bool(np.all(self.ok)), message=self.summary())

    def __repr__(self):
        runs = "1 run" if self.n_runs is None else f"{self.n_runs} runs"
        return (f"<SimulationResult {type(self.plant).__name__} + {self.law.name}, {runs}, "
                f"t = {self.t[0]:g}..{self.t[-1]:g} s, Ts = {self.Ts:g} s: "
                f"{self.summary()}>")


def simulate(plant, law, x0, t_final, Ts=1e-3, *, substeps=1, disturbance=None,
             controller_model=None, sensor=None, u_max=None, record_every=1, t0=0.0,
             divergence_bound=1e6, gamma_min=None, progress=False, raise_on_failure=False):
    """Simulate a sampled-data sliding-mode loop, one run or a batch.

    Parameters
    ----------
    plant : Model
        The plant, with the parameters it really has.
    law : Law
        The control law. Its internal states are reset at ``t0``.
    x0 : array_like
        Initial state, shape ``(n,)`` for one run or ``(n, N)`` for N runs.
    t_final : float
        Length of the simulation (s), a whole number of sample periods.
    Ts : float, default 1e-3
        Controller sample period (s).
    substeps : int, default 1
        RK4 steps per sample period.
    disturbance : float, array or callable, optional
        Matched input disturbance ``delta`` added to the held input:
        a number, an array of shape ``(N,)``, or ``delta(t)`` returning either.
    controller_model : Model, optional
        The model whose canonical form the controller uses; default the
        plant. Pass a nominal model to study a perturbed plant.
    sensor : object, optional
        Measurement model with ``reset(t, x)`` and ``sensor(t, x) -> x_measured``
        (see :mod:`smclab.sensors`); default: exact state.
    u_max : float, optional
        Actuator saturation ``|u| <= u_max``.
    record_every : int, default 1
        Record every m-th sample (must divide the number of samples).
    t0 : float, default 0
    divergence_bound : float, default 1e6
        A state component beyond it in magnitude counts as divergence.
    gamma_min : float, optional
        The controller's canonical form counts as singular (``cos(beta) = 0``
        for the ball and beam) where ``|gamma| < gamma_min``; default
        ``1e-6 |gamma|`` at the first sample.
    progress : bool, default False
        Show a tqdm progress bar.
    raise_on_failure : bool, default False
        Raise :class:`SimulationError` if a run is stopped.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> import smclab
    >>> from smclab.gains import gain_set
    >>> law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=0.22)
    >>> res = smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 15.0, Ts=1e-3)
    >>> res.status.ok, round(float(res.x[0, -1]), 3)
    (True, 0.22)
    """
    if not isinstance(plant, Model):
        raise TypeError(f"simulate: plant must be an smclab Model, got {type(plant).__name__}")
    if not isinstance(law, Law):
        raise TypeError(f"simulate: law must be an smclab Law, got {type(law).__name__}")
    model = plant if controller_model is None else controller_model
    nf = model.normal_form
    law.check_model(nf)

    Ts = _positive("Ts", Ts)
    t_final = _positive("t_final", t_final)
    n_steps = int(round(t_final / Ts))
    if abs(n_steps * Ts - t_final) > 1e-9 * max(1.0, t_final):
        raise ValueError(f"simulate: t_final = {t_final:g} s must be a whole number of "
                         f"sample periods Ts = {Ts:g} s")
    substeps = _count("substeps", substeps)
    record_every = _count("record_every", record_every)
    if n_steps % record_every:
        raise ValueError(f"simulate: record_every = {record_every} must divide the number "
                         f"of samples t_final/Ts = {n_steps}")
    if u_max is not None:
        u_max = _positive("u_max", u_max)

    x = _initial_state(plant, x0)
    single = x.ndim == 1
    runs_shape = x.shape[1:]
    N = 1 if single else x.shape[1]
    dist = _disturbance(disturbance, runs_shape)
    if sensor is not None:
        sensor.reset(t0, x)

    n_rec = n_steps // record_every + 1
    r = nf.relative_degree
    rec = {
        "x": np.full((plant.n_states,) + runs_shape + (n_rec,), np.nan),
        "xi": np.full((r,) + runs_shape + (n_rec,), np.nan),
        "u": np.full(runs_shape + (n_rec,), np.nan),
        "sigma": np.full(runs_shape + (n_rec,), np.nan),
        "d": None if dist is None else np.full(runs_shape + (n_rec,), np.nan),
    }
    t_rec = t0 + Ts * record_every * np.arange(n_rec)
    statuses = [RunStatus() for _ in range(N)]
    active = np.ones(runs_shape, dtype=bool)

    def stop(mask, t, code, reason_of):
        for i in np.flatnonzero(np.atleast_1d(mask & active)):
            statuses[i] = RunStatus(code, float(t), reason_of(i))
        active[...] = active & ~mask

    def keep(value):            # NaN for runs already stopped
        return value if single else np.where(active, value, np.nan)

    h = Ts / substeps
    rhs = plant.rhs
    zeros = np.zeros(runs_shape)
    bar = _progress_bar(progress, n_steps, f"{type(plant).__name__} + {law.name}")
    tick = max(1, n_steps // 200)
    state_rec = {}
    with np.errstate(all="ignore"):
        for k in range(n_steps + 1):
            t = t0 + k * Ts
            xm = x if sensor is None else sensor(t, x)
            xi, phi, gamma = nf.evaluate(xm)
            if k == 0:
                law.reset(t, xi)
                if gamma_min is None:
                    gamma_min = 1e-6 * np.min(np.abs(gamma))
                state_rec = {name: np.full(runs_shape + (n_rec,), np.nan)
                             for name in law.state}
            record = k % record_every == 0
            if record:
                j = k // record_every
                for name, value in law.state.items():
                    state_rec[name][..., j] = keep(value)
            if k == n_steps:
                u, sigma, _ = law(t, xi, phi, gamma)
            else:
                u, sigma = law.step(t, xi, phi, gamma, Ts)
            u = u + zeros
            finite = np.isfinite(u) & (np.abs(gamma) >= gamma_min)
            if not finite.all():
                stop(~finite, t, "singular",
                     lambda i: f"the controller's canonical form is singular "
                               f"(gamma = {_at(gamma, i):.3g}, u = {_at(u, i):.3g})")
            if u_max is not None:
                u = np.clip(u, -u_max, u_max)
            if record:
                rec["x"][..., j] = keep(x)
                rec["xi"][..., j] = keep(xi)
                rec["u"][..., j] = keep(u)
                rec["sigma"][..., j] = keep(sigma)
                if dist is not None:
                    rec["d"][..., j] = keep(dist(t) + zeros)
            if k == n_steps or not active.any():
                break
            if not single:
                u = np.where(active, u, 0.0)
            x_old = x
            for s in range(substeps):
                x = _rk4_step(rhs, t + s * h, x, u, h, dist)
            ok = (np.abs(x) < divergence_bound).all(axis=0) & plant.in_domain(x)
            if not ok.all():
                x = _stop_failed(plant, x, x_old, t + Ts, divergence_bound, stop)
                if not active.any():
                    break
            if bar is not None and k % tick == 0:
                bar.update(min(tick, n_steps - bar.n))
    if bar is not None:
        bar.update(n_steps - bar.n)
        bar.close()

    result = SimulationResult(
        t=t_rec, x=rec["x"], u=rec["u"], sigma=rec["sigma"], xi=rec["xi"],
        reference=np.asarray(law.reference(t_rec), dtype=float) + np.zeros(n_rec),
        disturbance=rec["d"], states=state_rec or {},
        status=statuses[0] if single else statuses, plant=plant, law=law, Ts=Ts)
    return result.check() if raise_on_failure else result


def _rk4_step(rhs, t, x, u, h, dist):
    """One classical Runge-Kutta step with the input held at ``u``."""
    if dist is None:
        k1 = rhs(t, x, u)
        k2 = rhs(t, x + 0.5 * h * k1, u)
        k3 = rhs(t, x + 0.5 * h * k2, u)
        k4 = rhs(t, x + h * k3, u)
    else:
        u_mid = u + dist(t + 0.5 * h)
        k1 = rhs(t, x, u + dist(t))
        k2 = rhs(t, x + 0.5 * h * k1, u_mid)
        k3 = rhs(t, x + 0.5 * h * k2, u_mid)
        k4 = rhs(t, x + h * k3, u + dist(t + h))
    return x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def _stop_failed(plant, x, x_old, t, bound, stop):
    """Stop the runs whose new state diverged or left the domain, and freeze them."""
    finite = (np.abs(x) < bound).all(axis=0)
    failed = ~finite
    if failed.any():
        def reason(i):
            xi = x if x.ndim == 1 else x[:, i]
            j = int(np.argmax(~(np.abs(xi) < bound)))
            return (f"state {plant.state_names[j]} = {xi[j]:.4g} "
                    f"(|x| must stay below {bound:g})")
        stop(failed, t, "diverged", reason)
    for c, bad, value in plant.domain_violations(np.where(finite, x, x_old)):
        stop(bad, t, "left domain", lambda i, c=c, v=value: c.message(_at(v, i)))
        failed = failed | bad
    return np.where(failed, x_old, x)


def _at(value, i):
    return float(np.asarray(value).reshape(-1)[i] if np.ndim(value) else value)


def _initial_state(plant, x0):
    x = np.array(x0, dtype=float)
    n = plant.n_states
    if x.ndim not in (1, 2) or x.shape[0] != n:
        raise ValueError(f"simulate: x0 must have shape ({n},) or ({n}, N) for "
                         f"{type(plant).__name__} with states {plant.state_names}, "
                         f"got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"simulate: x0 = {x0!r} must be finite")
    batch = plant.params.batch_size
    if batch is not None:
        if x.ndim == 1:
            x = np.repeat(x[:, None], batch, axis=1)
        elif x.shape[1] != batch:
            raise ValueError(f"simulate: the plant's parameters are batched over {batch} "
                             f"runs but x0 has {x.shape[1]}")
    for c, bad, value in plant.domain_violations(x):
        i = int(np.argmax(np.atleast_1d(bad)))
        raise ValueError(f"simulate: x0 is outside the model's domain: "
                         f"{c.message(_at(value, i))}")
    return x


def _disturbance(d, runs_shape):
    if d is None:
        return None
    fn = d if callable(d) else (lambda t, value=np.asarray(d, dtype=float): value)
    probe = np.asarray(fn(0.0), dtype=float)
    if probe.shape not in ((), runs_shape):
        raise ValueError(f"simulate: the disturbance must be a number or have shape "
                         f"{runs_shape} (one value per run), got shape {probe.shape}")
    return fn


def _positive(name, value):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"simulate: {name} = {value!r} must be a number") from None
    if not np.isfinite(number) or number <= 0:
        raise ValueError(f"simulate: {name} = {value!r} must be a positive number")
    return number


def _count(name, value):
    if not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"simulate: {name} = {value!r} must be an integer >= 1")
    return int(value)


def _progress_bar(progress, total, desc):
    if not progress:
        return None
    from tqdm.auto import tqdm
    return tqdm(total=total, desc=desc, unit="sample", leave=False)
