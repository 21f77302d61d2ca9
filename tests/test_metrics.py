"""Metrics on responses whose values are known in closed form."""

import numpy as np
import pytest

import smclab
from smclab import metrics


T = np.linspace(0, 20, 200001)


def test_first_order_step():
    y = 1 - np.exp(-T)                          # tau = 1
    assert metrics.settling_time(T, y, 1.0) == pytest.approx(np.log(50), abs=1e-3)
    assert metrics.rise_time(T, y, 1.0) == pytest.approx(np.log(9), abs=1e-3)
    assert metrics.overshoot(T, y, 1.0) == 0.0
    assert metrics.iae(T, y - 1) == pytest.approx(1 - np.exp(-20), rel=1e-6)
    assert metrics.ise(T, y - 1) == pytest.approx(0.5 * (1 - np.exp(-40)), rel=1e-6)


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
    assert set(m) == {"settling_time", "rise_time", "overshoot_pct", "steady_state_error",
                      "iae", "energy", "chattering_index", "sigma_accuracy"}
    assert 0 < m["rise_time"] < m["settling_time"] < 10
    assert m["steady_state_error"] < 1e-4


def test_chattering_amplitude_of_a_switching_signal_on_a_slow_trend():
    t = np.arange(0, 5 + 1e-9, 1e-3)
    u = 0.3 * np.sin(0.5 * t) + 0.07 * (-1.0) ** np.arange(t.size)
    assert metrics.chattering_amplitude(t, u) == pytest.approx(0.07, rel=0.02)
    assert metrics.chattering_amplitude(t, 0.3 * np.sin(0.5 * t)) < 1e-4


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
