"""Dask runs the chunks: an embedded local cluster by default, any cluster if given.

:func:`sweep` checks its arguments into a :class:`~smclab.sweeps.spec.SweepSpec`,
opens the store (if any) to see which chunks are done, hands the missing ones
to Dask as tasks (each one :func:`~smclab.sweeps.chunk.run_chunk`), writes each
result to the store as it arrives, and returns the whole sweep as an
:class:`xarray.Dataset`.
"""

from __future__ import annotations

import contextlib
import inspect
import logging
import os
import uuid

import numpy as np

from ..metric_registry import signal_units
from .chunk import STATUS_CODES, T_STOP, fields, run_chunk, simulate_point
from .spec import make_spec
from .store import SweepStore

__all__ = ["sweep", "trajectories", "local_cluster", "SCHEDULERS", "local_workers"]

#: Where the chunks run when no client is given: "distributed" (an embedded
#: dask.distributed LocalCluster, the default), "processes" (dask's local
#: multiprocessing scheduler), "threads", "synchronous" (in this process, one
#: chunk after the other).
SCHEDULERS = ("distributed", "processes", "threads", "synchronous")
DEFAULT_SCHEDULER = "distributed"


def local_workers() -> int:
    """The cores this process may run on (its CPU affinity), at least 1.

    Returns
    -------
    int
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def local_cluster(n_workers=None, dashboard=False):
    """A :class:`distributed.LocalCluster` that listens on the loopback interface only.

    One single-threaded worker process per core. The scheduler, the workers and
    their nannies bind 127.0.0.1; the dashboard is off, or on a free loopback
    port with ``dashboard=True`` (distributed's own default, ``:8787``, binds
    every interface).

    Parameters
    ----------
    n_workers : int, optional
        Default: :func:`local_workers`.
    dashboard : bool, default False

    Returns
    -------
    distributed.LocalCluster
    """
    import dask
    from distributed import LocalCluster

    # distributed starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which turns off
    # glibc's adaptive mmap threshold: every chunk's trajectory arrays are then fresh
    # pages (measured: 15-20 % of a worker's time in page faults). A sweep's arrays have
    # the same sizes chunk after chunk, so let glibc reuse them.
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        # The scheduler always serves HTTP (health checks; the dashboard too if bokeh is
        # installed and dashboard=True): on a free loopback port, not distributed's :8787.
        return LocalCluster(
            n_workers=n_workers or local_workers(),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": bool(dashboard)},
            silence_logs=logging.ERROR,
            worker_dashboard_address=None,
        )


def sweep(
    plant,
    law,
    grid=None,
    draws=None,
    n_draws=None,
    seed=None,
    *,
    x0,
    t_final,
    Ts=1e-3,
    substeps=1,
    u_max=None,
    disturbance=None,
    sensor=None,
    noise=None,
    controller_model=None,
    gamma_min=None,
    divergence_bound=1e6,
    backend="auto",
    window=None,
    record_every=1,
    metrics=None,
    store=None,
    client=None,
    scheduler=None,
    n_workers=None,
    chunk_size=None,
    progress=True,
    dashboard=False,
):
    """Simulate a closed loop over a grid of gains and parameters crossed with random draws.

    Each run is one :func:`smclab.simulate` of `plant` under `law` from `x0`,
    with the values of its grid point and its draw; what is kept of it is its
    metrics, not its trajectory. The runs are cut into chunks (consecutive runs,
    each chunk as few batched ``simulate`` calls as the grid allows) that Dask
    runs as tasks, here on every core or on a cluster.

    Parameters
    ----------
    plant : Model
        The nominal plant. Its parameters may be swept (``grid``/``draws``
        names such as ``"m"``); each run's plant is then the perturbed one.
    law : Law
        The template law; its gains may be swept by the law's own names
        (``"K"``, ``"c1"``, ``"k3"``, ...). Each grid point's law is built with
        the law's own constructor, so it checks its gains as usual: a point it
        refuses (not Hurwitz, ``p >= q``, ...) is recorded with status
        ``"invalid"`` and the constructor's message as its reason.
    grid : dict of str -> sequence of float, optional
        The grid's axes, by name (see :mod:`smclab.sweeps.spec` for every name:
        law gains, plant parameters, ``x0.<state>``, ``Ts``, ``u_max``,
        ``disturbance``, ``disturbance.amplitude`` ..., ``sensor.resolution`` ...).
        An unknown name is a ValueError listing the valid ones.
    draws : dict of str -> (distribution, a, b), optional
        Random draws, crossed with the grid: ``("uniform", low, high)``,
        ``("normal", mean, std)``, ``("loguniform", low, high)``. Draw ``i`` is
        the same at every grid point (common random numbers, so grid points are
        compared on the same plants) and depends only on `seed` and ``i``.
    n_draws : int, optional
        Number of draws (needed with `draws`; default 1 without).
    seed : int or sequence of int, optional
        Seed of :class:`numpy.random.SeedSequence`; needed with `draws`.
    x0 : array_like, shape (n,)
        Initial state (its components may be swept as ``x0.<state>``).
    t_final, Ts, substeps, u_max, disturbance, divergence_bound
        As :func:`smclab.simulate`. `disturbance` a number, a
        :class:`smclab.disturbances.Sinusoid` (its fields may be swept), a
        :class:`smclab.disturbances.Pulse` on either (its fields too: ``pulse.value``,
        ...), or for ``backend="numpy"`` any function of ``t``.
    sensor : Sensor or dict, optional
        A sensor of :mod:`smclab.sensors` for every run, or the keyword
        arguments of :func:`smclab.sensors.rig_sensor` (without ``Ts``, which
        the sweep passes) so that its steps can be swept. Without noise: see `noise`.
    noise : smclab.sweeps.Noise, optional
        Gaussian measurement noise added before `sensor`, seeded per block of draws
        (:class:`~smclab.sweeps.spec.Noise`): each block is a simulate call of its own,
        and the chunks hold whole blocks.
    controller_model : Model or "plant", optional
        The model the controller uses. Default: the nominal `plant` (a
        robustness study: perturbed plants, controller designed on the nominal
        one). ``"plant"``: each run's own (perturbed) plant.
    gamma_min : float, optional
        As :func:`smclab.simulate`; default ``1e-6 |gamma|`` of the controller's
        model at `x0`, one threshold for every run (simulate's own default
        depends on the batch, a sweep's results must not).
    backend : {"auto", "numba", "numpy"}, default "auto"
        ``"auto"``: the compiled loop for every run if it can run the sweep's
        nominal point (:func:`smclab.compiled.refusal`: a law with a kernel, a
        disturbance that is a number or a Sinusoid, a plant model as the
        controller's), numpy otherwise; decided once, whatever the sweep's size.
    window : float, optional
        Steady-state window (s) of the metrics measured over it (the steady-state
        error, the chattering index and amplitude, max ``|sigma|``); default the last
        10 % of the run.
    record_every : int, default 1
        As :func:`smclab.simulate`: the metrics see every `record_every`-th sample (the
        energy and the chattering index still every sample; a metric that needs every
        sample of ``u``, the chattering amplitude, raises).
    metrics : sequence of str or Metric, optional
        What each run is reduced to: names of :data:`smclab.metrics.METRICS` that apply
        to a sweep, or :class:`~smclab.metric_registry.Metric` objects of the caller's
        own (a specification's measure, :meth:`smclab.robustness.Specification.measures`);
        default every registry metric that applies to a sweep.
    store : str or path-like, optional
        A zarr folder. Each finished chunk is written to it at once; called
        again with the same arguments, the sweep computes only the chunks that
        are not there and returns the same Dataset. A store of another sweep is
        refused (:class:`~smclab.sweeps.store.StoreMismatch`) naming what differs.
    client : distributed.Client or str, optional
        Run on this Dask cluster (or the scheduler at this address, e.g.
        ``"tcp://10.0.0.5:8786"``); the sweep is unchanged. Default: an
        embedded cluster (see `scheduler`), closed when the sweep ends or fails.
    scheduler : {"distributed", "processes", "threads", "synchronous"}, optional
        Without `client`: the embedded ``distributed.LocalCluster`` (default,
        loopback only, see :func:`local_cluster`), dask's local multiprocessing
        or threaded scheduler, or one chunk after the other in this process.
    n_workers : int, optional
        Worker processes of the embedded scheduler; default every core.
    chunk_size : int, optional
        Runs per chunk; default about 2e6 samples of runs (a few tenths of a
        second of work, about 128 MB of trajectories while it runs), at most
        1000 runs, and at least 16 chunks. The results do not depend on it, but
        a store remembers it.
    progress : bool, default True
        A progress bar (tqdm: a widget in a notebook, text in a terminal).
    dashboard : bool, default False
        Give the embedded cluster a dashboard, on a loopback port.

    Returns
    -------
    xarray.Dataset
        Dimensions: the grid's axes (coordinates: their values) and ``draw``.
        Variables: each metric of `metrics` (by default of :data:`smclab.metrics.METRICS`
        that applies to a sweep: ``settling_time``, ``overshoot``,
        ``steady_state_error``, ``energy``, ``chattering_index``,
        ``chattering_amplitude``, ``max_abs_u``, ``max_abs_sigma``), its ``attrs`` its
        ``long_name``, ``units`` (in the plant's units) and ``description``; ``t_stop``
        (float, NaN where not applicable), ``status`` (``"ok"``, ``"diverged"``, ``"left domain"``,
        ``"singular"``, ``"invalid"``), ``reason`` (str, empty for ``"ok"``) and each
        drawn knob (over ``draw``; a ``factor`` over ``level`` and ``draw``). ``attrs``
        hold the sweep's description.

    Raises
    ------
    TypeError, ValueError
        For bad arguments, naming the argument, its value and the rule.

    Examples
    --------
    >>> import smclab
    >>> from smclab.gains import gain_set
    >>> law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=0.22)
    >>> ds = smclab.sweep(smclab.BallBeam(), law, grid={"K": [20.0, 50.0]},
    ...                   draws={"m": ("uniform", 0.03, 0.05)}, n_draws=2, seed=1,
    ...                   x0=[0.4, 0, 0, 0], t_final=0.5, scheduler="synchronous",
    ...                   progress=False)
    >>> dict(ds.sizes)
    {'K': 2, 'draw': 2}
    >>> sorted(set(ds.status.values.ravel().tolist()))
    ['ok']
    """
    spec = make_spec(
        plant,
        law,
        grid=grid,
        draws=draws,
        n_draws=n_draws,
        seed=seed,
        x0=x0,
        t_final=t_final,
        Ts=Ts,
        substeps=substeps,
        u_max=u_max,
        disturbance=disturbance,
        sensor=sensor,
        noise=noise,
        controller_model=controller_model,
        gamma_min=gamma_min,
        divergence_bound=divergence_bound,
        backend=backend,
        window=window,
        record_every=record_every,
        metrics=metrics,
        chunk_size=chunk_size,
    )
    if scheduler is not None and client is not None:
        raise ValueError("sweep: give client= (a cluster) or scheduler= (a local one), not both")
    scheduler = DEFAULT_SCHEDULER if scheduler is None else scheduler
    if scheduler not in SCHEDULERS:
        raise ValueError(f"sweep: scheduler = {scheduler!r} is not one of {list(SCHEDULERS)}")
    sink = SweepStore(store, spec) if store is not None else _Memory(spec)
    todo = [i for i, done in enumerate(sink.done()) if not done]
    if todo:
        with _progress_bar(progress, spec.n_chunks, spec.n_chunks - len(todo)) as bar:
            _execute(spec, todo, sink, bar, client, scheduler, n_workers, dashboard)
    return to_dataset(spec, sink.read())


#: The arguments of :func:`sweep` that say where and how it runs, not what it computes.
ENGINE_ARGUMENTS = ("store", "client", "scheduler", "n_workers", "progress", "dashboard")


def spec_arguments(**kwargs):
    """A :func:`sweep` call's arguments for :func:`~smclab.sweeps.spec.make_spec`.

    Parameters
    ----------
    **kwargs
        Keyword arguments of a :func:`sweep` call (without `plant` and `law`).

    Returns
    -------
    dict
        Every argument of :func:`sweep` that describes the runs, with `sweep`'s own
        defaults for those not given, and none of :data:`ENGINE_ARGUMENTS`.
    """
    defaults = {
        name: p.default
        for name, p in inspect.signature(sweep).parameters.items()
        if name not in ("plant", "law") and p.default is not inspect.Parameter.empty
    }
    return {k: v for k, v in {**defaults, **kwargs}.items() if k not in ENGINE_ARGUMENTS}


def trajectories(plant, law, points, **kwargs):
    """The full responses of a few points of a sweep (which keeps only metrics).

    Parameters
    ----------
    plant, law
        As given to :func:`sweep`.
    points : sequence of dict
        Each a point of the sweep's Dataset: a value of every grid axis and a
        ``draw`` index, e.g. ``{"K": 20.0, "draw": 3}`` (``draw`` may be left
        out with one draw).
    **kwargs
        The other arguments of the :func:`sweep` call (``grid``, ``draws``,
        ``n_draws``, ``seed``, ``x0``, ``t_final``, ...); those of its engine
        (``store``, ``client``, ``progress``, ...) are ignored.

    Returns
    -------
    list of SimulationResult
        One single-run result per point, the run the sweep measured there.
    """
    spec = make_spec(plant, law, **spec_arguments(**kwargs))
    layout = spec.layout
    out = []
    for point in points:
        point = dict(point)
        point.setdefault("draw", 0)
        unknown = sorted(set(point) - set(layout.dims))
        missing = [d for d in layout.dims if d not in point]
        if unknown or missing:
            raise ValueError(
                f"trajectories: point {point!r} must give each of {list(layout.dims)}"
                f"; unknown {unknown}, missing {missing}"
            )
        index = []
        for dim in layout.dims:
            values = np.arange(spec.n_draws) if dim == "draw" else spec.grid[dim]
            where = np.flatnonzero(values == point[dim])
            if where.size != 1:
                raise ValueError(
                    f"trajectories: {dim} = {point[dim]!r} is not a value of the "
                    f"sweep's {dim} axis {values.tolist()}"
                )
            index.append(int(where[0]))
        run = int(np.ravel_multi_index([index[d] for d in layout.order], layout.run_shape))
        out.append(simulate_point(spec, run).run(0))
    return out


# -- executing the chunks ---------------------------------------------------------------
def _execute(spec, todo, sink, bar, client, scheduler, n_workers, dashboard):
    def finished(i, result):
        sink.write(i, result)
        bar.update(1)

    if client is not None:
        with _client(client) as c:
            return _on_client(c, spec, todo, finished)
    if scheduler == "distributed":
        from distributed import Client

        with local_cluster(n_workers, dashboard) as cluster, Client(cluster) as c:
            return _on_client(c, spec, todo, finished)
    if scheduler == "synchronous":
        for i in todo:
            finished(i, run_chunk(spec, *spec.chunk(i)))
        return None
    return _on_local_scheduler(spec, todo, finished, scheduler, n_workers)


@contextlib.contextmanager
def _client(client):
    """A given Client as it is, or one we connect (and close) to a scheduler address."""
    if isinstance(client, str):
        from distributed import Client

        with Client(client) as c:
            yield c
        return
    if not hasattr(client, "submit") or not hasattr(client, "scatter"):
        raise TypeError(
            f"sweep: client must be a distributed.Client or a scheduler address, "
            f"got {type(client).__name__}"
        )
    yield client


def _on_client(client, spec, todo, finished):
    """Submit the chunks in `todo` to a distributed client; store each as it finishes."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:12]
    [spec_future] = client.scatter([spec], broadcast=True, hash=False)
    futures = {}
    for i in todo:
        fut = client.submit(
            run_chunk, spec_future, *spec.chunk(i), pure=False, key=f"smclab-sweep-{token}-{i}"
        )
        futures[fut.key] = (i, fut)
    try:
        for fut in as_completed([f for _, f in futures.values()]):
            i = futures[fut.key][0]
            finished(i, fut.result())  # raises the task's error, if it failed
            fut.release()
    finally:
        client.cancel([f for _, f in futures.values()])
        spec_future.release()


def _on_local_scheduler(spec, todo, finished, scheduler, n_workers):
    """The chunks on dask's local multiprocessing or threaded scheduler."""
    import dask
    from dask.callbacks import Callback

    keys = {f"chunk-{i}": i for i in todo}
    graph = {"spec": spec}
    graph.update({k: (run_chunk, "spec", *spec.chunk(i)) for k, i in keys.items()})

    class Writer(Callback):
        def _posttask(self, key, result, dsk, state, worker_id):
            if key in keys:
                finished(keys[key], result)
                state["cache"][key] = None  # written: not kept in memory

    get = dask.multiprocessing.get if scheduler == "processes" else dask.threaded.get
    with Writer():
        get(graph, list(keys), num_workers=n_workers or local_workers())


# -- in memory (no store) ---------------------------------------------------------------
class _Memory:
    """The results of a sweep without a store (same interface as SweepStore)."""

    def __init__(self, spec):
        n = spec.n_runs
        self.spec = spec
        self.arrays = {name: np.full(n, np.nan) for name in fields(spec)}
        self.arrays["status"] = np.full(n, -1, dtype=np.int8)
        self.arrays["reason"] = np.full(n, "", dtype=object)
        self._done = np.zeros(spec.n_chunks, dtype=bool)

    def done(self):
        return self._done

    def write(self, i, result):
        a, b = self.spec.chunk(i)
        for name, values in result.items():
            self.arrays[name][a:b] = values
        self._done[i] = True

    def read(self):
        out = dict(self.arrays)
        out["reason"] = out["reason"].astype(str)
        return out


# -- the Dataset ------------------------------------------------------------------------
def to_dataset(spec, flat):
    """The results over the runs (computed order) as the sweep's :class:`xarray.Dataset`."""
    import xarray as xr

    layout = spec.layout
    coords = {name: values for name, values in spec.grid.items()}
    coords["draw"] = np.arange(spec.n_draws)
    data = {}
    units = signal_units(spec.plant, spec.law)
    for m in spec.metrics:
        attrs = {
            "long_name": m.long_name,
            "units": m.units_for(units),
            "description": m.description,
        }
        data[m.name] = (layout.dims, layout.to_dataset_order(flat[m.name]), attrs)
    data["t_stop"] = (layout.dims, layout.to_dataset_order(flat["t_stop"]), dict(T_STOP))
    codes = np.asarray(flat["status"])
    if np.any(codes < 0):
        raise RuntimeError("sweep: some runs have no result (a chunk is missing)")
    status = np.asarray(STATUS_CODES, dtype=object)[codes].astype(str)
    data["status"] = (
        layout.dims,
        layout.to_dataset_order(status),
        {"long_name": "how the run ended", "codes": list(STATUS_CODES)},
    )
    data["reason"] = (
        layout.dims,
        layout.to_dataset_order(np.asarray(flat["reason"], dtype=str)),
        {"long_name": "why the run stopped or the point is invalid"},
    )
    for j, d in enumerate(spec.draws):
        data[d.knob.name] = _drawn(spec, j, d)
    import json

    # what the results depend on: the description less the chunk size, which they do not
    what = {k: v for k, v in spec.description.items() if k != "chunk_size"}
    attrs = {
        "sweep": json.dumps(what),
        "n_runs": spec.n_runs,
        "plant": type(spec.plant).__name__,
        "law": spec.law.name,
        "backend": spec.backend,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _drawn(spec, j, d):
    """The Dataset variable of draw `d`: its values over ``draw`` (over ``level`` and
    ``draw`` for a ``factor``, whose value depends on the level)."""
    if d.distribution == "values":
        return ("draw",), spec.drawn[:, j], {"long_name": f"given {d.knob.kind} value"}
    if d.distribution != "factor":
        what = f"drawn {d.knob.kind} value, {d.distribution}({d.a:g}, {d.b:g})"
        return ("draw",), spec.drawn[:, j], {"long_name": what}
    levels = spec.grid["level"]
    values = d.value(
        np.broadcast_to(spec.drawn[:, j], (levels.size, spec.n_draws)),
        np.repeat(levels[:, None], spec.n_draws, axis=1),
    )
    what = f"drawn {d.knob.kind} value, loguniform within x/÷ level of {d.a:g}"
    return ("level", "draw"), values, {"long_name": what}


class _NoBar:
    def update(self, n):
        pass


@contextlib.contextmanager
def _progress_bar(progress, total, initial):
    if not progress:
        yield _NoBar()
        return
    from tqdm.auto import tqdm

    bar = tqdm(total=total, initial=initial, desc="sweep", unit="chunk")
    try:
        yield bar
    finally:
        bar.close()
