"""Every command and Python block of the README runs, so an example that stops working fails CI.

The README's ```bash and ```python blocks are read from README.md itself, and each
command is run as a user would, in a fresh folder (the checkout's notebooks are found
from there, as the README's commands find them), in README order (the compare recipe
compares the runs before it). What is run otherwise than as written, and why:

- The two set-up commands (a fresh venv, ``pip install -r environment.txt``, then
  ``python -m smclab report`` or ``python -m pytest``) are not run here: the full report
  takes about 10 minutes and the full suite includes this test. They are what CI runs
  (``.ci/run``); the test checks that they are the README's set-up commands and that
  ``.ci/run`` still runs their parts.
- ``python -m smclab report --only 04 ...`` (new gains): run with the README's values
  plus :data:`SHORT_04`, the short horizons of tests/test_chapter4.py, so that it takes
  seconds rather than minutes.
- ``jupyter lab notebooks/`` starts a server that runs until stopped: run as
  ``jupyter lab --version``, and the folder it opens must exist.

Every other command runs exactly as written. A command the test does not know fails it:
add it to :func:`_as_run` with the reason.
"""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
SETUP = [
    "python3 -m venv .venv && . .venv/bin/activate && pip install -r environment.txt && python -m smclab report",
    "python3 -m venv .venv && . .venv/bin/activate && pip install -r environment.txt && python -m pytest",
]
# 04's horizons cut short (as tests/test_chapter4.py's QUICK): seconds instead of minutes.
SHORT_04 = ["-p", "t_reach", "1.0", "-p", "t_square", "4.0", "-p", "t_sine", "4.0", "-p", "t_twin", "4.0",
            "-p", "t_case1", "2.0", "-p", "mass_factors", "[1.0]", "-p", "animation_frames", "3"]


def _blocks(language):
    return re.findall(rf"^```{language}\n(.*?)^```", README, flags=re.M | re.S)


def _commands():
    """The README's shell commands, one per line of its ```bash blocks, in order."""
    return [line.strip() for block in _blocks("bash") for line in block.splitlines() if line.strip()]


def _as_run(command):
    """``(argv, cwd_is_root, reason)``: how the test runs `command` (see the module docstring)."""
    argv = shlex.split(command)
    if argv[:3] == ["python", "-m", "smclab"]:
        argv = [sys.executable, *argv[1:]]
        if argv[3:6] == ["report", "--only", "04"] and "-p" in argv:
            return argv + SHORT_04, False, "short horizons"
        return argv, False, "as written"
    if argv == ["jupyter", "lab", "notebooks/"]:
        assert (ROOT / "notebooks").is_dir()
        return [str(Path(sys.executable).parent / "jupyter"), "lab", "--version"], True, "a server: --version"
    pytest.fail(f"the README's command {command!r} is not known to tests/test_readme.py: run it in _as_run")


def test_the_readme_is_short_and_has_both_set_up_commands():
    assert len(README.splitlines()) <= 150
    commands = _commands()
    assert commands[:2] == SETUP
    assert "environment.txt" in README and "pytest" in README


def test_ci_runs_the_set_up_commands():
    """What the test does not run itself, CI does: .ci/run installs environment.txt into a fresh venv,
    then runs the test command and the full report."""
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"python3 -m venv", ci) and re.search(r"pip install .*-r environment\.txt", ci)
    assert re.search(r"python -m pytest", ci) and re.search(r"-m smclab report", ci)


def test_the_readme_links_resolve():
    for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README):
        if not link.startswith("http"):
            assert (ROOT / link).exists(), link


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """Every README command after the set-up ones, run in one fresh folder in order: {command: process}."""
    here = tmp_path_factory.mktemp("readme")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    done = {}
    for command in _commands()[2:]:
        argv, at_root, _ = _as_run(command)
        done[command] = subprocess.run(argv, cwd=ROOT if at_root else here, env=env, capture_output=True,
                                       text=True, timeout=900)
    return here, done


def test_every_readme_command_runs(ran):
    _, done = ran
    assert done, "the README has no command beyond the set-up"
    failed = {c: (p.returncode, p.stderr[-2000:]) for c, p in done.items() if p.returncode != 0}
    assert not failed


def test_the_readme_commands_do_what_it_says(ran):
    here, done = ran
    listing = next(p.stdout for c, p in done.items() if "--list-params 04" in c)
    assert "poles" in listing and "K " in listing  # the parameters the recipe sets exist
    assert (here / "reports" / "index.html").is_file()  # "open reports/index.html"
    assert (here / "reports" / "search.html").is_file()  # "search"
    assert (here / "reports" / "K8" / "compare-base" / "compare.html").is_file()  # the page it names
    # "linked from the run page of reports/K8"
    assert 'href="compare-base/compare.html"' in (here / "reports" / "K8" / "run.html").read_text()
    compare = next(p.stdout for c, p in done.items() if "compare" in c)
    assert re.search(r"^  K\s+2\.0\s+8\.0$", compare, re.M)


def test_every_python_block_runs_and_prints_what_its_comments_say(tmp_path):
    blocks = _blocks("python")
    assert blocks
    for code in blocks:
        expected = [m.group(1) for m in re.finditer(r"^print\(.*\)\s+# (.*)$", code, flags=re.M)]
        process = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                                 timeout=300)
        assert process.returncode == 0, process.stderr
        assert process.stdout.splitlines() == expected


def test_the_book_pages_parameter_examples_are_real(tmp_path):
    """docs/book.md's -p and -f gains.yaml examples name parameters the notebooks declare, with
    values of the right type and shape (resolved as `smclab report` would, nothing executed)."""
    from smclab import cli
    from smclab import report as rp

    book = (ROOT / "docs" / "book.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"^```bash\n(.*?)^```", book, flags=re.M | re.S) if "-f gains.yaml" in b)
    lines = block.splitlines()
    first = next(line for line in lines if "-f gains.yaml" in line)
    column = first.index("# gains.yaml:") + len("# gains.yaml:  ")
    yaml_text = "\n".join(line[column:] for line in lines[lines.index(first):])
    (tmp_path / "gains.yaml").write_text(yaml_text + "\n")
    everything = rp.find_notebooks(ROOT / "notebooks")
    for line in lines:
        argv = shlex.split(line.split("#")[0].replace("gains.yaml", str(tmp_path / "gains.yaml")))
        if not argv:
            continue  # a line of the comment that spells gains.yaml
        args = cli._parser().parse_args(argv[3:])
        selected = rp.select_notebooks(everything, args.only)
        resolved = cli._requested_parameters(args, everything, selected)
        assert any(resolved.values()), line
