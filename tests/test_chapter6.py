"""Chapter 6: facts the notebook 06_future_directions relies on, checked on the ball and
beam against the theory each section states (the notebook's own outputs are checked by nbval)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import smclab
import smclab.stable
from smclab import metrics
from smclab import report as rp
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
    for name in ("mus", "lipschitz_factors", "friction_scale", "u_limits", "adapt_epsilon", "alphas",
                 "results_path"):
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
    a, b = (smclab.simulate(smclab.BallBeam(), law, X0, 4.0, Ts=TS, disturbance=0.1) for law in (sta, ssta))
    reaching = slice(0, int(np.argmax(np.sign(a.sigma) != np.sign(a.sigma[0]))))
    assert reaching.stop > 50                            # sigma(0) = 14: it takes ~0.2 s
    scale = np.max(np.abs(a.u[reaching]))
    np.testing.assert_allclose(b.u[reaching], a.u[reaching], rtol=0, atol=1e-12 * scale)
    ma, mb = metrics.tracking_metrics(a, SET_POINT["r_d"]), metrics.tracking_metrics(b, SET_POINT["r_d"])
    assert ma["settling_time"] < 3.0 and abs(ma["settling_time"] - mb["settling_time"]) <= 2 * TS
    for name in ("energy", "iae", "chattering_index"):
        assert mb[name] == pytest.approx(ma[name], rel=1e-3), name
    for name in ("steady_state_error", "sigma_accuracy"):   # at the O(Ts^2) floor: absolute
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


def test_ssta_chatters_three_to_four_orders_of_magnitude_less_than_sta():
    """Section 1 of notebook 06 prints SSTA mu = 3's chattering index after "≈" (its last
    digits differ from run to run of the ensemble); what it says of it holds on every run."""
    sta, _ = _sta_pair(2.0)
    x0 = smclab.stable.ulp_ensemble(X0, n=3)
    index = {}
    for mu, law in ((2.0, sta), (3.0, _sta_pair(3.0)[1]), (4.0, _sta_pair(4.0)[1])):
        res = smclab.simulate(smclab.BallBeam(), law, x0, SET_POINT["t_final"], Ts=TS, disturbance=_DELTA)
        index[mu] = metrics.chattering_index(res, window=5.0)
    assert np.all((1e3 < index[2.0] / index[3.0]) & (index[2.0] / index[3.0] < 1e4))
    assert np.all((1e4 < index[2.0] / index[4.0]) & (index[2.0] / index[4.0] < 1e5))


def test_the_adaptive_gain_cuts_energy_and_chattering_on_every_run():
    """Section 4 of notebook 06 prints the adaptive ISMC's figures after "≈" (chaotic in their
    last digits); its text says energy falls about sevenfold and chattering about fiftyfold
    against the fixed gain: within these tolerances on every run of a last-bit ensemble."""
    import ast

    from smclab.laws import AdaptiveISMC

    nb = {name: ast.literal_eval(p["default"]) for name, p in rp.notebook_parameters(NB).items()}
    args = dict(c=table_5_1("simulation")["ISMC"].law_arguments()["c"], k0=smclab.place_gains(nb["poles"]),
                reference=SET_POINT["r_d"])

    def step(t):
        before = nb["d_offset"] + nb["d_amplitude"] * np.sin(nb["d_omega"] * t)
        after = nb["d_offset_after"] + nb["d_amplitude_after"] * np.sin(nb["d_omega"] * t)
        return np.where(t < nb["t_step"], before, after)

    laws = {"fixed": smclab.ISMC(**args, K=nb["K_fixed"]),
            "adaptive": AdaptiveISMC(**args, K=nb["K_fixed"], K_min=nb["K_min"], K_max=nb["K_max"],
                                     rate=nb["adapt_rate"], epsilon=nb["adapt_epsilon"])}
    x0 = smclab.stable.ulp_ensemble(X0, n=3)
    runs = {name: smclab.simulate(smclab.BallBeam(), law, x0, SET_POINT["t_final"], Ts=TS, disturbance=step)
            for name, law in laws.items()}
    assert all(all(s.ok for s in r.status) for r in runs.values())
    energy = {k: metrics.energy(r) for k, r in runs.items()}
    chatter = {k: metrics.chattering_index(r, window=nb["window"]) for k, r in runs.items()}
    assert np.all((4 < energy["fixed"] / energy["adaptive"]) & (energy["fixed"] / energy["adaptive"] < 12))
    assert np.all(chatter["fixed"] / chatter["adaptive"] > 25)


def test_friction_at_the_joint_is_absorbed_and_on_the_ball_is_not():
    """Section 2: matched joint friction moves the ball a fraction of what the unmatched
    rolling resistance does, least under ISMC, which slides from t = 0."""
    f = BallBeamFriction.from_table()
    nominal = smclab.BallBeam()
    plants = {"none": nominal, "joint": smclab.BallBeam(friction=dataclasses.replace(f, mu_r=0.0)),
              "rolling": smclab.BallBeam(friction=dataclasses.replace(f, b_j=0.0, tau_c=0.0))}
    moved = {}
    for law_name in ("FOSMC", "ISMC"):
        law = table_5_1("simulation")[law_name].make_law(reference=SET_POINT["r_d"])
        y = {}
        for name, p in plants.items():
            res = smclab.simulate(p, law, X0, SET_POINT["t_final"], Ts=TS, controller_model=nominal,
                                  disturbance=lambda t: 0.1 + 0.2 * np.sin(2.0 * t))
            assert res.ok
            y[name] = res.y
        moved[law_name] = {k: np.max(np.abs(y[k] - y["none"])) for k in ("joint", "rolling")}
        assert moved[law_name]["joint"] < 0.1 * moved[law_name]["rolling"], law_name
    assert moved["ISMC"]["joint"] < 0.1 * moved["FOSMC"]["joint"]


def test_table_5_1_switching_amplitudes_against_a_10_volt_actuator():
    """Section 3: K/|gamma| at the set point, gamma = -g/(T4 (m r^2 + T1)) by hand."""
    p = smclab.BallBeamParams.from_table()
    gamma = p.g / (p.T4 * (p.m * SET_POINT["r_d"] ** 2 + p.T1))
    rows = table_5_1("simulation")
    assert rows["FOSMC"].values["K"] / gamma > 100
    assert rows["ISMC"].values["K"] / gamma > 10 > rows["FTSMC"].values["K"] / gamma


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
    assert sta.keys() == ssta2.keys()                    # one function written two ways: to round-off
    assert all(ssta2[k] == (pytest.approx(v, rel=1e-3, abs=1e-9) if isinstance(v, float) else v)
               for k, v in sta.items())
    assert r["friction"]["parameters"] == dataclasses.asdict(BallBeamFriction.from_table())
    assert r["tora"]["relative_degree"] == 4
    assert r["tora"]["tau_max"] == smclab.models.Tora().params.tau_max          # one limit, from data/
    assert r["parameters"]["u_max"] == r["bounded_inputs"]["u_max"] == scenario("rig")["u_max"]
    assert all(m["max_abs_tau"] <= r["tora"]["tau_max"] for m in r["tora"]["runs"].values() if m["status"] == "ok")


def test_results_show_the_anti_windup_keeping_sigma_at_zero(quick_results):
    runs = quick_results["bounded_inputs"]["runs"]
    plain, aw = runs["ISMC, |u| <= 10"], runs["ISMC anti-windup, |u| <= 10"]
    assert aw["max_abs_sigma"] < 1e-2 < plain["max_abs_sigma"]
    assert aw["max_abs_z"] < plain["max_abs_z"]
