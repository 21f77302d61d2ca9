"""Which printed numbers of the notebooks depend on the last bits of the arithmetic?

Re-executes notebooks with every initial state that `smclab.simulate` receives nudged
by one unit in the last place (``np.nextafter`` towards zero, which keeps a state on
the edge of a model's domain inside it)
and prints each text output that no longer matches the committed one, after the
sanitising that nbval applies. A printed number that moves under a 1-ulp change of x0
moves on another CPU too (another libm, BLAS kernel or SIMD width changes last bits
the same way), so it is printed too precisely for nbval's exact comparison.

    python .ci/perturbed_outputs.py [NAME ...]      # default: every notebook

It exits 1 if any output changed. It is a tool for authors (it executes each notebook
once more, which CI does not pay for); CI checks the same property on an emulated CPU.
"""

from __future__ import annotations

import argparse
import configparser
import difflib
import os
import re
import sys
from pathlib import Path

import nbclient
import nbformat

from smclab.report import KERNEL_ENV

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"

NUDGE = '''\
import sys as _sys
import numpy as _np
import smclab as _smclab

_simulate = _smclab.simulate


def _nudged(plant, law, x0, *args, **kwargs):
    x0 = _np.nextafter(_np.asarray(x0, dtype=float), 0.0)     # zeros stay zero
    return _simulate(plant, law, x0, *args, **kwargs)


# where simulate is defined (so that modules imported later take the nudged one) and every
# smclab module that has already imported it
_sys.modules[_simulate.__module__].simulate = _nudged
for _name, _module in list(_sys.modules.items()):
    if _name.split(".")[0] == "smclab" and getattr(_module, "simulate", None) is _simulate:
        _module.simulate = _nudged
_smclab.simulate = _nudged
'''


IGNORED = {"nbval-ignore-output", "nbval-skip"}     # cells nbval does not compare


def sanitizers():
    """The (regex, replacement) pairs of notebooks/nbval_sanitize.cfg, in order."""
    parser = configparser.ConfigParser(interpolation=None)
    parser.read(NOTEBOOKS / "nbval_sanitize.cfg", encoding="utf-8")
    return [(re.compile(parser[s]["regex"]), parser[s]["replace"]) for s in parser.sections()]


def text_of(cell, rules):
    """A code cell's text outputs as nbval compares them (streams merged, sanitised)."""
    parts = []
    for out in cell.get("outputs", []):
        if out.get("output_type") == "stream":
            parts.append(out.get("text", ""))
        elif "data" in out and "text/plain" in out["data"]:
            parts.append(out["data"]["text/plain"])
    text = "".join(parts)
    text = "\n".join(line.rsplit("\r", 1)[-1] for line in text.split("\n"))
    for regex, replace in rules:
        text = regex.sub(replace, text)
    return text


def perturbed(path: Path) -> list[str]:
    """Differences between the committed outputs of `path` and a nudged execution."""
    committed = nbformat.read(path, as_version=4)
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(NUDGE))
    nbclient.NotebookClient(nb, timeout=1800, resources={"metadata": {"path": str(path.parent)}},
                            allow_errors=True).execute()
    rules, report = sanitizers(), []
    code = [c for c in committed.cells if c.cell_type == "code"]
    ran = [c for c in nb.cells[1:] if c.cell_type == "code"]
    for index, (old, new) in enumerate(zip(code, ran)):
        if IGNORED & set(old.metadata.get("tags", [])) or "NBVAL_IGNORE_OUTPUT" in old.source:
            continue
        a, b = text_of(old, rules), text_of(new, rules)
        if a != b:
            diff = difflib.unified_diff(a.splitlines(), b.splitlines(), "committed", "nudged",
                                        lineterm="", n=0)
            report.append(f"{path.name} code cell {index}:\n" + "\n".join(diff))
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="notebooks (default: all)")
    args = parser.parse_args(argv)
    os.environ.update(KERNEL_ENV)          # inline figures, as nbval's kernels
    paths = sorted(NOTEBOOKS.glob("*.ipynb"))
    if args.names:
        paths = [p for p in paths if any(p.name.startswith(n) for n in args.names)]
    changed = 0
    for path in paths:
        report = perturbed(path)
        print(f"{path.name}: {len(report)} output(s) changed", flush=True)
        for entry in report:
            print(entry, flush=True)
        changed += len(report)
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
