"""The canonical form against a derivation done here by repeated time derivatives
of y = x1 along the thesis' model (4.44), and against the printed (4.45)."""

import numpy as np
import pytest
import sympy as sp

import smclab
from conftest import random_ball_beam_states
from helpers import euler_lagrange


@pytest.fixture(scope="module")
def derived(thesis_ball_beam):
    tb = thesis_ball_beam
    x, u, F = tb["x"], tb["u"], tb["rhs"]
    ys = [x[0]]
    for _ in range(4):   # y^(k+1) = d/dt y^(k) along x' = F(x, u)
        ys.append(sp.expand(sum(sp.diff(ys[-1], xi) * Fi for xi, Fi in zip(x, F))))
    assert all(sp.diff(y, u) == 0 for y in ys[:4])       # relative degree 4 ...
    gamma = sp.diff(ys[4], u)
    assert gamma != 0                                    # ... exactly
    phi = ys[4].subs(u, 0)
    return {"fn": sp.lambdify([x], [*ys[:4], phi, gamma], "numpy"), "x": x, "u": u,
            "phi": phi, "gamma": gamma, "params": tb["params"]}


def test_relative_degree_and_xi_phi_gamma_at_random_states(derived, rng):
    nf = smclab.BallBeam().normal_form
    assert nf.relative_degree == 4
    X = random_ball_beam_states(rng, 200)
    xi, phi, gamma = nf.evaluate(X)[:3]
    ref = [np.broadcast_to(v, (200,)) for v in derived["fn"](X)]
    np.testing.assert_allclose(xi, np.array(ref[:4]), rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(phi, ref[4], rtol=1e-11)
    np.testing.assert_allclose(gamma, ref[5], rtol=1e-11)
    # the single-state API agrees with the batch
    x = X[:, 7]
    np.testing.assert_allclose(nf.xi(x), xi[:, 7])
    assert nf.phi(x) == pytest.approx(phi[7], rel=1e-13)
    assert nf.gamma(x) == pytest.approx(gamma[7], rel=1e-13)


def _printed(params, x):
    """phi and gamma as printed: (4.45)/(4.46) in Chapter 4 and (5.34) in Chapter 5."""
    p = params
    x1, x2, x3, x4 = x
    D = p.m * x1 ** 2 + p.T1
    hold = p.m * p.g * x1 + p.L / 2 * p.M * p.g
    phi_ch4 = p.g / p.T4 * (((2 * p.m * x1 * x2 + p.T2) * x4 + hold * np.cos(x3)) / D
                            * np.cos(x3) + x4 ** 2 * np.sin(x3))
    phi_ch5 = p.g / p.T4 * (((2 * p.m * x1 * x2 + p.T2) * x4 + hold * np.cos(x3) ** 2
                             + x4 ** 2 * np.sin(x3)) / D)
    gamma = -p.g * np.cos(x3) / (p.T4 * D)
    # (4.45)'s bracket for y^(4), with the factor 1/(T4 D) as printed (no g)
    def y4_printed(rho):
        return (-rho * np.cos(x3) + (2 * p.m * x1 * x2 + p.T2) * x4 * np.cos(x3)
                + hold * np.cos(x3) ** 2 + x4 ** 2 * D * np.sin(x3)) / (p.T4 * D)
    return phi_ch4, phi_ch5, gamma, y4_printed


def test_printed_phi_gamma_of_chapter_4_are_right(derived, rng):
    X = random_ball_beam_states(rng, 100)
    nf = smclab.BallBeam().normal_form
    _, phi, gamma = nf.evaluate(X)[:3]
    phi4, _, gamma_printed, _ = _printed(derived["params"], X)
    np.testing.assert_allclose(phi, phi4, rtol=1e-11)
    np.testing.assert_allclose(gamma, gamma_printed, rtol=1e-11)


def test_printed_errata_differ_from_the_derivation(derived, rng):
    """(5.34) misplaces cos x3 and 1/D; (4.45)'s y^(4) lacks the factor g."""
    X = random_ball_beam_states(rng, 100)
    _, phi, gamma = smclab.BallBeam().normal_form.evaluate(X)[:3]
    _, phi5, _, y4 = _printed(derived["params"], X)
    assert np.max(np.abs(phi5 - phi) / np.abs(phi)) > 0.1
    rho = 0.8
    g = derived["params"].g
    np.testing.assert_allclose(g * y4(rho), phi + gamma * rho, rtol=1e-11)  # g restores it


def test_full_model_relative_degree_is_ill_defined():
    """With r beta'^2 kept, L_g L_f^2 h = 2 x1 x4 / (T4 D): zero at beta' = 0."""
    from smclab.normal_form import lie_derivative
    sym = smclab.BallBeam(full=True).symbolic
    x, f, g = sym.x, sym.f, sym.g
    h1 = lie_derivative(sym.h, f, x)
    h2 = lie_derivative(h1, f, x)
    assert sp.simplify(lie_derivative(sym.h, g, x)) == 0
    assert sp.simplify(lie_derivative(h1, g, x)) == 0
    decoupling = sp.simplify(lie_derivative(h2, g, x))
    assert decoupling != 0 and decoupling.subs(x[3], 0) == 0
    # so the full plant is controlled through the canonical form of (4.44)
    assert smclab.BallBeam(full=True).normal_form.relative_degree == 4


@pytest.mark.parametrize("model, r", [(smclab.Pendulum(), 2), (smclab.Integrator(1), 1),
                                      (smclab.Integrator(3), 3),
                                      (smclab.InertiaWheelPendulum(), 4)])
def test_relative_degrees(model, r):
    nf = model.normal_form
    assert nf.relative_degree == r
    # y^(r) = phi + gamma u reproduces the model's own dynamics of xi_r
    rng = np.random.default_rng(1)
    x = rng.uniform(-0.5, 0.5, model.n_states)
    sym = model.symbolic
    last = nf.xi_expr[-1]
    grad = sp.Matrix([last]).jacobian(sym.x)
    subs = dict(zip(sym.x, x)) | sym.params
    for u in (0.0, 1.3):
        lhs = float((grad * sym.rhs).subs(subs).subs(sym.u, u)[0])
        _, phi, gamma = nf.evaluate(x)[:3]
        assert lhs == pytest.approx(phi + gamma * u, rel=1e-10, abs=1e-12)


def test_pendulum_canonical_form_is_that_of_39_with_the_right_sign():
    p = smclab.PendulumParams.from_table()
    x = np.array([0.7, -0.2])
    xi, phi, gamma = smclab.Pendulum().normal_form.evaluate(x)[:3]
    assert phi == pytest.approx(-p.g / p.l * np.sin(0.7))
    assert gamma == pytest.approx(1 / (p.m * p.l ** 2))


def test_inertia_wheel_pendulum_xi_phi_gamma_from_euler_lagrange(rng):
    """(2.1) from the bodies' energies (raw values of data/inertia_wheel_params.csv, not
    smclab's d11, d12, mgl or vector field), y from the momentum of the unactuated q1,
    and xi, phi, gamma by repeated time derivatives of y."""
    p = smclab.InertiaWheelParams.from_table()
    # exact rationals of the table's decimals, so that cancellations are exact
    m1, l1, lc1, I1, m2, I2, g = (sp.Rational(repr(getattr(p, k))) for k in ("m_1", "l_1", "l_c1", "I_1", "m_2", "I_2", "g"))
    q1, dq1, q2, dq2, a1, a2, tau = sp.symbols("q1 dq1 q2 dq2 a1 a2 tau", real=True)
    # pendulum about its pivot, wheel's centre at l1 on it, wheel turning at q1' + q2' (q2 relative)
    T = (sp.Rational(1, 2) * (m1 * lc1**2 + I1 + m2 * l1**2) * dq1**2
         + sp.Rational(1, 2) * I2 * (dq1 + dq2)**2)
    V = (m1 * lc1 + m2 * l1) * g * sp.cos(q1)  # upright at q1 = 0
    acc = euler_lagrange(T, V, (q1, q2), (dq1, dq2), (a1, a2), (0, tau))  # motor torque on the wheel
    x = (q1, dq1, q2, dq2)
    F = (dq1, acc[a1], dq2, acc[a2])
    # The inertia matrix is constant, so y = M11 q1 + M12 q2 has y' = dT/dq1', the momentum of q1,
    # and y'' = dL/dq1, the gravity torque: tau reaches y only in y''''.
    y = sp.diff(T, dq1, dq1) * q1 + sp.diff(T, dq1, dq2) * q2
    ys = [y]
    for _ in range(4):
        ys.append(sp.expand(sum(sp.diff(ys[-1], xi) * Fi for xi, Fi in zip(x, F))))
    assert all(sp.simplify(sp.diff(yk, tau)) == 0 for yk in ys[:4])
    gamma = sp.simplify(sp.diff(ys[4], tau))
    phi = ys[4].subs(tau, 0)
    assert gamma != 0
    derived = sp.lambdify([x], [*ys[:4], phi, gamma], "numpy")

    plant = smclab.InertiaWheelPendulum()
    X = np.vstack([rng.uniform(-1.4, 1.4, 200), rng.uniform(-3, 3, 200),
                   rng.uniform(-10, 10, 200), rng.uniform(-50, 50, 200)])   # |q1| < pi/2
    xi_s, phi_s, gamma_s = plant.normal_form.evaluate(X)[:3]
    ref = [np.broadcast_to(np.asarray(v, dtype=float), (200,)) for v in derived(X)]
    np.testing.assert_allclose(plant.output(X), ref[0], rtol=1e-12)
    np.testing.assert_allclose(xi_s, np.array(ref[:4]), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(phi_s, ref[4], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(gamma_s, ref[5], rtol=1e-10)
