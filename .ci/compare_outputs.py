"""Compare the notebooks a report run executed with their committed outputs, as nbval does.

    python .ci/compare_outputs.py REPORT_FOLDER [NOTEBOOK_FOLDER]

CI's report check runs `smclab report` on the machine's own CPU and then this (the tests
check's nbval runs on the emulated AVX2 CPU), instead of a second nbval pass that would
execute every notebook once more: each code cell of
an executed notebook (papermill's injected-parameters cell left out) is compared with the
same cell of the committed notebook by nbval's own comparison (`IPyNbCell.compare_outputs`,
with the sanitize file pyproject.toml names, the same skipped keys, streams coalesced the
same way, and the cells nbval skips or whose output it ignores left out). Exit status 1
and the differences if any notebook differs, or if a committed notebook was not executed.
"""

from __future__ import annotations

import difflib
import sys
import tomllib
from collections import OrderedDict
from pathlib import Path

import nbformat
from nbval import plugin

ROOT = Path(__file__).resolve().parents[1]
RUN_TAGS = {"injected-parameters", "papermill-error-cell-tag"}


class _Parent:
    """What nbval's compare_outputs reads from the notebook it belongs to."""

    def __init__(self, patterns):
        self.sanitize_patterns = patterns
        # IPyNbFile's keys, with images (nbval compares them only with --nbdime)
        self.skip_compare = ("metadata", "traceback", "prompt_number", "output_type", "name",
                             "execution_count", "application/vnd.jupyter.widget-view+json",
                             "image/png", "image/jpeg")


class _Cell:
    """Enough of an nbval cell for IPyNbCell.compare_outputs and sanitize."""

    compare_outputs = plugin.IPyNbCell.compare_outputs
    sanitize = plugin.IPyNbCell.sanitize
    colors = plugin.nocolors

    def __init__(self, parent):
        self.parent = parent
        self.comparison_traceback = []

    def format_output_compare(self, key, left, right):
        """A unified diff of one output key (nbval's own formatting goes through pytest)."""
        lines = difflib.unified_diff(str(left).splitlines(), str(right).splitlines(),
                                     "committed", "executed", lineterm="", n=1)
        self.comparison_traceback.append(f"  {key}:\n" + "\n".join(lines))


def sanitize_patterns():
    """nbval's patterns from the sanitize file that pyproject.toml's addopts names."""
    opts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    words = opts["addopts"].split()
    cfg = ROOT / words[words.index("--nbval-sanitize-with") + 1]
    return OrderedDict(plugin.get_sanitize_patterns(cfg.read_text()))


def _checked(cell):
    """Whether nbval compares this code cell's outputs: as IPyNbFile.collect reads its markers
    (tags, then comments over them) and IPyNbCell.runtest skips an unrun reference cell."""
    options = dict(plugin.find_metadata_tags(cell.metadata))
    options.update(plugin.find_comment_markers(cell.source))
    return not options.get("skip") and options.get("check", True) and cell.execution_count is not None


def _code_cells(nb, executed):
    cells = [c for c in nb.cells if c.cell_type == "code"]
    if executed:
        cells = [c for c in cells if not RUN_TAGS & set(c.metadata.get("tags", []))]
    return cells


def compare(executed_path, committed_path, patterns):
    """The differences between one executed notebook and its committed outputs."""
    run = nbformat.read(executed_path, as_version=4)
    ref = nbformat.read(committed_path, as_version=4)
    a, b = _code_cells(run, True), _code_cells(ref, False)
    if len(a) != len(b):
        return [f"{len(a)} code cells executed, {len(b)} committed"]
    problems = []
    for i, (new, old) in enumerate(zip(a, b)):
        if new.source != old.source:
            return [f"cell {i}: the executed source differs from the committed one"]
        if not _checked(old):
            continue
        cell = _Cell(_Parent(patterns))
        ok = cell.compare_outputs(plugin.coalesce_streams(new.outputs),
                                  plugin.coalesce_streams(old.outputs))
        if not ok:
            problems.append(f"code cell {i}:\n" + "\n".join(cell.comparison_traceback))
    return problems


def main(argv):
    if not 1 <= len(argv) <= 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    report = Path(argv[0])
    notebooks = Path(argv[1]) if len(argv) > 1 else ROOT / "notebooks"
    patterns = sanitize_patterns()
    failed = False
    for committed in sorted(notebooks.glob("*.ipynb")):
        executed = report / committed.name
        if not executed.is_file():
            print(f"{committed.name}: not in {report} (not executed?)")
            failed = True
            continue
        problems = compare(executed, committed, patterns)
        print(f"{committed.name}: {'same outputs' if not problems else 'DIFFERS'}")
        for p in problems:
            print("  " + p.replace("\n", "\n  "))
        failed |= bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
