"""Chapter 5: the pieces notebook 05_comparative_study relies on, checked against references
outside the code (integrals done by hand, signals of known frequency, single-plant runs, the
Euler-Lagrange equations), and the notebook's JSON results (run once, shortened)."""

from pathlib import Path

import control as ct
import numpy as np
import pytest
import sympy as sp

import smclab
from smclab import metrics
from smclab import report as rp
from smclab.data import errata
from smclab.gains import table_5_1
from smclab.data import scenario
from smclab import plots
from smclab.gains import gain_set
from smclab.sensors import GaussianNoise, rig_sensor
from smclab.stable import ulp_ensemble
from helpers import euler_lagrange

ROOT = Path(__file__).resolve().parents[1]
NB = ROOT / "notebooks" / "05_comparative_study.ipynb"
LAWS = ("FOSMC", "STA", "ISMC", "FTSMC")


# -- the twin's figures that the notebook prints after "≈" (chaotic: nbval does not compare them) --
def test_the_twin_ftsmc_with_the_robust_differentiator_settles_and_then_chatters_chaotically():
    """Notebook 05, section 3: FTSMC on the twin (implementation row, robust differentiator)
    settles in about 6 s on every run of the ensemble; its steady state differs from run to
    run (so the notebook marks it "≈"), within these tolerances of the committed figures
    (0.30 mm, 4.4e3 1/s, 13, 5): below the 1 mm resolution, and switching between the
    +-10 limits at a good part of the 2 ms samples (2 u_max / Ts = 1e4 1/s at every one)."""
    rig = scenario("rig")
    law = table_5_1("implementation")["FTSMC"].make_law(reference=rig["r_d"])
    sensor = rig_sensor("levant", Ts=rig["Ts"], resolution=rig["position_resolution"], L=(0.5, 1.0))
    res = smclab.simulate(smclab.BallBeam(), law, ulp_ensemble(rig["x0"]), 30.0, Ts=rig["Ts"], sensor=sensor,
                          u_max=10.0, disturbance=lambda t: 0.1 + 0.2 * np.sin(2.0 * t))
    assert all(s.ok for s in res.status)
    band = 2 * rig["position_resolution"] / abs(rig["r_d"] - rig["x0"][0])
    steady = res.t >= res.t[-1] - 5.0
    settle = metrics.settling_time(res.t, res.y, rig["r_d"], band=band)
    error = metrics.steady_state_error(res.t, res.y, rig["r_d"], window=5.0)
    chatter = metrics.chattering_index(res.t, res.u, window=5.0)
    sigma = np.max(np.abs(res.sigma[:, steady]), axis=1)
    assert np.all((5.5 < settle) & (settle < 6.5))
    assert np.all(error < rig["position_resolution"]) and np.median(error) == pytest.approx(0.30e-3, rel=0.3)
    assert np.all((0.25e4 < chatter) & (chatter < 1e4)) and np.median(chatter) == pytest.approx(4.4e3, rel=0.2)
    assert np.median(sigma) == pytest.approx(5.0, rel=0.4)
    assert np.ptp(chatter) > 0.02 * np.median(chatter)          # chaotic indeed: the runs disagree


# -- the energy criterion (5.51) and the chattering frequency ----------------------------
def test_energy_of_a_sine_over_whole_periods_is_a2_T_over_2():
    """int_0^T (a sin wt)^2 dt = a^2 T / 2 over whole periods; the held input's rectangle sum
    over 200 samples a period is exactly that (the sum of sin^2 over N equal steps is N/2)."""
    Ts, a, f, T = 1e-3, 3.0, 5.0, 2.0
    t = np.arange(round(T / Ts) + 1) * Ts
    u = a * np.sin(2 * np.pi * f * t)
    assert metrics.energy(t, u) == pytest.approx(a**2 * T / 2, rel=1e-12)
    assert metrics.energy(t, u, t_end=1.0) == pytest.approx(a**2 * 1.0 / 2, rel=1e-12)
    assert metrics.energy(t, np.vstack([u, 2 * u])) == pytest.approx([a**2 * T / 2, 4 * a**2 * T / 2],
                                                                       rel=1e-12)


def test_dominant_frequency_of_synthetic_chattering_signals():
    """A switching term of known frequency on a slow equivalent control and a trend, with noise:
    Welch's peak is within one frequency bin of it; switching at every sample is Nyquist."""
    Ts, nperseg = 1e-3, 1024
    t = np.arange(8001) * Ts
    rng = np.random.default_rng(0)
    slow = 2.0 + 0.5 * t + 3.0 * np.sin(0.7 * t)
    u = np.vstack([slow + 0.8 * np.sign(np.sin(2 * np.pi * f0 * t)) + 0.05 * rng.standard_normal(t.size)
                   for f0 in (83.0, 170.0)])
    f = metrics.dominant_frequency(t, u, window=4.0, nperseg=nperseg)
    assert np.all(np.abs(f - [83.0, 170.0]) <= 1.0 / (nperseg * Ts))
    every_sample = slow + 0.8 * (-1.0) ** np.arange(t.size)
    assert metrics.dominant_frequency(t, every_sample) == pytest.approx(1 / (2 * Ts))


def test_dominant_frequency_refuses_what_it_cannot_measure():
    t = np.arange(1000) * 1e-3
    with pytest.raises(ValueError, match="NaN"):
        metrics.dominant_frequency(t, np.full(t.size, np.nan))
    with pytest.raises(ValueError, match="leaves 11 samples; needs at least 16"):
        metrics.dominant_frequency(t, np.sin(t), window=0.01)
    with pytest.raises(ValueError, match="evenly spaced"):
        metrics.dominant_frequency(t**2, np.sin(t))
    with pytest.raises(ValueError, match="nperseg = 8 must be an integer >= 16"):
        metrics.dominant_frequency(t, np.sin(t), nperseg=8)


# -- the Monte Carlo's batch ------------------------------------------------------------
def test_per_run_plant_parameters_and_disturbances_reach_each_run():
    """One batch with per-run m, J_m, C_b, disturbance and x1(0) equals, run by run, a single
    simulation of that plant; and the perturbed runs differ from the nominal plant's."""
    nominal = smclab.BallBeam()
    p = nominal.params
    scale = np.array([0.7, 1.0, 1.3])
    batch_params = p.replace(m=p.m * scale, J_m=p.J_m * scale[::-1], C_b=p.C_b * (2 - scale))
    amp, om = np.array([0.0, 0.2, 0.4]), np.array([1.0, 3.0, 5.0])
    x0 = np.zeros((4, 3))
    x0[0] = [0.3, 0.32, 0.35]
    law = table_5_1("simulation")["FOSMC"].make_law(reference=0.22)
    batch = smclab.simulate(smclab.BallBeam(batch_params), law, x0, 1.0, controller_model=nominal,
                            disturbance=lambda t: 0.1 + amp * np.sin(om * t))
    for i in range(3):
        plant_i = smclab.BallBeam(p.replace(m=p.m * scale[i], J_m=p.J_m * scale[::-1][i],
                                            C_b=p.C_b * (2 - scale[i])))
        single = smclab.simulate(plant_i, law, x0[:, i], 1.0, controller_model=nominal,
                                 disturbance=lambda t, i=i: 0.1 + amp[i] * np.sin(om[i] * t))
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(batch.u[i], single.u, rtol=1e-9, atol=1e-9)
    nominal_run = smclab.simulate(nominal, law, x0[:, 0], 1.0, disturbance=lambda t: 0.1 + 0 * t)
    assert np.max(np.abs(batch.u[0] - nominal_run.u)) > 1e-3


def test_measurement_noise_is_seeded():
    law = table_5_1("simulation")["STA"].make_law(reference=0.22)
    x0 = np.array([[0.3, 0.35], [0, 0], [0, 0], [0, 0]], dtype=float)

    def run(seed):
        return smclab.simulate(smclab.BallBeam(), law, x0, 0.3,
                               sensor=GaussianNoise([5e-4, 2e-4], index=[0, 2], seed=seed))

    a, b, c = run(5), run(5), run(6)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)
    assert np.max(np.abs(a.u - c.u)) > 1e-6


# -- the unmatched force on the ball ----------------------------------------------------
def test_a_force_on_the_ball_is_the_state_derivative_F_over_m_T4():
    """Euler-Lagrange with the generalised force F on r: r'' = (m r beta'^2 - m g sin beta + F)/(m T4);
    (4.44) drops the centripetal term, so the force adds F/(m T4) to its x2'."""
    m, g, L, M, T1, T2, T4, F, rho = sp.symbols("m g L M T1 T2 T4 F rho", positive=True)
    r, b, dr, db, ddr, ddb = sp.symbols("r beta dr dbeta ddr ddbeta")
    kinetic = m * T4 * dr**2 / 2 + (m * r**2 + T1) * db**2 / 2
    potential = (m * g * r + L * M * g / 2) * sp.sin(b)
    sol = euler_lagrange(kinetic, potential, [r, b], [dr, db], [ddr, ddb], [F, rho - T2 * db])
    assert sp.simplify(sp.diff(sol[ddr], F) - 1 / (m * T4)) == 0
    sym = smclab.BallBeam().symbolic
    x1, x2, x3, x4 = sym.x
    model = sol[ddr].subs({db: 0, F: 0, r: x1, b: x3})
    names = {s.name: s for s in sym.rhs[1].free_symbols}
    assert sp.simplify(model.subs({g: names["g"], T4: names["T4"]}) - sym.rhs[1]) == 0


@pytest.mark.parametrize("law_name", ["FOSMC", "STA", "ours"])
def test_the_unmatched_force_leaves_the_offset_the_surface_predicts(law_name):
    """At rest under w = (0, w2, 0, 0): xi3 = -w2, so sigma = 0 gives e1 = c3 w2 / c1 (FOSMC, STA)
    and the ISMC manifold (xi4' = rho0 - c2 w2) gives e1 = (k3 - c2) w2 / k1."""
    plant = smclab.BallBeam()
    p = plant.params
    w2 = 0.002 / float(p.m * p.T4)
    rows = table_5_1("simulation")
    if law_name == "ours":
        law = rows["ISMC"].make_law(reference=0.22, k0=smclab.place_gains([-2.0, -2.5, -3.0, -3.5]), K=5.0)
        k1, _, k3, _ = law.k0
        predicted = (k3 - law.c[1]) * w2 / k1
    else:
        law = rows[law_name].make_law(reference=0.22)
        predicted = law.c[2] * w2 / law.c[0]
    res = smclab.simulate(plant, law, [0.3, 0, 0, 0], 8.0, disturbance=0.1,
                          state_disturbance=np.array([0.0, w2, 0.0, 0.0]))
    assert res.ok
    measured = np.mean(res.y[res.t >= 7.0] - 0.22)
    assert measured == pytest.approx(predicted, rel=0.02)
    assert abs(predicted) > 5e-3          # large enough to be seen against the sliding band



def test_the_ismc_offset_under_the_unmatched_force_vanishes_for_c2_equal_to_k3():
    """At rest on ISMC's manifold xi4' = rho0 - c2 w2 and xi3 = -w2, so k1 e1 = (k3 - c2) w2 (by
    hand): the offset vanishes for c2 = k3, a gain of the manifold that moves none of the poles
    (those of K0), while FOSMC's c3 w2 / c1 would need c3 = 0, which its Hurwitz surface
    excludes."""
    plant = smclab.BallBeam()
    p = plant.params
    w2 = 0.002 / float(p.m * p.T4)
    k0 = smclab.place_gains([-2.0, -2.5, -3.0, -3.5])
    offsets = {}
    for c2 in (1.2, float(k0[2])):
        law = smclab.ISMC(c=(1.2, c2, 0.11), k0=k0, K=5.0, reference=0.22)
        res = smclab.simulate(plant, law, [0.3, 0, 0, 0], 8.0, disturbance=0.1,
                              state_disturbance=np.array([0.0, w2, 0.0, 0.0]), backend="numba")
        assert res.ok
        offsets[c2] = np.mean(res.y[res.t >= 7.0] - 0.22)
    assert offsets[1.2] == pytest.approx((k0[2] - 1.2) * w2 / k0[0], rel=0.02)
    assert abs(offsets[float(k0[2])]) < 0.01 * abs(offsets[1.2])


# -- a matched pulse at equal switching gain ----------------------------------------------
def _pulsed(plant, law, x0, t_on, duration, t_end, d, a, Ts=1e-3):
    """One run in pieces, the matched disturbance d + a over [t_on, t_on + duration) and d
    elsewhere: each piece from the last plant and law states of the one before (t0 continues the
    clock)."""
    bounds = [0.0, t_on, t_on + duration, t_end] if t_on > 0 else [0.0, duration, t_end]
    extra = [0.0, a, 0.0] if t_on > 0 else [a, 0.0]
    x, states, t_all, y_all, s_all = np.asarray(x0, dtype=float), {}, [], [], []
    for k, (t_from, t_to) in enumerate(zip(bounds, bounds[1:])):
        piece = law.with_initial_state(**states) if states else law
        res = smclab.simulate(plant, piece, x, t_to - t_from, t0=t_from, Ts=Ts,
                              disturbance=d + extra[k], backend="numba")
        assert res.ok
        last = k == len(bounds) - 2
        t_all.append(res.t if last else res.t[:-1])
        y_all.append(res.y if last else res.y[:-1])
        s_all.append(res.sigma if last else res.sigma[:-1])
        x = res.x[:, -1]
        states = {name: float(np.asarray(v)[-1]) for name, v in res.law_states.items()}
    return np.concatenate(t_all), np.concatenate(y_all), np.concatenate(s_all)


def test_a_pulse_in_the_sliding_phase_moves_the_error_as_the_surface_filters_sigma():
    """Notebook 05, section 7: with the same K a matched pulse above K/|gamma(r_d)| pushes FOSMC's
    and ISMC's sigma off alike; the ball then moves as sigma through 1/P3(s) for FOSMC (sigma =
    P3(d/dt) e1, DC gain 1/c1) and through s/P4(s) for ISMC (sigma' = e4' + K0 e on its integral
    manifold, DC gain 0): python-control's forced response to the reaching law
    sigma' = -K sign(sigma) + gamma(r_d) (d + a) predicts both deviations. ISMC's is the same for
    a pulse at t = 0, where it has no reaching phase to skip either."""
    plant = smclab.BallBeam()
    p = plant.params
    gamma = float(p.g / (p.T4 * (p.m * 0.22**2 + p.T1)))
    K, d, a, t_on, duration, after = float(p.g / (p.T4 * p.T1)) * 0.3 + 0.5, 0.1, 4.0, 6.0, 1.0, 5.0
    c = smclab.place_gains([-2.0, -2.5, -3.0])
    k0 = smclab.place_gains([-2.0, -2.5, -3.0, -3.5])
    laws = {"FOSMC": smclab.FOSMC(c=c, K=K, reference=0.22),
            "ISMC": smclab.ISMC(c=c, k0=k0, K=K, reference=0.22)}
    filters = {"FOSMC": ct.tf([1.0], [1.0, c[2], c[1], c[0]]),
               "ISMC": ct.tf([1.0, 0.0], [1.0, *k0[::-1]])}
    assert ct.dcgain(filters["FOSMC"]) == pytest.approx(1 / c[0])
    assert ct.dcgain(filters["ISMC"]) == 0.0
    assert K < gamma * a
    t = np.arange(round((duration + after) / 1e-3) + 1) * 1e-3
    sigma = np.zeros(t.size)
    for k in range(t.size - 1):
        pushed = d + (a if t[k] < duration else 0.0)
        sigma[k + 1] = sigma[k] + 1e-3 * (-K * np.sign(sigma[k]) - gamma * pushed)
    x0 = [0.399, 0.0, 0.0, 0.0]
    deviation = {}
    for name, law in laws.items():
        ref = smclab.simulate(plant, law, x0, t_on + duration + after, disturbance=d,
                              backend="numba")
        for start in (0.0, t_on):
            tt, y, s = _pulsed(plant, law, x0, start, duration, t_on + duration + after, d, a)
            window = (tt >= start) & (tt <= start + duration + after)
            deviation[name, start] = np.max(np.abs(y[window] - ref.y[window]))
        in_pulse = (tt >= t_on) & (tt < t_on + duration)
        assert np.max(np.abs(s[in_pulse])) == pytest.approx(np.max(np.abs(sigma)), rel=0.05)
        predicted = np.max(np.abs(ct.forced_response(filters[name], t, sigma).outputs))
        assert deviation[name, t_on] == pytest.approx(predicted, rel=0.05), name
    assert deviation["ISMC", 0.0] == pytest.approx(deviation["ISMC", t_on], rel=0.1)
    assert deviation["FOSMC", t_on] > 3 * deviation["ISMC", t_on]


# -- the measures notebook 05 added: chattering amplitude, operations, colours, envelopes ----
def test_chattering_spectrum_gives_the_amplitude_of_tones_squares_and_switching():
    """A tone between bins keeps its amplitude (the Hann lobe is summed), a square wave gives its
    fundamental 4a/pi, switching at every sample its amplitude a at the Nyquist frequency (also
    when it skips a beat now and then, whose power stays there), on a slow equivalent control."""
    Ts = 1e-3
    t = np.arange(8001) * Ts
    slow = 2.0 + 0.5 * t + 3.0 * np.sin(0.7 * t)
    f, a = metrics.chattering_spectrum(t, slow + 0.8 * np.sin(2 * np.pi * 83.3 * t), window=6.0, min_frequency=5.0)
    assert abs(f - 83.3) < 1.0 and a == pytest.approx(0.8, rel=0.01)
    f, a = metrics.chattering_spectrum(t, slow + np.sign(np.sin(2 * np.pi * 50.0 * t + 0.1)), min_frequency=5.0)
    assert abs(f - 50.0) < 1.0 and a == pytest.approx(4 / np.pi, rel=0.02)
    switching = 112.0 * (-1.0) ** np.arange(t.size)
    f, a = metrics.chattering_spectrum(t, slow + switching, min_frequency=5.0)
    assert f == pytest.approx(1 / (2 * Ts)) and a == pytest.approx(112.0, rel=1e-3)
    skipped = switching.copy()
    skipped[::97] *= -1                                           # one sample in 97 of the wrong sign
    f, a = metrics.chattering_spectrum(t, slow + skipped, min_frequency=5.0)
    assert f > 490 and a == pytest.approx(112.0, rel=0.1)
    batch = metrics.chattering_spectrum(t, np.vstack([slow + switching, slow + 0.5 * switching]))
    np.testing.assert_allclose(batch[1], [112.0, 56.0], rtol=1e-3)
    with pytest.raises(ValueError, match="no frequency"):
        metrics.chattering_spectrum(t, slow, min_frequency=600.0)



@pytest.mark.parametrize("period", [4, 8, 16])
def test_a_clipped_square_wave_has_a_spectral_peak_above_its_clip_level(period):
    """A +-a square wave of P samples a period has its fundamental at 4 a / (P sin(pi/P)) (its DFT
    by hand): sqrt(2) a at 4 samples, 4 a / pi for long periods, so an input clipped to +-u_max
    can chatter with an amplitude above it."""
    Ts, a = 2e-3, 10.0
    t = np.arange(15001) * Ts
    u = np.where(np.arange(t.size) % period < period / 2, a, -a)
    f, amplitude = metrics.chattering_spectrum(t, u, window=5.0, min_frequency=5.0)
    assert f == pytest.approx(1 / (period * Ts), rel=0.02)
    assert amplitude == pytest.approx(4 * a / (period * np.sin(np.pi / period)), rel=0.02)
    assert amplitude > a


def _rms(v):
    return np.sqrt(np.mean(np.square(v)))


def test_the_reversed_ismc_row_feeds_the_beam_rate_back_into_its_input_through_k4():
    """ISMC's input is (rho0 - phi - K sign(sigma))/gamma: besides the switching term the rest is
    (rho0 - phi)/gamma. Table 5.1's row in the reading that is Hurwitz puts k4 = 402.98 on xi4, so
    that rest is nearly all k4 xi4/gamma and in phase with the switching, and the input's J over
    the last 5 s exceeds the switching's (K/|gamma|)^2 per second; with k4 = 11 (poles -2 to -3.5)
    the rest is small and J is the switching's."""
    plant = smclab.BallBeam()
    nf = plant.normal_form
    row = table_5_1("simulation", "hurwitz")["ISMC"]
    laws = {"row": row.make_law(reference=0.22),
            "placed": row.make_law(reference=0.22, k0=smclab.place_gains([-2.0, -2.5, -3.0, -3.5]))}
    gamma_rd = abs(float(nf.gamma(np.array([0.22, 0.0, 0.0, 0.0]))))
    found = {}
    for name, law in laws.items():
        res = smclab.simulate(plant, law, [0.399, 0, 0, 0], 12.0,
                              disturbance=smclab.Sinusoid(0.2, 2.0, offset=0.1), backend="numba")
        w = res.t >= 7.0
        g = nf.gamma(res.x[:, w])
        switch = -law.K * np.sign(res.sigma[w]) / g
        rest = res.u[w] - switch
        k4_part = _rms(law.k0[3] * nf.xi(res.x[:, w])[3] / g)
        J_ratio = np.sum(res.u[w] ** 2) * 1e-3 / ((law.K / gamma_rd) ** 2 * 5.0)
        found[name] = (_rms(rest), k4_part, np.corrcoef(rest, switch)[0, 1], J_ratio)
    rest, k4_part, corr, J_ratio = found["row"]
    assert k4_part >= 0.9 * rest and corr > 0.9 and J_ratio > 1.3
    assert found["placed"][0] < 0.2 * rest and found["placed"][3] == pytest.approx(1.0, abs=0.05)


def test_the_switching_of_fosmc_in_simulation_has_the_amplitude_K_over_gamma():
    """Table 5.1's FOSMC switches its input by +-K/|gamma(r_d)| at nearly every sample."""
    plant = smclab.BallBeam()
    law = table_5_1("simulation")["FOSMC"].make_law(reference=0.22)
    res = smclab.simulate(plant, law, [0.399, 0, 0, 0], 8.0, disturbance=smclab.Sinusoid(0.2, 2.0, offset=0.1),
                          backend="numba")
    gamma = abs(float(plant.normal_form.gamma(np.array([0.22, 0.0, 0.0, 0.0]))))
    f, a = metrics.chattering_spectrum(res.t, res.u, window=3.0, min_frequency=5.0)
    assert f > 490 and a == pytest.approx(law.K / gamma, rel=0.1)


def _nominal_loop_settling(k0, e1_0, t_final, band):
    """python-control's initial response of s^4 + k4 s^3 + k3 s^2 + k2 s + k1 from
    e = (e1_0, 0, 0, 0): its settling time into +-band of the step."""
    k1, k2, k3, k4 = k0
    A = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-k1, -k2, -k3, -k4]]
    loop = ct.ss(A, np.zeros((4, 1)), [[1, 0, 0, 0]], 0)
    t = np.arange(round(t_final / 1e-3) + 1) * 1e-3
    e1 = ct.initial_response(loop, t, [e1_0, 0, 0, 0]).outputs
    return float(metrics.settling_time(t, e1, 0.0, band=band))


def test_ismc_settles_when_its_nominal_loop_does_whatever_its_switching_gain():
    """Notebook 05, sections 2 and 6: on its integral manifold ISMC's position error follows the
    linear loop of K0 from t = 0, so its settling time on the nonlinear, sampled, disturbed ball and
    beam is the linear loop's (python-control's initial response), and the switching gain K, which
    only keeps the state on the manifold, leaves it alone. FOSMC with the same surface poles, which
    has a reaching phase, is slowed by a small K."""
    poles = [-2.0, -2.5, -3.0, -3.5]
    k0, c = smclab.place_gains(poles), smclab.place_gains(poles[:3])
    x0 = [0.399, 0.0, 0.0, 0.0]
    predicted = _nominal_loop_settling(k0, x0[0] - 0.22, 15.0, 0.02)

    def settling(law):
        res = smclab.simulate(smclab.BallBeam(), law, x0, 15.0,
                              disturbance=smclab.Sinusoid(0.2, 2.0, offset=0.1), backend="numba")
        return float(metrics.settling_time(res.t, res.y, 0.22, band=0.02))

    ismc = [settling(smclab.ISMC(c=c, k0=k0, K=K, reference=0.22)) for K in (0.3, 5.0)]
    assert ismc == pytest.approx([predicted, predicted], rel=0.01)
    fosmc = [settling(smclab.FOSMC(c=c, K=K, reference=0.22)) for K in (0.3, 5.0)]
    assert fosmc[0] > 1.5 * fosmc[1]


def test_the_printed_ismc_row_settles_when_its_nominal_loop_does():
    """Table 5.1's ISMC simulation row in its Hurwitz reading (K0 reversed) settles only after its
    nominal loop's 41.6 s, which the notebook predicts with python-control; here the 60 s run
    against the same prediction."""
    gs = gain_set("5.1", "ISMC", "simulation").hurwitz_reading()
    law = gs.make_law(reference=0.22)
    res = smclab.simulate(smclab.BallBeam(), law, [0.399, 0, 0, 0], 60.0,
                          disturbance=smclab.Sinusoid(0.2, 2.0, offset=0.1), backend="numba")
    predicted = _nominal_loop_settling(law.k0, 0.179, 60.0, 0.02)
    assert 35.0 < predicted < 50.0
    settled = float(metrics.settling_time(res.t, res.y, 0.22, band=0.02))
    assert settled == pytest.approx(predicted, rel=0.01)


def test_operations_are_counted_from_the_kernel():
    """FOSMC's kernel, written out: sigma = c.e[:3] + e4 (3 products, 2 sums, 1 sum), the known
    part c.e[1:] (5), u = (-known - phi + r_n - K sign(sigma)) / gamma (7): 18 operations; each
    internal state adds its Euler update (2); the ball and beam's canonical form is counted by sympy."""
    rows = table_5_1("simulation")
    assert smclab.flops.law_operations(rows["FOSMC"].make_law(), 4) == 18
    counts = {n: smclab.flops.law_operations(g.make_law(), 4) for n, g in rows.items()}
    assert counts["FOSMC"] < counts["STA"] < counts["ISMC"] < counts["FTSMC"]
    assert smclab.flops.law_operations(rows["FOSMC"].make_law(), 4) + 2 <= counts["ISMC"]
    assert 20 < smclab.flops.canonical_operations(smclab.BallBeam()) < 60
    with pytest.raises(ValueError, match="no kernel"):
        from smclab.laws.printed import PrintedFOSMC
        smclab.flops.law_operations(PrintedFOSMC(c=(1.0, 2.0, 3.0), K=1.0), 4)


def test_a_variant_of_a_law_has_a_colour_of_its_own():
    assert plots.label_color("ISMC (ours)") not in (plots.law_color("ISMC"), None)
    assert plots.label_color("FTSMC (terminal)") not in (plots.law_color("FTSMC"), None)
    colours = [plots.label_color(n) for n in ("FOSMC", "STA", "ISMC", "FTSMC", "ISMC (ours)", "FTSMC (terminal)")]
    assert len(set(colours)) == len(colours)
    assert plots.label_color("ISMC (Table 5.1)") == plots.law_color("ISMC")


def test_the_envelope_keeps_a_switching_signal_readable():
    t = np.arange(1000) * 1e-3
    u = 3.0 + 2.0 * (-1.0) ** np.arange(t.size)
    centre, low, high, mean = plots.envelope(t, u, 0.05)
    assert centre.size == 20 and np.allclose(low, 1.0) and np.allclose(high, 5.0) and np.allclose(mean, 3.0)
    with pytest.raises(ValueError, match="one run"):
        plots.envelope(t, np.vstack([u, u]), 0.05)


def test_a_gain_set_takes_new_columns_and_says_so():
    gs = gain_set("5.1", "STA", "simulation").replace(c1=20.0, k3=4.0, k1=None)
    assert gs.values["c1"] == 20.0 and gs.values["k3"] == 4.0 and gs.values["k1"] == 37.0
    assert gs.reading == "printed; set c1, k3" and gs.make_law().k[2] == 4.0
    rev = gain_set("5.1", "ISMC", "simulation").hurwitz_reading().replace(k1=24.0)
    assert rev.reading == "k reversed; set k1" and rev.values["k4"] == 402.98
    with pytest.raises(ValueError, match="no column"):
        gain_set("5.1", "FOSMC", "simulation").replace(alpha=1.0)
    with pytest.raises(ValueError, match="must be a number"):
        gain_set("5.1", "FOSMC", "simulation").replace(K="5")


# -- the notebook -------------------------------------------------------------------------
QUICK = {"t_sim": 6.0, "window": 2.0, "t_twin": 6.0, "u_max": 20.0, "u_max_sweep": [20.0],
         "mc_runs": 4, "mc_block": 4, "margin_levels": 2, "pulse_levels": 2, "noise_levels": 2,
         "sweep_points": 2, "K_fosmc_override": 10.0, "F_t0": 1.0}
# the same with other gains: FOSMC's switching below the rule's 'severe', ISMC's nominal poles at -4 to -5.5
CHANGED = {**QUICK, "K_fosmc_override": 2.0, "ismc_k0_override": [495.0, 422.75, 134.75, 19.0]}


def test_parameters_cell_follows_the_pattern():
    assert rp.lint_parameters(NB) == []
    declared = rp.notebook_parameters(NB)
    for name in ("Ts_sim", "t_sim", "d_offset", "K_fosmc_override", "fosmc_c_override", "sta_k1_override",
                 "sta_c_override", "K_ismc_override", "ismc_k0_override", "ismc_c_override", "ftsmc_c_override",
                 "ftsmc_alpha_override", "ftsmc_beta_override", "ftsmc_pq_override", "ours_poles", "twin_Ts",
                 "position_step", "u_max", "twin_velocity", "u_max_sweep", "mc_runs", "mc_seed", "margin_range",
                 "mc_d_amplitude", "pulse_range", "noise_range", "F_ball", "fair_poles", "sweep_K_range",
                 "results_path"):
        assert name in declared, name


@pytest.fixture(scope="module")
def quick_results(quick_run):
    return quick_run(NB, QUICK)


METRICS = {"settling_time", "overshoot", "steady_state_error", "final_error", "chattering_amplitude",
           "chattering_frequency", "chattering_index", "beta_chattering", "sigma_0", "sigma_norm", "u_max_abs",
           "u_rms", "u_rms_steady", "J"}
ATTRIBUTES = {"tracking", "settling time", "overshoot", "chattering", "sliding surface convergence",
              "control effort", "energy", "computational complexity"}
VERDICTS = ("supported", "contradicted", "not measurable here", "depends on the setting")


def test_results_hold_metrics_table_5_3_and_both_velocity_estimates_per_law(quick_results):
    laws = quick_results["laws"]
    assert set(laws) == {*LAWS, "ISMC (ours)"}
    for name, entry in laws.items():
        for e in (entry["simulation"], entry["twin"], entry["twin"]["other_velocity_estimate"]):
            if e["status"] == "ok":
                assert METRICS <= set(e), name
            cells = e["table_5_3"]
            assert set(cells) == ATTRIBUTES, name
            for cell in cells.values():
                assert {"thesis", "agrees", "certain"} <= set(cell) and isinstance(cell["agrees"], bool)
        assert entry["twin"]["velocity_estimate"] in ("backward", "levant")
        for mc in entry["twin"]["monte_carlo"].values():
            assert mc["proportion"]["n"] == QUICK["mc_runs"] and 0 <= mc["proportion"]["k"] <= QUICK["mc_runs"]
    assert laws["FOSMC"]["simulation"]["table_5_3"]["computational complexity"]["thesis"] == "low"
    twin = quick_results["twin_setting"]
    assert {twin["used"], twin["other"]} == {"backward", "levant"} and twin["chosen_by"] == "rig description"
    assert all(len(v) == 7 for v in twin["descriptions"].values())


def test_results_hold_each_margin_with_its_interval_and_the_trade_off_points(quick_results):
    r = quick_results["robustness"]
    assert len(r["margins"]) == 9
    for key, kinds in r["margins"].items():
        for kind in ("parametric", "pulse", "noise"):
            m = kinds[kind]
            assert m["low"] <= m["level"] <= m["high"], (key, kind)
            assert len(m["proportions"]) == (QUICK["margin_levels"] if kind == "parametric" else
                                             QUICK[f"{kind}_levels"])
        assert kinds["mass"]["n"] == QUICK["mc_runs"]
    points = quick_results["tradeoff"]["points"]
    assert set(points) == {"FOSMC", "STA", "ISMC", "FTSMC (terminal)"}
    for pts in points.values():
        assert [p["sweep"] for p in pts] == ["K"] * QUICK["sweep_points"] + ["Ts"] * 4
    assert set(quick_results["which_law"]) == {"Table 5.1 gains", "shared poles"}


def test_results_follow_the_parameters(quick_results):
    """u_max bounds the twin's input and J; K/|gamma| sets FOSMC's switching in simulation."""
    p = smclab.BallBeamParams.from_table()
    for name, entry in quick_results["laws"].items():
        for twin in (entry["twin"], entry["twin"]["other_velocity_estimate"]):
            if twin["status"] == "ok":
                assert twin["u_max_abs"] <= QUICK["u_max"] + 1e-12
                assert twin["J"] <= QUICK["u_max"]**2 * QUICK["t_twin"] + 1e-9
    fos = quick_results["laws"]["FOSMC"]["simulation"]
    gamma_at_rd = p.g / (p.T4 * (p.m * 0.22**2 + p.T1))
    # at most the switching term, and most of it: the input switches at nearly every sample
    assert 0.7 <= fos["chattering_amplitude"] / (QUICK["K_fosmc_override"] / gamma_at_rd) <= 1.05
    assert fos["chattering_frequency"] == pytest.approx(1 / (2 * quick_results["parameters"]["Ts_sim"]), rel=0.05)


def test_results_hold_the_printed_failures_the_comparisons_and_the_errata(quick_results):
    r = quick_results
    assert len(r["printed_runs"]) == 5 and not any(s == "ok" for s in r["printed_runs"].values())
    assert r["gains"]["simulation/ISMC"]["Hurwitz as printed"] is False
    assert r["gains"]["implementation/FOSMC"]["reading used"] == "c reversed"
    assert r["ismc_orderings"]["hurwitz"] == 10 and r["ismc_orderings"]["of"] == 24
    assert r["ismc_orderings"]["best_slowest_pole"] == pytest.approx(-0.31, abs=0.01)
    assert set(r["operations"]["laws"]) == set(r["laws"]) and all(v > 0 for v in r["operations"]["laws"].values())
    assert set(r["fair_comparison"]["ranking_survives"]) == {"settling", "overshoot", "chattering", "sigma/c",
                                                              "rms u", "J"}
    assert len(r["claims"]) >= 20
    for c in r["claims"]:
        assert {"claim", "where", "rule", "evidence", "verdict", "verdicts"} <= set(c)
        assert c["verdict"].startswith(VERDICTS), c
        for v in c["verdicts"].values():
            assert v.startswith(VERDICTS[:3]), c
    rig = [c for c in r["claims"] if c["where"].startswith("5.5")]
    assert rig and all(set(c["verdicts"]) == {"backward", "levant"} for c in rig)
    known = {e["id"]: e for e in errata()}
    ids = {e["id"] for e in r["errata_chapter5"]}
    assert {f"E{i}" for i in (*range(38, 47), 59, 60)} <= ids <= set(known)
    assert r["energy"]["J"]["thesis"]["ISMC"] == pytest.approx(2.3461e4)
    assert "_about" in r and r["_about"]["settling_time"]["unit"] == "s"



def test_the_rig_descriptions_that_chose_the_velocity_estimate_say_so(quick_results):
    """The twin's velocity estimate is the one under which more of Section 5.5's descriptions hold:
    those that hold under one estimate only decided it, and exactly their rows in the claims table
    say they are no evidence."""
    twin = quick_results["twin_setting"]
    descriptions = twin["descriptions"]
    differ = [a["description"] for a, b in zip(descriptions["backward"], descriptions["levant"])
              if a["holds"] != b["holds"]]
    assert twin["decided_by"] == differ
    rules = {d["description"] for d in descriptions["levant"]}
    rows = [c for c in quick_results["claims"]
            if c["rule"] in rules or c["claim"].startswith("the four rig results")]
    assert len(rows) == len(rules)
    for row in rows:
        split = row["verdicts"]["backward"] != row["verdicts"]["levant"]
        assert ("helped choose" in row["caveat"]) == split, row["claim"]


def test_the_parametric_rows_say_their_draws_stay_in_the_input_channel(quick_results):
    """m, J_m and C_b enter (4.44) only in x4' (sympy: the model's first three rows hold none of
    m, T1, T2, which carry J_m and C_b), where a sliding law is invariant on its surface: the
    robustness rows built on these draws say that they do not test Remark 5.4's order reduction,
    and name a law that fails on the nominal plant."""
    rhs = smclab.BallBeam().symbolic.rhs
    assert not any({"m", "T1", "T2"} & {s.name for s in r.free_symbols} for r in rhs[:3])
    assert {"m", "T1", "T2"} <= {s.name for s in rhs[3].free_symbols}
    margins = quick_results["robustness"]["margins"]
    for start in ("in robustness enhancement", "ISMC is sensitive"):
        row = next(c for c in quick_results["claims"] if c["claim"].startswith(start))
        assert "input channel only" in row["caveat"] and "order-reduction" in row["caveat"]
        nominal = margins["Table 5.1 gains/ISMC"]["parametric"]["proportions"][0]
        named = "ISMC misses the specification on the nominal plant" in row["caveat"]
        assert named == (nominal["estimate"] < 0.95)


def test_the_pulse_mechanism_is_written_from_the_filters_of_the_surfaces(quick_results):
    """The sentence on why ISMC keeps the ball under a pulse names the DC gains of the error's
    filters: 1/c1 of FOSMC's surface s^3 + c3 s^2 + c2 s + c1 with roots -2, -2.5, -3 (c1 = 15, by
    Vieta), and 0 for ISMC's s/P4(s); its predicted deviations are those the results hold."""
    found = quick_results["findings"]["pulse_mechanism"]
    assert f"{1 / (2.0 * 2.5 * 3.0):.3g} m" in found["text"]
    assert "DC gain 0" in found["text"] and "python-control" in found["text"]
    predicted = quick_results["pulse_mechanism"]["predicted"]
    assert ", ".join(f"{1e3 * v:.1f}" for v in predicted["FOSMC"]) in found["text"]
    # the deviation FOSMC's filter predicts exceeds ISMC's, as the DC gains say
    assert all(f > i for f, i in zip(predicted["FOSMC"], predicted["ISMC"]))


def _verdict(results, claim, setting="Table 5.1 gains"):
    row = next(c for c in results["claims"] if c["claim"].startswith(claim))
    return row["verdicts"][setting]


@pytest.fixture(scope="module")
def changed_results(quick_run):
    return quick_run(NB, CHANGED)


def test_other_gains_change_the_verdicts_they_should(quick_results, changed_results):
    """The verdicts are computed: lowering FOSMC's K below the rule's 'severe' chattering makes
    'FOSMC suffers from a substantial magnitude of chattering' contradicted, and nominal ISMC
    gains with poles at -4 to -5.5 make 'ISMC's tracking is very fast' supported (short runs)."""
    changed = changed_results
    fos = (quick_results["laws"]["FOSMC"]["simulation"], changed["laws"]["FOSMC"]["simulation"])
    severe = quick_results["rules"]["table_5_3"]["chatter_moderate"]
    assert fos[0]["chattering_amplitude"] >= severe > fos[1]["chattering_amplitude"]
    assert _verdict(quick_results, "FOSMC suffers") == "supported"
    assert _verdict(changed, "FOSMC suffers") == "contradicted"
    settle = {n: changed["laws"][n]["simulation"]["settling_time"] for n in ("ISMC", "FOSMC", "STA")}
    settle = {n: np.inf if v is None else v for n, v in settle.items()}     # JSON writes "never" as null
    assert settle["ISMC"] < min(settle["FOSMC"], settle["STA"])
    assert _verdict(quick_results, "ISMC's tracking is very fast") == "contradicted"
    assert _verdict(changed, "ISMC's tracking is very fast") == "supported"
    assert changed["gains"]["simulation/ISMC"]["reading used"] == "k reversed; set k1, k2, k3, k4"


def _settling(results, name):
    value = results["laws"][name]["simulation"]["settling_time"]
    return np.inf if value is None else value           # JSON writes "never" as null


def test_other_gains_rewrite_the_findings_as_their_numbers_say(quick_results, changed_results):
    """The sentences of notebook 05 are written from its numbers: with other gains (FOSMC's K,
    ISMC's K0) the findings in the JSON change where those numbers do, say what the numbers say,
    and stay as they were where they do not depend on the gains changed (the fair set's
    trade-offs, the twin, the pulse at equal K)."""
    p = smclab.BallBeamParams.from_table()
    gamma = p.g / (p.T4 * (p.m * 0.22**2 + p.T1))
    printed = gain_set("5.1", "ISMC", "simulation").hurwitz_reading().values
    printed_k0 = [printed[k] for k in ("k1", "k2", "k3", "k4")]
    runs = ((quick_results, QUICK["K_fosmc_override"], printed_k0),
            (changed_results, CHANGED["K_fosmc_override"], CHANGED["ismc_k0_override"]))
    for results, K, k0 in runs:
        found = results["findings"]
        assert all(set(f) == {"text", "holds", "rule"} for f in found.values())
        # the nominal loop's slowest pole (numpy's roots) in the sentence on the gains
        slowest = max(np.roots([1.0, k0[3], k0[2], k0[1], k0[0]]).real)
        assert f"(the reading used: {slowest:.2f} 1/s)" in found["gains"]["text"]
        # ISMC the slowest of the five laws exactly when the sentence says so; its settling time is
        # the nominal loop's
        settle = {n: _settling(results, n) for n in results["laws"]}
        slowest_law = settle["ISMC"] >= max(v for n, v in settle.items() if n != "ISMC")
        assert ("is the slowest law" in found["ismc_speed"]["text"]) == slowest_law
        if np.isfinite(settle["ISMC"]):
            assert f"it settles in {settle['ISMC']:.3g} s" in found["ismc_speed"]["text"]
            loop = _nominal_loop_settling(k0, 0.179, 15.0, 0.02)
            assert settle["ISMC"] == pytest.approx(loop, rel=0.01)
        else:
            assert f"not settled in {QUICK['t_sim']:g} s" in found["ismc_speed"]["text"]
        # FOSMC's switching gain, its predicted amplitude and its word, as the figures give them
        assert f"FOSMC ($K$ = {K:g})" in found["simulation_signals"]["text"]
        assert f"= {K / gamma:.3g}" in found["simulation_signals"]["text"]
        word = results["laws"]["FOSMC"]["simulation"]["table_5_3"]["chattering"]["word"]
        fosmc = f"$K$ = {K:g} is {word} ("
        matches = found["comparison"]["text"].split("**What differs")[0]
        assert fosmc in matches and (fosmc in matches.split("**not**")[0]) == (word == "severe")
    q, c = quick_results["findings"], changed_results["findings"]
    assert "is the slowest law" in q["ismc_speed"]["text"]
    assert "is not the slowest law" in c["ismc_speed"]["text"]
    assert "is severe (" in q["comparison"]["text"]
    assert "is severe (" not in c["comparison"]["text"]
    for unchanged in ("tradeoffs", "twin", "pulse_mechanism"):
        assert q[unchanged] == c[unchanged]

