"""The implicit (backward Euler) laws of smclab.laws.implicit against anchors outside the code.

* On x' = u (Integrator of order 1) the implicit FOSMC takes x0 to zero in ceil(|x0| / (K Ts))
  samples and keeps it there, and with a disturbance its input is -d: the sample-by-sample
  recursion x_(k+1) = x_k - K Ts proj(x_k / (K Ts)) worked by hand. For a disturbance d(t) the
  state after a step in the linear zone is the integral of d over the period, so the input is
  minus d's mean over the last period: |u_k + d(t_k)| <= Ts max|d'| / 2.
* The explicit FOSMC on x' = u ends on the period-2 orbit {a, a - K Ts} (a = x0 mod K Ts),
  of peak-to-peak amplitude K Ts, by hand.
* Implicit FOSMC on a canonical form of order 4 is the backward Euler step of
  sigma' = -K Sgn(sigma): that step is the proximal map of K Ts |.| (Moreau), computed here by
  scipy's minimisation, independently of the projection.
* Implicit STA's closed-form step solves its inclusion (residual < 1e-12) and agrees with a
  bracketed scipy root of the same monotone equation.
* Both backends run each implicit law alike; a law written for one Ts refuses another.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import smclab
from smclab.gains import table_5_1
from smclab.laws import FOSMC, ImplicitFOSMC, ImplicitISMC, ImplicitSuperTwisting
from smclab.laws.implicit import (
    implicit_fosmc_control,
    implicit_super_twisting_control,
    implicit_super_twisting_step,
)

TS = 2.0**-10                 # dyadic numbers keep the recursions below exact in binary
K = 1.0
SCALAR = smclab.Integrator(order=1)


def _samples(x0):
    return math.ceil(abs(x0) / (K * TS))


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_implicit_fosmc_reaches_zero_in_ceil_x0_over_K_Ts_samples_and_stays(backend):
    x0 = np.array([5.25, -3.5, 0.75, -0.125, 7.0]) * K * TS          # dyadic: exact arithmetic
    res = smclab.simulate(SCALAR, ImplicitFOSMC(c=(), K=K, Ts=TS), x0[None, :], 64 * TS, Ts=TS,
                          backend=backend)
    x = res.x[0]                                                       # (runs, samples)
    for i, a in enumerate(x0):
        n = _samples(a)
        assert np.all(x[i, n:] == 0.0), (a, n)
        assert np.all(x[i, :n] != 0.0), (a, n)
        steps = np.diff(x[i, : n + 1])
        np.testing.assert_array_equal(steps[:-1], -np.sign(a) * K * TS)   # full steps, then the rest


def test_implicit_fosmc_reaching_count_holds_off_the_dyadic_grid():
    rng = np.random.default_rng(3)
    x0 = rng.uniform(-0.05, 0.05, 20)
    res = smclab.simulate(SCALAR, ImplicitFOSMC(c=(), K=K, Ts=TS), x0[None, :], 64 * TS, Ts=TS,
                          backend="numpy")
    for i, a in enumerate(x0):
        n = _samples(a)
        assert np.max(np.abs(res.x[0, i, n:])) <= 1e-15
        assert abs(res.x[0, i, n - 1]) > 1e-15


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_implicit_input_is_minus_a_constant_disturbance_without_switching(backend):
    d = 0.375
    res = smclab.simulate(SCALAR, ImplicitFOSMC(c=(), K=K, Ts=TS), [0.01], 64 * TS, Ts=TS,
                          disturbance=d, backend=backend)
    n = math.ceil(0.01 / ((K - d) * TS)) + 1                # reaching at rate (K - d), then one step
    tail = slice(n, None)
    np.testing.assert_allclose(res.u[tail], -d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.x[0, tail], d * TS, rtol=0, atol=1e-15)   # rest point d Ts


def test_implicit_input_follows_a_varying_disturbance_within_Ts_max_rate_over_two():
    amp, omega, offset = 0.3, 20.0, 0.2
    dist = smclab.Sinusoid(amp, omega, offset=offset)
    Ts = 1e-3
    res = smclab.simulate(SCALAR, ImplicitFOSMC(c=(), K=K, Ts=Ts), [0.0], 1.0, Ts=Ts,
                          disturbance=dist, substeps=4, backend="numpy")
    t, u = res.t, res.u
    error = np.abs(u[1:] + dist(t[1:]))
    bound = Ts * amp * omega / 2
    assert np.max(error) <= bound * (1 + 1e-6)
    assert np.max(error) >= 0.5 * bound                     # the bound is the right order, not loose


@pytest.mark.parametrize("frac", [0.25, 0.5, 0.875])
def test_explicit_fosmc_ends_on_the_period_two_orbit_of_amplitude_K_Ts(frac):
    x0 = (6 + frac) * K * TS
    res = smclab.simulate(SCALAR, FOSMC(c=(), K=K), [x0], 64 * TS, Ts=TS, backend="numpy")
    tail = res.x[0, 20:]
    assert set(tail.tolist()) == {frac * K * TS, (frac - 1) * K * TS}   # by hand: a, a - K Ts
    assert np.max(tail) - np.min(tail) == K * TS
    assert np.all(tail[1:] != tail[:-1])                                 # period 2
    assert set(res.u[20:].tolist()) == {-K, K}
    implicit = smclab.simulate(SCALAR, ImplicitFOSMC(c=(), K=K, Ts=TS), [x0], 64 * TS, Ts=TS)
    assert np.all(implicit.x[0, 20:] == 0.0)


def _canonical_sample(rng, n=4, runs=50):
    e = rng.normal(scale=0.3, size=(n, runs))
    return e, rng.normal(size=runs), rng.normal(size=runs), -rng.uniform(0.5, 20.0, runs)


def test_implicit_fosmc_is_the_backward_euler_step_solved_as_a_proximal_map():
    """sigma_(k+1) = argmin_y (y - sigma_k)^2 / 2 + K Ts |y| (the backward Euler step of
    sigma' = -K Sgn sigma); the input that makes the nominal sigma' = (sigma_(k+1) - sigma_k) / Ts
    is the implicit law's."""
    rng = np.random.default_rng(7)
    c, Kg, Ts = np.array([80.0, 48.0, 24.0]), 50.0, 1e-3
    e, r_n, phi, gamma = _canonical_sample(rng)
    e[:, :25] *= 1e-4                          # half the runs inside the band |sigma| <= K Ts
    u, sigma = implicit_fosmc_control(c, Kg, Ts, e, r_n, phi, gamma)
    known = c @ e[1:]
    assert np.any(np.abs(sigma) <= Kg * Ts) and np.any(np.abs(sigma) > Kg * Ts)
    for i in range(e.shape[1]):
        s = sigma[i]
        step = minimize_scalar(lambda y, s=s: 0.5 * (y - s) ** 2 + Kg * Ts * abs(y),
                               bounds=(-abs(s) - 1, abs(s) + 1), method="bounded",
                               options={"xatol": 1e-13})
        nxt = 0.0 if abs(step.x) < 1e-9 else step.x
        rate = (nxt - s) / Ts                                # sigma' the step asks for
        expected = (rate - known[i] - phi[i] + r_n[i]) / gamma[i]   # sigma' = known + phi + gamma u - r_n
        assert u[i] == pytest.approx(expected, rel=1e-6, abs=1e-6)


def _inclusion_residual(k, Ts, sigma, omega, y, s):
    """|a y + b |y|^(1/2) s + c s - w|, and whether s is in Sgn(y)."""
    k1, k2, k3, k4 = k
    a, b, c = 1 + Ts * k2 + Ts**2 * k4, Ts * k1, Ts**2 * k3
    w = sigma + Ts * omega
    member = np.where(y != 0, s == np.sign(y), np.abs(s) <= 1)
    return np.abs(a * y + b * np.sqrt(np.abs(y)) * s + c * s - w), member


@pytest.mark.parametrize("k", [(37.0, 0.0, 2.0, 0.0), (1.5, 3.0, 1.1, 2.0)])
def test_implicit_sta_step_solves_its_inclusion(k):
    rng = np.random.default_rng(11)
    k, Ts = np.array(k), 1e-3
    scale = np.repeat([1e-6, 1.0], 200)             # half the runs inside |w| <= Ts^2 k3
    sigma, omega = rng.normal(size=(2, scale.size)) * scale * np.array([[Ts], [1.0]])
    y, s = implicit_super_twisting_step(k, Ts, sigma, omega)
    residual, member = _inclusion_residual(k, Ts, sigma, omega, y, s)
    assert np.all(member) and np.max(residual) < 1e-12
    assert np.any(y == 0) and np.any(y != 0)
    a, b, c = 1 + Ts * k[1] + Ts**2 * k[3], Ts * k[0], Ts**2 * k[2]
    for wi, yi in zip(sigma + Ts * omega, y):                # a bracketed root, independently
        if abs(wi) <= c:
            assert yi == 0.0
            continue
        f = lambda v, wi=wi: a * v + b * np.sqrt(abs(v)) * np.sign(v) + c * np.sign(v) - wi  # noqa: E731
        root = brentq(f, -abs(wi), abs(wi), xtol=1e-15, rtol=1e-15)
        assert yi == pytest.approx(root, rel=1e-10, abs=1e-15)


def test_implicit_sta_input_realises_its_step():
    """rho_1 = (y - sigma) / Ts is (5.20)'s rho_1 with every term at the next sample."""
    rng = np.random.default_rng(5)
    c, k, Ts = np.array([80.0, 48.0, 14.0]), np.array([37.0, 1.0, 2.0, 0.5]), 2e-3
    e, r_n, phi, gamma = _canonical_sample(rng)
    omega = rng.normal(size=e.shape[1])
    u, sigma, omega_rate = implicit_super_twisting_control(c, k, Ts, omega, e, r_n, phi, gamma)
    y, s = implicit_super_twisting_step(k, Ts, sigma, omega)
    omega_next = omega + Ts * omega_rate
    rho1 = -k[0] * np.sqrt(np.abs(y)) * s - k[1] * y + omega_next
    np.testing.assert_allclose(c @ e[1:] + phi + gamma * u - r_n, rho1, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_implicit_sta_rests_at_d_Ts_with_input_minus_d(backend):
    """x' = u + d under implicit STA: the rest point of the step is y = 0, omega = -d, so the
    sampled x is d Ts and u = -d, without switching."""
    d, Ts = 0.3, 1e-3
    law = ImplicitSuperTwisting(c=(), k=(1.5, 0.0, 1.1, 0.0), Ts=Ts)
    res = smclab.simulate(SCALAR, law, [0.5], 8.0, Ts=Ts, disturbance=d, backend=backend)
    tail = res.t >= 6.0
    np.testing.assert_allclose(res.x[0, tail], d * Ts, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.u[tail], -d, rtol=0, atol=1e-6)


def _ball_beam_laws(Ts):
    rows = table_5_1("simulation")
    args = {name: rows[name].law_arguments() for name in ("FOSMC", "STA", "ISMC")}
    r = 0.22
    return [
        ImplicitFOSMC(**args["FOSMC"], reference=r, Ts=Ts),
        ImplicitSuperTwisting(**args["STA"], reference=r, Ts=Ts),
        ImplicitISMC(**args["ISMC"], reference=r, Ts=Ts),
    ]


@pytest.mark.parametrize("index", [0, 1, 2])
def test_both_backends_run_the_implicit_laws_alike_on_the_ball_and_beam(index):
    Ts = 2e-3
    law = _ball_beam_laws(Ts)[index]
    plant = smclab.BallBeam()
    x0 = np.array([[0.3, 0.35, 0.2], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    kw = {"Ts": Ts, "disturbance": smclab.Sinusoid(0.2, 2.0, offset=0.1)}
    a = smclab.simulate(plant, law, x0, 3.0, backend="numpy", **kw)
    b = smclab.simulate(plant, law, x0, 3.0, backend="numba", **kw)
    assert np.all(a.ok) and np.all(b.ok)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-6)


def test_a_law_written_for_one_sample_period_refuses_another():
    law = ImplicitFOSMC(c=(), K=1.0, Ts=1e-3)
    with pytest.raises(ValueError, match=r"implicit FOSMC is written for the sample period Ts = 0\.001 s"):
        smclab.simulate(SCALAR, law, [0.1], 0.1, Ts=2e-3)
    with pytest.raises(ValueError, match="Ts"):
        ImplicitFOSMC(c=(), K=1.0, Ts=0.0)


def test_the_explicit_laws_keep_their_arithmetic():
    """FOSMC's kernel through its switched form is still (5.43): sigma' = -K sign(sigma)."""
    rng = np.random.default_rng(2)
    c, Kg = np.array([80.0, 48.0, 24.0]), 50.0
    e, r_n, phi, gamma = _canonical_sample(rng)
    from smclab.laws.fosmc import fosmc_control

    u, sigma = fosmc_control(c, Kg, e, r_n, phi, gamma)
    np.testing.assert_allclose(c @ e[1:] + phi + gamma * u - r_n, -Kg * np.sign(sigma), rtol=1e-12,
                               atol=1e-9)
