"""Classical laws for underactuated mechanical systems (Chapter 2): LQR state
feedback, collocated and non-collocated partial feedback linearisation (PFL),
and an energy-based swing-up that hands over to a balancer.

Unlike the sliding-mode laws these feed back the measured plant state, which
every :class:`~smclab.normal_form.CanonicalForm` carries as ``form.x``; they
ignore ``xi``, ``phi`` and ``gamma``. The PFL laws and the swing-up are
written on the terms of (2.1), ``M(q) q'' + h(q, q') = (0, tau)``, that a model
gives with ``model.mechanics(x)`` (see
:class:`~smclab.models.inertia_wheel.InertiaWheelPendulum`), for the model the
controller believes in: in a robustness study, the nominal one.
"""

from __future__ import annotations

import control
import numpy as np

from .. import validation
from .base import Controller, LawOutput

__all__ = ["StateLaw", "LQR", "CollocatedPFL", "NonCollocatedPFL", "EnergySwingUp", "wrap_angle"]


def wrap_angle(q):
    """An angle (rad) brought into ``[-pi, pi)``, elementwise.

    Parameters
    ----------
    q : float or array_like
        Angles, rad.

    Returns
    -------
    float or ndarray
        ``q`` plus the multiple of ``2 pi`` that lands it in ``[-pi, pi)``.
    """
    return np.mod(np.asarray(q, dtype=float) + np.pi, 2 * np.pi) - np.pi


class StateLaw(Controller):
    """Base class of the laws on the measured state ``form.x`` (no internal states).

    A protocol of its own beside :class:`~smclab.laws.base.Law`: no reference
    (the recorded ``reference`` of a result is zero), no relative degree, no
    tracking errors. Subclasses set :attr:`n_states` and implement
    :meth:`control`, the input as a function of the state(s), and
    :meth:`polynomial`.
    """

    #: Number of plant states the law feeds back.
    n_states = 4

    def __init__(self):
        super().__init__(strict=True)

    def control(self, x):
        """The input at state(s) `x`.

        Parameters
        ----------
        x : ndarray
            The measured state(s), shape ``(n,)`` or ``(n, N)``.

        Returns
        -------
        ndarray
            The input, one per run.
        """
        raise NotImplementedError

    def check_model(self, normal_form):
        """Raise ValueError if the controller's model has another number of states."""
        n = len(normal_form.model.state_names)
        if n != self.n_states:
            raise ValueError(
                f"{self.name} feeds back {self.n_states} states, but "
                f"{type(normal_form.model).__name__} has {n}"
            )

    def initial_state(self, t, form):
        return {}

    def evaluate(self, t, state, form):
        """Input from the measured state ``form.x``; sigma is zero (no surface).

        Raises
        ------
        TypeError
            If the form carries no state (built by hand without ``x``).
        """
        if form.x is None:
            raise TypeError(
                f"{self.name}: the canonical form carries no measured state "
                "(form.x is None); state feedback needs it"
            )
        u = self.control(form.x)
        return LawOutput(u, np.zeros(np.shape(u)), {})


def _mechanical(owner, model):
    if not callable(getattr(model, "mechanics", None)):
        raise TypeError(
            f"{owner}: model = {type(model).__name__} must give the terms of "
            "(2.1) with a mechanics(x) method (as InertiaWheelPendulum does)"
        )
    return model


class LQR(StateLaw):
    r"""Linear-quadratic regulator on the linearisation at an equilibrium.

    ``u = -K (x - x_eq)`` with the gain of :func:`control.lqr` for the
    linearisation of :meth:`Model.to_nlsys` by :func:`control.linearize`,
    which minimises :math:`\int (\delta x^T Q \delta x + R u^2)\,dt` on it.
    The entries listed in `angles` are wrapped into ``[-pi, pi)`` before the
    feedback, so a pendulum that arrives upright after whole turns is caught.

    Parameters
    ----------
    model : Model
        The controller's model.
    Q : array_like
        State weight, symmetric positive semidefinite, ``(k, k)`` for the `k`
        states designed on (a sequence gives a diagonal).
    R : float
        Input weight, positive.
    x_eq : array_like, optional
        Equilibrium (default the origin), with input 0.
    states : sequence of int, optional
        Design on these states only (default all); the others get zero gain.
        The inertia wheel's angle ``q2`` does not enter its dynamics, so a
        design on ``(0, 1, 3)`` balances the pendulum and stops the wheel
        wherever it is.
    angles : sequence of int, default (0,)
        State indices that are angles to wrap.

    Attributes
    ----------
    K : ndarray, shape (n,)
        The gain, zero on the states left out.
    A, B : ndarray
        The linearisation of the designed states.
    """

    name = "LQR"

    def __init__(self, model, Q, R, x_eq=None, states=None, angles=(0,)):
        super().__init__()
        n = len(model.state_names)
        self.n_states = n
        self.x_eq = (
            np.zeros(n)
            if x_eq is None
            else validation.array(self.name, "x_eq", x_eq, length=n, rule="finite")
        )
        self.states = (
            tuple(range(n)) if states is None else validation.indices(self.name, "states", states)
        )
        self.angles = validation.indices(self.name, "angles", angles) if angles else ()
        for what, idx in (("states", self.states), ("angles", self.angles)):
            if any(i >= n for i in idx):
                raise ValueError(f"{self.name}: {what} = {idx} must be indices below {n}")
        k = len(self.states)
        Q = np.asarray(Q, dtype=float)
        Q = (
            np.diag(validation.array(self.name, "Q", Q, length=k, rule="nonnegative"))
            if Q.ndim <= 1
            else Q
        )
        if Q.shape != (k, k) or not np.allclose(Q, Q.T) or np.linalg.eigvalsh(Q).min() < 0:
            raise ValueError(
                f"{self.name}: Q must be a symmetric positive semidefinite "
                f"{k} x {k} matrix (or {k} diagonal entries), got shape {Q.shape}"
            )
        self.Q, self.R = Q, validation.scalar(self.name, "R", R)
        lin = control.linearize(model.to_nlsys(), self.x_eq, [0.0])
        idx = np.array(self.states)
        self.A, self.B = np.asarray(lin.A)[np.ix_(idx, idx)], np.asarray(lin.B)[idx]
        gain, _, _ = control.lqr(self.A, self.B, self.Q, self.R)
        self.K = np.zeros(n)
        self.K[idx] = np.asarray(gain).reshape(-1)

    def polynomial(self):
        """Characteristic polynomial of ``A - B K`` on the designed states."""
        K = self.K[np.array(self.states)]
        return np.real(np.poly(np.linalg.eigvals(self.A - self.B @ K[None, :])))

    def gains(self):
        return {"K": self.K}

    def control(self, x):
        shape = (-1,) + (1,) * (np.ndim(x) - 1)
        dx = np.array(x, dtype=float) - self.x_eq.reshape(shape)
        for i in self.angles:
            dx[i] = wrap_angle(dx[i])
        return -np.tensordot(self.K, dx, axes=1)


class _PFL(StateLaw):
    """Shared by the two PFLs: an outer PD loop on one coordinate of (2.1)."""

    coordinate = 0

    def __init__(self, model, kp, kd):
        super().__init__()
        self.model = _mechanical(self.name, model)
        self.kp = validation.scalar(self.name, "kp", kp)
        self.kd = validation.scalar(self.name, "kd", kd)

    def polynomial(self):
        """``s^2 + kd s + kp``: the linearised coordinate's closed loop."""
        return np.array([1.0, self.kd, self.kp])

    def gains(self):
        return {"kp": self.kp, "kd": self.kd}

    def outer_loop(self, x):
        """The new input: the acceleration asked of the linearised coordinate."""
        i = 2 * self.coordinate
        q = wrap_angle(x[i]) if self.coordinate == 0 else x[i]
        return -self.kp * q - self.kd * x[i + 1]

    def torque(self, x, v, p=None, ns=np):
        """The input that makes the linearised coordinate's acceleration ``v``.

        Parameters
        ----------
        x : array_like
            State(s).
        v : float or ndarray
            The new input.
        p : ParameterSet, optional
            Default the model's (sympy symbols for a symbolic check).
        ns : module, default numpy
            ``numpy`` or ``sympy``.
        """
        raise NotImplementedError

    def control(self, x):
        return self.torque(x, self.outer_loop(x))


class CollocatedPFL(_PFL):
    r"""Collocated PFL (2.2)-(2.7): the actuated coordinate's acceleration is the new input.

    .. math::
        \tau = \Big(m_{22} - \frac{m_{21} m_{12}}{m_{11}}\Big) v
               + h_2 - \frac{m_{21}}{m_{11}} h_1
        \quad\Longrightarrow\quad \ddot q_2 = v,
        \qquad v = -k_p q_2 - k_d \dot q_2,

    always possible since ``m11 > 0``. The unactuated coordinate is left
    with ``m11 q1'' + h1 = -m12 v`` (2.5).

    Parameters
    ----------
    model : Model
        With ``mechanics(x)`` (the terms of (2.1)), the controller's model.
    kp, kd : float
        Gains of the outer loop on ``q2``, positive.
    K : array_like, optional
        A full-state outer loop ``v = -K x`` (``q1`` wrapped) instead of the
        PD loop on ``q2``: the partially linearised system (2.6) is
        controllable through ``v`` wherever ``m12 != 0``, so a gain designed
        on its linearisation (pole placement or LQR) balances the unactuated
        coordinate too, which the loop on ``q2`` alone cannot.

    Notes
    -----
    The thesis' (2.4), ``rho = (m22 - m21 m12 / m11)(tau + h2 - m21 h1 / m11)``
    with its ``rho`` the torque and its ``tau`` the new input (here the torque
    and ``v``), multiplies the bias term by the Schur complement as well; with
    it ``q2''`` is not the new input unless the bias vanishes (E51).
    """

    name = "PFL (collocated)"
    coordinate = 1

    def __init__(self, model, kp, kd, K=None):
        super().__init__(model, kp, kd)
        n = len(model.state_names)
        self.K = None if K is None else validation.array(self.name, "K", K, length=n, rule="finite")

    def gains(self):
        return {"kp": self.kp, "kd": self.kd, "K": self.K}

    def outer_loop(self, x):
        """The new input ``v``: the PD loop on ``q2``, or ``-K x`` with a full-state gain."""
        if self.K is None:
            return super().outer_loop(x)
        dx = np.array(x, dtype=float)
        dx[0] = wrap_angle(dx[0])
        return -np.tensordot(self.K, dx, axes=1)

    def torque(self, x, v, p=None, ns=np):
        m = self.model.mechanics(x, p, ns)
        return (m.m22 - m.m12 * m.m12 / m.m11) * v + m.h2 - m.m12 * m.h1 / m.m11


class NonCollocatedPFL(_PFL):
    r"""Non-collocated PFL (2.8)-(2.10): the unactuated coordinate's acceleration is the new input.

    .. math::
        \tau = \Big(m_{21} - \frac{m_{22} m_{11}}{m_{12}}\Big) \vartheta
               + h_2 - \frac{m_{22}}{m_{12}} h_1
        \quad\Longrightarrow\quad \ddot q_1 = \vartheta,
        \qquad \vartheta = -k_p q_1 - k_d \dot q_1,

    which needs the inertial coupling ``m12 != 0`` (strong inertial coupling,
    checked on construction). The actuated coordinate is left with the
    internal dynamics ``q2'' = -(m11 vartheta + h1) / m12``.

    Parameters
    ----------
    model : Model
        With ``mechanics(x)``, the controller's model.
    kp, kd : float
        Gains of the outer loop on ``q1`` (wrapped into ``[-pi, pi)``), positive.

    Raises
    ------
    ValueError
        If ``m12`` vanishes at the origin of the model.
    """

    name = "PFL (non-collocated)"
    coordinate = 0

    def __init__(self, model, kp, kd):
        super().__init__(model, kp, kd)
        m12 = self.model.mechanics(np.zeros(4)).m12
        if not np.all(np.abs(m12) > 0):
            raise ValueError(
                f"{self.name}: the inertial coupling m12 = {m12} vanishes; "
                "q1 cannot be linearised through the actuated coordinate"
            )

    def torque(self, x, v, p=None, ns=np):
        m = self.model.mechanics(x, p, ns)
        return (m.m12 - m.m22 * m.m11 / m.m12) * v + m.h2 - m.m22 * m.h1 / m.m12


class EnergySwingUp(StateLaw):
    r"""Energy pumping from hanging down, then a balancer near the top.

    Outside the switching region the torque pumps the pendulum's energy
    ``E`` (``model.pendulum_energy``, zero upright at rest) towards zero,

    .. math::
        \tau = \mathrm{sat}_{\tau_{max}}\big(k\,E\,\dot q_1\big),
        \qquad \dot E = -\tau\,\dot q_1 = -k E \dot q_1^2 \ge 0 \ (E < 0),

    the Åström-Furuta idea for a pendulum whose energy the input changes at
    the rate ``-tau q1'``: ``E`` rises as long as it is negative (saturation
    keeps the sign). Inside ``|q1| < theta_switch`` (``q1`` wrapped into
    ``[-pi, pi)``) the `balancer` acts; the switch has no memory, so a
    pendulum that falls out of the region is pumped again.

    Parameters
    ----------
    model : Model
        With ``pendulum_energy(x)``, the controller's model.
    k : float
        Pumping gain, positive (1/(J s) for the inertia wheel).
    tau_max : float
        Largest pumping torque, positive.
    balancer : StateLaw
        The law inside the region, e.g. an :class:`LQR`.
    theta_switch : float
        Half-width of the region around the top (rad), in ``(0, pi)``.
    """

    name = "swing-up"

    def __init__(self, model, k, tau_max, balancer, theta_switch):
        super().__init__()
        if not callable(getattr(model, "pendulum_energy", None)):
            raise TypeError(
                f"{self.name}: model = {type(model).__name__} must give pendulum_energy(x)"
            )
        if not isinstance(balancer, StateLaw):
            raise TypeError(
                f"{self.name}: balancer must be a state-feedback law (StateLaw), "
                f"got {type(balancer).__name__}"
            )
        self.model, self.balancer = model, balancer
        self.n_states = balancer.n_states
        self.k = validation.scalar(self.name, "k", k)
        self.tau_max = validation.scalar(self.name, "tau_max", tau_max)
        self.theta_switch = validation.scalar(self.name, "theta_switch", theta_switch)
        if self.theta_switch >= np.pi:
            raise ValueError(f"{self.name}: theta_switch = {theta_switch:g} must be below pi")

    def polynomial(self):
        """The balancer's closed loop (the pumping phase has no linear one)."""
        return self.balancer.polynomial()

    def gains(self):
        return {"k": self.k, "tau_max": self.tau_max, "theta_switch": self.theta_switch}

    def balancing(self, x):
        """Whether the balancer acts at state(s) ``x`` (the switching rule)."""
        return np.abs(wrap_angle(x[0])) < self.theta_switch

    def control(self, x):
        pump = np.clip(self.k * self.model.pendulum_energy(x) * x[1], -self.tau_max, self.tau_max)
        return np.where(self.balancing(x), self.balancer.control(x), pump)


class CollocatedEnergySwingUp(StateLaw):
    r"""Energy pumping through the actuated coordinate's acceleration, then a balancer.

    The Åström-Furuta swing-up of a pendulum on a cart: collocated PFL makes
    the cart's acceleration ``a`` the new input, and

    .. math::
        a = \mathrm{sat}_{a_{max}}\big(k\,E\,\dot\theta\cos\theta\big) - k_x x - k_v\dot x,
        \qquad \dot E = -m l\cos\theta\,\dot\theta\,a ,

    so the first term raises a negative pole energy ``E``
    (``model.pendulum_energy``, zero upright at rest) and the last two keep
    the cart near the centre of its track. Inside ``|theta| < theta_switch``
    (wrapped) the `balancer` acts; the switch has no memory.

    Parameters
    ----------
    model : Model
        With ``mechanics``, ``pendulum_energy`` and ``energy_pump_direction``
        (as :class:`~smclab.models.CartPole`), the controller's model.
    k : float
        Pumping gain, positive (m/s^2 per J rad/s).
    a_max : float
        Largest pumping acceleration, positive (m/s^2).
    balancer : StateLaw
        The law inside the region, e.g. an :class:`LQR`.
    theta_switch : float
        Half-width of the region around the top (rad), in ``(0, pi)``.
    k_x, k_v : float, default 0
        Centring gains on the cart's position (1/s^2) and speed (1/s), nonnegative.

    Raises
    ------
    TypeError
        If the model lacks those methods or the balancer is not a StateLaw.
    ValueError
        If a gain is out of its range.
    """

    name = "swing-up (collocated)"

    def __init__(self, model, k, a_max, balancer, theta_switch, k_x=0.0, k_v=0.0):
        super().__init__()
        for method in ("pendulum_energy", "energy_pump_direction"):
            if not callable(getattr(model, method, None)):
                raise TypeError(
                    f"{self.name}: model = {type(model).__name__} must give {method}(x)"
                )
        if not isinstance(balancer, StateLaw):
            raise TypeError(
                f"{self.name}: balancer must be a state-feedback law (StateLaw), "
                f"got {type(balancer).__name__}"
            )
        self.model, self.balancer = _mechanical(self.name, model), balancer
        self.n_states = balancer.n_states
        self.pfl = CollocatedPFL(model, kp=1.0, kd=1.0)
        self.k = validation.scalar(self.name, "k", k)
        self.a_max = validation.scalar(self.name, "a_max", a_max)
        self.theta_switch = validation.scalar(self.name, "theta_switch", theta_switch)
        if self.theta_switch >= np.pi:
            raise ValueError(f"{self.name}: theta_switch = {theta_switch:g} must be below pi")
        self.k_x = validation.scalar(self.name, "k_x", k_x, rule="nonnegative")
        self.k_v = validation.scalar(self.name, "k_v", k_v, rule="nonnegative")

    def polynomial(self):
        """The balancer's closed loop (the pumping phase has no linear one)."""
        return self.balancer.polynomial()

    def gains(self):
        return {
            "k": self.k,
            "a_max": self.a_max,
            "theta_switch": self.theta_switch,
            "k_x": self.k_x,
            "k_v": self.k_v,
        }

    def balancing(self, x):
        """Whether the balancer acts at state(s) ``x`` (the switching rule)."""
        return np.abs(wrap_angle(x[0])) < self.theta_switch

    def acceleration(self, x):
        """The cart acceleration the pumping phase asks for."""
        pump = self.k * self.model.pendulum_energy(x) * self.model.energy_pump_direction(x)
        return np.clip(pump, -self.a_max, self.a_max) - self.k_x * x[2] - self.k_v * x[3]

    def control(self, x):
        force = self.pfl.torque(x, self.acceleration(x))
        return np.where(self.balancing(x), self.balancer.control(x), force)
