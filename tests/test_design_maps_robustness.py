"""Robustness maps (smclab.design_maps): perturbed plants, counts, grid margins.

Anchored outside the code under test: the Clopper-Pearson lower end of n successes in n
trials in closed form, ``((1 - c) / 2) ** (1 / n)``; a direct ``smclab.simulate`` of the
perturbed plant a sweep reports; the log-uniform factors read back from the drawn values.
"""

import numpy as np
import pytest
import xarray as xr

import smclab
from smclab import metrics
from smclab.design_maps import (
    MapSpecification,
    count_margins,
    grid_margin,
    level_counts,
    perturbation_sweep,
)
from smclab.disturbances import Sinusoid
from smclab.gains import table_5_1
from smclab.robustness import proportion


def test_the_grid_margin_needs_72_clean_runs_to_show_95_percent():
    # all n of n: the Clopper-Pearson lower end is 0.025 ** (1 / n) (textbook closed form),
    # at least 0.95 from n = 72 on (0.025 ** (1/72) = 0.95005, 0.025 ** (1/71) = 0.94938)
    assert 0.025 ** (1 / 72) >= 0.95 > 0.025 ** (1 / 71)
    levels = [1.5, 2.0, 3.0]
    for n, shown in ((72, True), (71, False)):
        assert proportion(n, n).low == pytest.approx(0.025 ** (1 / n), rel=1e-9)
        m = grid_margin(levels, [proportion(n, n), proportion(n, n), proportion(0, n)])
        assert m.level == 2.0 and not m.beyond
        assert m.low == (2.0 if shown else None)
        assert m.high == 2.0


def test_the_grid_margin_is_a_grid_level_and_marks_both_ends():
    props = [proportion(80, 80), proportion(77, 80), proportion(70, 80), proportion(10, 80)]
    m = grid_margin([1.25, 2.0, 3.2, 5.0], props)
    # 77/80 = 96 % stays above, 70/80 = 87.5 % is below; upper end of 70/80 is 0.94 < 0.95
    assert (m.level, m.low, m.high) == (2.0, 1.25, 2.0)
    assert m.text() == "2 (1.25-2)"
    every = grid_margin([1.25, 2.0], [proportion(80, 80)] * 2)
    assert every.beyond and every.text() == ">=2 (>=2->=2)"
    none = grid_margin([1.25, 2.0], [proportion(0, 80)] * 2)
    assert none.level is None and none.text(first=1.25) == "<1.25 (<1.25-<1.25)"
    with pytest.raises(ValueError, match="must increase"):
        grid_margin([2.0, 1.0], props[:2])


def test_slack_is_positive_exactly_where_the_specification_is_met():
    spec = MapSpecification(5.0, 1e-3, 50.0)
    dims = ("run",)
    ds = xr.Dataset({
        "settling_time": (dims, [4.0, 6.0, 2.5, 1.0, np.inf]),
        "steady_state_error": (dims, [5e-4, 1e-4, 2e-4, 9e-4, 1e-4]),
        "max_abs_u": (dims, [10.0, 10.0, 60.0, 10.0, 10.0]),
        "status": (dims, ["ok", "ok", "ok", "ok", "ok"]),
    })
    slack = spec.slack(ds).values
    assert ((slack > 0) == spec.met(ds).values).all()
    # the nearest threshold: 1 - 4/5, 1 - 6/5, 1 - 60/50, 1 - 0.9, -inf
    assert slack[:4] == pytest.approx([0.2, -0.2, -0.2, 0.1])
    assert slack[4] == -np.inf


@pytest.fixture(scope="module")
def setting():
    plant = smclab.BallBeam()
    x0 = np.array([float(plant.params.L) - 1e-3, 0.0, 0.0, 0.0])
    law = table_5_1("simulation")["ISMC"].make_law(
        reference=0.22, k0=smclab.place_gains([-2.0, -2.5, -3.0, -3.5]), K=5.0)
    kw = dict(x0=x0, t_final=3.0, Ts=1e-3, disturbance=Sinusoid(0.2, 2.0, offset=0.1), window=1.0)
    return plant, law, kw


def test_a_perturbed_run_is_the_single_simulation_of_that_plant(setting):
    plant, law, kw = setting
    ds = perturbation_sweep(plant, law, [1.5, 3.0], n_draws=4, seed=2, **kw)
    m0, j0 = float(plant.params.m), float(plant.params.J_1)
    # common random numbers: the same exponent u of each factor l**u at both levels
    for name, nominal in (("m", m0), ("J_1", j0), ("disturbance.amplitude", 0.2)):
        u = np.log(ds[name].values / nominal) / np.log(ds.level.values)[:, None]
        assert u[0] == pytest.approx(u[1], rel=1e-12)
        assert np.all(np.abs(u) <= 1)
    point = ds.sel(level=3.0).isel(draw=1)
    params = plant.params.replace(m=float(point["m"]), J_1=float(point["J_1"]))
    runs_plant = smclab.BallBeam(params=params)
    d = Sinusoid(float(point["disturbance.amplitude"]), 2.0, offset=0.1)
    res = smclab.simulate(runs_plant, law, kw["x0"], kw["t_final"], Ts=kw["Ts"], disturbance=d,
                          controller_model=plant, backend="numba")
    assert str(point.status.values) == "ok" and res.ok
    assert float(point.max_abs_u) == pytest.approx(np.max(np.abs(res.u)), rel=1e-12)
    assert float(point.energy) == pytest.approx(metrics.energy(res.t, res.u), rel=1e-9)
    with pytest.raises(ValueError, match="must be above 1"):
        perturbation_sweep(plant, law, [1.0, 2.0], n_draws=4, seed=2, **kw)


def test_level_counts_stops_at_a_nominal_failure_and_the_margin_says_so(setting):
    plant, law, kw = setting
    spec = MapSpecification(0.5, 1e-3, 50.0)   # settling in 0.5 s: the 18 cm step cannot
    c = level_counts(plant, law, spec, [1.5, 2.0], n_draws=4, seed=2, **kw)
    assert c["nominal"] == {"tight": 0, "loose": 0} and c["levels"] == []
    tight, loose = count_margins(c, [1.5, 2.0])
    assert tight.level is None and tight.text(first=1) == "<1 (<1-<1)"
