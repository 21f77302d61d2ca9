"""smclab.phase: phase-plane runs, the vector field, the convergence-time measure,
the STA Lyapunov bound and the fast terminal closed forms, each checked against
something computed independently (finite differences, scipy, the published
matrices, the simulated trajectories)."""

import copy

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import smclab
from smclab import phase

STA = smclab.SuperTwisting(c=(), k=(1.0, 0.0, 1.1, 0.0))


def _ring(n=12, radius=1.0):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return radius * np.cos(a), radius * np.sin(a)


@pytest.mark.parametrize("law", [
    STA,
    smclab.SuperTwisting(c=(), k=(1.0, 0.3, 1.1, 0.2)),
    smclab.SmoothSuperTwisting(c=(), k=(1.0, 1.1), mu=3.0),
    smclab.SmoothSuperTwisting(c=(), k=(1.0, 1.1), mu=2.0, integrate_output=True),
], ids=["STA", "STA-4-gains", "SSTA-mu3", "SSTA-printed"])
def test_runs_start_at_the_requested_points_and_leave_the_law_alone(law):
    s0, ds0 = np.array([1.0, -0.5, 0.0, 0.2]), np.array([0.0, 1.0, -1.5, 0.3])
    before = copy.deepcopy(vars(law))
    runs = phase.simulate_plane(law, s0, ds0, 0.5, Ts=1e-3, disturbance=lambda t: 0.3 + 0.1 * t)
    np.testing.assert_allclose(runs.sigma[:, 0], s0, atol=1e-15)
    np.testing.assert_allclose(runs.dsigma[:, 0], ds0, atol=1e-12)
    assert runs.sigma.shape == runs.dsigma.shape == (4, 501)
    after = vars(law)
    assert after.keys() == before.keys() and after["initial"] == before["initial"]
    for name in ("k", "c"):
        np.testing.assert_array_equal(after[name], before[name])


def test_sigma_dot_is_the_slope_of_sigma_between_samples():
    """Without a perturbation the held input is sigma' over the whole sample period."""
    s0, ds0 = _ring(6)
    runs = phase.simulate_plane(STA, s0, ds0, 2.0, Ts=1e-3)
    slope = np.diff(runs.sigma, axis=1) / 1e-3
    np.testing.assert_allclose(slope, runs.dsigma[:, :-1], atol=1e-9)


def test_a_constant_reference_shifts_sigma_only():
    law = smclab.SuperTwisting(c=(), k=(1.0, 0.0, 1.1, 0.0), reference=2.0)
    runs = phase.simulate_plane(law, [1.0], [0.5], 3.0)
    free = phase.simulate_plane(STA, [1.0], [0.5], 3.0)
    np.testing.assert_allclose(runs.result.x[0, 0, 0], 3.0)
    np.testing.assert_allclose(runs.sigma, free.sigma, atol=1e-12)
    np.testing.assert_allclose(runs.dsigma, free.dsigma, atol=1e-12)


@pytest.mark.parametrize("law", [STA, smclab.SmoothSuperTwisting(c=(), k=(2.0, 1.0), mu=3.0)],
                         ids=["STA", "SSTA"])
def test_vector_field_is_the_simulated_acceleration(law):
    """sigma'' of the field against finite differences of a finely sampled trajectory."""
    Ts = 1e-5
    runs = phase.simulate_plane(law, [1.0, -0.8], [0.5, 0.0], 0.05, Ts=Ts)
    accel_fd = np.diff(runs.dsigma, axis=1) / Ts
    _, accel = phase.vector_field(law, runs.sigma[:, :-1], runs.dsigma[:, :-1])
    np.testing.assert_allclose(accel, accel_fd, rtol=1e-3, atol=1e-3)


def test_vector_field_is_vertical_on_the_sigma_axis():
    ds, acc = phase.vector_field(STA, np.zeros(3), np.array([-1.0, 0.0, 1.0]))
    assert acc[0] == np.inf and acc[2] == -np.inf and acc[1] == 0.0
    with pytest.raises(TypeError, match="integrate_output"):
        phase.vector_field(smclab.SmoothSuperTwisting(c=(), k=(1, 1), mu=2, integrate_output=True), 1.0, 0.0)


def test_convergence_time_of_a_known_signal():
    """sigma = (1 - t)^2, sigma' = -2 (1 - t) until t = 1: N <= eps from t = 1 - eps/2."""
    t = np.linspace(0, 2, 2001)
    rest = np.maximum(1 - t, 0)
    eps = 0.1
    T = phase.convergence_time(t, rest ** 2, -2 * rest, eps=eps)
    assert T == pytest.approx(1 - eps / 2, abs=1e-3)
    # not converged at the end, or stopped (NaN): infinite
    assert phase.convergence_time(t, np.ones_like(t), np.zeros_like(t)) == np.inf
    stopped = np.where(t > 1.5, np.nan, rest ** 2)
    assert phase.convergence_time(t, stopped, -2 * rest) == np.inf
    # already inside at t = 0
    assert phase.convergence_time(t, np.zeros_like(t), np.zeros_like(t)) == 0.0
    with pytest.raises(ValueError, match="mu = 1.5 must be >= 2"):
        phase.convergence_time(t, rest, rest, mu=1.5)
    with pytest.raises(ValueError, match="share the time axis"):
        phase.convergence_time(t[:-1], rest, rest)
    with pytest.raises(ValueError, match="eps = 0 must be positive"):
        phase.convergence_time(t, rest, rest, eps=0)


def test_moreno_osorio_matrix_gives_their_Q():
    """Moreno and Osorio (2012): with their P, Q = (k1/2) [[2 k3 + k1^2, -k1], [-k1, 1]]."""
    k1, k3 = 1.3, 0.7
    lyap = phase.sta_lyapunov(k1, k3)
    Q = k1 / 2 * np.array([[2 * k3 + k1 ** 2, -k1], [-k1, 1.0]])
    assert lyap.q_min == pytest.approx(np.linalg.eigvalsh(Q)[0], rel=1e-12)
    lo, hi = np.linalg.eigvalsh(lyap.P)
    assert lyap.gamma_published == pytest.approx(np.sqrt(lo) * lyap.q_min / hi)
    assert lyap.gamma > lyap.gamma_published
    # V of the paper: 2 k3 |x1| + x2^2/2 + (k1 |x1|^(1/2) sign(x1) - x2)^2 / 2, x2 = sigma' + k1 ...
    s, ds = -0.4, 0.9
    x2 = ds + k1 * np.sqrt(abs(s)) * np.sign(s)
    V = 2 * k3 * abs(s) + x2 ** 2 / 2 + (k1 * np.sqrt(abs(s)) * np.sign(s) - x2) ** 2 / 2
    assert lyap.value(s, ds) == pytest.approx(V)


def _A(k1, k3, r):
    """zeta' = A(r) zeta / |zeta_1| (Moreno and Osorio), r = p' sign(sigma)."""
    return np.array([[-k1 / 2, 0.5], [-(k3 - r), 0.0]])


@pytest.mark.parametrize("P", ["moreno-osorio", "lyap"])
def test_V_dot_along_a_perturbed_trajectory_is_the_quadratic_form(P):
    """dV/dt = -zeta^T Q(r(t)) zeta / |zeta_1| exactly, with r(t) = p'(t) sign(sigma(t)).

    Finite differences of V along a finely sampled perturbed run against the
    quadratic form built here from A(r); and q_min is the smallest eigenvalue of
    Q at r = +-L.
    """
    import control

    k1, k3, amp, w = 1.5, 1.1, 0.2, 2.0
    L = amp * w
    if P == "lyap":      # another matrix: the Lyapunov equation of the unperturbed A
        P = control.lyap(_A(k1, k3, 0.0).T, np.eye(2))
    lyap = phase.sta_lyapunov(k1, k3, L, P=P)
    Qs = [-(_A(k1, k3, r).T @ lyap.P + lyap.P @ _A(k1, k3, r)) for r in (-L, L)]
    assert lyap.q_min == pytest.approx(min(np.linalg.eigvalsh(Q)[0] for Q in Qs), rel=1e-12)

    Ts = 1e-5
    runs = phase.simulate_plane(smclab.SuperTwisting(c=(), k=(k1, 0, k3, 0)), [1.0, -0.7], [0.3, 0.9],
                                0.2, Ts=Ts, disturbance=lambda t: amp * np.sin(w * t + 0.3))
    V = lyap.value(runs.sigma, runs.dsigma)
    V_dot = np.diff(V, axis=1) / Ts
    s, ds, t = runs.sigma[:, :-1], runs.dsigma[:, :-1], runs.t[:-1]
    z1 = np.sqrt(np.abs(s)) * np.sign(s)
    z = np.stack([z1, ds + k1 * z1])
    r = amp * w * np.cos(w * t + 0.3) * np.sign(s)
    A = np.stack([np.stack([np.full_like(r, -k1 / 2), np.full_like(r, 0.5)]),
                  np.stack([-(k3 - r), np.zeros_like(r)])])            # (2, 2, N, n_t)
    Q = -(np.einsum("jins,jk->ikns", A, lyap.P) + np.einsum("ij,jkns->ikns", lyap.P, A))
    form = -np.einsum("ins,ikns,kns->ns", z, Q, z) / np.abs(z1)
    np.testing.assert_allclose(V_dot, form, rtol=2e-3, atol=2e-3)


def test_the_bound_holds_along_simulated_trajectories():
    """V^(1/2)(t) <= V^(1/2)(0) - gamma t / 2, and the convergence time is below the bound."""
    k1, k3, amp, w = 1.5, 1.1, 0.2, 2.0
    lyap = phase.sta_lyapunov(k1, k3, amp * w)
    assert lyap.certified
    s0, ds0 = _ring(12)
    runs = phase.simulate_plane(smclab.SuperTwisting(c=(), k=(k1, 0, k3, 0)), s0, ds0, 6.0,
                                Ts=1e-4, disturbance=lambda t: amp * np.sin(w * t + 0.3),
                                record_every=10)
    root_V = np.sqrt(lyap.value(runs.sigma, runs.dsigma))
    line = root_V[:, :1] - lyap.gamma * runs.t / 2
    away = root_V > 0.05 * root_V[:, :1]
    assert np.all(root_V[away] <= line[away] + 1e-3)
    assert np.all(lyap.time_bound(s0, ds0) >= runs.convergence_time(1e-2))


def test_optimal_bound_is_tighter_and_certified_where_moreno_osorio_is():
    s0, ds0 = _ring(8)
    for L in (0.0, 0.25, 0.5):
        mo = phase.sta_time_bound(s0, ds0, 1.0, 1.1, L)
        opt = phase.sta_time_bound(s0, ds0, 1.0, 1.1, L, P="optimal")
        assert np.all(opt <= mo + 1e-9)
        assert np.all(np.isfinite(opt[np.isfinite(mo)]))
    pub = phase.sta_time_bound(s0, ds0, 1.0, 1.1, published=True)
    assert np.all(pub > phase.sta_time_bound(s0, ds0, 1.0, 1.1))


def test_no_quadratic_certificate_once_the_perturbation_beats_k3():
    """With |p'| = k3 the perturbation can cancel the integral action: no certificate exists."""
    s0, ds0 = _ring(4)
    assert np.all(np.isinf(phase.sta_time_bound(s0, ds0, 1.5, 1.1, 1.1, P="optimal")))
    assert not phase.sta_lyapunov(1.5, 1.1, 1.2).certified


def test_lyapunov_arguments_are_checked():
    with pytest.raises(ValueError, match="k1 = -1 must be positive"):
        phase.sta_lyapunov(-1, 1)
    with pytest.raises(ValueError, match="L = -0.1 must be >= 0"):
        phase.sta_lyapunov(1, 1, -0.1)
    with pytest.raises(ValueError, match="symmetric positive definite"):
        phase.sta_lyapunov(1, 1, P=[[1, 2], [2, 1]])
    with pytest.raises(ValueError, match="'moreno-osorio' or a 2x2 matrix"):
        phase.sta_lyapunov(1, 1, P="best")


@pytest.mark.parametrize("alpha, beta", [(1.0, 1.0), (2.0, 0.5), (0.0, 1.0), (1.0, 0.0)])
@pytest.mark.parametrize("p, q", [(3, 5), (1, 3)])
def test_terminal_solution_solves_the_ode(alpha, beta, p, q):
    S0 = np.array([2.0, -0.5])

    def f(t, S):
        return -alpha * S - beta * np.sign(S) * np.abs(S) ** (p / q)

    t_r = phase.terminal_time(S0, alpha, beta, p, q)
    t_end = 0.9 * np.min(t_r) if beta > 0 else 3.0
    t = np.linspace(0, t_end, 50)
    sol = solve_ivp(f, (0, t_end), S0, t_eval=t, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(phase.terminal_solution(t[:, None], S0, alpha, beta, p, q),
                               sol.y.T, rtol=1e-7, atol=1e-10)
    if beta > 0:   # and it stays at zero after the finite reaching time
        assert np.all(phase.terminal_solution(t_r * 1.01, S0, alpha, beta, p, q) == 0.0)
        assert np.all(np.abs(phase.terminal_solution(t_r * 0.99, S0, alpha, beta, p, q)) > 0)


def test_terminal_time_formulas():
    """The brief's formula, and the two limits."""
    a, b, p, q, S0 = 1.5, 0.7, 3, 7, 4.0
    expected = q / (a * (q - p)) * np.log((a * S0 ** ((q - p) / q) + b) / b)
    assert phase.terminal_time(S0, a, b, p, q) == pytest.approx(expected)
    assert phase.terminal_time(S0, 0.0, b, p, q) == pytest.approx(q * S0 ** ((q - p) / q) / (b * (q - p)))
    assert phase.terminal_time(S0, a, 0.0, p, q, eps=1e-3) == pytest.approx(np.log(S0 / 1e-3) / a)
    assert phase.terminal_time(S0, a, 0.0, p, q) == np.inf
    assert phase.terminal_time(1e-4, a, b, p, q, eps=1e-3) == 0.0
    with pytest.raises(ValueError, match="p = 2 must be an odd positive integer"):
        phase.terminal_time(1.0, 1, 1, 2, 5)
    with pytest.raises(ValueError, match="p = 5 must be smaller than q = 3"):
        phase.terminal_time(1.0, 1, 1, 5, 3)
    with pytest.raises(ValueError, match="cannot both be 0"):
        phase.terminal_solution(0.0, 1.0, 0.0, 0.0, 1, 3)


def test_simulate_plane_refuses_what_it_cannot_run():
    with pytest.raises(TypeError, match="SuperTwisting or SmoothSuperTwisting"):
        phase.simulate_plane(smclab.FOSMC(c=(), K=1.0), [1.0], [0.0], 1.0)
    with pytest.raises(ValueError, match="relative degree 1"):
        phase.simulate_plane(smclab.SuperTwisting(c=(1.0,), k=(1, 0, 1, 0)), [1.0], [0.0], 1.0)
    with pytest.raises(ValueError, match="do not broadcast"):
        phase.simulate_plane(STA, [1.0, 2.0], [0.0, 1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="must be finite"):
        phase.simulate_plane(STA, [np.nan], [0.0], 1.0)
