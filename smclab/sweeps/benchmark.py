"""What a sweep costs: ``python -m smclab.sweeps.benchmark``.

A sweep of 10 000 runs (FOSMC on the ball and beam, 100 switching gains x 100
drawn ball masses, 5 s runs: a short horizon, so that the benchmark takes about a
minute on two cores) is timed four ways:

1. the baseline: the same chunks' batched :func:`smclab.simulate` calls, built
   here from the public API, in this process one after the other;
2. :func:`smclab.sweep` on a running ``LocalCluster`` of one worker;
3. the same on two workers;
4. the embedded default, cluster start included.

It prints the throughput of two workers against one (the issue's target: at
least 1.7x) and the engine's cost against the baseline at one worker (at most
1.15x), in wall time and in CPU time (the workers' and this process's, which
hosts the scheduler and the client), with the load average: on a machine whose
cores other jobs share, wall time measures them too, and the CPU time per run
and the cores the sweep got say what the engine itself costs. Then the
arithmetic for 10^6 runs of 15 s.
"""

from __future__ import annotations

import os
import time

import numpy as np

__all__ = ["main", "run"]

C = (80.0, 48.0, 24.0)
X0 = (0.4, 0.0, 0.0, 0.0)


def _setup(n_gains, n_draws, t_final):
    import smclab
    from smclab.laws import FOSMC

    plant = smclab.BallBeam()
    law = FOSMC(c=C, K=50.0, reference=0.22)
    kwargs = dict(
        grid={"K": np.linspace(20.0, 60.0, n_gains)},
        draws={"m": ("uniform", 0.03, 0.05)},
        n_draws=n_draws,
        seed=2026,
        x0=X0,
        t_final=t_final,
        Ts=1e-3,
        progress=False,
    )
    return plant, law, kwargs


def _baseline(plant, kwargs, m):
    """The sweep's simulate calls (one per gain, its runs batched), one after the other, here."""
    import smclab
    from smclab.laws import FOSMC

    x0 = np.repeat(np.asarray(X0)[:, None], m.size, axis=1)
    perturbed = smclab.BallBeam(plant.params.replace(m=m))
    start = time.perf_counter()
    for K in kwargs["grid"]["K"]:
        smclab.simulate(
            perturbed,
            FOSMC(c=C, K=float(K), reference=0.22),
            x0,
            kwargs["t_final"],
            kwargs["Ts"],
            controller_model=plant,
            backend="numba",
        )
    return time.perf_counter() - start


def _warm(client, plant, law):
    """Load smclab and the compiled loop on every worker (a tiny sweep)."""
    import smclab

    smclab.sweep(
        plant,
        law,
        grid={"K": [10.0, 20.0, 30.0, 40.0]},
        draws={"m": ("uniform", 0.03, 0.05)},
        n_draws=2,
        seed=0,
        x0=X0,
        t_final=0.01,
        client=client,
        chunk_size=2,
        progress=False,
    )


def _on_clusters(plant, law, kwargs):
    """Wall time, CPU time and Dataset of the sweep on a running cluster of 1 and of 2 workers."""
    from distributed import Client

    import smclab

    from .engine import local_cluster

    times, cpus, results = {}, {}, {}
    for workers in (1, 2):
        with local_cluster(workers) as cluster, Client(cluster) as client:
            _warm(client, plant, law)
            before = _cpu(client)
            start = time.perf_counter()
            results[workers] = smclab.sweep(plant, law, client=client, **kwargs)
            times[workers] = time.perf_counter() - start
            cpus[workers] = _cpu(client) - before
    return times, cpus, results


def run(n_gains=100, n_draws=100, t_final=5.0):
    """Time the sweep (see the module); yields the lines to print.

    Parameters
    ----------
    n_gains, n_draws : int
        The grid's size over K and the number of draws of the ball's mass.
    t_final : float
        Horizon of each run, s.

    Yields
    ------
    str
    """
    import smclab

    from .chunk import run_chunk
    from .engine import spec_arguments
    from .spec import make_spec

    plant, law, kwargs = _setup(n_gains, n_draws, t_final)
    n = n_gains * n_draws
    ref = smclab.sweep(
        plant, law, scheduler="synchronous", **{**kwargs, "grid": {"K": [50.0]}, "n_draws": 2}
    )  # compile once
    del ref
    spec = make_spec(plant, law, **spec_arguments(**kwargs))
    yield (
        f"sweep: FOSMC on BallBeam, {n_gains} K x {n_draws} draws of m = {n} runs of "
        f"{t_final:g} s (Ts = 1 ms, a short horizon), {spec.n_chunks} chunks of "
        f"{spec.chunk_size} runs (the default), backend {spec.backend}"
    )
    m = spec.drawn[:, 0]  # the sweep's masses
    yield f"  load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
    cpu = time.process_time()
    base = _baseline(plant, kwargs, m)
    base_cpu = time.process_time() - cpu
    yield (
        f"  in-process batched simulate, one call per K after the other: {base:6.2f} s "
        f"({1e3 * base / n:.3f} ms/run, {1e3 * base / n / t_final:.3f} ms per simulated s)"
    )
    start, cpu = time.perf_counter(), time.process_time()
    for i in range(spec.n_chunks):
        run_chunk(spec, *spec.chunk(i))
    chunks, chunks_cpu = time.perf_counter() - start, time.process_time() - cpu
    yield (
        f"  in-process run_chunk (simulate + metrics), chunk after chunk: {chunks:6.2f} s "
        f"(metrics {100 * (chunks - base) / base:+.0f} %)"
    )
    times, cpus, results = _on_clusters(plant, law, kwargs)
    yield (
        f"  sweep on a running LocalCluster, 1 worker:  {times[1]:6.2f} s -> engine cost "
        f"{times[1] / base:.2f}x the bare simulate calls (target <= 1.15x), "
        f"{times[1] / chunks:.2f}x the same chunks in-process"
    )
    yield (
        f"  sweep on a running LocalCluster, 2 workers: {times[2]:6.2f} s -> "
        f"{times[1] / times[2]:.2f}x the throughput of 1 worker (target >= 1.7x)"
    )
    yield (
        f"  CPU time (workers + scheduler/client process): in-process "
        f"{base_cpu:.2f} s bare, {chunks_cpu:.2f} s with metrics; sweep "
        f"{cpus[1]:.2f} s on 1 worker ({cpus[1] / chunks_cpu:.2f}x), {cpus[2]:.2f} s on 2 "
        f"({cpus[2] / chunks_cpu:.2f}x)"
    )
    yield (
        f"  cores the sweep got: {cpus[1] / times[1]:.2f} with 1 worker, "
        f"{cpus[2] / times[2]:.2f} with 2 (of {os.cpu_count()}; other processes had the "
        f"rest); throughput per core-second, 2 workers / 1: "
        f"{cpus[1] / cpus[2]:.2f}"
    )
    start = time.perf_counter()
    default = smclab.sweep(plant, law, **kwargs)
    total = time.perf_counter() - start
    yield (
        f"  smclab.sweep() default (embedded cluster on every core, start and close "
        f"included): {total:6.2f} s"
    )
    same = results[1].identical(results[2]) and results[1].identical(default)
    yield f"  the three Datasets identical: {same}"
    yield f"  load average after: {os.getloadavg()[0]:.2f} (other processes share the cores)"
    per_run = cpus[1] / n / t_final * 15.0  # core-seconds per 15 s run
    yield (
        f"  10^6 runs of 15 s at {1e3 * per_run:.2f} ms of one core each (the 1-worker "
        f"sweep's CPU time, scaled): "
        f"{per_run * 1e6 / 60:.0f} core-minutes; on N cores about "
        f"{per_run * 1e6 / 60:.0f}/N minutes (N = 2: {per_run * 1e6 / 120:.0f} min, "
        f"N = 64: {per_run * 1e6 / 64:.0f} s)"
    )


def _cpu(client):
    """CPU seconds used so far by the workers and by this process (scheduler, client)."""
    return sum(client.run(time.process_time).values()) + time.process_time()


def main():
    """Print the benchmark's lines (see the module)."""
    for line in run():
        print(line, flush=True)


if __name__ == "__main__":
    main()
