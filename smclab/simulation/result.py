"""What a simulation gives back: the recorded response and how each run ended."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "RunStatus",
    "SimulationError",
    "SimulationResult",
    "DecimatedSignal",
    "record_every_of",
    "STOP_CODES",
    "singular_reason",
    "diverged_reason",
    "make_result",
]

#: The :attr:`RunStatus.code` of each way a run can end; both backends number them so.
STOP_CODES = ("ok", "diverged", "left domain", "singular")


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


class DecimatedSignal(np.ndarray):
    """A signal recorded at every m-th sample only (``record_every = m > 1``).

    The input of a decimated :class:`SimulationResult` is one: it carries
    its :attr:`record_every`, and so do its views (a run, a slice), so that
    :mod:`smclab.metrics` can refuse it where every sample is needed.
    Anything computed from it (arithmetic, reductions) is a plain ndarray.

    Attributes
    ----------
    record_every : int
        Every how many samples it was recorded.
    """

    record_every = 1

    def __array_finalize__(self, obj):
        self.record_every = getattr(obj, "record_every", 1)

    def __array_wrap__(self, array, context=None, return_scalar=False):
        out = np.asarray(array).view(np.ndarray)
        return out[()] if return_scalar else out

    def __repr__(self):
        return repr(self.view(np.ndarray))


def record_every_of(array) -> int:
    """Every how many samples `array` was recorded.

    Parameters
    ----------
    array : array_like
        A signal, e.g. the ``u`` of a :class:`SimulationResult` or a view of it.

    Returns
    -------
    int
        The ``record_every`` of a decimated result's input (or a view of it),
        1 for anything else; :mod:`smclab.metrics` uses it to refuse what
        needs every sample.
    """
    return int(getattr(array, "record_every", 1))


@dataclass
class SimulationResult:
    """Time response of a sampled-data simulation.

    Shapes follow python-control: one run gives ``x`` of shape ``(n, n_t)``
    and ``u``, ``sigma`` of shape ``(n_t,)``; a batch of N runs inserts a runs
    axis after the state axis, ``x`` of shape ``(n, N, n_t)`` and ``u`` of
    shape ``(N, n_t)``. The names ``time``, ``states``, ``inputs`` and
    ``outputs`` mean what they mean in :class:`control.TimeResponseData`.

    Attributes
    ----------
    t : ndarray
        Recorded sample times (also ``time``).
    x : ndarray
        Plant states (also ``states``).
    u : ndarray
        Controller output held from each sample to the next (the disturbance
        is not included; also ``inputs``).
    sigma : ndarray
        Sliding variable as the controller computed it.
    xi : ndarray
        Canonical (phase) variables from the controller's measurements: the
        recorded ones with a sensor (``measured_xi``); without one they are a
        function of ``x``, evaluated on first access with the controller's
        model (``controller_model``) instead of being stored during the run.
    reference : ndarray
        ``r_d(t)``, shape ``(n_t,)``.
    disturbance : ndarray or None
        The matched input disturbance at the sample times.
    law_states : dict of ndarray
        The law's internal states (z, omega, ...) at the sample times.
    status : RunStatus or list of RunStatus
        One per run.
    plant : Model
    law : Law
    Ts : float
        Controller sample period.
    record_every : int
        Every how many samples the signals were recorded.
    u_energy, u_variation : ndarray or None
        With ``record_every > 1``: ``int_t0^t u^2 dt`` and the total variation
        ``sum |u_(k+1) - u_k|`` from the start to each recorded sample,
        accumulated at every sample (what :func:`smclab.metrics.energy` and
        :func:`~smclab.metrics.chattering_index` use for this result); None
        when every sample is recorded.
    measured_xi : ndarray or None
        ``xi`` as recorded during the run (runs with a sensor), else None.
    controller_model : CanonicalModel or None
        The model whose canonical form the controller used (default: the plant).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    sigma: np.ndarray
    reference: np.ndarray
    disturbance: np.ndarray | None
    law_states: dict
    status: object
    plant: object = field(repr=False)
    law: object = field(repr=False)
    Ts: float = 0.0
    record_every: int = 1
    u_energy: np.ndarray | None = field(default=None, repr=False)
    u_variation: np.ndarray | None = field(default=None, repr=False)
    measured_xi: np.ndarray | None = field(default=None, repr=False)
    controller_model: object = field(default=None, repr=False)

    def __post_init__(self):
        if self.record_every > 1 and record_every_of(self.u) != self.record_every:
            self.u = np.asarray(self.u).view(DecimatedSignal)
            self.u.record_every = self.record_every

    @property
    def xi(self):
        """Canonical (phase) variables as the controller computed them (see the class)."""
        if self.measured_xi is not None:
            return self.measured_xi
        xi = self.__dict__.get("_xi")
        if xi is None:
            xi = self.__dict__["_xi"] = _xi_of(self.controller_model or self.plant, self.x)
        return xi

    # -- python-control's names ----------------------------------------------------
    @property
    def time(self):
        """The sample times, ``t``."""
        return self.t

    @property
    def states(self):
        """The plant states, ``x``."""
        return self.x

    @property
    def inputs(self):
        """The controller output, ``u``."""
        return self.u

    @property
    def outputs(self):
        """The plant output, ``y``."""
        return self.y

    # -- runs ----------------------------------------------------------------------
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

    def single(self, owner, label=None):
        """This result, if it is one run; else a ValueError saying how to pick one.

        Parameters
        ----------
        owner : str
            The function that needs one run (named in the message).
        label : str, optional
            The result's name among several (named in the message).

        Returns
        -------
        SimulationResult
            ``self``.

        Raises
        ------
        ValueError
            For a batch result.
        """
        if self.n_runs is not None:
            what = "the result" if label is None else repr(label)
            raise ValueError(
                f"{owner}: {what} is a batch of {self.n_runs} runs; pass one run, res.run(i)"
            )
        return self

    def run(self, i):
        """Run ``i`` of a batch as a single-run result."""
        if self.n_runs is None:
            raise IndexError("run(i) needs a batch result; this is a single run")

        def pick(a):
            return None if a is None else a[i]

        return SimulationResult(
            t=self.t,
            x=self.x[:, i],
            u=self.u[i],
            sigma=self.sigma[i],
            measured_xi=None if self.measured_xi is None else self.measured_xi[:, i],
            controller_model=None
            if self.controller_model is None
            else self.controller_model.take([i]),
            reference=self.reference,
            disturbance=pick(self.disturbance),
            law_states={k: v[i] for k, v in self.law_states.items()},
            status=self.status[i],
            plant=self.plant,
            law=self.law,
            Ts=self.Ts,
            record_every=self.record_every,
            u_energy=pick(self.u_energy),
            u_variation=pick(self.u_variation),
        )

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
            self.t,
            outputs,
            states=self.x,
            inputs=inputs,
            output_labels=[self.plant.output_name, "sigma"],
            state_labels=list(self.plant.state_names),
            input_labels=[self.plant.input_name],
            multi_trace=multi,
            sysname=f"{type(self.plant).__name__} + {self.law.name}",
            success=bool(np.all(self.ok)),
            message=self.summary(),
        )

    def __repr__(self):
        runs = "1 run" if self.n_runs is None else f"{self.n_runs} runs"
        return (
            f"<SimulationResult {type(self.plant).__name__} + {self.law.name}, {runs}, "
            f"t = {self.t[0]:g}..{self.t[-1]:g} s, Ts = {self.Ts:g} s: "
            f"{self.summary()}>"
        )


def singular_reason(gamma, u):
    """Why a run stopped at a singular canonical form.

    Parameters
    ----------
    gamma, u : float
        The run's ``gamma`` and input at the sample where it stopped.

    Returns
    -------
    str
    """
    return f"the controller's canonical form is singular (gamma = {gamma:.3g}, u = {u:.3g})"


def diverged_reason(plant, x, bound):
    """Why a run whose state left ``|x| < bound`` stopped.

    Parameters
    ----------
    plant : Model
        The plant (for its state names).
    x : ndarray, shape (n,)
        The run's state where it stopped.
    bound : float
        The divergence bound.

    Returns
    -------
    str
    """
    j = int(np.argmax(~(np.abs(x) < bound)))
    return f"state {plant.state_names[j]} = {x[j]:.4g} (|x| must stay below {bound:g})"


def make_result(
    plan,
    t,
    x,
    u,
    sigma,
    law_states,
    status,
    *,
    measured_xi=None,
    disturbance=None,
    u_energy=None,
    u_variation=None,
):
    """The :class:`SimulationResult` of `plan` from the recorded arrays (either backend's).

    Parameters
    ----------
    plan : Plan
        What was simulated.
    t : ndarray
        The recorded sample times.
    x, u, sigma : ndarray
        The recorded signals, shaped as :class:`SimulationResult` says.
    law_states : dict of str -> ndarray
        The law's internal states at the recorded samples.
    status : RunStatus or list of RunStatus
        One per run.
    measured_xi, disturbance, u_energy, u_variation : ndarray, optional
        See :class:`SimulationResult`.

    Returns
    -------
    SimulationResult
    """
    # a law on the measured state has no reference: it regulates, r_d = 0
    ref = getattr(plan.law, "reference", None)
    reference = np.zeros(t.size) + (0.0 if ref is None else np.asarray(ref(t), dtype=float))
    return SimulationResult(
        t=t,
        x=x,
        u=u,
        sigma=sigma,
        measured_xi=measured_xi,
        controller_model=plan.model,
        reference=reference,
        disturbance=disturbance,
        law_states=law_states,
        status=status,
        plant=plan.plant,
        law=plan.law,
        Ts=plan.Ts,
        record_every=plan.record_every,
        u_energy=u_energy,
        u_variation=u_variation,
    )


def _xi_of(model, x):
    """The canonical variables of ``model`` at recorded states ``x`` (NaN where stopped).

    ``x`` is ``(n, n_t)`` for one run or ``(n, N, n_t)`` for a batch; a batch is
    evaluated as ``(n, n_t, N)`` so that per-run parameters (shape ``(N,)``)
    broadcast over the runs axis, as they do in the loop.
    """
    with np.errstate(all="ignore"):
        if x.ndim == 2:
            return model.normal_form.evaluate(x).xi
        xi = model.normal_form.evaluate(np.ascontiguousarray(np.moveaxis(x, 1, -1))).xi
    return np.moveaxis(xi, -1, 1)
