"""Plant models against Euler-Lagrange derivations done here, in sympy."""

import control
import numpy as np
import pytest
import sympy as sp

import smclab
from conftest import random_ball_beam_states


def euler_lagrange(T, V, q, dq, ddq, Q):
    """Accelerations solving d/dt dL/ddq - dL/dq = Q for L = T - V."""
    Lag = T - V
    t = sp.Symbol("t")
    path = {qi: sp.Function(f"f{i}")(t) for i, qi in enumerate(q)}
    back = {}
    for i, qi in enumerate(q):
        back[path[qi].diff(t, 2)] = ddq[i]
        back[path[qi].diff(t)] = dq[i]
        back[path[qi]] = qi
    eqs = []
    for qi, dqi, Qi in zip(q, dq, Q):
        dL = sp.diff(Lag, dqi).subs(dict(zip(dq, [path[x].diff(t) for x in q])))
        dL = dL.subs(path)
        ddt = sp.diff(dL, t).subs(back)
        eqs.append(sp.Eq(ddt - sp.diff(Lag, qi), Qi))
    return sp.solve(eqs, ddq, dict=True)[0]


def test_ball_beam_full_model_is_the_euler_lagrange_equations():
    plant = smclab.BallBeam(full=True)
    sym = plant.symbolic
    P = smclab.BallBeamParams.symbols()
    r, dr, b, db = sym.x
    ddr, ddb = sp.symbols("ddr ddb")
    # beam+motor inertia T1, ball rolling (T4 = 1 + 2/5), damping T2 at the motor
    T = sp.Rational(1, 2) * (P.m * r ** 2 + P.T1) * db ** 2 + sp.Rational(1, 2) * P.m * P.T4 * dr ** 2
    V = (P.m * P.g * r + P.M * P.g * P.L / 2) * sp.sin(b)
    acc = euler_lagrange(T, V, (r, b), (dr, db), (ddr, ddb), (0, sym.u - P.T2 * db))
    rhs = sym.rhs
    assert sp.simplify(rhs[1] - acc[ddr]) == 0
    assert sp.simplify(rhs[3] - acc[ddb]) == 0
    assert rhs[0] == dr and rhs[2] == db


def test_state_space_model_444_drops_only_the_centripetal_term():
    full, approx = smclab.BallBeam(full=True).symbolic, smclab.BallBeam().symbolic
    r, _, _, db = full.x
    P = smclab.BallBeamParams.symbols()
    diff = sp.simplify(full.rhs - approx.rhs)
    assert diff == sp.Matrix([0, r * db ** 2 / P.T4, 0, 0])


def test_ball_beam_numeric_rhs_matches_thesis_444(thesis_ball_beam, rng):
    tb = thesis_ball_beam
    f = sp.lambdify((tb["x"], tb["u"]), tb["rhs"], "numpy")
    plant = smclab.BallBeam()
    X = random_ball_beam_states(rng, 50)
    U = rng.uniform(-5, 5, 50)
    expected = np.array(f(X, U), dtype=float).reshape(4, 50)
    np.testing.assert_allclose(plant.rhs(0.0, X, U), expected, rtol=1e-12)
    # one run and a batch give the same numbers
    np.testing.assert_allclose(plant.rhs(0.0, X[:, 3], U[3]), expected[:, 3], rtol=1e-12)


def test_pendulum_is_38():
    sym = smclab.Pendulum().symbolic
    th, dth = sym.x
    P = smclab.PendulumParams.symbols()
    ddth = sp.Symbol("ddth")
    acc = euler_lagrange(sp.Rational(1, 2) * P.m * P.l ** 2 * dth ** 2,
                         -P.m * P.g * P.l * sp.cos(th), (th,), (dth,), (ddth,), (sym.u,))
    assert sp.simplify(sym.rhs[1] - acc[ddth]) == 0


def test_inertia_wheel_pendulum_is_euler_lagrange():
    sym = smclab.InertiaWheelPendulum().symbolic
    q1, dq1, q2, dq2 = sym.x
    P = smclab.InertiaWheelParams.symbols()
    a1, a2 = sp.symbols("a1 a2")
    T = (sp.Rational(1, 2) * (P.d11 - P.d12) * dq1 ** 2
         + sp.Rational(1, 2) * P.d12 * (dq1 + dq2) ** 2)     # pendulum + wheel
    V = P.mgl * sp.cos(q1)                                   # upright at q1 = 0
    acc = euler_lagrange(T, V, (q1, q2), (dq1, dq2), (a1, a2), (0, sym.u))
    assert sp.simplify(sym.rhs[1] - acc[a1]) == 0
    assert sp.simplify(sym.rhs[3] - acc[a2]) == 0


def test_domain_constraints_name_the_violation():
    plant = smclab.BallBeam()
    x = np.array([[0.2, 0.45, 0.1], [0, 0, 0], [0.1, 0.0, 1.6], [0, 0, 0]])
    found = {c.name: bad for c, bad, _ in plant.domain_violations(x)}
    assert found["ball on the beam"].tolist() == [False, True, False]
    assert found["beam angle"].tolist() == [False, False, True]
    assert plant.in_domain(x).tolist() == [True, False, False]
    c = plant.constraints[0]
    assert c.message(0.45) == "ball on the beam violated: r = 0.45 m (needs 0 <= r <= L = 0.4 m)"


def test_to_nlsys_agrees_with_rhs(rng):
    plant = smclab.BallBeam()
    sys = plant.to_nlsys()
    assert isinstance(sys, control.NonlinearIOSystem)
    x = random_ball_beam_states(rng, 1)[:, 0]
    np.testing.assert_allclose(sys._rhs(0.0, x, [0.7]), plant.rhs(0.0, x, 0.7))
    # python-control's own simulation of the open loop, held input
    resp = control.input_output_response(sys, np.linspace(0, 0.5, 51), U=0.4,
                                         X0=[0.2, 0, 0, 0])
    assert resp.outputs.shape == (51,)
    assert np.all(np.isfinite(resp.states))


def test_batched_parameters_give_one_plant_per_run():
    p = smclab.BallBeamParams.from_table()
    masses = np.array([0.5, 1.0, 2.0]) * p.m
    plant = smclab.BallBeam(p.replace(m=masses))
    assert plant.params.batch_size == 3
    x = np.tile(np.array([[0.3], [0.1], [0.05], [0.2]]), 3)
    out = plant.rhs(0.0, x, 0.5)
    for i, m in enumerate(masses):
        single = smclab.BallBeam(p.replace(m=float(m))).rhs(0.0, x[:, i], 0.5)
        np.testing.assert_allclose(out[:, i], single, rtol=1e-13)


def test_bad_params_type():
    with pytest.raises(TypeError, match="params must be a BallBeamParams"):
        smclab.BallBeam(params=smclab.PendulumParams.from_table())
