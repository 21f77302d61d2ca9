"""Benchmark: the sampled-data simulator against a bare numpy loop and python-control.

Run ``python -m smclab.benchmark``. It simulates the ball and beam under
first-order SMC (Table 5.1, simulation gains) for 15 s at Ts = 1 ms

* with :func:`smclab.simulate`, one run and a batch of 1000 runs from
  seeded random initial positions, every sample recorded and every 10th;
* with a bare numpy loop of the same closed loop on the same batch (the
  canonical form, the law and the RK4 step of the plant, nothing checked or
  recorded), the reference for what the simulator's bookkeeping costs, also
  measured with numpy's transparent-huge-page advice off
  (``NUMPY_MADVISE_HUGEPAGE=0``): how the machine hands out memory weighs on
  what recording every sample costs, and the header line says how this one
  does (huge pages, free page reporting to a virtual machine's host);
* with the same batch in which all runs but one leave the beam in the first
  0.1 s, against the batch in which all finish (stopped runs should cost
  nothing);
* with :func:`control.input_output_response` on the same closed loop
  (continuous-time, as python-control has no zero-order-hold path);
* with the compiled backend, ``simulate(..., backend="numba")``, one run and
  the batch, against :func:`hand_loop`, the same closed loop written by hand
  as one numba function (the plant, its canonical form and FOSMC typed out,
  one RK4 step per sample, x and u recorded at every sample, nothing
  checked): the floor for compiled code. Compile times are measured apart, in
  fresh interpreters with an empty cache and then with the cache filled,

and prints seconds per run and the ratios. It also times, in fresh
interpreters, ``import smclab`` (lazy: nothing heavy), the same import followed
by every public name (what ``import smclab`` loaded before it was lazy),
``from smclab.report import write_results`` (what each notebook imports) and
``python -m smclab --help``; ``--import-only`` prints just these.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import subprocess
import sys
import time
import types

import control
import numpy as np

import smclab
from smclab.data import scenario
from smclab.gains import gain_set


def _best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def _interleaved_best(runs, rounds, repeat):
    """Best time of each of `runs` (name -> function), each run `repeat(name)` times in a
    row and all in turn `rounds` times, so that a machine busy for a while slows all alike."""
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(rounds):
        for name, fn in runs.items():
            best[name] = min(best[name], _best_of(fn, repeat(name)))
    return best


def _print_rows(rows, digits):
    """The table of (label, seconds, runs): seconds in total and per run."""
    print(f"{'method':<66}{'s total':>10}{'s / run':>12}")
    for label, seconds, runs in rows:
        print(f"{label:<66}{seconds:>10.{digits}f}{seconds / runs:>12.5f}")


def bare_loop(plant, law, x0, t_final, Ts):
    """The closed loop with nothing but numpy: canonical form, law, one RK4 step per sample.

    No validation, no recording, no status, no failure handling: the floor
    under :func:`smclab.simulate` for the same batch. The law must have no
    internal state (FOSMC). Returns the final state.
    """
    form_of, rhs = plant.normal_form.evaluate, plant.rhs
    x, h = np.array(x0, dtype=float), Ts
    for k in range(int(round(t_final / Ts))):
        t = k * Ts
        u = law.evaluate(t, {}, form_of(x)).u
        k1 = rhs(t, x, u)
        k2 = rhs(t, x + 0.5 * h * k1, u)
        k3 = rhs(t, x + 0.5 * h * k2, u)
        k4 = rhs(t, x + h * k3, u)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return x


# The hand-written compiled loop: ball and beam (4.44), its canonical form (4.45)-(4.48) and
# FOSMC (5.43), typed out for this one plant and law; numba compiles them on first use
# (hand_loop()). Plain functions here, so that they read as what they are.
def _hand_field(r, v, b, w, u, p):
    """(4.44): (r', r'', beta', beta''), with the parameters ``p = (g, m, M, L, T1, T2, T4)``."""
    g, m, M, L, T1, T2, T4 = p
    beam = u - (2 * m * r * v + T2) * w - (m * g * r + L / 2 * M * g) * math.cos(b)
    return v, -g * math.sin(b) / T4, w, beam / (m * r * r + T1)


def _hand_loop(X0, g, m, M, L, T1, T2, T4, c1, c2, c3, K, r_d, Ts, n_steps):
    """FOSMC on the ball and beam, every run of X0 (4, N): x and u of every sample."""
    h, p = Ts, (g, m, M, L, T1, T2, T4)
    out_x = np.empty((X0.shape[1], n_steps + 1, 4))
    out_u = np.empty((X0.shape[1], n_steps + 1))
    for run in range(X0.shape[1]):
        r, v, b, w = X0[0, run], X0[1, run], X0[2, run], X0[3, run]
        for k in range(n_steps + 1):
            # canonical form: xi = (r, r', r'', r'''), xi4' = phi + gamma u
            sb, cb = math.sin(b), math.cos(b)
            inertia = m * r * r + T1
            drift = (-(2 * m * r * v + T2) * w - (m * g * r + L / 2 * M * g) * cb) / inertia
            xi3, xi4 = -g * sb / T4, -g * cb * w / T4
            phi = g / T4 * (sb * w * w - cb * drift)
            gamma = -g * cb / (T4 * inertia)
            # FOSMC on sigma = c1 e1 + c2 e2 + c3 e3 + e4
            sigma = c1 * (r - r_d) + c2 * v + c3 * xi3 + xi4
            known = c1 * v + c2 * xi3 + c3 * xi4
            u = (-known - phi - K * np.sign(sigma)) / gamma
            out_x[run, k, 0], out_x[run, k, 1], out_x[run, k, 2], out_x[run, k, 3] = r, v, b, w
            out_u[run, k] = u
            if k == n_steps:
                break
            # one RK4 step with u held
            r1, v1, b1, w1 = _hand_field(r, v, b, w, u, p)
            r2, v2, b2, w2 = _hand_field(
                r + h / 2 * r1, v + h / 2 * v1, b + h / 2 * b1, w + h / 2 * w1, u, p
            )
            r3, v3, b3, w3 = _hand_field(
                r + h / 2 * r2, v + h / 2 * v2, b + h / 2 * b2, w + h / 2 * w2, u, p
            )
            r4, v4, b4, w4 = _hand_field(r + h * r3, v + h * v3, b + h * b3, w + h * w3, u, p)
            r += h / 6 * (r1 + 2 * (r2 + r3) + r4)
            v += h / 6 * (v1 + 2 * (v2 + v3) + v4)
            b += h / 6 * (b1 + 2 * (b2 + b3) + b4)
            w += h / 6 * (w1 + 2 * (w2 + w3) + w4)
    return out_x, out_u


def hand_loop():
    """:func:`_hand_loop` compiled with numba (in memory, not cached)."""
    from numba import njit

    field = njit(_hand_field)
    return njit(types.FunctionType(_hand_loop.__code__, {**globals(), "_hand_field": field}))


def _hand_arguments(plant, law, X0, t_final, Ts):
    p = plant.params
    c1, c2, c3 = law.c
    return (
        np.ascontiguousarray(X0),
        p.g,
        p.m,
        p.M,
        p.L,
        p.T1,
        p.T2,
        p.T4,
        c1,
        c2,
        c3,
        law.K,
        law.reference.value,
        Ts,
        int(round(t_final / Ts)),
    )


#: A fresh interpreter's first compiled simulation: its time and the warm one's.
_COMPILE_PROBE = """
import time, smclab
from smclab.data import scenario
from smclab.gains import gain_set
sp = scenario("set_point")
plant = smclab.BallBeam()
law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=sp["r_d"])
plant.normal_form
times = []
for _ in range(2):
    start = time.perf_counter()
    smclab.simulate(plant, law, sp["x0"], sp["t_final"], Ts=1e-3, backend="numba")
    times.append(time.perf_counter() - start)
print(*times)
"""


def compile_times():
    """``(empty cache, cache filled)``: a fresh interpreter's first compiled simulation minus
    its second, each with the same new cache folder (numba imported, code generated and
    compiled or loaded)."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "SMCLAB_CACHE": folder}
        env.pop("NUMBA_CACHE_DIR", None)
        out = []
        for _ in range(2):
            text = subprocess.run(
                [sys.executable, "-c", _COMPILE_PROBE],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            first, warm = (float(v) for v in text.split())
            out.append(first - warm)
    return tuple(out)


def compiled_times(plant, law, x0, X0, t_final, Ts, repeat=3):
    """Best times of the compiled backend and of the hand-written loop, one run and the batch.

    Each is run `repeat` times in a row (5 `repeat` for one run), and all in turn twice.
    """
    hand = hand_loop()
    start = time.perf_counter()
    hand(*_hand_arguments(plant, law, x0[:, None], 0.01, Ts))
    hand_compile = time.perf_counter() - start
    one = _hand_arguments(plant, law, x0[:, None], t_final, Ts)
    many = _hand_arguments(plant, law, X0, t_final, Ts)
    smclab.simulate(plant, law, x0, 0.01, Ts=Ts, backend="numba")  # load or compile
    runs = {
        "numba 1 run": lambda: smclab.simulate(plant, law, x0, t_final, Ts=Ts, backend="numba"),
        "hand 1 run": lambda: hand(*one),
        "numba batch": lambda: smclab.simulate(plant, law, X0, t_final, Ts=Ts, backend="numba"),
        "numba batch every 10th": lambda: smclab.simulate(
            plant, law, X0, t_final, Ts=Ts, backend="numba", record_every=10
        ),
        "hand batch": lambda: hand(*many),
    }
    best = _interleaved_best(runs, 2, lambda name: repeat if "batch" in name else 5 * repeat)
    res = smclab.simulate(plant, law, x0, t_final, Ts=Ts, backend="numba")
    best["final r"] = (float(res.x[0, -1]), float(hand(*one)[0][0, -1, 0]))
    best["hand compile"] = hand_compile
    return best


def _print_compiled(plant, law, x0, X0, t_final, Ts, numpy_single, numpy_batch, n):
    import numba

    best = compiled_times(plant, law, x0, X0, t_final, Ts)
    cold, cached = compile_times()
    print()
    print(f"compiled loops (numba {numba.__version__}), best of several runs:")
    rows = [
        ("simulate(backend='numba'), 1 run", best["numba 1 run"], 1),
        ("hand-written numba loop, 1 run", best["hand 1 run"], 1),
        (f"simulate(backend='numba'), batch of {n} (every sample kept)", best["numba batch"], n),
        (
            f"simulate(backend='numba'), batch of {n} (every 10th sample kept)",
            best["numba batch every 10th"],
            n,
        ),
        (
            f"hand-written numba loop, batch of {n} (x, u of every sample kept)",
            best["hand batch"],
            n,
        ),
    ]
    _print_rows(rows, 4)
    print(
        f"compile: backend {cold:.1f} s in a new interpreter with an empty cache, "
        f"{cached:.2f} s with the cache filled; hand-written loop {best['hand compile']:.1f} s"
    )
    numba_r, hand_r = best["final r"]
    print(f"final ball position: backend {numba_r:.6f} m, hand-written {hand_r:.6f} m")
    print(
        f"1 run, backend / hand-written:         {best['numba 1 run'] / best['hand 1 run']:6.2f}"
        "   (at most 5)"
    )
    print(
        f"1 run, numpy backend / numba backend:  {numpy_single / best['numba 1 run']:6.0f}"
        "   (at least 100)"
    )
    print(
        f"batch, backend / hand-written:         {best['numba batch'] / best['hand batch']:6.2f}"
        "   (at most 2)"
    )
    print(f"batch, numpy backend / numba backend:  {numpy_batch / best['numba batch']:6.1f}")


def _hugepage_ratio(runs):
    """The every-sample / bare ratio in a fresh interpreter with numpy's huge-page advice off.

    numpy asks the kernel for transparent huge pages on large arrays, such as
    the 0.72 GB of recording buffers of a batch of 1000 with every sample
    kept; ``NUMPY_MADVISE_HUGEPAGE=0`` (numpy's switch) shows what the ratio
    is with the kernel's 4 KiB pages.
    """
    code = "import smclab.benchmark as b; b._print_batch_ratios(" + str(runs) + ")"
    env = {**os.environ, "NUMPY_MADVISE_HUGEPAGE": "0"}
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, env=env, capture_output=True, text=True
    ).stdout
    return float(out.split()[-1])


def _print_batch_ratios(runs):
    """Print the every-sample / bare ratio (used by :func:`_hugepage_ratio`)."""
    sp = scenario("set_point")
    plant = smclab.BallBeam()
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=sp["r_d"])
    X0 = _batch_x0(runs)
    times = batch_times(plant, law, X0, sp["t_final"], 1e-3)
    print(times["every sample"] / times["bare"])


def _batch_x0(runs):
    rng = np.random.default_rng(0)
    X0 = np.zeros((4, runs))
    X0[0] = rng.uniform(0.25, 0.4, runs)
    return X0


def _memory_settings():
    """How the kernel hands out memory: transparent huge pages and free page reporting.

    E.g. ``transparent huge pages enabled=madvise defrag=madvise; free page
    reporting (155 GiB handed back since boot)``. With free page reporting
    (``page_reporting``, a virtual machine's balloon device) free memory goes
    back to the host, and pages touched later come back from it one fault at a
    time: the reason the simulator writes its recording buffers when it makes
    them (:func:`smclab.simulation.recorder._unrecorded`).
    """

    def chosen(path):
        try:
            text = open(path).read()
        except OSError:
            return "?"
        return text[text.find("[") + 1 : text.find("]")] if "[" in text else text.strip()

    thp, reporting = "/sys/kernel/mm/transparent_hugepage/", "/sys/module/page_reporting/"
    reported = chosen(reporting + "parameters/reported_kib")  # this VM kernel's counter
    if reported.isdigit():
        pages = f"free page reporting ({int(reported) / 2**20:.0f} GiB handed back since boot)"
    else:
        pages = "free page reporting " + ("in the kernel" if os.path.isdir(reporting) else "off")
    return (
        f"transparent huge pages enabled={chosen(thp + 'enabled')} "
        f"defrag={chosen(thp + 'defrag')}; {pages}"
    )


def batch_times(plant, law, X0, t_final, Ts, repeat=3, rounds=3):
    """Best times of the bare loop and of simulate (every sample kept, every 10th).

    Each is run `repeat` times in a row, and the three in turn `rounds` times,
    so that a machine busy for a while slows all three alike.
    """
    runs = {
        "bare": lambda: bare_loop(plant, law, X0, t_final, Ts),
        "every sample": lambda: smclab.simulate(plant, law, X0, t_final, Ts=Ts, backend="numpy"),
        "every 10th": lambda: smclab.simulate(
            plant, law, X0, t_final, Ts=Ts, record_every=10, backend="numpy"
        ),
    }
    return _interleaved_best(runs, rounds, lambda name: repeat)


def control_time(plant, law, x0, t_final, Ts):
    """Seconds and response of :func:`control.input_output_response` on the same closed loop.

    The loop is continuous (python-control has no zero-order-hold path): RK45
    with its adaptive step resolving every switch of ``sign(sigma)``.
    """
    nf = plant.normal_form

    def closed_loop(t, x, u, params):
        return plant.rhs(t, x, law.evaluate(t, {}, nf.evaluate(x)).u)

    sys = control.nlsys(closed_loop, None, states=4, inputs=0, outputs=4)
    T = np.linspace(0, t_final, int(t_final / Ts) + 1)
    start = time.perf_counter()
    resp = control.input_output_response(sys, T, X0=x0)
    return time.perf_counter() - start, resp


#: (label, arguments of a fresh ``python``) for the import-time table.
IMPORTS = (
    ("python -c pass (the interpreter alone)", ["-c", "pass"]),
    ("import smclab", ["-c", "import smclab"]),
    (
        "import smclab, then every public name (the eager import of before)",
        ["-c", "import smclab\nfor name in smclab.__all__: getattr(smclab, name)"],
    ),
    ("from smclab.report import write_results", ["-c", "from smclab.report import write_results"]),
    ("python -m smclab --help", ["-m", "smclab", "--help"]),
)


def import_times(repeat=5):
    """Best wall time, in seconds, of a fresh interpreter running each of :data:`IMPORTS`."""

    def run(arguments):
        subprocess.run([sys.executable, *arguments], check=True, stdout=subprocess.DEVNULL)

    return {label: _best_of(lambda a=arguments: run(a), repeat) for label, arguments in IMPORTS}


def _print_import_times(repeat=5):
    times = import_times(repeat)
    print(f"{'fresh interpreter, best of ' + str(repeat):<70}{'s':>8}")
    for label, seconds in times.items():
        print(f"{label:<70}{seconds:>8.3f}")
    lazy, eager = times["import smclab"], times[IMPORTS[2][0]]
    print(f"import smclab takes {lazy / eager:.1%} of the eager import")


def _arguments(argv):
    """The command line's options."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=1000, help="batch size (default 1000)")
    parser.add_argument(
        "--skip-control",
        action="store_true",
        help="skip the (slow) input_output_response measurement",
    )
    parser.add_argument(
        "--skip-compiled",
        action="store_true",
        help="skip the compiled backend and the hand-written numba loop",
    )
    parser.add_argument(
        "--skip-sweep",
        action="store_true",
        help="skip the sweep on Dask (smclab.sweeps.benchmark, 10 000 runs)",
    )
    parser.add_argument("--import-only", action="store_true", help="time the imports only")
    return parser.parse_args(argv)


def _print_header(t_final, Ts):
    """What was measured and on what machine."""
    print(
        f"smclab benchmark: ball and beam, FOSMC (Table 5.1 simulation), "
        f"{t_final:g} s at Ts = {Ts * 1e3:g} ms ({int(t_final / Ts)} samples)"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}, control {control.__version__}"
    )
    print(f"memory: {_memory_settings()}")
    print()


def main(argv=None):
    """``python -m smclab.benchmark``: measure and print (see the module's docstring).

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``).
    """
    args = _arguments(argv)
    if args.import_only:
        _print_import_times()
        return
    _simulation_benchmark(args)
    if not args.skip_sweep:
        from .sweeps import benchmark as sweep_benchmark

        print()
        sweep_benchmark.main()


def _simulation_benchmark(args):
    """The simulator's part of :func:`main`: single runs, batches, the compiled backend."""

    sp = scenario("set_point")
    x0, t_final, Ts = np.array(sp["x0"]), sp["t_final"], 1e-3
    plant = smclab.BallBeam()
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=sp["r_d"])
    smclab.simulate(plant, law, x0, 0.1, Ts=Ts, backend="numpy")  # warm-up (sympy derivation)

    single = _best_of(lambda: smclab.simulate(plant, law, x0, t_final, Ts=Ts, backend="numpy"), 3)
    X0 = _batch_x0(args.runs)
    times = batch_times(plant, law, X0, t_final, Ts)
    no_hugepages = _hugepage_ratio(args.runs)
    res = smclab.simulate(plant, law, X0, t_final, Ts=Ts, record_every=10, backend="numpy")
    finished = int(np.sum(res.ok))
    # all runs but the first roll off the end of the beam within 0.1 s
    X0_off = np.tile(np.array([[0.39], [0.6], [0.0], [0.0]]), args.runs)
    X0_off[:, 0] = X0[:, 0]
    off = smclab.simulate(plant, law, X0_off, t_final, Ts=Ts, record_every=10, backend="numpy")
    assert int(np.sum(off.ok)) == 1 and max(s.t for s in off.status[1:]) < 0.1
    stopped = _best_of(
        lambda: smclab.simulate(
            plant, law, X0_off, t_final, Ts=Ts, record_every=10, backend="numpy"
        ),
        3,
    )

    _print_header(t_final, Ts)
    n = args.runs
    rows = [
        ("smclab.simulate, 1 run", single, 1),
        (f"bare numpy loop, batch of {n} (nothing recorded)", times["bare"], n),
        (f"smclab.simulate, batch of {n} (every sample kept)", times["every sample"], n),
        (f"smclab.simulate, batch of {n} (every 10th sample kept)", times["every 10th"], n),
        (f"smclab.simulate, batch of {n}, all but one off the beam by 0.1 s", stopped, n),
    ]
    _print_rows(rows, 3)
    if not args.skip_control:
        ctl, resp = control_time(plant, law, x0, t_final, Ts)
        label = "control.input_output_response, 1 run (RK45)"
        print(f"{label:<66}{ctl:>10.3f}{ctl:>12.4f}")
    print()
    bare = times["bare"]
    print(f"batch / bare loop, every sample kept:   {times['every sample'] / bare:.2f}")
    print(f"  the same with NUMPY_MADVISE_HUGEPAGE=0:  {no_hugepages:.2f}")
    print(f"batch / bare loop, every 10th kept:     {times['every 10th'] / bare:.2f}")
    print(f"all but one off the beam / all finish:  {stopped / times['every 10th']:.2f}")
    if not args.skip_control:
        print(
            f"throughput, batch vs input_output_response: {ctl / (times['every 10th'] / n):,.0f} x"
        )
        print(
            f"final ball position: smclab {res.x[0, 0, -1]:.4f} m, python-control "
            f"{resp.states[0, -1]:.4f} m (r_d = {sp['r_d']:g} m)"
        )
    print(f"batch runs finished: {finished} of {args.runs}")
    if not args.skip_compiled:
        _print_compiled(plant, law, x0, X0, t_final, Ts, single, times["every sample"], n)
    print()
    _print_import_times()


if __name__ == "__main__":
    main()
