"""Metrics on responses whose values are known in closed form."""

import numpy as np
import pytest

import smclab
from smclab import metrics
from smclab.metric_registry import Metric, Registry, Response, signal_units


T = np.linspace(0, 20, 200001)


def test_first_order_step():
    y = 1 - np.exp(-T)                          # tau = 1
    assert metrics.settling_time(T, y, 1.0) == pytest.approx(np.log(50), abs=1e-3)
    assert metrics.rise_time(T, y, 1.0) == pytest.approx(np.log(9), abs=1e-3)
    assert metrics.overshoot(T, y, 1.0) == 0.0
    assert metrics.iae(T, y - 1) == pytest.approx(1 - np.exp(-20), rel=1e-6)
    assert metrics.ise(T, y - 1) == pytest.approx(0.5 * (1 - np.exp(-40)), rel=1e-6)


def test_overshoot_of_a_run_that_starts_at_its_target_is_nan_without_a_warning():
    """No step, no percentage: a batch where one run starts at the set point gives NaN
    there (quietly: a sweep over initial states meets it) and the others their value."""
    import warnings

    y = np.vstack([np.full(T.size, 0.22), 0.22 + 0.18 * np.exp(-T) * np.cos(5 * T)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        values = metrics.overshoot(T, y, 0.22)
    assert np.isnan(values[0])
    # the second run starts 0.18 m above and is lowest where tan(5t) = -1/5
    t_min = (np.pi - np.arctan(1 / 5)) / 5
    assert values[1] == pytest.approx(100 * np.exp(-t_min) * abs(np.cos(5 * t_min)), rel=1e-6)


def test_underdamped_second_order_overshoot():
    zeta, wn = 0.3, 2.0
    wd = wn * np.sqrt(1 - zeta ** 2)
    y = 1 - np.exp(-zeta * wn * T) * (np.cos(wd * T) + zeta / np.sqrt(1 - zeta ** 2)
                                      * np.sin(wd * T))
    expected = 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta ** 2))
    assert metrics.overshoot(T, y, 1.0) == pytest.approx(expected, rel=1e-4)


def test_decreasing_step_like_the_ball_from_040_to_022():
    y = 0.22 + 0.18 * np.exp(-T) * np.cos(3 * T)
    # lowest where tan(3t) = -1/3, below the target by exp(-t) |cos 3t| of the 0.18 step
    t_min = (np.pi - np.arctan(1 / 3)) / 3
    assert metrics.overshoot(T, y, 0.22) == pytest.approx(
        100 * np.exp(-t_min) * abs(np.cos(3 * t_min)), rel=1e-6)
    assert metrics.settling_time(T, y, 0.22) < 5


def test_never_settles_is_inf_not_nan():
    y = np.sin(T)
    assert metrics.settling_time(T, y, 0.0, y0=1.0) == np.inf
    assert metrics.rise_time(T, 0 * T, 1.0) == np.inf


def test_energy_of_held_input_is_exact():
    t = np.arange(0, 15.001, 0.001)
    u = np.where(t < 5, 2.0, -1.0)
    assert metrics.energy(t, u) == pytest.approx(4 * 5 + 1 * 10, rel=1e-9)
    assert metrics.energy(t, u, t_end=5.0) == pytest.approx(20, rel=1e-9)


def test_chattering_index_of_a_switching_signal():
    Ts, K = 1e-3, 3.0
    t = np.arange(0, 2 + Ts / 2, Ts)
    u = K * (-1.0) ** np.arange(t.size)      # +-K every sample
    assert metrics.chattering_index(t, u) == pytest.approx(2 * K / Ts, rel=1e-3)
    assert metrics.chattering_index(t, 0.5 * t) == pytest.approx(0.5)


def test_batch_axis_and_nan_refused():
    y = np.vstack([1 - np.exp(-T), 1 - np.exp(-2 * T)])
    st = metrics.settling_time(T, y, 1.0)
    assert st.shape == (2,) and st[1] == pytest.approx(np.log(50) / 2, abs=1e-3)
    with pytest.raises(ValueError, match="NaN: the run was stopped"):
        metrics.energy(T, np.r_[np.ones(10), np.nan * np.ones(T.size - 10)])


def test_tracking_metrics_of_a_simulation():
    law = smclab.PolePlacement.from_poles([-2, -2.5, -3, -3.5], reference=0.22)
    res = smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 10.0)
    m = metrics.tracking_metrics(res)
    assert set(m) == {"settling_time", "rise_time", "overshoot", "steady_state_error",
                      "iae", "energy", "chattering_index", "max_abs_sigma"}
    assert 0 < m["rise_time"] < m["settling_time"] < 10
    assert m["steady_state_error"] < 1e-4


def test_chattering_peak_to_peak_of_a_switching_signal_on_a_slow_trend():
    t = np.arange(0, 5 + 1e-9, 1e-3)
    u = 0.3 * np.sin(0.5 * t) + 0.07 * (-1.0) ** np.arange(t.size)    # +-0.07: 0.14 peak to peak
    assert metrics.chattering_peak_to_peak(t, u) == pytest.approx(0.14, rel=0.02)
    assert metrics.chattering_peak_to_peak(t, 0.3 * np.sin(0.5 * t)) < 2e-4


def test_chattering_peak_to_peak_of_a_sinusoid_is_its_1_to_99_percent_range():
    """The samples of A sin(theta), theta uniform, have the arcsine distribution: its q-th
    quantile is A sin(pi (q - 1/2)), so the 1-99 % range is 2 A cos(0.01 pi). The 0.1 s
    moving average spans 5 periods of 50 Hz (it removes the tone) and follows the slow trend."""
    t = np.arange(0, 4 + 1e-9, 1e-4)
    A = 0.2
    u = 0.3 * np.sin(0.5 * t) + A * np.sin(2 * np.pi * 50.0 * t + 0.1)
    assert metrics.chattering_peak_to_peak(t, u, window=2.0) == pytest.approx(
        2 * A * np.cos(0.01 * np.pi), rel=1e-3)


def test_harmonic_fit_recovers_gain_and_lag():
    t = np.linspace(0, 20, 4001)
    amp, phase, offset = metrics.harmonic_fit(t, 0.2 + 0.134 * np.sin(t - 0.95), 1.0)
    assert (amp, phase, offset) == pytest.approx((0.134, -0.95, 0.2), rel=1e-9)


def test_piecewise_metrics_per_step():
    law = smclab.PolePlacement.from_poles([-2, -2.5, -3, -3.5],
                                          reference=smclab.Piecewise([0, 8], [0.25, 0.15]))
    res = smclab.simulate(smclab.BallBeam(), law, [0.3, 0, 0, 0], 16.0)
    steps = metrics.piecewise_metrics(res, [0, 8], [0.25, 0.15])
    assert [s["to"] for s in steps] == [0.25, 0.15]
    assert steps[0]["from"] == pytest.approx(0.3) and steps[1]["from"] == pytest.approx(0.25, abs=1e-3)
    # the nominal loop is linear: both steps settle in the same time
    assert steps[0]["settling_time"] == pytest.approx(steps[1]["settling_time"], abs=0.05)
    assert all(s["steady_state_error"] < 1e-3 for s in steps)


# -- the registry ------------------------------------------------------------------------
def _response(t, u, window):
    """A Response of the input `u` alone (the other signals zero)."""
    zero = np.zeros_like(u)
    return Response(t, zero, u, zero, np.zeros_like(t), 0.0, window)


def test_the_chattering_amplitude_is_the_spectral_peak_above_the_floor():
    """A square wave of amplitude a sampled N times a period has a fundamental of amplitude
    4 a / (N sin(pi / N)) (its discrete Fourier series; 4 a / pi as N grows); under it, a
    larger tone below CHATTER_MIN_FREQUENCY is not chattering."""
    t = np.arange(0, 6 + 1e-9, 1e-3)
    slow = 0.4 * np.sin(2 * np.pi * 1.5 * t)                      # 1.5 Hz, below the floor
    square = 0.3 * np.sign(np.sin(2 * np.pi * 50.0 * t + 0.1))
    tone = 0.8 * np.sin(2 * np.pi * 83.3 * t)
    assert metrics.CHATTER_MIN_FREQUENCY > 1.5
    r = _response(t, np.vstack([slow + square, slow + tone]), window=4.0)
    values = metrics.measure(r, ["chattering_amplitude", "chattering_frequency"])
    N = 20                                                        # 50 Hz at 1 kHz
    np.testing.assert_allclose(values["chattering_amplitude"],
                               [4 * 0.3 / (N * np.sin(np.pi / N)), 0.8], rtol=1e-3)
    np.testing.assert_allclose(values["chattering_frequency"], [50.0, 83.3], atol=1.0)
    one = metrics.measure(r.run(0), ["chattering_amplitude"])
    assert one == {"chattering_amplitude": values["chattering_amplitude"][0]}


def test_a_window_that_cannot_show_chattering_gives_nan():
    t = np.arange(0, 1 + 1e-9, 1e-3)
    u = np.sin(2 * np.pi * 50.0 * t)
    short = metrics.measure(_response(t, u, window=0.01), ["chattering_amplitude"])
    assert np.isnan(short["chattering_amplitude"])                 # 11 samples, fewer than 16
    slow = np.arange(0, 2 + 1e-9, 5e-3)                           # Nyquist 100 Hz
    coarse = np.arange(0, 10 + 1e-9, 0.1)                         # Nyquist 5 Hz, at the floor
    assert np.isfinite(metrics.measure(_response(slow, np.sin(2 * np.pi * 50 * slow), 1.0),
                                       ["chattering_amplitude"])["chattering_amplitude"])
    assert np.isnan(metrics.measure(_response(coarse, np.sin(coarse), 5.0),
                                    ["chattering_amplitude"])["chattering_amplitude"])


def test_measure_of_a_batch_gives_each_run_its_single_run_values_and_nan_when_stopped():
    law = smclab.PolePlacement.from_poles([-2, -2.5, -3, -3.5], reference=0.22)
    x0 = np.array([[0.4, 0.3, 0.39], [0, 0, 1.0], [0, 0, 0], [0, 0, 0]])  # the last leaves the beam
    batch = smclab.simulate(smclab.BallBeam(), law, x0, 4.0)
    assert list(batch.ok) == [True, True, False]
    names = list(metrics.METRICS)
    values = metrics.measure(batch, names, window=1.0)
    for i in (0, 1):
        # the run alone, cut out of the batch (a simulate call of its own may differ in
        # the last bits: the batched arithmetic is the simulator's)
        expected = metrics.measure(batch.run(i), names, window=1.0)
        for name in names:
            assert values[name][i] == expected[name], name
    assert all(np.isnan(values[name][2]) for name in names)


def test_tracking_metrics_is_the_registry_table_of_one_run():
    law = smclab.PolePlacement.from_poles([-2, -2.5, -3, -3.5], reference=0.22)
    res = smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 6.0)
    table = metrics.tracking_metrics(res, window=1.0)
    values = metrics.measure(res, metrics.METRICS.applying("run"), window=1.0)
    assert table == values                  # the registry's names, nothing renamed
    # the functions of arrays, called as a user would
    t, y, u = res.t, res.y, res.u
    assert table["overshoot"] == metrics.overshoot(t, y, 0.22)
    assert table["max_abs_sigma"] == metrics.sigma_accuracy(t, res.sigma, window=1.0)
    assert table["chattering_index"] == metrics.chattering_index(t, u, window=1.0)


def test_every_unit_is_written_in_the_signals_units():
    # the ball's position r in m, its input rho; sigma ~ e4, the third derivative of r's
    # error (relative degree 4)
    units = signal_units(smclab.BallBeam(), smclab.FOSMC(c=(80.0, 48.0, 24.0), K=50.0))
    assert units == {"y": "m", "u": "rho", "sigma": "m/s^3"}
    assert signal_units(smclab.Pendulum(), smclab.FOSMC(c=(2.0,), K=5.0))["sigma"] == "rad/s"
    expected = {"settling_time": "s", "overshoot": "%", "steady_state_error": "m",
                "iae": "m s", "energy": "rho^2 s", "chattering_index": "rho/s",
                "chattering_amplitude": "rho", "chattering_frequency": "Hz",
                "max_abs_sigma": "m/s^3"}
    assert {k: metrics.METRICS[k].units_for(units) for k in expected} == expected


def test_the_registry_refuses_what_it_cannot_hold():
    entry = metrics.METRICS["energy"]
    with pytest.raises(ValueError, match="'energy' is given twice"):
        Registry(entry, entry)
    with pytest.raises(ValueError, match=r"names \['w'\]"):
        Metric("x", "{w}^2", "x", "x", lambda r: 0.0, {"batch"})
    with pytest.raises(ValueError, match=r"applies = \['grid'\]"):
        Metric("x", "s", "x", "x", lambda r: 0.0, {"grid"})
    res = smclab.simulate(smclab.BallBeam(), smclab.PolePlacement.from_poles(
        [-2, -2.5, -3, -3.5], reference=0.22), [0.4, 0, 0, 0], 1.0)
    with pytest.raises(ValueError, match=r"measure: no metric \['energie'\]; the metrics are "
                                         r"\['settling_time'"):
        metrics.measure(res, ["energie"])


def test_the_measures_of_every_sample_refuse_a_decimated_input():
    law = smclab.PolePlacement.from_poles([-2, -2.5, -3, -3.5], reference=0.22)
    full = smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 2.0)
    decimated = smclab.simulate(smclab.BallBeam(), law, [0.4, 0, 0, 0], 2.0, record_every=10)
    # the energy and the chattering index come from the sums of every sample
    both = [metrics.measure(res, ["energy", "chattering_index"], window=0.5)
            for res in (full, decimated)]
    assert both[1] == pytest.approx(both[0], rel=1e-12)
    for name in ("chattering_amplitude", "chattering_peak_to_peak"):
        with pytest.raises(ValueError, match=rf"{name}: u was recorded every 10 samples"):
            metrics.measure(decimated, [name])
