"""Plant models against Euler-Lagrange derivations done here, in sympy."""

import control
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import smclab
from conftest import random_ball_beam_states
from helpers import euler_lagrange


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


def test_to_nlsys_is_the_thesis_model_in_python_control(thesis_ball_beam, rng):
    """The nlsys' dynamics and output are (4.44) and y = r as transcribed in conftest, and
    python-control's simulation of the open loop follows scipy's solve_ivp of that transcription."""
    tb = thesis_ball_beam
    f = sp.lambdify((tb["x"], tb["u"]), tb["rhs"], "numpy")
    sys = smclab.BallBeam().to_nlsys()
    assert isinstance(sys, control.NonlinearIOSystem)
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (4, 1, 1)
    for x, u in zip(random_ball_beam_states(rng, 5).T, rng.uniform(-5, 5, 5)):
        np.testing.assert_allclose(sys.dynamics(0.0, x, [u]), np.ravel(f(x, u)), rtol=1e-12)
        np.testing.assert_allclose(sys.output(0.0, x, [u]), [x[0]], rtol=1e-15)
    T, x0, u = np.linspace(0, 1.0, 101), [0.2, 0.0, 0.0, 0.0], 2.0   # input held; the ball rolls
    resp = control.input_output_response(sys, T, U=u, X0=x0, solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    ref = solve_ivp(lambda t, x: np.ravel(f(x, u)), (0, T[-1]), x0, t_eval=T, rtol=1e-10, atol=1e-12)
    assert np.ptp(ref.y[0]) > 0.02 and np.ptp(ref.y[2]) > 0.04, "compare motions, not two resting states"
    np.testing.assert_allclose(resp.states, ref.y, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(resp.outputs, ref.y[0], rtol=1e-6, atol=1e-9)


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


def test_take_keeps_the_runs_asked_for_with_their_derived_parameters():
    """Model.take / ParameterSet.take, which the simulator uses to drop stopped runs."""
    p = smclab.BallBeamParams.from_table()
    masses = np.array([0.5, 1.0, 2.0, 3.0]) * p.m
    plant = smclab.BallBeam(p.replace(m=masses), full=True)
    some = plant.take(np.array([3, 1]))
    assert some.full and some.params.batch_size == 2
    np.testing.assert_array_equal(some.params.m, masses[[3, 1]])
    assert some.params.T1 == plant.params.T1                      # derived from unbatched ones
    x = np.tile(np.array([[0.3], [0.1], [0.05], [0.2]]), 2)
    np.testing.assert_array_equal(some.rhs(0.0, x, 0.5), plant.rhs(0.0, np.tile(x, 2), 0.5)[:, [3, 1]])
    np.testing.assert_array_equal(some.normal_form.gamma(x), plant.normal_form.gamma(np.tile(x, 2))[[3, 1]])
    L = p.L * np.array([1.0, 0.5])
    short = smclab.BallBeam(p.replace(L=L)).take(np.array([1]))
    assert short.in_domain(np.array([[0.3], [0], [0], [0]])).tolist() == [False]   # 0.3 m > L/2
    nominal = smclab.BallBeam()
    assert nominal.take(np.array([0, 0])) is nominal and nominal.params.take([0]) is nominal.params
