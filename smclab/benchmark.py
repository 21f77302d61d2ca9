"""Benchmark: the sampled-data simulator against a bare numpy loop and python-control.

Run ``python -m smclab.benchmark``. It simulates the ball and beam under
first-order SMC (Table 5.1, simulation gains) for 15 s at Ts = 1 ms

* with :func:`smclab.simulate`, one run and a batch of 1000 runs from
  seeded random initial positions, every sample recorded and every 10th;
* with a bare numpy loop of the same closed loop on the same batch (the
  canonical form, the law and the RK4 step of the plant, nothing checked or
  recorded), the reference for what the simulator's bookkeeping costs, also
  measured with numpy's transparent-huge-page advice off
  (``NUMPY_MADVISE_HUGEPAGE=0``), which isolates the cost of the machine's
  memory compaction from the simulator's own;
* with the same batch in which all runs but one leave the beam in the first
  0.1 s, against the batch in which all finish (stopped runs should cost
  nothing);
* with :func:`control.input_output_response` on the same closed loop
  (continuous-time, as python-control has no zero-order-hold path),

and prints seconds per run and the ratios. It also times, in fresh
interpreters, ``import smclab`` (lazy: nothing heavy), the same import followed
by every public name (what ``import smclab`` loaded before it was lazy),
``from smclab.report import write_results`` (what each notebook imports) and
``python -m smclab --help``; ``--import-only`` prints just these.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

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


def _hugepage_ratio(runs):
    """The every-sample / bare ratio in a fresh interpreter with numpy's huge-page advice off.

    numpy asks the kernel for transparent huge pages on large arrays. Where the
    kernel compacts memory to find them (``defrag`` set to ``madvise``, as on the
    CI machine), the first touch of a fresh recording buffer stalls, about a
    second per gigabyte here, which is what recording every sample of a large
    batch costs beyond the loop. ``NUMPY_MADVISE_HUGEPAGE=0`` (numpy's switch)
    shows the simulator's own cost.
    """
    code = ("import smclab.benchmark as b; b._print_batch_ratios(" + str(runs) + ")")
    env = {**os.environ, "NUMPY_MADVISE_HUGEPAGE": "0"}
    out = subprocess.run([sys.executable, "-c", code], check=True, env=env,
                         capture_output=True, text=True).stdout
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


def _transparent_hugepages():
    """The kernel's transparent huge page settings, e.g. ``enabled=madvise defrag=madvise``."""
    def chosen(name):
        try:
            text = open(f"/sys/kernel/mm/transparent_hugepage/{name}").read()
        except OSError:
            return "?"
        return text[text.find("[") + 1:text.find("]")] if "[" in text else text.strip()
    return f"enabled={chosen('enabled')} defrag={chosen('defrag')}"


def batch_times(plant, law, X0, t_final, Ts, repeat=3, rounds=2):
    """Best times of the bare loop and of simulate (every sample kept, every 10th).

    Each is run `repeat` times in a row, and the three in turn `rounds` times,
    so that a machine busy for a while slows all three alike.
    """
    runs = {"bare": lambda: bare_loop(plant, law, X0, t_final, Ts),
            "every sample": lambda: smclab.simulate(plant, law, X0, t_final, Ts=Ts),
            "every 10th": lambda: smclab.simulate(plant, law, X0, t_final, Ts=Ts,
                                                  record_every=10)}
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(rounds):
        for name, fn in runs.items():
            best[name] = min(best[name], _best_of(fn, repeat))
    return best


#: (label, arguments of a fresh ``python``) for the import-time table.
IMPORTS = (
    ("python -c pass (the interpreter alone)", ["-c", "pass"]),
    ("import smclab", ["-c", "import smclab"]),
    ("import smclab, then every public name (the eager import of before)",
     ["-c", "import smclab\nfor name in smclab.__all__: getattr(smclab, name)"]),
    ("from smclab.report import write_results", ["-c", "from smclab.report import write_results"]),
    ("python -m smclab --help", ["-m", "smclab", "--help"]),
)


def import_times(repeat=5):
    """Best wall time, in seconds, of a fresh interpreter running each of :data:`IMPORTS`."""
    def run(arguments):
        subprocess.run([sys.executable, *arguments], check=True, stdout=subprocess.DEVNULL)
    return {label: _best_of(lambda: run(arguments), repeat) for label, arguments in IMPORTS}


def _print_import_times(repeat=5):
    times = import_times(repeat)
    print(f"{'fresh interpreter, best of ' + str(repeat):<70}{'s':>8}")
    for label, seconds in times.items():
        print(f"{label:<70}{seconds:>8.3f}")
    lazy, eager = times["import smclab"], times[IMPORTS[2][0]]
    print(f"import smclab takes {lazy / eager:.1%} of the eager import")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=1000, help="batch size (default 1000)")
    parser.add_argument("--skip-control", action="store_true",
                        help="skip the (slow) input_output_response measurement")
    parser.add_argument("--import-only", action="store_true", help="time the imports only")
    args = parser.parse_args(argv)
    if args.import_only:
        _print_import_times()
        return

    sp = scenario("set_point")
    x0, t_final, Ts = np.array(sp["x0"]), sp["t_final"], 1e-3
    plant = smclab.BallBeam()
    law = gain_set("5.1", "FOSMC", "simulation").make_law(reference=sp["r_d"])
    smclab.simulate(plant, law, x0, 0.1, Ts=Ts)            # warm-up (sympy derivation)

    single = _best_of(lambda: smclab.simulate(plant, law, x0, t_final, Ts=Ts), 3)
    X0 = _batch_x0(args.runs)
    times = batch_times(plant, law, X0, t_final, Ts)
    no_hugepages = _hugepage_ratio(args.runs)
    res = smclab.simulate(plant, law, X0, t_final, Ts=Ts, record_every=10)
    finished = int(np.sum(res.ok))
    # all runs but the first roll off the end of the beam within 0.1 s
    X0_off = np.tile(np.array([[0.39], [0.6], [0.0], [0.0]]), args.runs)
    X0_off[:, 0] = X0[:, 0]
    off = smclab.simulate(plant, law, X0_off, t_final, Ts=Ts, record_every=10)
    assert int(np.sum(off.ok)) == 1 and max(s.t for s in off.status[1:]) < 0.1
    stopped = _best_of(lambda: smclab.simulate(plant, law, X0_off, t_final, Ts=Ts,
                                               record_every=10), 3)

    print(f"smclab benchmark: ball and beam, FOSMC (Table 5.1 simulation), "
          f"{t_final:g} s at Ts = {Ts * 1e3:g} ms ({int(t_final / Ts)} samples)")
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}, control {control.__version__}")
    print()
    n = args.runs
    rows = [("smclab.simulate, 1 run", single, 1),
            (f"bare numpy loop, batch of {n} (nothing recorded)", times["bare"], n),
            (f"smclab.simulate, batch of {n} (every sample kept)", times["every sample"], n),
            (f"smclab.simulate, batch of {n} (every 10th sample kept)", times["every 10th"], n),
            (f"smclab.simulate, batch of {n}, all but one off the beam by 0.1 s", stopped, n)]
    print(f"{'method':<66}{'s total':>10}{'s / run':>12}")
    for label, seconds, runs in rows:
        print(f"{label:<66}{seconds:>10.3f}{seconds / runs:>12.5f}")
    if not args.skip_control:
        nf = plant.normal_form

        def closed_loop(t, x, u, params):
            return plant.rhs(t, x, law.evaluate(t, {}, nf.evaluate(x)).u)

        sys = control.nlsys(closed_loop, None, states=4, inputs=0, outputs=4)
        T = np.linspace(0, t_final, int(t_final / Ts) + 1)
        start = time.perf_counter()
        resp = control.input_output_response(sys, T, X0=x0)
        ctl = time.perf_counter() - start
        label = "control.input_output_response, 1 run (RK45)"
        print(f"{label:<66}{ctl:>10.3f}{ctl:>12.4f}")
    print()
    bare = times["bare"]
    print(f"batch / bare loop, every sample kept:   {times['every sample'] / bare:.2f}")
    print(f"  the same with NUMPY_MADVISE_HUGEPAGE=0:  {no_hugepages:.2f}   (transparent huge "
          f"pages: {_transparent_hugepages()})")
    print(f"batch / bare loop, every 10th kept:     {times['every 10th'] / bare:.2f}")
    print(f"all but one off the beam / all finish:  {stopped / times['every 10th']:.2f}")
    if not args.skip_control:
        print(f"throughput, batch vs input_output_response: "
              f"{ctl / (times['every 10th'] / n):,.0f} x")
        print(f"final ball position: smclab {res.x[0, 0, -1]:.4f} m, python-control "
              f"{resp.states[0, -1]:.4f} m (r_d = {sp['r_d']:g} m)")
    print(f"batch runs finished: {finished} of {args.runs}")
    print()
    _print_import_times()


if __name__ == "__main__":
    main()
