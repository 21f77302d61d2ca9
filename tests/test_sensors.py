"""The rig's measurement chain (smclab.sensors) against facts known outside the code:
the grid of a quantiser, the Taylor error of a backward difference, the accuracy
Levant (1998) proves for his robust exact differentiator, and what simulate feeds
the controller."""

import numpy as np
import pytest

import smclab
from smclab.data import scenario
from smclab.gains import gain_set
from smclab.sensors import (BackwardDifference, Chain, ExactState, GaussianNoise,
                            LevantDifferentiator, Quantizer, add_noise, backward_difference,
                            first_velocity, levant_update, quantize, rig_sensor)

RIG = scenario("rig")


def run_sensor(sensor, t, x):
    """Feed x[..., k] (time last) to the sensor at the times t, carrying its state; stack the outputs."""
    state = sensor.initial_state(t[0], x[..., 0])
    out = []
    for k, tk in enumerate(t):
        y, state = sensor.measure(tk, state, x[..., k])
        out.append(y)
    return np.stack(out, axis=-1)


def measure_once(sensor, x):
    return sensor.measure(0.0, sensor.initial_state(0.0, x), x)[0]


def sine_state(t, amplitude=0.05, omega=2.0, offset=0.2):
    """(r, r', beta, beta') with r a sine: |r''| <= amplitude omega^2."""
    x = np.zeros((4, t.size))
    x[0] = offset + amplitude * np.sin(omega * t)
    x[1] = amplitude * omega * np.cos(omega * t)
    return x


# -- quantiser ------------------------------------------------------------------------
def test_quantised_position_lies_on_the_rig_grid(rng):
    q = RIG["position_resolution"]
    x = np.vstack([rng.uniform(0, 0.4, 500), rng.normal(size=(3, 500))])
    y = measure_once(Quantizer(q), x)
    grid = y[0] / q
    np.testing.assert_allclose(grid, np.round(grid), atol=1e-9)     # multiples of 1 mm
    assert np.max(np.abs(y[0] - x[0])) <= q / 2 + 1e-15           # error at most q/2
    np.testing.assert_array_equal(y[1:], x[1:])                    # other states untouched
    assert y.shape == x.shape and not np.shares_memory(x, y)


def test_quantiser_of_several_components_and_single_state():
    y = measure_once(Quantizer([1e-3, 0.01], index=(0, 2)), np.array([0.12345, 1.0, 0.0567, 2.0]))
    np.testing.assert_allclose(y, [0.123, 1.0, 0.06, 2.0])


@pytest.mark.parametrize("make, message", [
    (lambda: Quantizer(0.0), "step = 0.0 must be positive"),
    (lambda: Quantizer(np.nan), "step = nan must be finite"),
    (lambda: Quantizer([1e-3, 1e-3], index=0), "one value per index"),
    (lambda: Quantizer(1e-3, index=-1), "indices >= 0"),
    (lambda: Quantizer(1e-3, index=(0, 0)), "repeats a state index"),
    (lambda: BackwardDifference(0.0), "Ts = 0.0 must be positive"),
    (lambda: BackwardDifference(1e-3, pairs=((0, 0),)), "distinct state indices"),
    (lambda: BackwardDifference(1e-3, initial="last"), "initial = 'last'"),
    (lambda: LevantDifferentiator(1e-3, L=-1.0), "L = -1.0 must be positive"),
    (lambda: LevantDifferentiator(1e-3, L=(1.0, 2.0, 3.0)), "one value per pair"),
    (lambda: LevantDifferentiator(1e-3, L=1.0, lambdas=(1.5,)), "two positive numbers"),
    (lambda: GaussianNoise(-1.0), "std = -1.0 must be >= 0"),
    (lambda: Chain(), "at least one stage"),
    (lambda: rig_sensor("simulink", Ts=1e-3, resolution=1e-3), "velocity = 'simulink'"),
])
def test_bad_arguments_raise_naming_the_argument(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_type_errors():
    with pytest.raises(TypeError, match="Ts = '2ms' must be a number"):
        BackwardDifference("2ms")
    with pytest.raises(TypeError, match="is not a Sensor"):
        Chain(Quantizer(1e-3), "derivative")
    with pytest.raises(TypeError, match="seed = 1.5 must be an integer"):
        GaussianNoise(0.1, seed=1.5)


def test_state_too_short_is_refused():
    with pytest.raises(ValueError, match="uses state index 3, but the state has only 2"):
        measure_once(BackwardDifference(1e-3), np.zeros(2))


# -- backward difference --------------------------------------------------------------
def test_backward_difference_of_a_ramp_is_its_slope():
    Ts, v = 2e-3, 0.037
    t = np.arange(0, 1, Ts)
    x = np.zeros((4, t.size))
    x[0] = 0.1 + v * t
    x[2] = -0.3 + 2 * v * t
    y = run_sensor(BackwardDifference(Ts), t, x)
    assert y[1, 0] == 0.0 and y[3, 0] == 0.0                  # Simulink's block starts at 0
    np.testing.assert_allclose(y[1, 1:], v, rtol=1e-9)
    np.testing.assert_allclose(y[3, 1:], 2 * v, rtol=1e-9)
    exact = run_sensor(BackwardDifference(Ts, initial="exact"), t, x + np.array([[0], [v], [0], [0]]))
    assert exact[1, 0] == pytest.approx(v)


def test_backward_difference_of_a_sine_has_error_order_Ts():
    """Taylor: (p(t) - p(t - Ts))/Ts = p'(t) - Ts/2 p''(t) + O(Ts^2)."""
    A, w = 0.05, 2.0
    errors = []
    for Ts in (4e-3, 2e-3, 1e-3):
        t = np.arange(0, 5, Ts)
        x = sine_state(t, A, w)
        y = run_sensor(BackwardDifference(Ts, pairs=((0, 1),)), t, x)
        err = np.max(np.abs(y[1, 1:] - x[1, 1:]))
        assert err <= Ts / 2 * A * w**2 * 1.01
        errors.append(err)
    assert errors[0] / errors[1] == pytest.approx(2, rel=0.05)
    assert errors[1] / errors[2] == pytest.approx(2, rel=0.05)


def test_backward_difference_of_a_quantised_signal_spikes_by_q_over_Ts():
    Ts, q = RIG["Ts"], RIG["position_resolution"]
    t = np.arange(0, 2, Ts)
    x = sine_state(t, 0.02, 1.0)
    y = run_sensor(Quantizer(q) >> BackwardDifference(Ts, pairs=((0, 1),)), t, x)
    values = np.unique(np.round(y[1] * Ts / q, 9))
    assert set(values) <= {-1.0, 0.0, 1.0}                    # 0 or one grid step per sample
    assert np.max(np.abs(y[1])) == pytest.approx(q / Ts)     # 0.5 m/s at the rig's 1 mm, 2 ms


def test_differentiator_refuses_a_wrong_sample_period():
    d = BackwardDifference(2e-3)
    _, state = d.measure(0.0, d.initial_state(0.0, np.zeros(4)), np.zeros(4))
    with pytest.raises(ValueError, match="built for Ts = 0.002 s"):
        d.measure(0.001, state, np.zeros(4))
    # simulate refuses it before the first sample, naming the stage and both periods
    law = smclab.FOSMC(c=(6, 11, 6), K=5)
    with pytest.raises(ValueError, match=r"sensor .*: BackwardDifference: built for Ts = 0.002 s, "
                                         r"but the controller samples every 0.001 s"):
        smclab.simulate(smclab.BallBeam(), law, [0.3, 0, 0, 0], 1.0, Ts=1e-3,
                        sensor=Quantizer(1e-3) >> d)


# -- Levant's robust exact differentiator ---------------------------------------------
def _red_error(Ts, L, q=None, T=20.0, A=0.05, w=2.0):
    t = np.arange(0, T, Ts)
    x = sine_state(t, A, w)
    stages = ([Quantizer(q)] if q else []) + [LevantDifferentiator(Ts, L, pairs=((0, 1),))]
    y = run_sensor(Chain(*stages), t, x)
    return np.max(np.abs(y[1] - x[1])[t > T / 2])


def test_red_on_a_clean_sampled_sine_is_accurate_to_order_L_Ts():
    """Levant 1998, Thm 2: with sampling step tau, |z1 - f'| <= mu L tau."""
    L = 0.5                                       # >= A w^2 = 0.2
    Ts_values = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    errors = np.array([_red_error(Ts, L) for Ts in Ts_values])
    assert np.all(errors <= 5 * L * Ts_values)
    slope = np.polyfit(np.log(Ts_values), np.log(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.1)


def test_red_on_a_quantised_sine_is_accurate_to_order_sqrt_L_eps():
    """Levant 1998, Thm 1: measurement error eps gives |z1 - f'| <= mu (L eps)^(1/2),
    independent of the sampling step once it is small; the backward difference gives q/Ts."""
    L = 0.5
    for q in (2.5e-4, 1e-3, 4e-3):
        eps = q / 2
        for Ts in (2e-3, 1e-3):
            err = _red_error(Ts, L, q=q)
            assert err <= 3 * np.sqrt(L * eps)
            assert err < 0.25 * q / Ts               # far below the derivative block's spikes
    errs = np.array([_red_error(1e-3, L, q=q) for q in (2.5e-4, 1e-3, 4e-3)])
    slope = np.polyfit(np.log([2.5e-4, 1e-3, 4e-3]), np.log(errs), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.12)     # error ~ eps^(1/2)


def test_red_converges_in_finite_time_from_a_wrong_initial_velocity():
    Ts, L = 1e-3, 0.5
    t = np.arange(0, 10, Ts)
    x = sine_state(t)
    y = run_sensor(LevantDifferentiator(Ts, L, pairs=((0, 1),)), t, x)   # starts at z1 = 0
    err = np.abs(y[1] - x[1])
    assert err[0] == pytest.approx(abs(x[1, 0]))
    assert np.max(err[t > 3]) < 5 * L * Ts


# -- composition, determinism, batches ------------------------------------------------
def test_chain_applies_stages_in_order():
    Ts, q = 2e-3, 1e-3
    t = np.arange(0, 1, Ts)
    x = sine_state(t, 0.02, 2.0)
    quantise_first = run_sensor(Quantizer(q) >> BackwardDifference(Ts), t, x)
    differentiate_first = run_sensor(BackwardDifference(Ts) >> Quantizer(q), t, x)
    np.testing.assert_array_equal(quantise_first[0], differentiate_first[0])
    assert np.max(np.abs(quantise_first[1])) == pytest.approx(q / Ts)   # spikes
    assert np.max(np.abs(differentiate_first[1])) < 0.05                 # smooth
    nested = Chain(Quantizer(q), Chain(BackwardDifference(Ts), ExactState()))
    assert len(nested.stages) == 3


def test_sensors_are_deterministic_and_start_afresh():
    Ts = 1e-3
    t = np.arange(0, 0.5, Ts)
    x = sine_state(t)
    s = GaussianNoise(1e-3, index=(0, 2), seed=7) >> LevantDifferentiator(Ts, 1.0)
    a, b = run_sensor(s, t, x), run_sensor(s, t, x)
    np.testing.assert_array_equal(a, b)
    other = run_sensor(GaussianNoise(1e-3, index=(0, 2), seed=8) >> LevantDifferentiator(Ts, 1.0), t, x)
    assert not np.array_equal(a, other)
    noise = run_sensor(GaussianNoise(1e-3, seed=3), np.arange(0, 20, Ts), np.zeros((4, 20000)))[0]
    assert noise.std() == pytest.approx(1e-3, rel=0.05) and abs(noise.mean()) < 1e-4


def test_batches_of_runs_are_measured_run_by_run():
    Ts = 2e-3
    t = np.arange(0, 0.2, Ts)
    runs = np.stack([sine_state(t, A) for A in (0.01, 0.03)], axis=1)     # (4, 2, n_t)
    batch = run_sensor(rig_sensor("levant", Ts=Ts, resolution=1e-3), t, runs)
    for i in range(2):
        single = run_sensor(rig_sensor("levant", Ts=Ts, resolution=1e-3), t, runs[:, i])
        np.testing.assert_allclose(batch[:, i], single, rtol=1e-12, atol=1e-15)


def test_stage_functions_give_each_run_on_arrays_what_they_give_it_on_numbers(rng):
    """The stages call them on all runs at once, the compiled backend compiles them with
    numba and calls them on one run's floats: both must give the same numbers (also where
    z0 equals the reading: sign(0))."""
    from numba import njit
    a, b, c, d = rng.normal(size=(4, 50))
    c[:5] = a[:5]
    Ts, lam0, lam1 = 2e-3, 1.1, 1.5
    calls = [(quantize, (a, 1e-3)), (add_noise, (a, 1e-3, b)), (backward_difference, (a, b, Ts)),
             (levant_update, (a, b, c, Ts, lam0, lam1, d ** 2)),
             (first_velocity, (a, True)), (first_velocity, (a, False))]
    for fn, args in calls:
        on_arrays = np.array(fn(*args)).reshape(-1, a.size)
        compiled = njit(error_model="numpy")(fn)      # as smclab.compiled compiles them
        for i in range(a.size):
            one = compiled(*(float(v[i]) if np.ndim(v) else v for v in args))
            assert np.array_equal(np.ravel(one), on_arrays[:, i]), (fn.__name__, i)


def test_a_stage_subclass_without_its_own_kind_runs_on_numpy_only():
    """The compiled loop writes each kind's arithmetic itself: a subclass that measures
    otherwise must not inherit its parent's compiled code."""

    class Coarser(Quantizer):
        def measure(self, t, state, x):
            y, state = super().measure(t, state, x)
            return 2.0 * y, state

    plant, law = smclab.Integrator(order=2), smclab.FOSMC(c=(1.0,), K=2.0)
    with pytest.raises(ValueError, match="cannot be compiled"):
        smclab.simulate(plant, law, [1.0, 0.0], 0.1, Ts=1e-3, sensor=Coarser(1e-3),
                        backend="numba")
    assert smclab.simulate(plant, law, [1.0, 0.0], 0.1, Ts=1e-3, sensor=Coarser(1e-3)).ok


def test_rig_sensor_builds_the_requested_chain():
    chain = rig_sensor(("levant", "backward"), Ts=2e-3, resolution=1e-3, angle_resolution=1e-3,
                       L=(0.5, 1.0))
    kinds = [type(s).__name__ for s in chain.stages]
    assert kinds == ["Quantizer", "Quantizer", "BackwardDifference", "LevantDifferentiator"]
    assert chain.stages[2].pairs == ((2, 3),) and chain.stages[3].pairs == ((0, 1),)
    assert chain.stages[3].L.tolist() == [0.5]
    assert isinstance(rig_sensor("exact", Ts=2e-3, resolution=None), ExactState)


def test_simulate_feeds_the_controller_the_measured_state():
    """In a closed loop at the rig's Ts, the controller's xi1 is on the 1 mm grid and its
    xi2 is exactly the backward difference of xi1: the Simulink derivative block."""
    Ts, q = RIG["Ts"], RIG["position_resolution"]
    law = smclab.ISMC.from_poles(c=gain_set("4.4").law_arguments()["c"], poles=[-1, -1.5, -2, -2.5], K=4,
                                 reference=RIG["r_d"])
    res = smclab.simulate(smclab.BallBeam(), law, RIG["x0"], 3.0, Ts=Ts,
                          sensor=rig_sensor("backward", Ts=Ts, resolution=q), u_max=10.0)
    assert res.status.ok
    grid = res.xi[0] / q
    np.testing.assert_allclose(grid, np.round(grid), atol=1e-9)
    np.testing.assert_allclose(res.xi[1, 1:], np.diff(res.xi[0]) / Ts, atol=1e-9)
    assert res.xi[1, 0] == 0.0
    assert np.max(np.abs(res.xi[0] - res.x[0])) <= q / 2 + 1e-12
    assert np.max(np.abs(res.u)) <= 10.0


def test_noise_a_run_receives_does_not_depend_on_which_runs_have_stopped():
    """Each sample draws for the whole batch; after runs stop, the others get the same draws."""
    sensor = GaussianNoise(1e-3, index=(0, 2), seed=4)
    t = np.arange(0, 0.01, 1e-3)
    x = np.zeros((4, 3, t.size))
    full = run_sensor(sensor, t, x)
    state = sensor.initial_state(0.0, x[..., 0])
    y, state = sensor.measure(0.0, state, x[..., 0])
    np.testing.assert_array_equal(y, full[..., 0])
    state = {**state, "runs": state["runs"][[0, 2]]}           # what simulate does when run 1 stops
    y, state = sensor.measure(1e-3, state, x[:, [0, 2], 1])
    np.testing.assert_array_equal(y, full[:, [0, 2], 1])
    assert np.all(full[[0, 2]] != 0) and np.all(full[[1, 3]] == 0)
