"""Case 1 of Section 4.2, the ISMC on the cascaded form (4.7), (4.14)-(4.20).

The identities are derived here with sympy from (4.7) and (4.14) as printed, for
generic f1, f2, b, independently of smclab.laws.cascade; the module is then checked
against them numerically on the ball and beam transcribed from (4.44) in conftest."""

import numpy as np
import pytest
import sympy as sp

import smclab
from conftest import random_ball_beam_states
from smclab.laws.cascade import CascadeForm, CascadeISMC, CascadeModel
from smclab.data import scenario
from smclab.gains import gain_set
from smclab.laws.printed import PrintedCascadeISMC, PrintedISMC

TABLE_43 = gain_set("4.3").law_arguments()
C_43 = TABLE_43["c"]

X = sp.symbols("x1:5", real=True)
RHO, K, S = sp.symbols("rho K s", real=True)          # S stands for sign(sigma)
C = sp.symbols("c1:4", real=True)
D = sp.symbols("d1:4", real=True)
P = sp.Symbol("rho0", real=True)


def _generic(f1_args=(0, 1, 2)):
    f1 = sp.Function("f1")(*[X[i] for i in f1_args])
    f2, b = sp.Function("f2")(*X), sp.Function("b")(*X)
    flow = [X[1] + D[0], f1 + D[1], X[3], f2 + b * RHO + D[2]]          # (4.7)
    e = [X[0], X[1], f1,
         sp.diff(f1, X[0]) * X[1] + sp.diff(f1, X[1]) * f1 + sp.diff(f1, X[2]) * X[3]]   # (4.14)
    return f1, f2, b, flow, e


def _ddt(expr, flow):
    return sum(sp.diff(expr, xi) * fi for xi, fi in zip(X, flow))


def _sigma_dot(f1_args=(0, 1, 2), law="corrected"):
    f1, f2, b, flow, e = _generic(f1_args)
    no_d = dict.fromkeys(D, 0)
    e4_dot = sp.expand(_ddt(e[3], flow).subs(no_d))
    a = sp.diff(e4_dot, RHO)
    F = sp.expand(e4_dot - a * RHO)
    f1_x3 = sp.diff(f1, X[2])
    F_rest = F - f1_x3 * f2
    known = C[0] * e[1] + C[1] * e[2] + C[2] * e[3]
    if law == "corrected":
        z_dot, rho = -(known + P), P + (-F - (a - 1) * P - K * S) / a
    else:
        beta_z = b if law == "printed, b restored" else 1
        z_dot = -known - F_rest - f1_x3 * beta_z * P                       # (4.18)
        rho = P - (f1_x3 * f2 + K * S) / (f1_x3 * b)                       # (4.19)-(4.20)
    sigma0 = C[0] * e[0] + C[1] * e[1] + C[2] * e[2] + e[3]
    sigma_dot = sp.expand((_ddt(sigma0, flow) + z_dot).subs(RHO, rho))
    manifold = sp.simplify(e4_dot.subs(RHO, rho).subs(S, 0) - P)
    return sigma_dot, manifold, dict(f1=f1, f2=f2, b=b, a=a, F_rest=F_rest, f1_x3=f1_x3, e=e, flow=flow)


def test_e_of_4_14_are_the_output_derivatives():
    f1, _, _, flow, e = _generic()
    no_d = dict.fromkeys(D, 0)
    for i in range(3):
        assert sp.simplify(_ddt(e[i], flow).subs(no_d) - e[i + 1]) == 0
    e4_dot = _ddt(e[3], flow).subs(no_d)
    assert sp.simplify(sp.diff(e4_dot, RHO) - sp.diff(f1, X[2]) * sp.Function("b")(*X)) == 0


def test_corrected_case1_slides_and_gives_the_chain_4_24():
    sigma_dot, manifold, _ = _sigma_dot()
    assert sp.simplify(sigma_dot.subs(dict.fromkeys(D, 0)) + K * S) == 0     # sigma' = -K sign
    assert manifold == 0                                                      # e4' = rho0


def test_disturbance_bound_under_4_23_needs_f1_of_x3_alone():
    sigma_dot, _, t = _sigma_dot()
    extra = [sp.diff(sigma_dot, D[0]) - C[0], sp.diff(sigma_dot, D[1]) - C[1],
             sp.diff(sigma_dot, D[2]) - t["f1_x3"]]
    assert sp.simplify(extra[2]) == 0
    assert sp.simplify(extra[0]) != 0 and sp.simplify(extra[1]) != 0
    sigma_dot3, _, t3 = _sigma_dot(f1_args=(2,))
    assert sp.simplify(sigma_dot3 - (-K * S + C[0] * D[0] + C[1] * D[1] + t3["f1_x3"] * D[2])) == 0


def test_printed_case1_does_not_slide_or_has_the_wrong_sliding_dynamics():
    sigma_dot, manifold, t = _sigma_dot(law="printed")
    free = sigma_dot.subs(dict.fromkeys(D, 0))
    assert sp.simplify(free - (-K * S + t["f1_x3"] * (t["b"] - 1) * P)) == 0
    sigma_dot_b, manifold_b, t = _sigma_dot(law="printed, b restored")
    assert sp.simplify(sigma_dot_b.subs(dict.fromkeys(D, 0)) + K * S) == 0
    assert sp.simplify(manifold_b - (t["F_rest"] + (t["a"] - 1) * P)) == 0
    assert sp.simplify(manifold - manifold_b) == 0


# -- smclab.laws.cascade against the above, on the ball and beam ----------------------
@pytest.fixture(scope="module")
def form():
    return CascadeForm(smclab.BallBeam())


def test_ball_beam_case1_coordinates_are_xi(form):
    nf = smclab.BallBeam().normal_form
    for e_i, xi_i in zip(form.e_expr, nf.xi_expr):
        assert sp.simplify(e_i - xi_i) == 0
    assert sp.simplify(form.F_expr - nf.phi_expr) == 0
    assert sp.simplify(form.a_expr - nf.gamma_expr) == 0
    g, T4 = smclab.BallBeamParams.symbols().g, smclab.BallBeamParams.symbols().T4
    x1, x2, x3, x4 = form.model.symbolic.x
    assert sp.simplify(form.F_rest_expr - g / T4 * x4**2 * sp.sin(x3)) == 0


def _numeric_e4_dot(thesis_ball_beam, X, u):
    """e4' along (4.44) transcribed in conftest, with e4 written from (4.14): (df1/dx3) x4."""
    tb = thesis_ball_beam
    x1, x2, x3, x4 = tb["x"]
    p = tb["params"]
    e4 = -p.g / p.T4 * sp.cos(x3) * x4
    e4_dot = sp.lambdify((tb["x"], tb["u"]), sum(sp.diff(e4, xi) * fi for xi, fi in
                                                 zip(tb["x"], tb["rhs"])), "numpy")
    return e4_dot(X, u)


def test_cascade_law_identity_on_the_ball_beam(form, thesis_ball_beam, rng):
    X = random_ball_beam_states(rng, 100)
    c, k0, Kg = np.array(C_43), np.array([7.5, 19.25, 17.75, 7.0]), 5.0
    law = CascadeISMC(c=c, k0=k0, K=Kg)
    at_X = form.evaluate(X)
    e = at_X.xi
    state = law.initial_state(0.0, at_X)
    np.testing.assert_allclose(state["z"], -(c @ e[:3] + e[3]))
    state = {"z": state["z"] + rng.normal(size=100)}
    u, sigma, rates = law.evaluate(0.0, state, at_X)
    e4_dot = _numeric_e4_dot(thesis_ball_beam, X, u)
    np.testing.assert_allclose(c @ e[1:] + e4_dot + rates["z"], -Kg * np.sign(sigma), atol=1e-9)
    np.testing.assert_allclose(e4_dot, -k0 @ e - Kg * np.sign(sigma), atol=1e-9)


def test_printed_cascade_law_identity_on_the_ball_beam(thesis_ball_beam, rng):
    plant = smclab.BallBeam()
    cm = CascadeModel(plant)
    X = random_ball_beam_states(rng, 100)
    at_X = cm.normal_form.evaluate(X)
    e, pieces = at_X.xi, at_X.extras
    assert set(pieces) == {"f1_x3", "f2", "b", "F_rest"}
    c, k0, Kg = np.array(C_43), np.array([7.5, 19.25, 17.75, 7.0]), 5.0
    for b_in_z in (False, True):
        law = PrintedCascadeISMC(c=c, k0=k0, K=Kg, b_in_z=b_in_z)
        u, sigma, rates = law.evaluate(0.0, law.initial_state(0.0, at_X), at_X)
        rho0 = -k0 @ e
        e4_dot = _numeric_e4_dot(thesis_ball_beam, X, u)
        sigma_dot = c @ e[1:] + e4_dot + rates["z"]
        expected = -Kg * np.sign(sigma) + (0 if b_in_z else pieces["f1_x3"] * (pieces["b"] - 1) * rho0)
        np.testing.assert_allclose(sigma_dot, expected, atol=1e-9)
    with pytest.raises(TypeError, match="CascadeModel"):
        law.evaluate(0.0, {"z": np.zeros(100)}, at_X._replace(extras={}))
    with pytest.raises(TypeError, match=r"needs the canonical form's \['f1_x3', 'f2', 'b', 'F_rest'\]"):
        smclab.simulate(plant, law, [0.2, 0, 0, 0], 0.1)


def test_printed_4_51_leaves_the_manifold(rng):
    """E11: with the printed z' (4.51) and the control (4.52),
    sigma' = 2 c2 e3 + 2 c3 e4 + (1 - gamma) rho0 - phi - K sign(sigma)."""
    c, k0, Kg = np.array(C_43), np.array(TABLE_43["k0"]), 5.0
    law = PrintedISMC(c=c, k0=k0, K=Kg)
    e = rng.normal(size=(4, 50))
    phi, gamma = rng.normal(size=50), -rng.uniform(0.2, 2, 50)
    form = smclab.CanonicalForm(e, phi, gamma)
    u, sigma, rates = law.evaluate(0.0, law.initial_state(0.0, form), form)
    rho0 = -k0 @ e
    sigma_dot = c @ e[1:] + phi + gamma * u + rates["z"]
    expected = 2 * c[1] * e[2] + 2 * c[2] * e[3] + (1 - gamma) * rho0 - phi - Kg * np.sign(sigma)
    np.testing.assert_allclose(sigma_dot, expected, atol=1e-8)


def test_case1_equals_case2_in_closed_loop_and_printed_case1_fails():
    plant = smclab.BallBeam()
    poles = [-1.0, -1.5, -2.0, -2.5]
    k0 = smclab.place_gains(poles)
    rig = scenario("rig")
    x0, r_d = rig["x0"], rig["r_d"]

    def delta(t):
        return 0.1 + 0.2 * np.sin(2 * t)

    case2 = smclab.simulate(plant, smclab.ISMC(c=C_43, k0=k0, K=5, reference=r_d),
                            x0, 3.0, disturbance=delta)
    case1 = smclab.simulate(plant, CascadeISMC(c=C_43, k0=k0, K=5, reference=r_d),
                            x0, 3.0, disturbance=delta, controller_model=CascadeModel(plant))
    assert case1.status.ok and case2.status.ok
    np.testing.assert_allclose(case1.u, case2.u, atol=1e-9)
    assert case1.sigma[0] == pytest.approx(0.0, abs=1e-12)
    printed = smclab.simulate(plant, PrintedCascadeISMC(c=C_43, k0=k0, K=5, reference=r_d),
                              x0, 3.0, disturbance=delta, controller_model=CascadeModel(plant))
    assert printed.status.code == "left domain"


def test_cascade_form_refuses_other_structures():
    with pytest.raises(ValueError, match="has 2 states"):
        CascadeForm(smclab.Pendulum())
    with pytest.raises(ValueError, match="depends on x4"):   # r beta'^2 puts x4 into f1
        CascadeForm(smclab.BallBeam(full=True))
    with pytest.raises(ValueError, match="relative degree"):
        smclab.simulate(smclab.BallBeam(), CascadeISMC(c=(1, 1), k0=(1, 3, 3), K=1),
                        [0.2, 0, 0, 0], 0.1, controller_model=CascadeModel(smclab.BallBeam()))


def test_case1_derivation_is_shared_by_models_with_the_same_equations():
    """Derived once per set of equations: another CascadeModel of the ball and beam, with other
    parameter values, reuses it (the derivation takes sympy over a second), and evaluates
    with its own parameters; other equations get their own."""
    p = smclab.BallBeamParams.from_table()
    nominal, heavy = CascadeModel(smclab.BallBeam()), CascadeModel(smclab.BallBeam(p.replace(m=2 * p.m)))
    assert heavy.normal_form._fn is nominal.normal_form._fn
    assert heavy.normal_form.F_expr is nominal.normal_form.F_expr
    x = np.array([0.3, 0.1, 0.05, 0.2])
    heavy_form, nominal_form = heavy.normal_form.evaluate(x), nominal.normal_form.evaluate(x)
    np.testing.assert_allclose(heavy_form.gamma, smclab.BallBeam(p.replace(m=2 * p.m)).normal_form.gamma(x))
    assert heavy_form.gamma != nominal_form.gamma
    assert smclab.BallBeam().normal_form._fn is smclab.BallBeam(p.replace(m=2 * p.m)).normal_form._fn
    assert smclab.BallBeam(full=True).equations != smclab.BallBeam().equations
    assert smclab.Integrator(2).normal_form._fn is not smclab.Integrator(3).normal_form._fn
