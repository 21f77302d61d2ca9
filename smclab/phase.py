"""Phase-plane and convergence-time tools for second-order sliding modes.

The super-twisting algorithm (STA, (3.18)) and its smooth variant (SSTA,
(3.19)) are studied on the sliding-variable dynamics ``sigma' = u + d(t)``
(``smclab.Integrator(order=1)``), in the plane ``(sigma, sigma')``. This
module

* runs such a law from many points of that plane in one batched call of
  :func:`smclab.simulate` (:func:`simulate_plane`), and measures when each
  run reaches the origin (:func:`convergence_time`);
* gives the vector field of the unperturbed closed loop in that plane, for
  ``streamplot``/``quiver`` (:func:`vector_field`);
* bounds the STA's convergence time with a quadratic Lyapunov function of
  Moreno-Osorio type, with or without a Lipschitz perturbation
  (:func:`sta_lyapunov`, :func:`sta_time_bound`);
* gives the closed-form solution and reaching time of the fast terminal
  sliding dynamics ``S' = -alpha S - beta S^(p/q)`` of (3.38)
  (:func:`terminal_solution`, :func:`terminal_time`).

Notation: for STA the gains are ``k1`` (on ``|sigma|^(1/2)``) and ``k3`` (on
``sign(sigma)`` in the integral), as in (3.18); ``smclab.SuperTwisting``
takes them as ``k=(k1, 0, k3, 0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import validation
from .laws.super_twisting import SmoothSuperTwisting, SuperTwisting
from .models.integrator import Integrator
from .simulation import SimulationResult
from .simulator import simulate

__all__ = [
    "PlaneRuns",
    "simulate_plane",
    "convergence_time",
    "vector_field",
    "STALyapunov",
    "sta_lyapunov",
    "sta_time_bound",
    "terminal_solution",
    "terminal_time",
]


# --------------------------------------------------------------------------
# Trajectories in the (sigma, sigma') plane
# --------------------------------------------------------------------------


@dataclass
class PlaneRuns:
    """Trajectories of a second-order sliding-mode law in the ``(sigma, sigma')`` plane.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Sample times (s).
    sigma, dsigma : ndarray, shape (N, n_t)
        ``sigma`` and ``sigma' = u + d - r'`` at the samples (``u`` is held
        over each sample period, so ``sigma'`` is its value just after the
        sample).
    mu : float
        Homogeneity parameter of the law (2 for STA, ``mu`` for SSTA); sets
        the weights of :meth:`convergence_time`.
    result : SimulationResult
        The underlying batch simulation (states, control, status).
    """

    t: np.ndarray
    sigma: np.ndarray
    dsigma: np.ndarray
    mu: float
    result: SimulationResult

    def convergence_time(self, eps=1e-2):
        """Convergence time of each run (see :func:`convergence_time`)."""
        return convergence_time(self.t, self.sigma, self.dsigma, eps=eps, mu=self.mu)


def simulate_plane(law, sigma0, dsigma0, t_final, Ts=1e-3, *, disturbance=None, record_every=1):
    """Run an STA or SSTA law on ``sigma' = u + d`` from points of the ``(sigma, sigma')`` plane.

    All initial points are simulated in one batch with :func:`smclab.simulate`
    on ``smclab.Integrator(order=1)``. The law's internal state (``omega``
    for STA, ``z`` for SSTA) is initialised, run by run, so that the first
    sample has exactly the requested ``sigma'(0)``; the law passed in is not
    modified.

    Parameters
    ----------
    law : SuperTwisting or SmoothSuperTwisting
        A law for relative degree 1 (surface gains ``c=()``), so that
        ``sigma = x - r_d``. ``SmoothSuperTwisting(integrate_output=True)``
        (the printed (3.19)) is accepted: its integrated output ``v`` is set
        from ``sigma'(0)`` and ``z(0) = 0``.
    sigma0, dsigma0 : array_like
        Initial ``sigma`` and ``sigma'``, broadcast to a common shape (N,).
    t_final : float
        Horizon (s).
    Ts : float, default 1e-3
        Controller sample period (s).
    disturbance : float or callable, optional
        Matched perturbation ``d(t)`` (a number, or ``d(t)`` returning a
        number or an array of shape (N,)), as in :func:`smclab.simulate`.
    record_every : int, default 1
        Record every m-th sample.

    Returns
    -------
    PlaneRuns

    Raises
    ------
    TypeError
        If `law` is not a SuperTwisting or SmoothSuperTwisting instance.
    ValueError
        If the law is not for relative degree 1, or the initial points are
        not finite.

    Examples
    --------
    >>> import smclab
    >>> from smclab import phase
    >>> sta = smclab.SuperTwisting(c=(), k=(1.5, 0, 1.1, 0))
    >>> runs = phase.simulate_plane(sta, [1.0, -0.5], [0.0, 1.0], 10.0)
    >>> runs.sigma.shape, bool(np.all(runs.convergence_time() < 5.0))
    ((2, 10001), True)
    """
    if not isinstance(law, (SuperTwisting, SmoothSuperTwisting)):
        raise TypeError(
            f"simulate_plane: law must be a SuperTwisting or SmoothSuperTwisting, "
            f"got {type(law).__name__}"
        )
    if law.order != 1:
        raise ValueError(
            f"simulate_plane: the law must be for relative degree 1 (c=()), "
            f"got c = {tuple(law.c.tolist())}"
        )
    try:
        s0, ds0 = np.broadcast_arrays(
            np.asarray(sigma0, dtype=float), np.asarray(dsigma0, dtype=float)
        )
    except ValueError:
        raise ValueError(
            f"simulate_plane: sigma0 {np.shape(sigma0)} and dsigma0 "
            f"{np.shape(dsigma0)} do not broadcast to one shape"
        ) from None
    s0, ds0 = np.atleast_1d(s0).ravel(), np.atleast_1d(ds0).ravel()
    if not (np.all(np.isfinite(s0)) and np.all(np.isfinite(ds0))):
        raise ValueError("simulate_plane: sigma0 and dsigma0 must be finite")

    r0, r_dot0 = law.reference.derivatives(0.0, 1)[:2]
    d0 = (
        0.0
        if disturbance is None
        else np.asarray(disturbance(0.0) if callable(disturbance) else disturbance, dtype=float)
    )
    rho1_0 = ds0 - d0 + r_dot0  # the first sample's sigma' = rho1 + d - r'
    seeded = law.with_initial_state(**_initial_states(law, s0, rho1_0))
    res = simulate(
        Integrator(1),
        seeded,
        (s0 + r0)[None, :],
        t_final,
        Ts,
        disturbance=disturbance,
        record_every=record_every,
    )
    r_dot = np.array([law.reference.derivatives(float(t), 1)[1] for t in res.t])
    d = 0.0 if res.disturbance is None else res.disturbance
    mu = 2.0 if isinstance(law, SuperTwisting) else law.mu
    return PlaneRuns(t=res.t, sigma=res.sigma, dsigma=res.u + d - r_dot, mu=mu, result=res)


def _initial_states(law, s0, rho1_0):
    """Internal states giving ``rho1 = rho1_0`` at ``sigma = s0``."""
    sgn, mag = np.sign(s0), np.abs(s0)
    if isinstance(law, SuperTwisting):
        k1, k2 = law.k[:2]
        return {"omega": rho1_0 + k1 * np.sqrt(mag) * sgn + k2 * s0}
    if law.integrate_output:
        return {"z": np.zeros_like(s0), "v": rho1_0}
    return {"z": rho1_0 + law.k[0] * mag ** ((law.mu - 1) / law.mu) * sgn}


def convergence_time(t, sigma, dsigma, eps=1e-2, mu=2.0):
    """Time after which a trajectory stays near the origin of the ``(sigma, sigma')`` plane.

    "Near" is measured with the homogeneous norm of the law,

    .. math:: N(\\sigma, \\dot\\sigma) = \\max\\left(|\\sigma|^{1/\\mu},
              |\\dot\\sigma|^{1/(\\mu-1)}\\right) \\le \\varepsilon,

    whose weights match the dilation that leaves STA (``mu = 2``) and SSTA
    invariant, so the test is equally strict at every scale. The result is
    the first sample from which ``N <= eps`` holds to the end of the run.

    Parameters
    ----------
    t : array_like, shape (n_t,)
    sigma, dsigma : array_like, shape (..., n_t)
    eps : float, default 1e-2
        Radius of the target set, above the sampling residual (about ``Ts``
        in this norm for STA).
    mu : float, default 2
        At least 2.

    Returns
    -------
    float or ndarray
        Time from ``t[0]`` (s); ``inf`` for a run that is not within ``eps``
        at the end (or was stopped, NaN).
    """
    t = np.asarray(t, dtype=float)
    sigma, dsigma = np.asarray(sigma, dtype=float), np.asarray(dsigma, dtype=float)
    if t.ndim != 1 or sigma.shape != dsigma.shape or sigma.shape[-1] != t.size:
        raise ValueError(
            f"convergence_time: t {t.shape}, sigma {sigma.shape} and dsigma "
            f"{dsigma.shape} must share the time axis (last)"
        )
    eps = validation.scalar("convergence_time", "eps", eps)
    mu = validation.scalar("convergence_time", "mu", mu)
    if mu < 2:
        raise ValueError(f"convergence_time: mu = {mu:g} must be >= 2")
    norm = np.maximum(np.abs(sigma) ** (1 / mu), np.abs(dsigma) ** (1 / (mu - 1)))
    out = ~(norm <= eps)  # NaN counts as outside
    n = t.size
    last_out = np.where(out.any(-1), n - 1 - np.argmax(out[..., ::-1], -1), -1)
    idx = np.minimum(last_out + 1, n - 1)
    return np.where(out[..., -1], np.inf, t[idx] - t[0])[()]


def vector_field(law, sigma, dsigma):
    """Velocity ``(sigma', sigma'')`` of the unperturbed closed loop in the ``(sigma, sigma')``
    plane.

    For STA (3.17), ``sigma'' = -(k1 / (2 |sigma|^(1/2)) + k2) sigma' - k3
    sign(sigma) - k4 sigma``; for SSTA (3.19, with ``rho`` on the left),
    ``sigma'' = -k1 (mu-1)/mu |sigma|^(-1/mu) sigma' - k2 |sigma|^((mu-2)/mu)
    sign(sigma)``. At ``sigma = 0`` with ``sigma' != 0`` the field is
    vertical and unbounded (``sigma''`` is ``-inf * sign(sigma')``); use
    ``streamplot`` (which normalises) or normalise before ``quiver``.

    Parameters
    ----------
    law : SuperTwisting or SmoothSuperTwisting
        ``integrate_output=True`` (the printed (3.19), a third-order loop) has
        no field in this plane and is refused.
    sigma, dsigma : array_like
        Points of the plane (e.g. from ``np.meshgrid``).

    Returns
    -------
    (ndarray, ndarray)
        ``sigma'`` (= `dsigma`) and ``sigma''``, broadcast together.
    """
    sigma, dsigma = np.broadcast_arrays(
        np.asarray(sigma, dtype=float), np.asarray(dsigma, dtype=float)
    )
    sgn, mag = np.sign(sigma), np.abs(sigma)
    with np.errstate(divide="ignore", invalid="ignore"):
        if isinstance(law, SuperTwisting):
            k1, k2, k3, k4 = law.k
            damping = k1 / (2 * np.sqrt(mag)) + k2
            restoring = k3 * sgn + k4 * sigma
        elif isinstance(law, SmoothSuperTwisting) and not law.integrate_output:
            k1, k2 = law.k
            damping = k1 * (law.mu - 1) / law.mu * mag ** (-1 / law.mu)
            restoring = k2 * mag ** ((law.mu - 2) / law.mu) * sgn
        else:
            raise TypeError(
                "vector_field: law must be a SuperTwisting or a "
                "SmoothSuperTwisting without integrate_output"
            )
        accel = -np.where(dsigma == 0, 0.0, damping * dsigma) - restoring
    return dsigma.copy(), accel


# --------------------------------------------------------------------------
# A Lyapunov bound on the STA's convergence time
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class STALyapunov:
    """A quadratic Lyapunov function ``V = zeta^T P zeta`` of the super-twisting loop.

    With ``x2 = omega + d`` the loop ``sigma' = -k1 |sigma|^(1/2) sign(sigma) + x2``,
    ``x2' = -k3 sign(sigma) + d'`` becomes, in ``zeta = (|sigma|^(1/2)
    sign(sigma), x2)``, ``zeta' = A(r) zeta / |zeta_1|`` with
    ``A(r) = [[-k1/2, 1/2], [-(k3 - r), 0]]`` and ``r = d' sign(sigma)``,
    ``|r| <= L``. If ``Q(r) = -(A(r)^T P + P A(r))`` is positive definite at
    ``r = -L`` and ``r = +L`` (hence on the whole interval, as ``Q`` is affine
    in ``r``), ``V' <= -zeta^T Q zeta / |zeta_1| <= -gamma V^(1/2)`` and the
    origin is reached before ``T = 2 V(0)^(1/2) / gamma``.

    Attributes
    ----------
    k1, k3, L : float
        Gains of (3.18) and the bound ``|d'| <= L``.
    P : ndarray, shape (2, 2)
    q_min : float
        Smallest eigenvalue of ``Q(r)`` over ``|r| <= L``; the function is a
        certificate only if it is positive.
    gamma : float
        ``q_min / lambda_max(P)^(1/2)``, from ``|zeta_1| <= ||zeta||`` and
        ``||zeta||^2 >= V / lambda_max(P)``.
    gamma_published : float
        ``q_min lambda_min(P)^(1/2) / lambda_max(P)``, the constant of
        Moreno and Osorio (2012), smaller by ``(lambda_min/lambda_max)^(1/2)``.
    """

    k1: float
    k3: float
    L: float
    P: np.ndarray
    q_min: float
    gamma: float
    gamma_published: float

    @property
    def certified(self) -> bool:
        """Whether ``V`` proves finite-time convergence for every ``|d'| <= L``."""
        return self.q_min > 0

    def value(self, sigma, dsigma):
        """``V`` at points ``(sigma, sigma')`` of the plane."""
        return _quadratic(self.P, *_zeta(self.k1, sigma, dsigma))

    def time_bound(self, sigma, dsigma, published=False):
        """Upper bound on the convergence time from ``(sigma, sigma')`` (s).

        ``inf`` if not certified.
        """
        gamma = self.gamma_published if published else self.gamma
        if not self.certified:
            return np.full(np.broadcast(sigma, dsigma).shape, np.inf)[()]
        return (2 * np.sqrt(self.value(sigma, dsigma)) / gamma)[()]


def sta_lyapunov(k1, k3, L=0.0, P="moreno-osorio"):
    """The Lyapunov function of :class:`STALyapunov` for given gains and matrix.

    Parameters
    ----------
    k1, k3 : float
        Positive gains of (3.18).
    L : float, default 0
        Bound on ``|d'|``, the derivative of the perturbation in
        ``sigma' = u + d``.
    P : "moreno-osorio" or array_like (2, 2), default "moreno-osorio"
        ``"moreno-osorio"`` is their matrix ``P = 1/2 [[4 k3 + k1^2, -k1],
        [-k1, 2]]``, i.e. ``V = 2 k3 |sigma| + x2^2/2 + (k1 |sigma|^(1/2)
        sign(sigma) - x2)^2 / 2``; or a symmetric positive definite matrix.

    Returns
    -------
    STALyapunov

    Examples
    --------
    >>> lyap = sta_lyapunov(1.5, 1.1)
    >>> lyap.certified, round(float(lyap.time_bound(1.0, 0.0)), 2)
    (True, 20.86)
    """
    k1 = validation.scalar("sta_lyapunov", "k1", k1)
    k3 = validation.scalar("sta_lyapunov", "k3", k3)
    L = validation.scalar("sta_lyapunov", "L", L, rule="nonnegative")
    if isinstance(P, str):
        if P != "moreno-osorio":
            raise ValueError(f"sta_lyapunov: P = {P!r} must be 'moreno-osorio' or a 2x2 matrix")
        P = 0.5 * np.array([[4 * k3 + k1**2, -k1], [-k1, 2.0]])
    P = np.asarray(P, dtype=float)
    if P.shape != (2, 2) or not np.allclose(P, P.T) or np.linalg.eigvalsh(P)[0] <= 0:
        raise ValueError(
            f"sta_lyapunov: P = {P.tolist()} must be a symmetric positive definite 2x2 matrix"
        )
    a, b, c = P[0, 0], P[0, 1], P[1, 1]
    q_min = float(np.min(_q_min(k1, k3, L, a, b, c)))
    lo, hi = np.linalg.eigvalsh(P)
    return STALyapunov(
        k1=k1,
        k3=k3,
        L=L,
        P=P,
        q_min=q_min,
        gamma=q_min / np.sqrt(hi),
        gamma_published=q_min * np.sqrt(lo) / hi,
    )


def sta_time_bound(sigma0, dsigma0, k1, k3, L=0.0, P="moreno-osorio", published=False):
    """Upper bound on the STA's convergence time from each initial point.

    Parameters
    ----------
    sigma0, dsigma0 : array_like
        Initial points of the ``(sigma, sigma')`` plane.
    k1, k3, L : float
        As in :func:`sta_lyapunov`.
    P : "moreno-osorio", "optimal" or array_like (2, 2)
        ``"optimal"`` searches, for each initial point, the quadratic
        ``V = zeta^T P zeta`` that certifies convergence with the smallest
        bound (a grid over ``P = [[a, b], [b, 1]]`` refined with
        Nelder-Mead; the bound does not depend on the scale of ``P``).
        Every matrix tried is a valid certificate, so the result is a bound.
    published : bool, default False
        Use Moreno and Osorio's constant ``gamma_published`` (more
        conservative) instead of ``gamma``.

    Returns
    -------
    float or ndarray
        Bound (s) for each point; ``inf`` where no certificate was found
        (e.g. ``L >= k3``).
    """
    s0, ds0 = np.broadcast_arrays(np.asarray(sigma0, dtype=float), np.asarray(dsigma0, dtype=float))
    if not isinstance(P, str) or P != "optimal":
        return sta_lyapunov(k1, k3, L, P).time_bound(s0, ds0, published=published)
    k1 = validation.scalar("sta_time_bound", "k1", k1)
    k3 = validation.scalar("sta_time_bound", "k3", k3)
    L = validation.scalar("sta_time_bound", "L", L, rule="nonnegative")
    z1, z2 = (np.ravel(z) for z in _zeta(k1, s0, ds0))

    def bound(a, b):  # P = [[a, b], [b, 1]]; shapes broadcast
        q = _q_min(k1, k3, L, a, b, 1.0).min(axis=0)
        lo, hi = _eig2(a, b, 1.0)
        gamma = q * (np.sqrt(lo) / hi if published else 1 / np.sqrt(hi))
        V = a * z1**2 + 2 * b * z1 * z2 + z2**2
        ok = (q > 0) & (lo > 0)
        return np.where(ok, 2 * np.sqrt(np.abs(V)) / np.where(ok, gamma, 1.0), np.inf)

    # start: the best of a grid over (a, b = f sqrt(a)) and of Moreno-Osorio's matrix
    a_grid = np.r_[np.logspace(-2, 4, 49), (4 * k3 + k1**2) / 2][:, None, None]
    f_grid = np.r_[np.linspace(-0.98, 0.98, 50), -k1 / 2 / np.sqrt(a_grid[-1, 0, 0])][None, :, None]
    grid = bound(a_grid, f_grid * np.sqrt(a_grid)).reshape(-1, z1.size)  # (50 * 51, N)
    best = np.argmin(grid, axis=0)
    result = grid[best, np.arange(z1.size)]
    a0 = np.broadcast_to(a_grid, (a_grid.shape[0], f_grid.shape[1], 1)).reshape(-1)[best]
    f0 = np.broadcast_to(f_grid, (a_grid.shape[0], f_grid.shape[1], 1)).reshape(-1)[best]
    from scipy.optimize import minimize

    for i in np.flatnonzero(np.isfinite(result)):

        def cost(theta, i=i):
            a, f = np.exp(theta[0]), np.tanh(theta[1])
            value = bound(np.array([a]), np.array([f * np.sqrt(a)]))
            return min(float(value[i]), 1e300)

        opt = minimize(
            cost,
            [np.log(a0[i]), np.arctanh(f0[i])],
            method="Nelder-Mead",
            options={"xatol": 1e-6, "fatol": 1e-9},
        )
        result[i] = min(result[i], opt.fun)
    return result.reshape(s0.shape)[()]


def _zeta(k1, sigma, dsigma):
    """``zeta = (|sigma|^(1/2) sign(sigma), sigma' + k1 |sigma|^(1/2) sign(sigma))``."""
    sigma, dsigma = np.asarray(sigma, dtype=float), np.asarray(dsigma, dtype=float)
    z1 = np.sqrt(np.abs(sigma)) * np.sign(sigma)
    return z1, dsigma + k1 * z1


def _quadratic(P, z1, z2):
    return P[0, 0] * z1**2 + 2 * P[0, 1] * z1 * z2 + P[1, 1] * z2**2


def _eig2(a, b, c):
    """Eigenvalues (low, high) of the symmetric 2x2 ``[[a, b], [b, c]]``, elementwise."""
    mid, rad = (a + c) / 2, np.sqrt(((a - c) / 2) ** 2 + b**2)
    return mid - rad, mid + rad


def _q_min(k1, k3, L, a, b, c):
    """Smallest eigenvalue of ``Q(r) = -(A(r)^T P + P A(r))`` at ``r = -L`` and ``r = +L``.

    Stacked on a new first axis (one row per vertex).
    """
    out = []
    for r in (-L, L):
        kappa = k3 - r
        q11 = k1 * a + 2 * kappa * b
        q12 = -(a / 2 - k1 * b / 2 - kappa * c)
        q22 = -b
        out.append(_eig2(q11, q12, q22)[0])
    return np.stack(np.broadcast_arrays(*out))


# --------------------------------------------------------------------------
# Fast terminal sliding dynamics (3.38)
# --------------------------------------------------------------------------


def terminal_solution(t, S0, alpha, beta, p, q):
    """Solution of ``S' = -alpha S - beta S^(p/q)``, the motion on the surface (3.38).

    With ``y = |S|^((q-p)/q)`` the equation is linear, ``y' = -((q-p)/q)
    (alpha y + beta)``, so ``y(t) = (y0 + beta/alpha) exp(-alpha (q-p) t / q)
    - beta/alpha`` until ``y = 0``, where ``S`` stays. ``beta = 0`` is the
    linear surface (``S0 exp(-alpha t)``), ``alpha = 0`` the plain terminal one.

    Parameters
    ----------
    t : array_like
        Times (s), ``>= 0``.
    S0 : float or array_like
        Initial values; broadcast against `t`.
    alpha, beta : float
        Non-negative, not both zero.
    p, q : int
        Odd positive integers with ``p < q`` (``S^(p/q)`` is the real root).

    Returns
    -------
    ndarray
    """
    alpha, beta, r = _terminal_args("terminal_solution", alpha, beta, p, q)
    t = np.asarray(t, dtype=float)
    S0 = np.asarray(S0, dtype=float)
    if beta == 0:
        return S0 * np.exp(-alpha * t)
    y0 = np.abs(S0) ** r
    if alpha == 0:
        y = y0 - beta * r * t
    else:
        y = (y0 + beta / alpha) * np.exp(-alpha * r * t) - beta / alpha
    return np.sign(S0) * np.maximum(y, 0.0) ** (1 / r)


def terminal_time(S0, alpha, beta, p, q, eps=0.0):
    """Time for ``S' = -alpha S - beta S^(p/q)`` to bring ``|S|`` from ``|S0|`` down to `eps`.

    .. math:: t = \\frac{q}{\\alpha (q-p)} \\ln\\frac{\\alpha |S_0|^{(q-p)/q} + \\beta}
              {\\alpha \\varepsilon^{(q-p)/q} + \\beta}

    (with ``eps = 0`` the finite reaching time). ``alpha = 0`` gives
    ``q (|S0|^((q-p)/q) - eps^((q-p)/q)) / (beta (q-p))``; ``beta = 0`` (the
    linear surface) gives ``ln(|S0| / eps) / alpha``, infinite for ``eps = 0``.

    Parameters
    ----------
    S0 : float or array_like
    alpha, beta : float
        Non-negative, not both zero.
    p, q : int
        Odd positive integers, ``p < q``.
    eps : float, default 0

    Returns
    -------
    float or ndarray
        Zero where ``|S0| <= eps``.
    """
    alpha, beta, r = _terminal_args("terminal_time", alpha, beta, p, q)
    eps = validation.scalar("terminal_time", "eps", eps, rule="nonnegative")
    S = np.abs(np.asarray(S0, dtype=float))
    with np.errstate(divide="ignore"):
        if beta == 0:
            t = np.log(S / eps) / alpha
        elif alpha == 0:
            t = (S**r - eps**r) / (beta * r)
        else:
            t = np.log((alpha * S**r + beta) / (alpha * eps**r + beta)) / (alpha * r)
    return np.where(S <= eps, 0.0, t)[()]


def _terminal_args(where, alpha, beta, p, q):
    alpha = validation.scalar(where, "alpha", alpha, rule="nonnegative")
    beta = validation.scalar(where, "beta", beta, rule="nonnegative")
    if alpha == 0 and beta == 0:
        raise ValueError(f"{where}: alpha and beta cannot both be 0")
    p, q = validation.odd_exponents(where, p, q)
    return alpha, beta, (q - p) / q
