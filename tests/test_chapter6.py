"""Chapter 6: facts the notebook 06_future_directions relies on, checked on the ball and
beam against the theory each section states (the notebook's own outputs are checked by nbval)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import smclab
import smclab.stable
from smclab import metrics, report as rp
from smclab.data import scenario
from smclab.gains import table_5_1
from smclab.params import BallBeamFriction

ROOT = Path(__file__).resolve().parents[1]
NB = ROOT / "notebooks" / "06_future_directions.ipynb"
SET_POINT = scenario("set_point")
TS = 1e-3
X0 = [0.399, 0.0, 0.0, 0.0]
_DELTA = lambda t: 0.1 + 0.2 * np.sin(2.0 * t)        # noqa: E731  the notebooks' matched disturbance


def test_parameters_cell_follows_the_pattern():
    assert rp.lint_parameters(NB) == []
    declared = rp.notebook_parameters(NB)
    for name in ("mus", "lipschitz_factors", "friction_scale", "u_limits", "adapt_epsilon",
                 "alphas", "results_path"):
        assert name in declared, name


def _sta_pair(mu):
    args = table_5_1("simulation")["STA"].law_arguments()
    k = (args["k"][0], args["k"][2])
    return (smclab.SuperTwisting(**args, reference=SET_POINT["r_d"]),
            smclab.SmoothSuperTwisting(args["c"], k, mu, reference=SET_POINT["r_d"]))


def test_ssta_with_mu_2_is_the_table_5_1_sta_on_the_ball_and_beam():
    """(3.19) with mu = 2 is (5.21) written another way: the same input to round-off
    while sigma reaches zero (a smooth stretch), the same response once it slides.
    The two expressions need not agree bit for bit: which last bits they give depends
    on the CPU's libm and SIMD kernels, and a sliding loop amplifies last bits."""
    sta, ssta = _sta_pair(2.0)
    a, b = (smclab.simulate(smclab.BallBeam(), law, X0, 4.0, Ts=TS, disturbance=0.1)
            for law in (sta, ssta))
    reaching = slice(0, int(np.argmax(np.sign(a.sigma) != np.sign(a.sigma[0]))))
    assert reaching.stop > 50                            # sigma(0) = 14: it takes ~0.2 s
    scale = np.max(np.abs(a.u[reaching]))
    np.testing.assert_allclose(b.u[reaching], a.u[reaching], rtol=0, atol=1e-12 * scale)
    ma = metrics.tracking_metrics(a, SET_POINT["r_d"])
    mb = metrics.tracking_metrics(b, SET_POINT["r_d"])
    assert ma["settling_time"] < 3.0 and abs(ma["settling_time"] - mb["settling_time"]) <= 2 * TS
    for name in ("energy", "iae", "chattering_index"):
        assert mb[name] == pytest.approx(ma[name], rel=1e-3), name
    for name in ("steady_state_error", "max_abs_sigma"):   # at the O(Ts^2) floor: absolute
        assert mb[name] == pytest.approx(ma[name], abs=1e-6), name


def test_only_mu_2_keeps_its_sliding_accuracy_as_the_disturbance_changes_faster():
    """Section 1: STA rejects a Lipschitz perturbation exactly (|sigma| at its sampling
    floor whatever the amplitude); for mu > 2 |sigma| grows with the perturbation's rate."""
    amps = np.array([0.2, 2.0])
    x0 = np.repeat(np.array(X0)[:, None], amps.size, axis=1)
    dist = lambda t: 0.1 + amps * np.sin(2.0 * t)        # noqa: E731
    acc = {}
    for mu in (2.0, 4.0):
        res = smclab.simulate(smclab.BallBeam(), _sta_pair(mu)[1], x0, 8.0, Ts=TS, disturbance=dist)
        acc[mu] = metrics.sigma_accuracy(res.t, res.sigma, window=3.0)
    floor = 2 * TS ** 2 * (37.0 ** 2 + 2.0)              # O(Ts^2) band of the STA, generous
    assert np.all(acc[2.0] < floor) and acc[2.0][1] < 1.5 * acc[2.0][0]
    assert acc[4.0][1] > 3 * acc[4.0][0]


def _mean_slope(amplitude, omega, t0, t1):
    """(1/(t1 - t0)) int |amplitude omega cos(omega t)| dt in closed form: the mean slope of the
    input that cancels amplitude sin(omega t); int_0^u |cos s| ds = 2n + (-1)^n sin u with
    n = floor(u/pi + 1/2)."""
    def integral(u):
        n = np.floor(u / np.pi + 0.5)
        return 2 * n + (-1) ** n * np.sin(u)
    return abs(amplitude) * (integral(omega * t1) - integral(omega * t0)) / (t1 - t0)


def test_ssta_chattering_falls_to_the_slope_the_disturbance_itself_demands():
    """Section 1 of notebook 06: STA's chattering index is three to four orders of magnitude
    above SSTA mu = 3's, and from mu = 4 on the index is no chattering at all but the mean
    |delta'| of the disturbance (closed form), which any input that holds the ball must
    follow. mu = 3 is printed after "≈"; what the notebook says of it holds on every run."""
    sta, _ = _sta_pair(2.0)
    x0 = smclab.stable.ulp_ensemble(X0, n=3)
    t_final, window = SET_POINT["t_final"], 5.0
    floor = _mean_slope(0.2, 2.0, t_final - window, t_final)
    index = {}
    for mu, law in ((2.0, sta), (3.0, _sta_pair(3.0)[1]), (4.0, _sta_pair(4.0)[1])):
        res = smclab.simulate(smclab.BallBeam(), law, x0, t_final, Ts=TS, disturbance=_DELTA)
        index[mu] = metrics.chattering_index(res, window=window)
    assert np.all((1e3 < index[2.0] / index[3.0]) & (index[2.0] / index[3.0] < 1e4))
    assert np.all(index[3.0] > 2 * floor)
    np.testing.assert_allclose(index[4.0], floor, rtol=0.02)


def test_the_sta_past_k2_loses_accuracy_as_the_mismatch_it_builds_says():
    """Section 1: where the perturbation's rate L|cos| exceeds k2 the STA's integral term falls
    behind by X = int (L|cos(omega t)| - k2)^+ dt = (2/omega)(L sin(phi) - k2 phi) per half
    period, phi = arccos(k2/L), and k1|sigma|^(1/2) covers it at |sigma| ~ (X/k1)^2. Below the
    sampling floor at the notebook's largest rate (L = 2.86 > k2 = 2); far past it the
    estimate sets the accuracy (the quasi-static estimate is an upper bound, within 2.5x)."""
    args = table_5_1("simulation")["STA"].law_arguments()
    k1, k2 = args["k"][0], args["k"][2]
    gamma = float(smclab.BallBeam().normal_form.gamma(np.array([SET_POINT["r_d"], 0.0, 0.0, 0.0])))
    amps = np.array([0.0, 3.2, 6.0, 10.0])                # d1 a of the notebook's disturbance
    L = amps * 2.0 * abs(gamma)
    phi = np.arccos(np.minimum(k2 / np.maximum(L, 1e-300), 1.0))
    estimate = ((2.0 / 2.0) * (L * np.sin(phi) - k2 * phi) / k1) ** 2
    x0 = np.repeat(np.array(X0)[:, None], amps.size, axis=1)
    law = smclab.SuperTwisting(**args, reference=SET_POINT["r_d"])
    res = smclab.simulate(smclab.BallBeam(), law, x0, 12.0, Ts=TS,
                          disturbance=lambda t: 0.1 + amps * np.sin(2.0 * t))
    acc = metrics.sigma_accuracy(res.t, res.sigma, window=5.0)
    # the notebook's largest rate: at the sampling floor; past it, accuracy lost as estimated
    assert L[1] > k2 and estimate[1] < acc[0] and acc[1] < 1.5 * acc[0]
    assert np.all(acc[2:] > 5 * acc[0])
    assert np.all((0.4 * estimate[2:] < acc[2:]) & (acc[2:] <= estimate[2:]))


def test_the_twins_input_activity_comes_from_its_velocity_estimate():
    """Section 1: on the rig's twin (implementation gains, quantised position, Levant velocities)
    the STA's input is two orders of magnitude more active than with exact velocities on the
    same quantised position."""
    from smclab.sensors import rig_sensor

    rig = scenario("rig")
    args = table_5_1("implementation")["STA"].law_arguments()
    law = smclab.SuperTwisting(**args, reference=rig["r_d"])
    index = {}
    for velocity in ("levant", "exact"):
        chain = rig_sensor(velocity, Ts=rig["Ts"], resolution=rig["position_resolution"],
                           L=(0.5, 1.0))
        res = smclab.simulate(smclab.BallBeam(), law, rig["x0"], 20.0, Ts=rig["Ts"], sensor=chain,
                              u_max=rig["u_max"], disturbance=_DELTA)
        assert res.ok
        index[velocity] = metrics.chattering_index(res, window=10.0)
    assert index["levant"] > 100 * index["exact"]


def _defaults():
    import ast

    return {name: ast.literal_eval(p["default"]) for name, p in rp.notebook_parameters(NB).items()}


def test_the_adaptive_gain_cuts_energy_and_chattering_on_every_run():
    """Section 4 of notebook 06 prints the adaptive ISMC's figures after "≈" (chaotic in their
    last digits). On every run of a last-bit ensemble: energy falls four- to twelvefold and
    chattering over twenty-fivefold against the fixed gain; the fall of chattering is larger
    after the step than before it, where it follows the gain (K_fixed over the adaptive gain's
    mean, within 20 %); and every exit of sigma from the band eps after the step begins with
    K below |gamma Delta|."""
    from smclab.laws import AdaptiveISMC

    nb = _defaults()
    args = dict(c=table_5_1("simulation")["ISMC"].law_arguments()["c"],
                k0=smclab.place_gains(nb["poles"]), reference=SET_POINT["r_d"])

    def step(t):
        before = nb["d_offset"] + nb["d_amplitude"] * np.sin(nb["d_omega"] * t)
        after = nb["d_offset_after"] + nb["d_amplitude_after"] * np.sin(nb["d_omega"] * t)
        return np.where(t < nb["t_step"], before, after)

    laws = {"fixed": smclab.ISMC(**args, K=nb["K_fixed"]),
            "adaptive": AdaptiveISMC(**args, K=nb["K_fixed"], K_min=nb["K_min"], K_max=nb["K_max"],
                                     rate=nb["adapt_rate"], epsilon=nb["adapt_epsilon"])}
    x0 = smclab.stable.ulp_ensemble(X0, n=3)
    runs = {name: smclab.simulate(smclab.BallBeam(), law, x0, SET_POINT["t_final"], Ts=TS,
                                  disturbance=step)
            for name, law in laws.items()}
    assert all(all(s.ok for s in r.status) for r in runs.values())
    energy = {k: metrics.energy(r) for k, r in runs.items()}
    chatter = {k: metrics.chattering_index(r, window=nb["window"]) for k, r in runs.items()}
    saved = energy["fixed"] / energy["adaptive"]
    assert np.all((4 < saved) & (saved < 12))
    assert np.all(chatter["fixed"] / chatter["adaptive"] > 25)
    gamma = abs(float(smclab.BallBeam().normal_form.gamma(np.array([SET_POINT["r_d"], 0, 0, 0]))))
    for i in range(x0.shape[1]):
        fixed, adapted = runs["fixed"].run(i), runs["adaptive"].run(i)
        t, K = adapted.t, adapted.law_states["K"]
        before = t < nb["t_step"]
        fall = [metrics.chattering_index(t[part], fixed.u[part])
                / metrics.chattering_index(t[part], adapted.u[part]) for part in (before, ~before)]
        assert fall[1] > fall[0] and abs(fall[0] / (nb["K_fixed"] / np.mean(K[before])) - 1) < 0.2
        out = np.abs(adapted.sigma) > nb["adapt_epsilon"]
        exits = np.flatnonzero(out[1:] & ~out[:-1]) + 1
        exits = exits[t[exits] >= nb["t_step"]]
        assert exits.size >= 3 and np.all(K[exits] < gamma * np.abs(step(t[exits])))


def test_friction_at_the_joint_is_absorbed_and_on_the_ball_is_not():
    """Section 2: matched joint friction moves the ball a fraction of what the unmatched rolling
    resistance does; of the loops that settle, least under the pole-placed ISMC, which slides from
    t = 0 (the Table 5.1 ISMC never settles, so its small deviation is no test). FTSMC gets most of
    its deviation in its reaching phase, FOSMC most of its own after it."""
    f = BallBeamFriction.from_table()
    nominal = smclab.BallBeam()
    plants = {"none": nominal, "joint": smclab.BallBeam(friction=dataclasses.replace(f, mu_r=0.0)),
              "rolling": smclab.BallBeam(friction=dataclasses.replace(f, b_j=0.0, tau_c=0.0))}
    rows, nb = table_5_1("simulation"), _defaults()
    laws = {name: rows[name].make_law(reference=SET_POINT["r_d"]) for name in ("FOSMC", "FTSMC")}
    laws["ISMC placed"] = smclab.ISMC(c=rows["ISMC"].law_arguments()["c"],
                                      k0=smclab.place_gains(nb["poles"]), K=nb["K_fixed"],
                                      reference=SET_POINT["r_d"])
    moved, share = {}, {}
    for law_name, law in laws.items():
        runs = {name: smclab.simulate(p, law, X0, SET_POINT["t_final"], Ts=TS,
                                      controller_model=nominal, disturbance=_DELTA)
                for name, p in plants.items()}
        assert all(res.ok for res in runs.values())
        dev = {k: np.abs(runs[k].y - runs["none"].y) for k in ("joint", "rolling")}
        moved[law_name] = {k: np.max(v) for k, v in dev.items()}
        assert moved[law_name]["joint"] < 0.1 * moved[law_name]["rolling"], law_name
        sigma = runs["none"].sigma
        reached = runs["none"].t[np.argmax(np.sign(sigma) != np.sign(sigma[0]))]
        share[law_name] = np.max(dev["joint"][runs["none"].t <= reached]) / moved[law_name]["joint"]
    least_other = min(moved["FOSMC"]["joint"], moved["FTSMC"]["joint"])
    assert moved["ISMC placed"]["joint"] < 0.1 * least_other
    assert share["FTSMC"] > 0.5 > share["FOSMC"]


def test_the_wound_up_ismc_comes_back_at_the_reaching_rate():
    """Section 3: off the limit the ISMC's sigma obeys sigma' = -K sign(sigma) + gamma Delta, so
    from the last saturated sample it returns to its band in a time between
    |sigma|/(K + |gamma Delta|) and |sigma|/(K - |gamma Delta|), with |gamma Delta| bounded along
    the run."""
    nb = _defaults()
    law = smclab.ISMC(c=table_5_1("simulation")["ISMC"].law_arguments()["c"],
                      k0=smclab.place_gains(nb["windup_poles"]), K=nb["windup_K"],
                      reference=SET_POINT["r_d"])
    u_max = scenario("rig")["u_max"]
    res = smclab.simulate(smclab.BallBeam(), law, X0, 6.0, Ts=TS, disturbance=_DELTA, u_max=u_max)
    assert res.ok
    release = int(np.flatnonzero(np.abs(res.u) >= u_max - 1e-9).max())
    back = int(np.flatnonzero(np.abs(res.sigma) > 1e-2).max()) + 1
    g_delta = float(np.max(np.abs(smclab.BallBeam().normal_form.gamma(res.x)))) * (0.1 + 0.2)
    s, t = abs(res.sigma[release]), res.t[back] - res.t[release]
    assert s > 0.5                                  # sigma is well off its manifold at the release
    assert s / (law.K + g_delta) - 2 * TS <= t <= s / (law.K - g_delta) + 2 * TS


def test_the_toras_swing_is_the_nominal_chains():
    """Section 6: the ISMC slides from t = 0, so the TORA follows the nominal chain e4' = -K0 e
    (here its companion matrix, stepped with scipy's expm), and y - x = m e sin(theta)/(M + m)
    = xi1 + (M + m) xi3/k along it. That predicts the simulated swing from rest, and whether the
    displaced start of the notebook leaves |theta| < pi/2, with its poles and with them scaled
    to the spring's natural frequency."""
    from scipy.linalg import expm

    from smclab.models import Tora

    nb, tora = _defaults(), Tora()
    p = tora.params
    reach = p.m * p.e / (p.M + p.m)
    A, w = nb["tora_amplitude"], nb["tora_omega"]
    t = np.arange(0.0, nb["t_tora"] + TS / 2, TS)
    xi_d = A * np.array([np.sin(w * t), w * np.cos(w * t), -w**2 * np.sin(w * t),
                         -w**3 * np.cos(w * t)])
    spring = np.sqrt(p.k / (p.M + p.m))
    fast = np.asarray(nb["tora_poles"]) * spring / np.min(np.abs(nb["tora_poles"]))
    cases = {"rest": (nb["tora_poles"], 0.0), "displaced": (nb["tora_poles"], nb["tora_x0"]),
             "displaced, fast poles": (fast, nb["tora_x0"])}
    for name, (poles, x_start) in cases.items():
        chain = np.diag(np.ones(3), 1)
        chain[3] = -np.real(np.poly(poles))[:0:-1]          # companion row: -(a0, a1, a2, a3)
        step = expm(chain * TS)
        e = np.empty((4, t.size))
        e[:, 0] = np.array([x_start, 0.0, -p.k * x_start / (p.M + p.m), 0.0]) - xi_d[:, 0]
        for k in range(1, t.size):
            e[:, k] = step @ e[:, k - 1]
        shift = np.max(np.abs(xi_d[0] + e[0] + (p.M + p.m) * (xi_d[2] + e[2]) / p.k))
        law = smclab.ISMC.from_poles(c=(1.0, 1.0, 1.0), poles=poles, K=nb["tora_K"],
                                     reference=smclab.Sinusoid(A, w))
        res = smclab.simulate(tora, law, [x_start, 0.0, 0.0, 0.0], nb["t_tora"], Ts=TS,
                              u_max=p.tau_max,
                              disturbance=lambda s: nb["tora_disturbance"] * np.sin(3.0 * s))
        assert res.ok == (shift < reach), name
        if res.ok:
            swing = np.arcsin(shift / reach)
            assert np.max(np.abs(res.x[2])) == pytest.approx(swing, abs=0.02), name


def test_table_5_1_switching_amplitudes_against_a_10_volt_actuator():
    """Section 3: K/|gamma| at the set point, gamma = -g/(T4 (m r^2 + T1)) by hand."""
    p = smclab.BallBeamParams.from_table()
    gamma = p.g / (p.T4 * (p.m * SET_POINT["r_d"] ** 2 + p.T1))
    rows = table_5_1("simulation")
    assert rows["FOSMC"].values["K"] / gamma > 100
    assert rows["ISMC"].values["K"] / gamma > 10 > rows["FTSMC"].values["K"] / gamma


def test_the_sta_reaching_input_at_the_start_is_far_beyond_the_rigs_limit():
    """Section 3: at rest the STA of Table 5.1's simulation row starts with z = 0 and
    sigma(0) = c1 e1(0), so its first input is k1 |sigma(0)|^(1/2)/|gamma(x0)|, gamma by hand
    as above: some thirty times the rig's +-10, which is why it loses the ball there although it
    has no K to clip."""
    p = smclab.BallBeamParams.from_table()
    args = table_5_1("simulation")["STA"].law_arguments()
    sigma0 = args["c"][0] * (X0[0] - SET_POINT["r_d"])
    gamma0 = p.g / (p.T4 * (p.m * X0[0] ** 2 + p.T1))
    predicted = args["k"][0] * np.sqrt(sigma0) / gamma0
    law = smclab.SuperTwisting(**args, reference=SET_POINT["r_d"])
    res = smclab.simulate(smclab.BallBeam(), law, X0, 0.05, Ts=TS, disturbance=_DELTA)
    assert res.sigma[0] == pytest.approx(sigma0, rel=1e-9)
    assert np.max(np.abs(res.u)) == pytest.approx(predicted, rel=0.01)
    u_max = scenario("rig")["u_max"]
    assert predicted > 20 * u_max
    limited = smclab.simulate(smclab.BallBeam(), law, X0, 4.0, Ts=TS, disturbance=_DELTA,
                              u_max=u_max)
    assert not limited.ok


def test_the_rolling_resistance_slows_the_approach_through_a_slow_root():
    """Section 2: below v_r the smoothed rolling resistance is a damping b r', b = mu_r g/(T4 v_r),
    which the controller does not know: its chain becomes e1' = e2, e2' = e3 - b e2, and on the
    surface e3' = -(c1 e1 + c2 e2 + c3 e3), whose characteristic polynomial by hand is
    s^3 + (b + c3) s^2 + (c2 + b c3) s + c1, with a slow root near -c1/(c2 + b c3). The error
    of FOSMC and STA decays at that root's rate over the last seconds, and keeps decaying: no
    offset, a slower approach."""
    f = BallBeamFriction.from_table()
    p = smclab.BallBeamParams.from_table()
    b = f.mu_r * p.g / (p.T4 * f.v_r)
    rolling = smclab.BallBeam(friction=dataclasses.replace(f, b_j=0.0, tau_c=0.0))
    rows, r_d = table_5_1("simulation"), SET_POINT["r_d"]
    for name in ("FOSMC", "STA"):
        c1, c2, c3 = rows[name].law_arguments()["c"]
        root = float(np.max(np.roots([1.0, b + c3, c2 + b * c3, c1]).real))
        assert root == pytest.approx(-c1 / (c2 + b * c3), rel=0.1)
        assert float(np.max(np.roots([1.0, c3, c2, c1]).real)) < 2 * root    # far faster without
        res = smclab.simulate(rolling, rows[name].make_law(reference=r_d), X0, 15.0, Ts=TS,
                              disturbance=_DELTA, controller_model=smclab.BallBeam())
        assert res.ok
        e = np.abs(res.y - r_d)
        early, late = np.mean(e[(res.t >= 10.0) & (res.t < 11.0)]), np.mean(e[res.t >= 14.0])
        assert np.log(early / late) / 4.0 == pytest.approx(-root, rel=0.2), name


def test_the_smooth_sta_with_mu_3_steps_only_where_sigma_changes_sign():
    """Section 1: sampled, a correction Ts k1 |sigma|^((mu-1)/mu) overshoots zero once
    |sigma| < (k1 Ts/2)^mu, so the SSTA with mu = 3 steps at the sample rate only in bursts
    at sigma's sign changes, with |sigma| within a few times that band; mu = 4 does not step."""
    args = table_5_1("simulation")["STA"].law_arguments()
    k1 = args["k"][0]
    step = 10 * 0.2 * 2.0 * TS                       # ten times the largest step -delta asks
    for mu, steps_expected in ((3.0, True), (4.0, False)):
        _, law = _sta_pair(mu)
        res = smclab.simulate(smclab.BallBeam(), law, X0, 15.0, Ts=TS, disturbance=_DELTA)
        w = res.t[1:] >= 10.0
        steps = np.flatnonzero(w & (np.abs(np.diff(res.u)) > step)) + 1
        assert (steps.size > 20) == steps_expected, mu
        if steps.size:
            flips = np.flatnonzero(w & (np.sign(res.sigma[1:]) != np.sign(res.sigma[:-1]))) + 1
            gap = np.min(np.abs(res.t[steps][:, None] - res.t[flips][None, :]), axis=1)
            assert np.all(gap <= 0.01)
            assert np.all(np.abs(res.sigma[steps]) < 10 * (k1 * TS / 2) ** mu)


def test_the_ball_and_beams_one_input_limit_is_erratum_e37s_assumption():
    """The rig's limit in data/scenarios.toml, used by the twin and the bounded-input runs of 06
    (and notebook 05's twin), is the +-10 that E37 states as our assumption."""
    e37 = next(e for e in smclab.data.errata() if e["id"] == "E37")
    u_max = scenario("rig")["u_max"]
    assert f"|rho| <= {u_max:g}" in e37["effect"] and "assumption" in e37["effect"]


# -- the notebook's JSON results (run once, short) ----------------------------------------
QUICK = {"horizon": 3.0, "window": 1.0, "mus": [2.0, 3.0], "lipschitz_factors": [0.0, 4.0],
         "t_twin": 12.0, "u_limits": [10.0], "t_step": 1.0, "alphas": [0.9], "t_tora": 4.0}
SECTIONS = ("baseline", "ssta", "friction", "bounded_inputs", "adaptive", "terminal", "tora")


@pytest.fixture(scope="module")
def quick_results(quick_run):
    return quick_run(NB, QUICK)


def test_results_hold_every_section_with_its_baseline(quick_results):
    r = quick_results
    assert set(SECTIONS) <= set(r)
    assert set(r["baseline"]) == {"FOSMC", "STA", "ISMC", "FTSMC"}
    assert r["parameters"]["t_final"] == QUICK["horizon"]
    for section, key in (("ssta", "baseline_STA"), ("friction", "baseline"),
                         ("bounded_inputs", "baseline_ISMC"), ("adaptive", "baseline_ISMC"),
                         ("terminal", "baseline_ISMC")):
        assert key in r[section], section
    assert {**r["ssta"]["baseline_STA"], "reading": "printed"} == r["baseline"]["STA"]
    sta, ssta2 = r["ssta"]["simulation"]["STA (5.20)"], r["ssta"]["simulation"]["SSTA mu=2"]
    assert sta.keys() == ssta2.keys()           # one function written two ways: to round-off
    assert all(ssta2[k] == (pytest.approx(v, rel=1e-3, abs=1e-9) if isinstance(v, float) else v)
               for k, v in sta.items())
    assert r["friction"]["parameters"] == dataclasses.asdict(BallBeamFriction.from_table())
    assert r["tora"]["relative_degree"] == 4
    assert r["tora"]["tau_max"] == smclab.models.Tora().params.tau_max    # one limit, from data/
    assert r["parameters"]["u_max"] == r["bounded_inputs"]["u_max"] == scenario("rig")["u_max"]
    assert all(m["max_abs_tau"] <= r["tora"]["tau_max"] for m in r["tora"]["runs"].values()
               if m["status"] == "ok")


def test_results_show_the_anti_windup_keeping_sigma_at_zero(quick_results):
    runs = quick_results["bounded_inputs"]["runs"]
    plain, aw = runs["ISMC, |u| <= 10"], runs["ISMC anti-windup, |u| <= 10"]
    assert aw["sigma_max"] < 1e-2 < plain["sigma_max"]
    assert aw["max_abs_z"] < plain["max_abs_z"]


def test_results_findings_say_what_their_numbers_say(quick_results):
    """The sentences in the JSON (findings, summary) follow the numbers beside them under the short
    settings of QUICK, where other parts of the notebook's verdicts hold than with its defaults
    (no mu reaches the chattering floor, fewer loops settle, the anti-windup run keeps the ball)."""
    r = quick_results
    found, summary = r["findings"], r["summary"]
    assert found["baseline_ismc"]["holds"] == (r["baseline"]["ISMC"]["settling_time"] is None)
    floor = r["ssta"]["demanded"]["chattering_index"]
    assert f"demands {floor:.3g} of any input" in found["ssta_simulation"]["text"]
    at_floor = [label for label, m in r["ssta"]["simulation"].items()
                if label.startswith("SSTA") and label != "SSTA mu=2"
                and abs(m["chattering_index"] / floor - 1) < 0.02]
    assert ("at that floor" in found["ssta_simulation"]["text"]) == bool(at_floor)
    assert ("a floor no mu reaches" in summary["ssta"]["text"]) == (not at_floor)
    settling = [n for n, m in r["friction"]["baseline"].items()
                if m.get("settling_time") is not None]
    rolling = r["friction"]["runs"]["rolling"]
    worst = max(settling, key=lambda n: rolling[n]["max_deviation_mm"])
    text = summary["friction"]["text"]
    assert f"rolling {rolling[worst]['max_deviation_mm']:.1f} mm ({worst})" in text
    for name in r["friction"]["baseline"]:
        assert (f"{name} (rolling" in summary["friction"]["text"]) == (name not in settling), name
    low = min(QUICK["u_limits"])
    lost = r["bounded_inputs"]["runs"][f"ISMC anti-windup, |u| <= {low:g}"]["status"] != "ok"
    assert ("with the rule the ball leaves the beam" in found["bounded_inputs"]["text"]) == lost
    plain = r["bounded_inputs"]["runs"][f"ISMC, |u| <= {low:g}"]
    text = found["bounded_inputs"]["text"]
    assert ("never reaches the limit" in text) == ("last_at_limit" not in plain)
    assert ("returns at the slope" in text) <= ("last_at_limit" in plain)
    never = r["terminal"]["baseline_FTSMC"]["times_to_tolerance"]["1e-05"] is None
    assert ("never reaches 1e-05 m" in found["terminal"]["text"]) == never
    displaced = f"from x(0) = {1e3 * _defaults()['tora_x0']:g} mm"
    left = r["tora"]["runs"][displaced]["status"] != "ok"
    assert ("leaves the canonical form's domain" in found["tora"]["text"]) == left
    assert left == (r["tora"]["nominal_need"][displaced] >= r["tora"]["reach"])
