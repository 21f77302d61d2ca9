"""The sampled-data simulator: closed loops that must converge, theorems on
sliding accuracy, cross-checks against scipy and python-control, and runs
that must be stopped and reported."""

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import smclab
from smclab import metrics
from smclab.data import scenario
from smclab.gains import gain_set

SET_POINT = scenario("set_point")
STA = gain_set("5.1", "STA", "simulation").law_arguments()
C_ISMC = gain_set("4.3").law_arguments()["c"]
X0, R_D = SET_POINT["x0"], SET_POINT["r_d"]


def _laws():
    """One law of each family; printed gains where they are Hurwitz (Table 5.1, 4.3)."""
    return {
        "FOSMC": gain_set("5.1", "FOSMC", "simulation").make_law(reference=R_D),
        "STA": gain_set("5.1", "STA", "simulation").make_law(reference=R_D),
        "SSTA": smclab.SmoothSuperTwisting(c=STA["c"], k=STA["k"][::2], mu=3, reference=R_D),
        "ISMC": gain_set("4.3", "ISMC", "simulation").make_law(reference=R_D),
        "FTSMC": gain_set("5.1", "FTSMC", "simulation").make_law(reference=R_D),
        "PolePlacement": smclab.PolePlacement.from_poles([-1, -2, -3, -4], reference=R_D),
    }


@pytest.mark.parametrize("name", list(_laws()))
def test_each_law_brings_the_ball_to_the_set_point(name):
    law = _laws()[name]
    res = smclab.simulate(smclab.BallBeam(), law, X0, 15.0, Ts=1e-3)
    assert res.status.ok, res.status
    assert res.x.shape == (4, 15001) and res.u.shape == res.sigma.shape == (15001,)
    assert abs(res.x[0, -1] - R_D) < 1e-3
    assert np.all(np.abs(res.x[1:, -1]) < 5e-3)          # at rest, beam level
    assert metrics.settling_time(res.t, res.y, R_D) < 12.0


def test_ismc_slides_from_t0_under_a_matched_disturbance():
    Ts, K = 1e-3, 5.0
    law = smclab.ISMC.from_poles(c=C_ISMC, poles=[-1, -2, -3, -4], K=K,
                                 reference=R_D)
    def delta(t):
        return 0.3 + 0.5 * np.sin(2 * t)
    res = smclab.simulate(smclab.BallBeam(), law, X0, 10.0, Ts=Ts, disturbance=delta)
    assert res.status.ok
    assert res.sigma[0] == pytest.approx(0.0, abs=1e-12)      # z(0) = -sigma0(xi(0))
    gamma_max = np.max(np.abs(smclab.BallBeam().normal_form.gamma(res.x)))
    assert K > gamma_max * 0.8                                 # (4.40) holds
    # discrete sliding: |sigma| within one sample of the largest sigma' from t = 0
    assert np.max(np.abs(res.sigma)) <= 2 * Ts * (K + gamma_max * 0.8)
    # a conventional surface with the same disturbance has a reaching phase
    fos = smclab.simulate(smclab.BallBeam(), smclab.FOSMC(c=C_ISMC, K=K,
                                                          strict=False, reference=R_D),
                          X0, 1.0, Ts=Ts, disturbance=delta)
    assert abs(fos.sigma[0]) > 10 * np.max(np.abs(res.sigma))


def test_super_twisting_integral_state_compensates_the_disturbance():
    """In sliding, sigma' = rho1 + gamma delta = 0 and rho1 -> omega, so omega -> -gamma delta.

    With gains scaled to the perturbation (Levant: k1 = 1.5 sqrt(L), k3 > L) the
    sampled loop shows it to within one integral step k3 Ts.
    """
    k3, Ts = 2.0, 1e-3
    law = smclab.SuperTwisting(c=STA["c"], k=(1.5 * np.sqrt(k3), 0, k3, 0), reference=R_D)
    res = smclab.simulate(smclab.BallBeam(), law, X0, 15.0, Ts=Ts,
                          disturbance=lambda t: 0.6 + 0.3 * np.sin(t))
    assert res.status.ok
    gamma = smclab.BallBeam().normal_form.gamma(res.x)
    last = res.t > 10
    assert np.max(np.abs(res.states["omega"] + gamma * res.disturbance)[last]) <= 2 * k3 * Ts
    assert res.disturbance.shape == res.t.shape


def _accuracy_slope(make_law, Ts_values, horizon=8.0):
    acc = []
    for Ts in Ts_values:
        res = smclab.simulate(smclab.BallBeam(), make_law(), X0, horizon, Ts=Ts,
                              disturbance=lambda t: 0.5 * np.sin(2 * t))
        assert res.status.ok
        acc.append(metrics.sigma_accuracy(res.t, res.sigma, window=2.0))
    return np.polyfit(np.log(Ts_values), np.log(acc), 1)[0]


def test_sliding_accuracy_is_order_Ts_for_fosmc_and_Ts2_for_super_twisting():
    """Levant (1993): with sampling, |sigma| = O(Ts) for sign(), O(Ts^2) for STA."""
    Ts_values = np.array([0.5e-3, 1e-3, 2e-3, 4e-3])
    fos = _accuracy_slope(lambda: gain_set("5.1", "FOSMC", "simulation").make_law(reference=R_D),
                          Ts_values)
    sta = _accuracy_slope(lambda: gain_set("5.1", "STA", "simulation").make_law(reference=R_D),
                          Ts_values)
    assert fos == pytest.approx(1.0, abs=0.15)
    assert sta == pytest.approx(2.0, abs=0.2)


def test_zero_order_hold_loop_matches_solve_ivp(thesis_ball_beam):
    """Controller at Ts, plant by solve_ivp between samples: the same trajectory."""
    import sympy as sp
    tb = thesis_ball_beam
    f = sp.lambdify((tb["x"], tb["u"]), tb["rhs"], "numpy")
    Ts, T = 0.01, 4.0
    law = smclab.PolePlacement.from_poles([-1, -1.5, -2, -2.5], reference=R_D)
    res = smclab.simulate(smclab.BallBeam(), law, X0, T, Ts=Ts, substeps=4)
    nf = smclab.BallBeam().normal_form
    x = np.array(X0, dtype=float)
    traj = [x]
    for k in range(int(round(T / Ts))):
        xi, phi, gamma = nf.evaluate(x)
        u = (-law.k0 @ (xi - [R_D, 0, 0, 0]) - phi) / gamma
        sol = solve_ivp(lambda t, s: np.ravel(f(s, u)), (k * Ts, (k + 1) * Ts), x,
                        method="DOP853", rtol=1e-11, atol=1e-13)
        x = sol.y[:, -1]
        traj.append(x)
    np.testing.assert_allclose(res.x, np.array(traj).T, atol=1e-8)


def test_sampled_loop_converges_to_python_controls_continuous_loop():
    """As Ts -> 0 the sampled-data loop tends to the continuous one, error O(Ts)."""
    plant = smclab.BallBeam()
    law = smclab.PolePlacement.from_poles([-1, -1.5, -2, -2.5], reference=R_D)
    nf = plant.normal_form

    def closed_loop(t, x, u, params):
        xi, phi, gamma = nf.evaluate(x)
        return plant.rhs(t, x, law(t, xi, phi, gamma)[0])

    sys = control.nlsys(closed_loop, None, states=4, inputs=0, outputs=4)
    T = np.linspace(0, 3, 301)
    ref = control.input_output_response(sys, T, X0=X0, t_eval=T, solve_ivp_kwargs=dict(
        rtol=1e-10, atol=1e-12)).states
    errors = []
    for Ts in (2e-3, 1e-3, 0.5e-3):
        res = smclab.simulate(plant, law, X0, 3.0, Ts=Ts, record_every=int(round(0.01 / Ts)))
        errors.append(np.max(np.abs(res.x - ref)))
    assert errors[-1] < 1e-3
    assert errors[0] / errors[1] == pytest.approx(2, rel=0.15)
    assert errors[1] / errors[2] == pytest.approx(2, rel=0.15)


def test_batch_equals_single_runs():
    law = gain_set("5.1", "STA", "simulation").make_law(reference=R_D)
    x0 = np.array([[0.4, 0.3, 0.1], [0, 0.05, 0], [0, 0, 0.02], [0, 0, 0]])
    batch = smclab.simulate(smclab.BallBeam(), law, x0, 3.0)
    assert batch.x.shape == (4, 3, 3001) and batch.u.shape == (3, 3001)
    assert batch.states["omega"].shape == (3, 3001)
    assert len(batch.status) == 3 and np.all(batch.ok)
    for i in range(3):
        single = smclab.simulate(smclab.BallBeam(), law, x0[:, i], 3.0)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(batch.sigma[i], single.sigma, rtol=1e-9, atol=1e-12)


def test_a_run_that_leaves_the_beam_is_stopped_and_the_others_go_on():
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=R_D)
    x0 = np.array([[0.3, 0.39], [0, 0.6], [0, 0], [0, 0]])   # second one rolls off the end
    res = smclab.simulate(smclab.BallBeam(), law, x0, 2.0)
    ok, off = res.status
    assert ok.ok
    assert off.code == "left domain" and "ball on the beam" in off.reason
    assert 0 < off.t < 0.1
    k = int(round(off.t / res.Ts))
    assert np.all(np.isfinite(res.x[:, 1, :k])) and np.all(np.isnan(res.x[:, 1, k:]))
    assert np.all(np.isfinite(res.x[:, 0]))
    assert "1 of 2 run(s) stopped" in res.summary()
    with pytest.raises(smclab.SimulationError, match="run 1: left domain at t = "):
        res.check()


def test_a_diverging_run_is_reported_by_status():
    law = smclab.PolePlacement(k0=(-1.0, 0.5), strict=False)   # unstable on purpose
    res = smclab.simulate(smclab.Integrator(2), law, [1.0, 0.0], 60.0, Ts=1e-2)
    assert res.status.code == "diverged"
    assert "|x| must stay below 1e+06" in res.status.reason
    k = int(round(res.status.t / 1e-2))
    assert np.all(np.isfinite(res.x[:, :k])) and np.all(np.isnan(res.x[:, k:]))
    assert np.max(np.abs(res.x[:, :k])) < 1e6


def test_printed_unstable_gains_are_reported_not_silent():
    law = gain_set("5.1", "FOSMC", "implementation").make_law(reference=R_D, strict=False)
    res = smclab.simulate(smclab.BallBeam(), law, X0, 15.0)
    assert not res.status.ok and res.status.code == "left domain"
    assert str(res.status).startswith("left domain at t = ")


def test_a_singular_canonical_form_stops_the_run():
    """gamma = 0 at cos(beta) = 0: the controller cannot invert it."""
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=R_D)
    plant = smclab.BallBeam()
    # measure beta = pi/2 while the plant itself stays valid
    class StuckSensor:
        def reset(self, t, x):
            pass

        def __call__(self, t, x):
            y = np.array(x, dtype=float)
            y[2] = np.pi / 2 if t >= 0.5 else y[2]
            return y
    res = smclab.simulate(plant, law, X0, 1.0, sensor=StuckSensor())
    assert res.status.code == "singular" and res.status.t == pytest.approx(0.5)


def test_bad_simulation_arguments():
    plant, law = smclab.BallBeam(), smclab.FOSMC(c=(6, 11, 6), K=5)
    with pytest.raises(ValueError, match=r"x0 must have shape \(4,\) or \(4, N\)"):
        smclab.simulate(plant, law, [0.1, 0.2], 1.0)
    with pytest.raises(ValueError, match="t_final = 1.0005 s must be a whole number"):
        smclab.simulate(plant, law, X0, 1.0005, Ts=1e-3)
    with pytest.raises(ValueError, match="Ts = 0 must be a positive number"):
        smclab.simulate(plant, law, X0, 1.0, Ts=0)
    with pytest.raises(ValueError, match="ball on the beam violated: r = 0.5 m"):
        smclab.simulate(plant, law, [0.5, 0, 0, 0], 1.0)
    with pytest.raises(ValueError, match="record_every = 7 must divide"):
        smclab.simulate(plant, law, X0, 1.0, record_every=7)
    with pytest.raises(ValueError, match=r"disturbance must be a number or have shape \(\)"):
        smclab.simulate(plant, law, X0, 1.0, disturbance=np.ones(3))
    with pytest.raises(TypeError, match="law must be an smclab Law"):
        smclab.simulate(plant, "FOSMC", X0, 1.0)


def test_robustness_perturbed_plant_nominal_controller():
    """Plant with a heavier ball, controller on the nominal model: ISMC still tracks."""
    p = smclab.BallBeamParams.from_table()
    masses = p.m * np.array([0.5, 1.0, 1.5])
    plant = smclab.BallBeam(p.replace(m=masses), full=True)
    law = smclab.ISMC.from_poles(c=C_ISMC, poles=[-1, -2, -3, -4], K=5,
                                 reference=R_D)
    res = smclab.simulate(plant, law, X0, 12.0, controller_model=smclab.BallBeam())
    assert res.x.shape == (4, 3, 12001) and np.all(res.ok)
    assert np.all(np.abs(res.x[0, :, -1] - R_D) < 2e-3)


def test_to_timeresponse():
    law = gain_set("5.1", "STA", "simulation").make_law(reference=R_D)
    res = smclab.simulate(smclab.BallBeam(), law, X0, 1.0)
    tr = res.to_timeresponse()
    assert isinstance(tr, control.TimeResponseData)
    np.testing.assert_array_equal(tr.time, res.t)
    np.testing.assert_array_equal(tr.outputs[0], res.x[0])
    np.testing.assert_array_equal(tr.outputs[1], res.sigma)
    batch = smclab.simulate(smclab.BallBeam(), law, np.tile(np.c_[X0], 2), 1.0)
    trb = batch.to_timeresponse()
    assert trb.ntraces == 2 and trb.states.shape == (4, 2, 1001)


@pytest.mark.parametrize("law", [
    smclab.ISMC.from_poles(c=(6, 11, 6), poles=[-2, -3, -4, -5], K=0.5),
    smclab.FOSMC(c=(6, 11, 6), K=0.5),
    smclab.SuperTwisting(c=(6, 11, 6), k=(1, 0, 0.5, 0)),
], ids=lambda law: law.name)
def test_the_same_laws_balance_the_inertia_wheel_pendulum(law):
    """Plant-agnostic laws: only the canonical form changes, not the law's code."""
    res = smclab.simulate(smclab.InertiaWheelPendulum(), law, [0.2, 0, 0, 0], 10.0)
    assert res.status.ok
    assert abs(res.x[0, -1]) < 1e-3 and abs(res.x[1, -1]) < 1e-2


def test_ismc_started_from_z0_zero_off_the_manifold_has_a_reaching_phase():
    """(3.35) starts the integral term at z(0) = 0: then sigma(0) = sigma0(e(0))."""
    c = C_ISMC
    law = smclab.ISMC.from_poles(c=c, poles=[-1, -2, -3, -4], K=5, reference=R_D)
    printed = law.with_initial_state(z=0.0)
    assert law.initial == {} and printed.initial == {"z": 0.0}
    res = smclab.simulate(smclab.BallBeam(), printed, X0, 2.0)
    sigma0 = c[0] * (X0[0] - R_D)                 # the ball starts at rest, beam level
    assert res.sigma[0] == pytest.approx(sigma0)
    reach = np.argmax(np.abs(res.sigma) < 0.01)
    assert reach > 0 and res.t[reach] == pytest.approx(sigma0 / 5, rel=0.1)   # |sigma'| = K
    with pytest.raises(ValueError, match=r"no internal state\(s\) \['w'\]; it has \['z'\]"):
        law.with_initial_state(w=1.0)
