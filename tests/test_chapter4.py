"""Chapter 4: facts the notebook 04_ismc_ball_beam relies on, checked against the
thesis' tables and text and against formulas derived by hand, and the notebook's
JSON results (run once, shortened, with non-default poles)."""

from pathlib import Path

import control
import numpy as np
import pytest
import scipy.signal
import sympy as sp
from helpers import routh_hurwitz

import smclab
from smclab import report as rp
from smclab.data import errata, scenario
from smclab.gains import gain_set
from smclab.sensors import rig_sensor

ROOT = Path(__file__).resolve().parents[1]
NB = ROOT / "notebooks" / "04_ismc_ball_beam.ipynb"
RIG = scenario("rig")


# -- facts of Chapter 4, without the notebook ------------------------------------------
@pytest.mark.parametrize("table", ["4.2", "4.3", "4.4"])
def test_surface_gains_are_hurwitz_only_with_indices_reversed(table):
    """N3: s^3 + c3 s^2 + c2 s + c1 of the printed c is not Hurwitz, reversed it is."""
    c = gain_set(table).law_arguments()["c"]
    assert not routh_hurwitz([1, c[2], c[1], c[0]])
    assert routh_hurwitz([1, c[0], c[1], c[2]])


def test_switching_amplitude_of_the_ismc_is_K_over_gamma():
    """N4: in sliding, rho of (4.54) swings by -K sign(sigma)/gamma around its average;
    with gamma = -g/(T4 (m r^2 + T1)) at rest that is K T4 (m r^2 + T1)/g, not +-0.07."""
    p = smclab.BallBeamParams.from_table()
    gs = gain_set("4.4")
    K = gs.values["K"]
    law = smclab.ISMC.from_poles(c=gs.law_arguments()["c"], poles=[-1, -1.5, -2, -2.5], K=K,
                                 reference=RIG["r_d"])
    x0 = [RIG["r_d"], 0.0, 0.0, 0.0]
    res = smclab.simulate(smclab.BallBeam(), law, x0, 2.0, Ts=RIG["Ts"],  # disturbed: it must slide
                          disturbance=lambda t: 0.1 + 0.2 * np.sin(2 * t))
    u = res.u[res.t > 1.0]
    predicted = K * p.T4 * (p.m * RIG["r_d"]**2 + p.T1) / p.g
    assert 0.5 * np.ptp(u) == pytest.approx(predicted, rel=0.02)
    assert predicted > 100 * RIG["chattering_amplitude"]


def test_tracking_errors_of_4_53_filter_a_sinusoid_through_the_nominal_chain():
    """N5: with e = (xi1 - r_d, xi2, xi3, xi4) the sliding loop is y = k1/p(s) r_d."""
    gs = gain_set("4.3")
    k = gs.law_arguments()["k0"]
    A, w, offset = 0.1, 1.0, 0.2

    def r_d(t):
        return offset + A * np.sin(w * t)

    res = smclab.simulate(smclab.BallBeam(), gs.make_law(reference=r_d), [offset, 0, 0, 0], 16.0)
    assert res.status.ok
    sel = res.t >= 8.0
    basis = np.stack([np.sin(w * res.t[sel]), np.cos(w * res.t[sel]), np.ones(sel.sum())], 1)
    a, b, _ = np.linalg.lstsq(basis, res.y[sel], rcond=None)[0]
    s = 1j * w
    H = k[0] / (s**4 + k[3] * s**3 + k[2] * s**2 + k[1] * s + k[0])
    assert np.hypot(a, b) / A == pytest.approx(abs(H), rel=0.01)
    assert np.arctan2(b, a) == pytest.approx(np.angle(H), abs=0.02)
    assert abs(H) > 1.3 and np.degrees(np.angle(H)) < -50


def test_printed_sinusoid_leaves_the_beam():
    """E20: r_d = sin t, 1 m of amplitude, on a 0.4 m beam."""
    sine = scenario("sinusoid")
    law = gain_set("4.3").make_law(reference=smclab.Sinusoid(sine["amplitude"], sine["omega"]))
    res = smclab.simulate(smclab.BallBeam(), law, [0.3, 0, 0, 0], 5.0)
    assert res.status.code == "left domain" and "ball on the beam" in res.status.reason


def test_T1_and_T2_of_4_43_are_not_dimensionally_homogeneous():
    """N7: with the units of Table 4.1 the terms of T1 (and of T2) differ in dimension."""
    from sympy.physics import units as u
    si = [u.kilogram, u.meter, u.second, u.ampere]
    R_m, J_m, C_m, C_b, d, L = (u.ohm, u.newton * u.meter * u.second**2,
                                u.newton * u.meter / u.ampere, u.volt * u.second, u.meter, u.meter)
    term1 = sp.simplify(u.convert_to(R_m * J_m * L / (C_m * C_b * d), si))
    term2 = sp.simplify(u.convert_to(u.kilogram * u.meter**2, si))
    assert term1 == u.second and term1 != term2
    t2 = {sp.simplify(u.convert_to(x, si)) for x in (L / d * C_m * C_b / R_m, L / d * C_b,
                                                     L / d * R_m * J_m / C_m)}
    assert len(t2) == 3


def _rest_gamma_phi(x1):
    """gamma and phi of (4.46) at rest (beta = 0), written out from Table 4.1."""
    p = smclab.BallBeamParams.from_table()
    D = p.m * x1**2 + p.T1
    return -p.g / (p.T4 * D), p.g / p.T4 * (p.m * p.g * x1 + p.L / 2 * p.M * p.g) / D


def test_table_4_3_overshoot_is_its_slow_pairs():
    """The 25 % of Table 4.3 is its slow pair's (zeta 0.405: 24.9 % alone), not the fast one's."""
    k = np.asarray(gain_set("4.3").law_arguments()["k0"], dtype=float)
    den = [1.0, k[3], k[2], k[1], k[0]]
    os_chain = control.step_info(control.tf([k[0]], den))["Overshoot"]
    pairs = np.roots(den)
    pairs = pairs[pairs.imag > 0]
    zeta = -pairs.real / np.abs(pairs)
    lone = 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))  # a second-order pair's overshoot
    slow = int(np.argmax(pairs.real))
    assert lone[slow] == pytest.approx(os_chain, abs=1.0)
    assert lone[1 - slow] > 2 * os_chain
    # the sliding loop follows that chain: a set-point step of the ISMC, matched disturbance on
    start, r_d = 0.3, 0.2
    law = gain_set("4.3").make_law(reference=r_d)
    res = smclab.simulate(smclab.BallBeam(), law, [start, 0, 0, 0], 10.0,
                          disturbance=lambda t: 0.1 + 0.2 * np.sin(2 * t))
    assert res.status.ok
    assert 100 * (r_d - np.min(res.y)) / (start - r_d) == pytest.approx(os_chain, abs=0.5)


def test_table_4_3_asks_its_peak_input_at_the_first_sample():
    """E68: (4.54) at the square wave's start asks (k1 e1(0) + phi + K)/|gamma|, about 190; under
    +-10 the ball is lost. The same K with K0 placed by python-control at the notebook's poles keeps
    it, although its switching K/|gamma| is clipped alike: the loss is k1 on e1(0)."""
    gs = gain_set("4.3")
    k1, K = gs.law_arguments()["k0"][0], gs.values["K"]
    x1, r_d = 0.399, scenario("square_wave")["levels"][0]
    gamma, phi = _rest_gamma_phi(x1)
    predicted = (k1 * (x1 - r_d) + phi + K) / abs(gamma)
    law = gs.make_law(reference=r_d)
    res = smclab.simulate(smclab.BallBeam(), law, [x1, 0, 0, 0], 0.01, Ts=1e-3)
    assert np.max(np.abs(res.u)) == pytest.approx(predicted, rel=0.02)
    assert predicted > 10 * RIG["u_max"]
    limited = smclab.simulate(smclab.BallBeam(), law, [x1, 0, 0, 0], 20.0, Ts=1e-3,
                              u_max=RIG["u_max"])
    assert limited.status.code == "left domain"
    assert K / abs(gamma) > RIG["u_max"]                  # the switching alone is clipped
    chain = (np.eye(4, k=1), np.eye(4)[:, 3:])
    K0 = np.asarray(control.acker(*chain, [-1.0, -1.5, -2.0, -2.5]), dtype=float).ravel()
    placed = gs.make_law(reference=r_d, strict=False, k0=K0)
    kept = smclab.simulate(smclab.BallBeam(), placed, [x1, 0, 0, 0], 20.0, Ts=1e-3,
                           u_max=RIG["u_max"])
    assert kept.ok and abs(kept.y[-1] - r_d) < 1e-3


def _xi_of(x):
    """xi of (4.45) from the state, written out: y, y', y'', y'''."""
    p = smclab.BallBeamParams.from_table()
    return np.vstack([x[0], x[1], -p.g / p.T4 * np.sin(x[2]), -p.g / p.T4 * x[3] * np.cos(x[2])])


def _measured_chain(k0, c, Ts, surface=True):
    """The chain on the measured manifold, d/dt(e4 + c.w[:3] + w4) = -k0.(e + w) + c1 w2 + c2 w3
    + c3 w4 (that is, d/dt(e4 + w4) = -k0.(e + w) - sum of c_i (w_i' - w_(i+1))), as a discrete
    system (zero-order hold) with states (e1, e2, e3, zeta) and input w."""
    k0, c = np.asarray(k0, dtype=float), np.asarray(c, dtype=float) * surface
    A = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], -k0], dtype=float)
    B = np.zeros((4, 4))
    B[2] = -np.r_[c, 1.0] * surface                       # e4 = zeta - c.w[:3] - w4
    B[3] = -k0 + np.r_[0.0, c] + k0[3] * np.r_[c, 1.0] * surface
    return scipy.signal.cont2discrete((A, B, np.eye(4)[:1], np.zeros((1, 4))), Ts, method="zoh")


def test_measurement_errors_enter_the_sliding_dynamics_through_K0_and_c():
    """E69: with the rig's chain (quantised position, RED) the ISMC holds its measured sigma at
    zero; the chain driven by the measurement errors w through K0 and c then gives the run's
    response, and without c it does not."""
    gs = gain_set("4.4")
    k0, c, K = gs.law_arguments()["k0"][::-1], gs.law_arguments()["c"], gs.values["K"]
    law = gs.make_law(reference=RIG["r_d"], strict=False, k0=k0, K=K)
    sensor = rig_sensor(("levant", "backward"), Ts=RIG["Ts"], resolution=RIG["position_resolution"],
                        L=(0.5, 1.0))
    res = smclab.simulate(smclab.BallBeam(), law, RIG["x0"], 12.0, Ts=RIG["Ts"], sensor=sensor,
                          disturbance=lambda t: 0.1 + 0.2 * np.sin(2 * t))
    assert res.status.ok
    xi = _xi_of(res.x)
    w = res.xi - xi
    e0 = xi[:, 0] - np.array([RIG["r_d"], 0, 0, 0])
    deviation = {}
    for surface in (True, False):
        A, B, C, D, dt = _measured_chain(k0, c, RIG["Ts"], surface)
        zeta0 = e0[3] + surface * (np.dot(c, w[:3, 0]) + w[3, 0])
        _, y, _ = scipy.signal.dlsim((A, B, C, D, dt), w.T, t=res.t, x0=np.r_[e0[:3], zeta0])
        deviation[surface] = np.max(np.abs(res.y - RIG["r_d"] - y[:, 0]))
    assert deviation[True] < 0.5e-3
    assert deviation[False] > 4 * deviation[True] and deviation[False] > 2e-3


class _ConsistentError(smclab.sensors.Sensor):
    """Measured xi = xi + (a, a', a'', a''') with a = A sin(w t): errors that are derivatives of
    one another (or, with `consistent` False, the same without the velocity error)."""

    def __init__(self, A, omega, consistent=True):
        self.A, self.omega, self.consistent = A, omega, consistent

    def measure(self, t, state, x):
        p = smclab.BallBeamParams.from_table()
        A, om = self.A, self.omega
        w = A * np.array([np.sin(om * t), om * np.cos(om * t), -om**2 * np.sin(om * t),
                          -om**3 * np.cos(om * t)])
        if not self.consistent:
            w[1] = 0.0
        x = np.array(x, dtype=float)
        xi3 = -p.g / p.T4 * np.sin(x[2]) + w[2]
        xi4 = -p.g / p.T4 * x[3] * np.cos(x[2]) + w[3]
        beta = np.arcsin(-p.T4 / p.g * xi3)
        return np.array([x[0] + w[0], x[1] + w[1], beta, -p.T4 / p.g * xi4 / np.cos(beta)]), state


def test_consistent_measurement_errors_leave_c_out():
    """E69: on the measured manifold c multiplies only w_i' - w_(i+1); with errors that are
    derivatives of one another two surfaces give the same response (though w changes it), with
    the velocity error left out they do not."""
    gs = gain_set("4.4")
    k0, K = gs.law_arguments()["k0"][::-1], gs.values["K"]
    runs = {}
    for consistent in (True, False):
        for c in ((8.0, 5.0, 1.0), (20.0, 10.0, 3.0)):
            law = gs.make_law(reference=RIG["r_d"], strict=False, k0=k0, K=K, c=c)
            res = smclab.simulate(smclab.BallBeam(), law, RIG["x0"], 10.0, Ts=RIG["Ts"],
                                  sensor=_ConsistentError(2e-3, 3.0, consistent), backend="numpy")
            assert res.ok
            runs[consistent, c] = res.y
    exact = gs.make_law(reference=RIG["r_d"], strict=False, k0=k0, K=K)
    nominal = smclab.simulate(smclab.BallBeam(), exact, RIG["x0"], 10.0, Ts=RIG["Ts"]).y
    a, b = runs[True, (8.0, 5.0, 1.0)], runs[True, (20.0, 10.0, 3.0)]
    assert np.max(np.abs(a - b)) < 0.1e-3                 # c drops out ...
    assert np.max(np.abs(a - nominal)) > 1e-3             # ... though w moves the ball
    a, b = runs[False, (8.0, 5.0, 1.0)], runs[False, (20.0, 10.0, 3.0)]
    assert np.max(np.abs(a - b)) > 1e-3


def test_a_clipped_switching_band_reads_above_the_limit_about_its_moving_average():
    """The +-10.40 of notebook 04's clipped runs: a band at +-U measured about its moving average
    reads U when its duty cycle is constant; when the average moves it reads more, though |u|
    never exceeds U."""
    U, Ts = 10.0, 2e-3
    t = np.arange(0.0, 20.0, Ts)
    alternating = U * (-1.0) ** np.arange(t.size)
    half = 0.5 * smclab.metrics.chattering_peak_to_peak(t, alternating)
    assert half == pytest.approx(U, rel=1e-12)
    rng = np.random.default_rng(4)
    drifting = U * np.where(rng.random(t.size) < 0.5 + 0.05 * np.sin(t), 1.0, -1.0)
    n = round(0.1 / Ts)
    average = np.convolve(drifting, np.ones(n) / n, mode="same")[n:-n]
    amplitude = 0.5 * smclab.metrics.chattering_peak_to_peak(t, drifting)
    assert np.max(np.abs(drifting)) == U
    assert U < amplitude <= U + np.max(np.abs(average))


# -- the notebook's JSON results --------------------------------------------------------
QUICK = {"poles": [-2.0, -2.5, -3.0, -3.5], "t_reach": 1.0, "t_square": 4.0, "t_sine": 4.0,
         "t_twin": 4.0, "t_case1": 2.0, "mass_factors": [1.0], "animation_frames": 3}
METRIC_KEYS = {"settling_time", "overshoot", "steady_state_error", "energy", "chattering_index"}
GAIN_SETS = {"Table 4.2 printed", "Table 4.2 reversed", "Table 4.3 printed", "Table 4.3 reversed",
             "Table 4.4 printed", "Table 4.4 reversed", "pole-placed"}


def test_parameters_cell_follows_the_pattern():
    assert rp.lint_parameters(NB) == []
    declared = rp.notebook_parameters(NB)
    for name in ("poles", "place_method", "K", "d_offset", "d_amplitude", "Ts_sim", "twin_Ts",
                 "position_step", "angle_step", "u_max", "sine_amplitude", "t_square", "t_twin",
                 "results_path"):
        assert name in declared, name


@pytest.fixture(scope="module")
def quick_results(quick_run):
    return quick_run(NB, QUICK)


def test_results_hold_poles_hurwitz_and_metrics_per_gain_set(quick_results):
    sets = quick_results["gain_sets"]
    assert set(sets) == GAIN_SETS
    for name, entry in sets.items():
        k = np.asarray(entry["k0"], dtype=float)
        poles = np.array([complex(re, im) for re, im in entry["poles"]])
        assert poles.size == 4
        np.testing.assert_allclose(np.real(np.poly(poles)), [1, k[3], k[2], k[1], k[0]], rtol=1e-4,
                                   atol=1e-4)
        assert entry["hurwitz"] == routh_hurwitz([1, k[3], k[2], k[1], k[0]]), name
        assert entry["hurwitz"] == (not name.startswith(("Table 4.2 printed", "Table 4.4 printed")))
        for scenario_name, metrics in entry["tracking"].items():
            if "full_model" in scenario_name:
                metrics = next(iter(metrics.values()))
            assert METRIC_KEYS <= set(metrics), (name, scenario_name)
    assert {"square_wave", "twin: Simulink derivative", "twin: robust differentiator"} <= set(
        sets["pole-placed"]["tracking"])
    assert "twin: Simulink derivative" in sets["Table 4.4 printed"]["tracking"]


def test_new_poles_change_K0_and_the_pole_placed_gain_set(quick_results):
    expected = np.real(np.poly(QUICK["poles"]))[1:][::-1]       # k1..k4 of prod (s - p)
    np.testing.assert_allclose(quick_results["pole_placement"]["K0"], expected, rtol=1e-9)
    entry = quick_results["gain_sets"]["pole-placed"]
    np.testing.assert_allclose(entry["k0"], expected, rtol=1e-9)
    np.testing.assert_allclose(sorted(re for re, _ in entry["poles"]), sorted(QUICK["poles"]),
                               atol=1e-6)


def test_results_hold_the_chapter_4_comparisons(quick_results):
    p = smclab.BallBeamParams.from_table()
    r = quick_results
    assert r["canonical_form"] == {"y4_printed_matches": False, "y4_ratio_derived_to_printed": "g",
                                   "phi_printed_matches": True, "gamma_printed_matches": True,
                                   "smclab_normal_form_matches": True}
    for name in ("T1", "T2", "T3", "T4"):
        assert r["T"][name] == pytest.approx(getattr(p, name))
    twin = r["twin"]
    assert twin["thesis_chattering_amplitude"] == RIG["chattering_amplitude"]
    K44 = gain_set("4.4").values["K"]
    assert twin["switching_amplitude_K_over_gamma"] == pytest.approx(
        K44 * p.T4 * (p.m * RIG["r_d"]**2 + p.T1) / p.g, rel=1e-9)
    assert r["case1_vs_case2"]["max_abs_u_difference"] < 1e-9
    assert r["integral_manifold"]["ISMC"]["sigma0"] == 0.0
    assert r["integral_manifold"]["FOSMC"]["sigma0"] > 1.0
    known = {e["id"] for e in errata()}
    ids = {e["id"] for e in r["errata_chapter4"]}
    assert {"E01", "E02", "E11", "E14", "E20", "E21"} <= ids <= known
    assert [f["id"] for f in r["new_findings"]] == [f"N{i}" for i in range(1, 10)]


def test_findings_follow_the_numbers_of_the_run(quick_results):
    """The sentences the notebook wrote under the short parameters state that run's numbers."""
    # a Finding is stored as its text, whether its rule held and the rule: read the text
    f = {key: value["text"] for key, value in quick_results["findings"].items()}
    poles = QUICK["poles"]
    pole_map = f"pole-placed: slowest {max(poles):.3g}, fastest {min(poles):.3g}."
    assert pole_map in f["pole_map"]
    replay = quick_results["twin_replay"].values()
    reproduced = all(r["max_deviation"] < 0.5e-3 for r in replay)
    needs_c = any(r["max_deviation_K0_only"] > 1e-3 for r in replay)
    assert ("these dynamics reproduce every twin run" in f["twin_mechanism"]) == reproduced
    assert ("Without the $c$ terms the replay misses" in f["twin_mechanism"]) == needs_c
    u_max = quick_results["parameters"]["u_max"]
    square = {name: entry["tracking"]["square_wave"]
              for name, entry in quick_results["gain_sets"].items()
              if entry["tracking"].get("square_wave", {}).get("status") == "ok"}
    above = {name for name, m in square.items() if m["peak_input"] > u_max}
    text = f["square_wave"]
    listed = text.split("Peak $|\\rho|$ above `u_max`: ", 1)[1].split(". ", 1)[0]
    assert {item.rsplit(" (", 1)[0] for item in listed.split("), ")} == above
    # the switching alone, K/|gamma(x0)| = K T4 (m x1^2 + T1)/g: where it exceeds u_max, so does
    # the input (max(|a + b|, |a - b|) >= |b| once sigma changes sign)
    p = smclab.BallBeamParams.from_table()
    x1 = 0.399                                               # the notebook's start, 1 mm inside L
    switching = quick_results["square_wave_input"]["switching_alone"]
    for name, value in switching.items():
        K = quick_results["gain_sets"][name]["K"]
        assert value == pytest.approx(K * p.T4 * (p.m * x1**2 + p.T1) / p.g, rel=1e-9)
        if value > u_max and name in square:
            assert name in above
    assert ("cannot switch in full" in text) == any(v > u_max for v in switching.values())
