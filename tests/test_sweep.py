"""smclab.sweep: metrics as single simulate calls give them, independent of workers and
chunks, resumable after a kill, invalid points and bad names reported, loopback only.

The expected values are built here from the public pieces (the laws' constructors,
``ParameterSet.replace``, ``simulate``, ``smclab.metrics``, numpy's SeedSequence, zarr),
not from the sweep's own helpers. Horizons are short (0.5-2 s) to keep the file fast.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

import smclab  # noqa: E402
from smclab import metrics  # noqa: E402
from smclab.laws import FOSMC, ISMC  # noqa: E402
from smclab.metric_registry import Metric, Registry, signal_units  # noqa: E402

X0 = [0.4, 0.0, 0.0, 0.0]
C = (80.0, 48.0, 24.0)


def fosmc(K=50.0, c=C):
    return FOSMC(c=c, K=K, reference=0.22)


SMALL = dict(grid={"K": [20.0, 50.0], "c3": [20.0, 24.0]}, draws={"m": ("uniform", 0.03, 0.05)},
             n_draws=3, seed=7, x0=X0, t_final=1.0, Ts=1e-3, progress=False)


def small(**kw):
    """A 2 x 2 grid x 3 draws FOSMC sweep of 1 s runs."""
    return smclab.sweep(smclab.BallBeam(), fosmc(), **{**SMALL, **kw})


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two worker processes, started here."""
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def reference():
    return small(scheduler="synchronous")


# -- the same numbers as single runs -----------------------------------------------------
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_metrics_are_those_of_single_simulate_calls(backend, reference):
    ds = reference if backend == "numba" else small(scheduler="synchronous", backend="numpy")
    assert ds.attrs["backend"] == backend
    nominal = smclab.BallBeam()
    for K, c3, draw in [(20.0, 20.0, 0), (50.0, 24.0, 2), (50.0, 20.0, 1)]:
        rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(draw,)))
        m = rng.uniform(0.03, 0.05)
        assert float(ds.m[draw]) == m
        plant = smclab.BallBeam(nominal.params.replace(m=m))
        res = smclab.simulate(plant, fosmc(K, (80.0, 48.0, c3)), X0, 1.0, 1e-3,
                              controller_model=nominal, backend=backend)
        assert res.status.ok
        t, y, u = res.t, res.y, res.u
        window = 0.1
        expected = {
            "settling_time": metrics.settling_time(t, y, 0.22),
            "overshoot": metrics.overshoot(t, y, 0.22),
            "steady_state_error": metrics.steady_state_error(t, y, 0.22, window),
            "energy": metrics.energy(t, u),
            "chattering_index": metrics.chattering_index(t, u, window=window),
            "chattering_amplitude": metrics.chattering_spectrum(t, u, window=window, min_frequency=5.0)[1],
            "max_abs_u": np.max(np.abs(u)),
            "max_abs_sigma": metrics.sigma_accuracy(t, res.sigma, window),
        }
        point = ds.sel(K=K, c3=c3, draw=draw)
        assert str(point.status.values) == "ok" and str(point.reason.values) == ""
        for name, value in expected.items():
            # batched runs give the single run's numbers (the compiled loop runs one run
            # at a time; numpy's arithmetic is elementwise over the runs)
            np.testing.assert_allclose(float(point[name]), value, rtol=1e-12, err_msg=name)


def test_the_dataset_is_labelled(reference):
    assert dict(reference.sizes) == {"K": 2, "c3": 2, "draw": 3}
    assert list(reference.K.values) == [20.0, 50.0]
    for name in ("settling_time", "overshoot", "steady_state_error", "energy",
                 "chattering_index", "chattering_amplitude", "max_abs_u", "max_abs_sigma", "status",
                 "reason", "m"):
        assert name in reference
    assert reference.m.dims == ("draw",)


def test_each_metric_carries_the_registry_units_and_label(reference):
    from xarray.plot.utils import label_from_attrs

    units = signal_units(smclab.BallBeam(), fosmc())
    for name in metrics.METRICS.applying("sweep"):
        entry = metrics.METRICS[name]
        assert reference[name].attrs == {"long_name": entry.long_name,
                                         "units": entry.units_for(units),
                                         "description": entry.description}, name
    # the ball's position in m, its input rho (u^2 s: J = int u^2 dt), sigma ~ r''' (m/s^3)
    assert {name: reference[name].attrs["units"] for name in
            ("settling_time", "overshoot", "steady_state_error", "energy", "chattering_index",
             "chattering_amplitude", "max_abs_u", "max_abs_sigma", "t_stop")} == {
        "settling_time": "s", "overshoot": "%", "steady_state_error": "m", "energy": "rho^2 s",
        "chattering_index": "rho/s", "chattering_amplitude": "rho", "max_abs_u": "rho",
        "max_abs_sigma": "m/s^3", "t_stop": "s"}
    assert label_from_attrs(reference.energy) == "control energy [rho^2 s]"


# -- independent of workers and chunks ---------------------------------------------------
def test_same_dataset_with_one_and_two_workers_and_two_chunk_sizes(client, reference):
    assert len(client.scheduler_info()["workers"]) == 2
    for chunk_size in (2, 5):
        ds = small(client=client, chunk_size=chunk_size)
        assert ds.identical(reference), chunk_size
    assert small(scheduler="synchronous", chunk_size=5).identical(reference)


def test_numpy_backend_does_not_depend_on_the_chunk_size():
    a = small(scheduler="synchronous", backend="numpy", chunk_size=12)
    b = small(scheduler="synchronous", backend="numpy", chunk_size=5)
    assert a.identical(b)


def test_a_scheduler_address_runs_the_same_sweep(client, reference):
    ds = small(client=client.scheduler.address, chunk_size=4)
    assert ds.identical(reference)


# -- invalid points, bad names -------------------------------------------------------------
def test_a_point_the_law_refuses_is_recorded_with_its_reason():
    ds = small(grid={"K": [50.0], "c3": [24.0, -1.0]}, scheduler="synchronous")
    with pytest.raises(ValueError) as refused:
        FOSMC(c=(80.0, 48.0, -1.0), K=50.0)
    bad = ds.sel(c3=-1.0)
    assert set(bad.status.values.ravel()) == {"invalid"}
    assert set(bad.reason.values.ravel()) == {str(refused.value)}
    assert np.all(np.isnan(bad.energy.values))
    assert set(ds.sel(c3=24.0).status.values.ravel()) == {"ok"}


def test_a_law_that_is_not_hurwitz_is_invalid_not_raised():
    law = ISMC(c=C, k0=(24.0, 50.0, 35.0, 10.0), K=5.0, reference=0.22)
    ds = smclab.sweep(smclab.BallBeam(), law, grid={"k4": [10.0, -10.0]}, x0=X0,
                      t_final=0.5, scheduler="synchronous", progress=False)
    assert list(ds.status.values[:, 0]) == ["ok", "invalid"]
    assert "not Hurwitz" in str(ds.reason.values[1, 0])


def test_an_unknown_name_lists_the_valid_ones():
    with pytest.raises(ValueError) as err:
        small(grid={"KK": [1.0]})
    text = str(err.value)
    assert "'KK'" in text and "did you mean 'K'" in text
    assert "c1, c2, c3, K" in text and "m, M, L" in text and "x0.r" in text


def test_empty_axes_and_missing_draw_settings_are_errors():
    with pytest.raises(ValueError, match=r"grid\['K'\] is empty"):
        small(grid={"K": []})
    with pytest.raises(ValueError, match="need n_draws"):
        small(n_draws=None)
    with pytest.raises(ValueError, match=r"draws\['m'\].*a < b"):
        small(draws={"m": ("uniform", 0.05, 0.03)})
    with pytest.raises(ValueError, match="both grid and draws"):
        small(draws={"K": ("uniform", 1.0, 2.0)})


def test_a_noisy_sensor_is_refused_since_its_runs_would_depend_on_the_chunking():
    """GaussianNoise draws by a run's position in its batch: the same runs in chunks of
    another size would see other noise (shown here with simulate itself), so a sweep
    refuses it rather than give results that depend on chunk_size."""
    from smclab.sensors import GaussianNoise, Quantizer

    noise = GaussianNoise(1e-3, index=0, seed=3)
    x0 = np.tile(np.array([[0.3], [0.0], [0.0], [0.0]]), 2)
    pair = smclab.simulate(smclab.BallBeam(), fosmc(), x0, 0.05, sensor=noise)
    alone = smclab.simulate(smclab.BallBeam(), fosmc(), x0[:, 1], 0.05, sensor=noise)
    assert not np.array_equal(pair.u[1], alone.u)          # the second run, alone: other noise
    for sensor in (noise, Quantizer(1e-3) >> noise):
        with pytest.raises(ValueError, match="GaussianNoise.*chunk size"):
            small(sensor=sensor)


# -- nothing lost -------------------------------------------------------------------------
def test_a_store_of_another_sweep_is_refused(tmp_path, reference):
    path = tmp_path / "s.zarr"
    assert small(scheduler="synchronous", store=path).identical(reference)
    assert small(scheduler="synchronous", store=path).identical(reference)   # all done
    with pytest.raises(ValueError, match=r"grid\['K'\]: store has \[20.0, 50.0\], this call "
                                         r"\[20.0, 60.0\]"):
        small(scheduler="synchronous", store=path, grid={"K": [20.0, 60.0], "c3": [20.0, 24.0]})


def _with_metric(monkeypatch, extra=(), without=()):
    """The registry with `extra` metrics added and those named in `without` left out."""
    kept = [m for name, m in metrics.METRICS.items() if name not in without]
    monkeypatch.setattr(metrics, "METRICS", Registry(*kept, *extra))


FINAL_ERROR = Metric("final_error", "{y}", "final error", "|y - target| at the last sample",
                     lambda r: np.abs(r.y[..., -1] - r.target), {"batch", "sweep"})


def test_a_store_written_with_other_metrics_is_refused_naming_them(tmp_path, monkeypatch):
    """Its arrays are the metrics it was written with: reading it would fail half-way (one
    missing) or lose one, so opening it is refused, naming the metrics that differ."""
    path = tmp_path / "fewer.zarr"
    with monkeypatch.context() as m:
        _with_metric(m, without=("chattering_amplitude",))
        small(scheduler="synchronous", store=path)
    assert "chattering_amplitude" not in zarr.open_group(str(path), mode="r")
    with pytest.raises(smclab.sweeps.StoreMismatch,
                       match=r"metrics\['chattering_amplitude'\]: store has '\(absent\)'"):
        small(scheduler="synchronous", store=path)
    path = tmp_path / "more.zarr"
    small(scheduler="synchronous", store=path)
    _with_metric(monkeypatch, extra=(FINAL_ERROR,))
    with pytest.raises(smclab.sweeps.StoreMismatch, match=r"metrics\['final_error'\]"):
        small(scheduler="synchronous", store=path)


def test_a_new_sweep_metric_is_one_registry_entry(tmp_path, monkeypatch, reference):
    """Added to the registry and nowhere else, a metric is measured on every run, stored,
    labelled with its units and part of what a store compares."""
    _with_metric(monkeypatch, extra=(FINAL_ERROR,))
    ds = small(scheduler="synchronous", store=tmp_path / "s.zarr")
    assert ds.final_error.attrs["units"] == "m" and ds.final_error.dims == reference.energy.dims
    assert ds.drop_vars("final_error").drop_attrs().identical(reference.drop_attrs())
    for K, c3, draw in [(20.0, 20.0, 0), (50.0, 24.0, 2)]:
        [res] = smclab.sweeps.trajectories(smclab.BallBeam(), fosmc(),
                                          [{"K": K, "c3": c3, "draw": draw}], **SMALL)
        assert float(ds.final_error.sel(K=K, c3=c3, draw=draw)) == pytest.approx(
            abs(res.y[-1] - 0.22), rel=1e-12)
    stored = zarr.open_group(str(tmp_path / "s.zarr"), mode="r")
    np.testing.assert_array_equal(np.sort(stored["final_error"][:]),
                                  np.sort(ds.final_error.values.ravel()))


def test_a_window_too_short_for_a_spectrum_leaves_the_amplitude_nan():
    # 11 samples: below chattering_spectrum's 16, which it refuses; the other metrics stand
    with pytest.raises(ValueError, match="at least 16"):
        metrics.chattering_spectrum(np.arange(11) * 1e-3, np.ones(11))
    ds = small(scheduler="synchronous", window=0.01, n_draws=1)
    assert set(ds.status.values.ravel()) == {"ok"}
    assert np.all(np.isnan(ds.chattering_amplitude.values))
    assert np.all(np.isfinite(ds.chattering_index.values))


_KILLED = """
import numpy as np, smclab
from smclab.laws import FOSMC
smclab.sweep(smclab.BallBeam(), FOSMC(c=(80.0, 48.0, 24.0), K=50.0, reference=0.22),
             grid={"K": np.linspace(20.0, 60.0, 10)}, draws={"m": ("uniform", 0.03, 0.05)},
             n_draws=6, seed=3, x0=[0.4, 0, 0, 0], t_final=2.0, backend="numpy",
             chunk_size=4, scheduler="synchronous", progress=False, store=STORE)
"""


def test_a_sweep_killed_mid_way_resumes_without_recomputing(tmp_path, monkeypatch):
    store = tmp_path / "killed.zarr"
    markers = store / "done" / "c"
    script = "STORE = " + repr(str(store)) + "\n" + textwrap.dedent(_KILLED)
    proc = subprocess.Popen([sys.executable, "-c", script], env=os.environ.copy())
    try:
        deadline = time.monotonic() + 120
        while not (markers.is_dir() and len(list(markers.iterdir())) >= 3):
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    done = np.asarray(zarr.open_group(str(store), mode="r")["done"][:]) == 1
    n_chunks = done.size                      # 60 runs / 4
    assert n_chunks == 15 and 3 <= done.sum() < n_chunks
    finished = {p.name: p.stat().st_mtime_ns for p in (store / "energy" / "c").iterdir()
                if done[int(p.name)]}

    import smclab.sweeps.engine as engine
    computed = []
    real = engine.run_chunk

    def counting(spec, start, stop):
        computed.append(start // spec.chunk_size)
        return real(spec, start, stop)
    monkeypatch.setattr(engine, "run_chunk", counting)
    args = dict(grid={"K": np.linspace(20.0, 60.0, 10)}, draws={"m": ("uniform", 0.03, 0.05)},
                n_draws=6, seed=3, x0=X0, t_final=2.0, backend="numpy", chunk_size=4,
                scheduler="synchronous", progress=False)
    resumed = smclab.sweep(smclab.BallBeam(), fosmc(), store=store, **args)
    assert sorted(computed) == [i for i in range(n_chunks) if not done[i]]
    assert {p.name: p.stat().st_mtime_ns for p in (store / "energy" / "c").iterdir()
            if p.name in finished} == finished               # finished chunks not rewritten
    monkeypatch.setattr(engine, "run_chunk", real)
    whole = smclab.sweep(smclab.BallBeam(), fosmc(), **args)
    assert resumed.identical(whole)


# -- the embedded cluster ----------------------------------------------------------------
def _listening(pids):
    import psutil
    return [c for c in psutil.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and c.pid in pids]


@pytest.mark.parametrize("dashboard", [False, True])
def test_the_embedded_cluster_listens_on_loopback_only(dashboard):
    import psutil
    from smclab.sweeps import local_cluster
    with local_cluster(2, dashboard=dashboard) as cluster:
        me = psutil.Process()
        pids = {me.pid, *(p.pid for p in me.children(recursive=True))}
        sockets = _listening(pids)
        assert len(cluster.workers) == 2
        # scheduler + two workers + two nannies at least
        assert len(sockets) >= 5, sockets
        assert {c.laddr.ip for c in sockets} == {"127.0.0.1"}, sockets


def test_the_default_sweep_closes_its_cluster_also_when_it_fails():
    import psutil
    me = psutil.Process()
    before = {p.pid for p in me.children(recursive=True)}

    def failing(t):
        if t > 0.05:
            raise ZeroDivisionError("a disturbance that fails on the worker")
        return 0.0
    with pytest.raises(ZeroDivisionError, match="fails on the worker"):
        smclab.sweep(smclab.BallBeam(), fosmc(), grid={"K": [20.0, 50.0]}, x0=X0,
                     t_final=0.2, disturbance=failing, backend="numpy", n_workers=1,
                     progress=False)
    deadline = time.monotonic() + 30
    while {p.pid for p in me.children(recursive=True)} - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not {p.pid for p in me.children(recursive=True) if p.is_running()} - before


def test_smclab_sweep_is_the_function_whatever_was_imported(reference):
    import smclab.sweeps.spec  # noqa: F401  (binds smclab.sweeps, the package, not smclab.sweep)
    from smclab.sweeps import engine
    assert smclab.sweep is engine.sweep and smclab.sweeps.sweep is engine.sweep
    assert small(scheduler="synchronous").identical(reference)


def test_trajectories_of_selected_points_are_the_runs_measured(reference):
    args = dict(grid={"K": [20.0, 50.0], "c3": [20.0, 24.0]},
                draws={"m": ("uniform", 0.03, 0.05)}, n_draws=3, seed=7, x0=X0, t_final=1.0)
    [res] = smclab.sweeps.trajectories(smclab.BallBeam(), fosmc(),
                                      [{"K": 50.0, "c3": 20.0, "draw": 2}], **args)
    assert res.status.ok and res.n_runs is None
    np.testing.assert_allclose(float(reference.sel(K=50.0, c3=20.0, draw=2).energy),
                               metrics.energy(res.t, res.u), rtol=1e-12)
    assert np.ravel(res.plant.params.m).tolist() == [float(reference.m[2])]
    with pytest.raises(ValueError, match="not a value"):
        smclab.sweeps.trajectories(smclab.BallBeam(), fosmc(), [{"K": 30.0, "c3": 20.0}], **args)
