"""One specification, one margin, on the sweep engine.

Anchored outside the code under test: each run simulated alone (``smclab.simulate``) and
judged there; the sweep's own ``loguniform`` draws from numpy's
``Generator.uniform`` (what the factor draws must give to the last bit); the definition of
a grid margin read off the proportions by hand.
"""

import numpy as np
import pytest

pytest.importorskip("xarray")

import smclab  # noqa: E402
from smclab import robustness as rb  # noqa: E402
from smclab.design_maps import MapSpecification, grid_margin, perturbation_sweep  # noqa: E402
from smclab.disturbances import Pulse, Sinusoid  # noqa: E402
from smclab.gains import table_5_1  # noqa: E402

PLANT = smclab.BallBeam()
DELTA = Sinusoid(0.2, 2.0, offset=0.1)
X0 = [0.35, 0.0, 0.0, 0.0]


def fosmc():
    return table_5_1("simulation")["FOSMC"].make_law(reference=0.22)


def test_a_specification_judged_on_a_sweep_is_the_one_judged_on_each_run():
    """A tracking specification's measures swept over K x drawn ball masses, against each
    run simulated alone and judged on its result; the map's specification likewise on the
    registry's metrics."""
    spec = rb.Specification.tracking(band=5e-3, deadline=3.5, window=0.5, max_error=5e-3)
    common = dict(x0=X0, t_final=spec.horizon, Ts=1e-3, disturbance=DELTA)
    grid, draws = {"K": [3.0, 30.0]}, {"m": ("uniform", 0.03, 0.05)}
    ds = smclab.sweep(
        PLANT,
        fosmc(),
        grid=grid,
        draws=draws,
        n_draws=3,
        seed=4,
        metrics=(*spec.measures(), "settling_time", "steady_state_error", "max_abs_u"),
        scheduler="synchronous",
        progress=False,
        backend="numpy",
        **common,
    )
    assert ds.band_time.attrs["units"] == "s" and ds.window_error.attrs["units"] == "m"
    met, slack = spec.met(ds), spec.slack(ds)
    design = MapSpecification(3.5, 5e-3, 40.0)
    for K in grid["K"]:
        for draw in range(3):
            plant = smclab.BallBeam(PLANT.params.replace(m=float(ds.m[draw])))
            law = fosmc().with_gains(K=K)
            res = smclab.simulate(
                plant,
                law,
                X0,
                spec.horizon,
                Ts=1e-3,
                disturbance=DELTA,
                controller_model=PLANT,
                backend="numpy",
            )
            alone = spec.judge(res, 0.22)
            assert bool(met.sel(K=K, draw=draw)) == bool(alone.met[0])
            assert float(slack.sel(K=K, draw=draw)) == alone.slack[0]
            assert float(ds.band_time.sel(K=K, draw=draw)) == alone.values["band_time"][0]
            assert bool(design.met(ds).sel(K=K, draw=draw)) == bool(design.judge(res).met[0])
    assert 0 < int(met.sum()) < met.size  # the grid holds both verdicts


def test_factor_draws_over_a_level_axis_are_the_loguniform_draws_to_the_last_bit():
    """perturbation_sweep is one sweep over level x draw; at each level its plants are those of
    a plain sweep with ('loguniform', m / level, m * level) draws of the same seed."""
    kw = dict(x0=X0, t_final=0.5, Ts=1e-3, disturbance=DELTA)
    levels = [1.5, 3.0]
    ds = perturbation_sweep(PLANT, fosmc(), levels, n_draws=4, seed=2, **kw)
    assert ds.settling_time.dims == ("level", "draw")
    m0, j0 = float(PLANT.params.m), float(PLANT.params.J_1)
    for level in levels:
        plain = smclab.sweep(
            PLANT,
            fosmc(),
            n_draws=4,
            seed=2,
            scheduler="synchronous",
            progress=False,
            draws={
                "m": ("loguniform", m0 / level, m0 * level),
                "J_1": ("loguniform", j0 / level, j0 * level),
                "disturbance.amplitude": ("loguniform", 0.2 / level, 0.2 * level),
            },
            **kw,
        )
        at = ds.sel(level=level)
        for name in ("m", "J_1", "disturbance.amplitude", "settling_time", "energy", "max_abs_u"):
            np.testing.assert_array_equal(at[name].values, plain[name].values)


def test_one_margin_function_gives_the_grid_margin_and_the_interpolated_one():
    ps = [
        rb.proportion(80, 80),
        rb.proportion(77, 80),
        rb.proportion(70, 80),
        rb.proportion(10, 80),
    ]
    levels = [1.25, 2.0, 3.2, 5.0]
    m = rb.margin(levels, ps, scale="grid")
    # by hand: the estimate first falls below 95 % at 3.2 (87.5 %), the lower ends at 2.0
    # (77/80's is 0.894), the upper ends at 3.2 (70/80's is 0.94)
    assert (m.level, m.low, m.high) == (2.0, 1.25, 2.0)
    assert grid_margin(levels, ps) == m and isinstance(m, rb.GridMargin)
    assert rb.margin(levels[:2], ps[:2], scale="grid", grid=levels).beyond is False
    assert rb.margin(levels, ps, scale="log").level == pytest.approx(
        2.0 * (3.2 / 2.0) ** ((77 / 80 - 0.95) / (77 / 80 - 70 / 80))
    )
    with pytest.raises(ValueError, match="'grid'"):
        rb.margin(levels, ps, scale="steps")


def test_a_pulse_in_a_sweep_is_run_with_pulse_on_the_same_runs():
    """The pulse's value swept as a grid axis: the sweep's verdicts are run_with_pulse's."""
    spec = rb.Specification.tracking(band=5e-3, deadline=3.5, window=0.5, max_error=5e-3)
    values = [2.0, 40.0]
    ds = smclab.sweep(
        PLANT,
        fosmc(),
        grid={"pulse.value": values},
        x0=X0,
        t_final=spec.horizon,
        Ts=1e-3,
        disturbance=Pulse(0.0, 0.0, 0.5, base=DELTA),
        metrics=spec.measures(),
        scheduler="synchronous",
        progress=False,
        backend="numpy",
    )
    x0 = np.array(X0)[:, None]
    for v in values:
        j = rb.run_with_pulse(
            PLANT, fosmc(), spec, 0.22, x0, v, 0.5, disturbance=DELTA, Ts=1e-3, backend="numpy"
        )
        at = ds.sel({"pulse.value": v}).isel(draw=0)
        assert bool(spec.met(at)) == bool(j.met[0])
        assert float(at.band_time) == j.values["band_time"][0] or not j.ok[0]


def test_a_specification_names_what_it_needs():
    spec = rb.Specification.tracking(band=5e-3, deadline=2.0)
    assert spec.deadline == 2.0 and spec.band == 5e-3 and spec.horizon == 7.0
    assert [c.units for c in spec.criteria] == ["s"]
    design = MapSpecification(5.0, 1e-3, 50.0)
    assert design.as_dict() == {
        "settling_time": 5.0,
        "steady_state_error": 1e-3,
        "max_abs_u": 50.0,
        "margin": 0.02,
    }
    with pytest.raises(ValueError, match="margin = 1 must be below 1"):
        MapSpecification(5.0, 1e-3, 50.0, margin=1.0)
    with pytest.raises(ValueError, match="no metric"):
        rb.Specification.on_metrics(settling=5.0)
    with pytest.raises(AttributeError, match="no parameter or criterion 'overshoot'"):
        _ = design.overshoot


def test_noise_per_block_in_a_sweep_is_run_batchs_noise():
    """run_batch seeds noise block b from Draws' noise stream; a sweep given the same stream
    (smclab.sweeps.Noise) and the same runs as given draws (x0.r, m) gets the same numbers."""
    law = table_5_1("simulation")["STA"].make_law(reference=0.22)
    spec = rb.Specification.tracking(band=3.6e-3, deadline=2.0, window=0.5, max_error=1e-3)
    draws = rb.Draws(seed=3, n_runs=20, n_plant=1, n_scenario=1, block=10)
    x0 = np.zeros((4, 20))
    x0[0] = 0.25 + 0.14 * draws.scenario()[0]
    params = rb.perturbed(PLANT.params, ("m",), 2.0, draws.plant())
    std, index = np.array([5e-4, 2e-4]), [0, 2]
    batch = rb.run_batch(PLANT, law, spec, 0.22, x0, params=params, disturbance=DELTA,
                         noise=(std, index), draws=draws, Ts=1e-3, backend="numpy")
    noise = smclab.sweeps.Noise(
        tuple(std), tuple(index), seed=3, block=10, stream=draws.child("noise").spawn_key
    )
    ds = smclab.sweep(
        PLANT,
        law,
        draws={"x0.r": ("values", x0[0]), "m": ("values", params.m)},
        n_draws=20,
        noise=noise,
        x0=[0.3, 0, 0, 0],
        t_final=spec.horizon,
        Ts=1e-3,
        disturbance=DELTA,
        metrics=spec.measures(),
        scheduler="synchronous",
        progress=False,
        backend="numpy",
    )
    np.testing.assert_array_equal(ds.window_error.values, batch.values["window_error"])
    np.testing.assert_array_equal(ds.band_time.values, batch.values["band_time"])
    np.testing.assert_array_equal(spec.met(ds).values, batch.met)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_run_batch_is_its_blocks_simulated_and_judged_alone(backend):
    """run_batch (a sweep whose draws are the runs) against plain simulate calls, one per
    noise block with GaussianNoise seeded by Draws.noise_seed, each result judged: the same
    values to the last bit."""
    from smclab.sensors import GaussianNoise

    law = table_5_1("simulation")["FOSMC"].make_law(reference=0.22)
    spec = rb.Specification.tracking(band=5e-3, deadline=3.5, window=0.5, max_error=5e-3)
    n = 25
    draws = rb.Draws(seed=8, n_runs=n, n_plant=2, n_scenario=2, block=10)
    u, s = draws.plant(), draws.scenario()
    x0 = np.zeros((4, n))
    x0[0] = 0.25 + 0.14 * s[0]
    params = rb.perturbed(PLANT.params, ("m", "J_m"), 3.0, u)
    d = Sinusoid(0.4 * s[1], 2.0, offset=0.1)
    std, index = np.array([5e-4, 2e-4]), [0, 2]
    kw = dict(params=params, disturbance=d, noise=(std, index), draws=draws, Ts=1e-3)
    batch = rb.run_batch(PLANT, law, spec, 0.22, x0, backend=backend, **kw)
    values = {"band_time": [], "window_error": []}
    for b, sel in enumerate(draws.blocks()):
        runs = np.arange(n)[sel]
        plant = smclab.BallBeam(params.take(runs))
        res = smclab.simulate(
            plant,
            law,
            x0[:, sel],
            spec.horizon,
            Ts=1e-3,
            backend=backend,
            disturbance=Sinusoid(0.4 * s[1][sel], 2.0, offset=0.1),
            sensor=GaussianNoise(std, index=index, seed=draws.noise_seed(b)),
            controller_model=PLANT,
        )
        j = spec.judge(res, 0.22)
        for name in values:
            values[name].append(j.values[name])
    for name, v in values.items():
        np.testing.assert_array_equal(batch.values[name], np.concatenate(v))
    assert np.isfinite(batch.values["band_time"]).sum() > n // 2  # most runs settle
    with pytest.raises(ValueError, match="the law's reference"):
        rb.run_batch(PLANT, law, spec, 0.3, x0, Ts=1e-3)
