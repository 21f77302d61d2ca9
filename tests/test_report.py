"""The report pipeline: parameters checked before running, failures kept,
JSON results, strict nbval over the committed notebooks.

The notebooks under tests/fixtures/report are small inputs written for these
tests (``ok`` computes ``K * arange(n)``, ``fails`` raises in its third code
cell); the expected values below are worked out by hand from their source.
tests/fixtures/figures/plots.ipynb shows one figure, then two.
"""

import contextlib
import dataclasses
import io
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import nbformat
import numpy as np
import pytest

from smclab import cli
from smclab import report as rp
from smclab.report import kernels

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
FIXTURES = Path(__file__).parent / "fixtures" / "report"
OK, FAILS = FIXTURES / "ok.ipynb", FIXTURES / "fails.ipynb"
# Committed with its outputs (by `smclab refresh`): one figure in its first plotting cell, two in the second.
PLOTS = Path(__file__).parent / "fixtures" / "figures" / "plots.ipynb"


def run_cli(*args):
    """Run ``smclab ARGS`` in-process; return (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


# --------------------------------------------------------------------------
# Parameters are checked before anything runs
# --------------------------------------------------------------------------


def test_unknown_parameter_is_rejected_with_the_valid_ones(tmp_path):
    code, _, err = run_cli("report", "--notebooks", FIXTURES, "--only", "ok", "--out", tmp_path / "r", "-p", "gain", "1")
    assert code == cli.EXIT_USAGE
    assert "unknown parameter 'gain' for ok.ipynb" in err
    for name, type_name, default, help_text in [
        ("K", "float", "5.0", "switching gain"),
        ("n", "int", "3", "number of samples"),
        ("label", "str", '"demo"', "printed before the total"),
        ("results_path", "str", '""', "where to write JSON results; empty means don't"),
    ]:
        assert re.search(rf"^\s+{name}\s+{type_name}\s+{re.escape(default)}\s+{re.escape(help_text)}$", err, re.M), name
    assert not (tmp_path / "r").exists(), "nothing may run before the parameters are checked"


def test_unknown_parameter_suggests_the_close_one():
    with pytest.raises(rp.ParameterError, match=r"did you mean 'K'\?"):
        rp.resolve_parameters([OK], overrides={"k": 1.0})


def test_shared_parameter_must_exist_in_some_notebook_but_goes_only_where_declared():
    resolved = rp.resolve_parameters([OK, FAILS], overrides={"K": 6.5})
    assert resolved == {OK: {"K": 6.5}, FAILS: {}}
    with pytest.raises(rp.ParameterError, match=r"unknown parameter 'gain' for any of ok.ipynb, fails.ipynb"):
        rp.resolve_parameters([OK, FAILS], overrides={"gain": 1.0})


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("-p", "n", "2.5"), "parameter 'n' of ok.ipynb is declared `n: int`, but got 2.5 (float)"),
        (("-p", "K", "fast"), "parameter 'K' of ok.ipynb is declared `K: float`, but got 'fast' (str)"),
        (("-p", "K", "True"), "parameter 'K' of ok.ipynb is declared `K: float`, but got True (bool)"),
        (("-p", "label", "3"), "use -r NAME VALUE"),
    ],
)
def test_wrong_type_is_rejected_naming_parameter_and_value(tmp_path, args, expected):
    code, _, err = run_cli("report", "--notebooks", FIXTURES, "--only", "ok", "--out", tmp_path / "r", *args)
    assert code == cli.EXIT_USAGE
    assert expected in err
    assert not (tmp_path / "r").exists()


def test_int_for_float_is_accepted_and_becomes_a_float():
    (value,) = rp.resolve_parameters([OK], overrides={"K": 8})[OK].values()
    assert value == 8.0 and type(value) is float


@pytest.mark.parametrize(
    ("type_name", "value"),
    [("float", 8), ("float", -0.5), ("int", 3), ("bool", False), ("str", ""), ("None", object()),
     ("Optional[float]", None), ("Optional[float]", 2), ("list[float]", [1, 2.5]), ("list", []),
     ("tuple[float, float]", [1.0, 2.0]), ("dict[str, float]", {"K": 1}), ("SomeAlias", "anything")],
)
def test_check_value_accepts(type_name, value):
    rp.check_value("x", value, type_name)


@pytest.mark.parametrize(
    ("type_name", "value"),
    [("float", True), ("float", "1.0"), ("int", 2.0), ("int", False), ("bool", 1), ("str", None),
     ("Optional[int]", "x"), ("list[float]", [1.0, "a"]), ("list", "abc"), ("tuple[float, float]", [1.0]),
     ("dict", [1]), ("dict[str, float]", {"K": "high"})],
)
def test_check_value_rejects(type_name, value):
    with pytest.raises(rp.ParameterError, match=r"parameter 'x' of the notebook is declared"):
        rp.check_value("x", value, type_name)


def test_a_quoted_number_for_a_float_gets_a_hint():
    with pytest.raises(rp.ParameterError, match=r"a number in quotes \(or given with -r\) is text"):
        rp.check_value("dt", "1e-3", "float")


def test_cli_values_are_yaml_literals():
    typed = [rp.parse_cli_value(s) for s in ("8", "-2", "8.0", "1e-3", "True", "False", "None", "sta", "")]
    assert typed == [8, -2, 8.0, 0.001, True, False, None, "sta", ""]
    assert [type(v) for v in typed[:3]] == [int, int, float]
    more = ["true", "null", "~", "[-1.0, -1.5, 2e-1]", "[[1, 2], [3, 4.5]]", "{a: 1}", "'8'", '"x y"',
            "yes", "off", "place", "a: b", "[unclosed", "1.0e+2", ".5"]
    assert [rp.parse_cli_value(s) for s in more] == [
        True, None, None, [-1.0, -1.5, 0.2], [[1, 2], [3, 4.5]], {"a": 1}, "8", "x y",
        "yes", "off", "place", "a: b", "[unclosed", 100.0, 0.5]  # YAML 1.2: yes/off are words


def test_a_parameter_file_reads_1e_3_as_a_number(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("K: 1e-3\nok:\n  n: 4\n  label: yes\n")
    shared, sections = rp.load_parameter_file(params, [OK])
    assert shared == {"K": 0.001} and sections == {OK: {"n": 4, "label": "yes"}}


# The real chapter notebooks' declarations (nothing executes: the request is refused, or
# only resolved). 04 declares `poles: list[float] = [-1.0, -1.5, -2.0, -2.5]`; K is declared
# by 00, 03 and 04 with three different help texts; 03's Ts_list is a sweep of any length.
NB04 = NOTEBOOKS / "04_ismc_ball_beam.ipynb"


def test_a_list_parameter_is_given_with_p(tmp_path):
    args = cli._parser().parse_args(["report", "--only", "04", "-p", "poles", "[-1, -2, -3, -4.5]"])
    everything = rp.find_notebooks(NOTEBOOKS)
    resolved = cli._requested_parameters(args, everything, rp.select_notebooks(everything, args.only))
    assert resolved == {NB04: {"poles": [-1, -2, -3, -4.5]}}


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("[-1.0, -2.0]", "parameter 'poles' of 04_ismc_ball_beam.ipynb must be a list of 4 elements, as its "
                         "default [-1.0, -1.5, -2.0, -2.5], but got 2: [-1.0, -2.0]"),
        ("[-1.0, -2.0, -3.0, x]", "parameter 'poles' of 04_ismc_ball_beam.ipynb is declared "
                                  "`poles: list[float]`, but got [-1.0, -2.0, -3.0, 'x'] (list)"),
        ("[[-1.0], [-2.0], [-3.0], [-4.0]]", "is declared `poles: list[float]`"),
        ("-1.0", "is declared `poles: list[float]`, but got -1.0 (float)"),
        ("[-1.0, -2.0", "a list is written [1.0, 2.0] in one argument"),
    ],
)
def test_a_list_of_the_wrong_length_or_elements_is_refused_before_running(tmp_path, value, expected):
    out = tmp_path / "r"
    code, stdout, err = run_cli("report", "--only", "04", "-p", "poles", value, "--out", out)
    assert code == cli.EXIT_USAGE
    assert expected in err
    assert not out.exists() and "notebook(s) into" not in stdout


def test_a_sweep_list_may_have_any_length_but_its_rows_keep_theirs():
    nb03 = NOTEBOOKS / "03_sliding_mode_fundamentals.ipynb"
    assert rp.resolve_parameters([nb03], overrides={"Ts_list": [0.001]})[nb03] == {"Ts_list": [0.001]}
    with pytest.raises(rp.ParameterError, match=r"'portrait_x0' .*: element 1 must be a list of 2 elements"):
        rp.resolve_parameters([nb03], overrides={"portrait_x0": [[1.0, 0.0], [1.0, 0.0, 0.0]]})
    with pytest.raises(rp.ParameterError, match=r"'sta_k' .* must be a list of 2 elements"):
        rp.resolve_parameters([nb03], overrides={"sta_k": [1.0, 1.1, 1.2]})


def test_the_free_length_mark_is_on_list_parameters_only():
    """A help comment saying "(any length)" frees a list's length; on a number it would
    mean nothing, and a sweep list without it would refuse every other length."""
    marked = 0
    for path in sorted(NOTEBOOKS.glob("[0-9]*.ipynb")):
        for name, d in rp.notebook_parameters(path).items():
            if rp.FREE_LENGTH_MARK in d["help"]:
                marked += 1
                assert d["inferred_type_name"].startswith("list"), (path.name, name)
    assert marked >= 10


def test_a_marked_list_takes_any_length_and_an_unmarked_one_keeps_its_default_length():
    nb07 = NOTEBOOKS / "07_design_maps.ipynb"
    assert rp.FREE_LENGTH_MARK in rp.notebook_parameters(nb07)["rob_Ts"]["help"]
    assert rp.resolve_parameters([nb07], overrides={"rob_Ts": [0.002]})[nb07] == {"rob_Ts": [0.002]}
    with pytest.raises(rp.ParameterError, match=r"'rob_range' .* must be a list of 2 elements"):
        rp.resolve_parameters([nb07], overrides={"rob_range": [1.25, 4.0, 16.0]})


def test_a_p_that_means_different_things_in_several_notebooks_needs_a_prefix(tmp_path):
    out = tmp_path / "r"
    code, stdout, err = run_cli("report", "-p", "K", "8.0", "--out", out)
    assert code == cli.EXIT_USAGE and not out.exists()
    assert "-p K reaches 3 notebooks, where 'K' means different things:" in err
    for line in ("  00_template.ipynb: K: float  # switching gain; must exceed the disturbance bound D",
                 "  04_ismc_ball_beam.ipynb: K: float  # switching gain of the pole-placed ISMC"):
        assert line in err
    assert "03_sliding_mode_fundamentals.ipynb: K: float" in err
    assert "name the notebook (for example -p 04:K 8.0) or choose one with --only" in err


def test_a_notebook_prefix_sets_the_parameter_there_only():
    everything = rp.find_notebooks(NOTEBOOKS)
    args = cli._parser().parse_args(["report", "-p", "04:K", "8", "-p", "00:K", "3.0"])
    resolved = cli._requested_parameters(args, everything, everything)
    assert {p.stem: v for p, v in resolved.items() if v} == {"00_template": {"K": 3.0}, "04_ismc_ball_beam": {"K": 8.0}}
    assert type(resolved[NB04]["K"]) is float


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["-p", "99:K", "8"], "-p 99:K: '99' names no notebook of this run"),
        (["--only", "00", "-p", "04:K", "8"], "04_ismc_ball_beam.ipynb is not among the notebooks of this run"),
        (["--only", "00", "-p", "00:poles", "[1]"], "unknown parameter 'poles' for 00_template.ipynb"),
    ],
)
def test_a_bad_prefix_is_refused(tmp_path, args, expected):
    code, _, err = run_cli("report", *args, "--out", tmp_path / "r")
    assert code == cli.EXIT_USAGE and expected in err


def test_a_p_that_means_the_same_everywhere_needs_no_prefix(tmp_path):
    # results_path is declared as `results_path: str = ""` by ok and fails, with the same help
    resolved = rp.resolve_parameters([OK, FAILS], overrides={"results_path": "x.json"})
    assert resolved == {OK: {"results_path": "x.json"}, FAILS: {"results_path": "x.json"}}


@pytest.mark.parametrize("command", ["report", "compare"])
def test_out_naming_a_file_is_a_clear_error(tmp_path, command):
    file = tmp_path / "taken"
    file.write_text("not a folder")
    before = ["report", "--notebooks", FIXTURES, "--only", "ok"] if command == "report" else [
        "compare", ROOT / "tests" / "fixtures" / "compare" / "a", ROOT / "tests" / "fixtures" / "compare" / "b"]
    for out in (file, file / "sub"):
        code, stdout, err = run_cli(*before, "--out", out)
        assert code == cli.EXIT_USAGE, err
        assert f"smclab {command}: error: --out {out}: {file} is a file, not a folder" in err
        assert "Traceback" not in err and "notebook(s) into" not in stdout
    assert file.read_text() == "not a folder"


def test_parameter_file_sections_and_precedence(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("label: everywhere\nn: 9\nok:\n  n: 4\n  label: only-ok\n")
    shared, sections = rp.load_parameter_file(params, [OK, FAILS])
    assert shared == {"label": "everywhere", "n": 9}
    assert sections == {OK: {"n": 4, "label": "only-ok"}}
    resolved = rp.resolve_parameters([OK, FAILS], shared, sections, overrides={"label": "cli"})
    assert resolved[OK] == {"label": "cli", "n": 4}  # -p beats a section, which beats the top level
    assert resolved[FAILS] == {}


def test_parameter_file_section_names_must_belong_to_their_notebook(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("fails:\n  K: 1.0\n")
    shared, sections = rp.load_parameter_file(params, [OK, FAILS])
    with pytest.raises(rp.ParameterError, match=r"unknown parameter 'K' for fails.ipynb"):
        rp.resolve_parameters([OK, FAILS], shared, sections)


def test_parameter_file_errors_are_clear(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("ok: 3\n")
    with pytest.raises(rp.ReportError, match=r"'ok' names the notebook ok.ipynb, so its value must be a mapping"):
        rp.load_parameter_file(bad, [OK])
    with pytest.raises(rp.ReportError, match=r"does not exist"):
        rp.load_parameter_file(tmp_path / "missing.yaml", [OK])


def test_list_params_prints_the_table():
    code, out, _ = run_cli("report", "--notebooks", FIXTURES, "--list-params", "ok")
    assert code == 0
    assert out.splitlines()[:3] == [
        "ok.ipynb:",
        "  name          type   default  help",
        "  K             float  5.0      switching gain",
    ]


def test_only_with_an_unknown_notebook_lists_the_notebooks(tmp_path):
    code, _, err = run_cli("report", "--notebooks", FIXTURES, "--only", "nope", "--out", tmp_path)
    assert code == cli.EXIT_USAGE
    assert "no notebook called 'nope'; the notebooks are: fails, ok" in err


# --------------------------------------------------------------------------
# A run over the fixtures: one notebook fails, the other completes
# --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fixture_run(tmp_path_factory):
    """``smclab report`` over both fixtures with ``-p K 8`` and ``-f`` setting ok's n to 4."""
    out = tmp_path_factory.mktemp("reports")
    params = out.parent / "params.yaml"
    params.write_text("ok:\n  n: 4\n")
    code, stdout, stderr = run_cli(
        "report", "--notebooks", FIXTURES, "--out", out, "-p", "K", "8", "-f", params, "--no-progress"
    )
    return SimpleNamespace(code=code, out=out, stdout=stdout, stderr=stderr)


def test_failed_notebook_exits_non_zero_with_a_summary(fixture_run):
    assert fixture_run.code == cli.EXIT_FAILED
    assert "2 notebook(s)" in fixture_run.stdout and "1 ok, 1 failed" in fixture_run.stdout
    assert "FAILED fails: ValueError: deliberate failure in a fixture (cell [4])" in fixture_run.stdout


def test_failed_notebook_still_has_its_error_report(fixture_run):
    nb = nbformat.read(fixture_run.out / "fails.ipynb", as_version=4)
    code_cells = {c.id: c for c in nb.cells if c.cell_type == "code"}
    assert code_cells["before"].outputs[0].text == "before the failure\n"
    (error,) = code_cells["boom"].outputs
    assert (error.output_type, error.ename, error.evalue) == ("error", "ValueError", "deliberate failure in a fixture")
    assert code_cells["after"].execution_count is None and not code_cells["after"].outputs
    html_text = (fixture_run.out / "fails.html").read_text()  # the site's page, marked failed
    assert "deliberate failure in a fixture" in html_text and "This notebook failed in cell [4]" in html_text
    assert 'href="#papermill-error-cell"' in html_text and 'id="papermill-error-cell"' in html_text


def test_other_notebooks_still_complete(fixture_run):
    nb = nbformat.read(fixture_run.out / "ok.ipynb", as_version=4)
    printed = [o.text for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "stream"]
    assert printed == ["demo: total 48.0\n"]  # 8 * (0 + 1 + 2 + 3)
    assert (fixture_run.out / "ok.html").exists()


def test_index_marks_status_and_parameters_used(fixture_run):
    index = json.loads((fixture_run.out / "index.json").read_text())
    rows = {r["name"]: r for r in index["notebooks"]}
    assert (rows["ok"]["status"], rows["fails"]["status"]) == ("ok", "failed")
    assert rows["fails"]["error"] == "ValueError: deliberate failure in a fixture"
    assert rows["fails"]["error_cell"] == 4  # In [4]: after the cell papermill injects
    used = {p["name"]: (p["value"], p["overridden"]) for p in rows["ok"]["parameters"]}
    assert used == {"K": ("8.0", True), "n": ("4", True), "label": ('"demo"', False)}
    page = " ".join(re.sub(r"<[^>]+>", " ", (fixture_run.out / "run.html").read_text()).split())
    assert "Failed (cell [4]): ValueError: deliberate failure in a fixture" in page
    assert "K float 8.0 5.0 yes" in page  # name, type, value, default, set by this run


def test_index_states_each_aim(fixture_run):
    """ok.ipynb labels its aim; fails.ipynb has none, so its first paragraph stands in."""
    rows = {r["name"]: r for r in json.loads((fixture_run.out / "index.json").read_text())["notebooks"]}
    assert rows["ok"]["aim"] == "Compute `K * arange(n)` and print its total."
    assert rows["fails"]["aim"] == "Used by tests/test_report.py only."
    home = " ".join(re.sub(r"<[^>]+>", "", (fixture_run.out / "index.html").read_text()).split())
    assert "Compute K * arange(n) and print its total." in home


def test_json_results_written_when_results_path_is_set(fixture_run):
    results = json.loads((fixture_run.out / "ok.json").read_text())
    assert results == {"K": 8.0, "n": 4, "samples": [0.0, 8.0, 16.0, 24.0], "total": 48.0}
    assert not (fixture_run.out / "fails.json").exists()


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.hrefs, self.scripts = [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "a" and attrs.get("href"):
            self.hrefs.append(attrs["href"])
        if tag == "script" and attrs.get("src"):
            self.scripts.append(attrs["src"])


def _links(path):
    parser = _Links()
    parser.feed(path.read_text())
    return parser


def test_run_page_links_resolve_and_pages_load_nothing_from_the_network(fixture_run):
    run = _links(fixture_run.out / "run.html")
    assert {"ok.html", "ok.ipynb", "ok.json", "fails.html", "fails.ipynb"} <= set(run.hrefs)
    for href in run.hrefs:
        if not href.startswith("#"):
            assert (fixture_run.out / href.split("#")[0]).is_file(), href
    for page in ("ok.html", "fails.html"):
        links = _links(fixture_run.out / page)
        assert "index.html" in links.hrefs
        for src in links.scripts:
            assert "//" not in src and (fixture_run.out / src.split("?")[0]).is_file(), src


def test_no_temporary_files_are_left(fixture_run):
    # .buildinfo: Sphinx's record of the configuration that built the site
    assert not [p.name for p in fixture_run.out.iterdir() if p.name.startswith(".") and p.name != ".buildinfo"]


def test_interrupted_run_keeps_the_previous_report(tmp_path, monkeypatch):
    import papermill

    for name in ("ok.ipynb", "ok.html", "ok.json"):
        (tmp_path / name).write_text("previous report")

    def interrupted(input_path, output_path, parameters, **kwargs):
        Path(output_path).write_text('{"half": ')  # papermill saves as it goes
        Path(parameters["results_path"]).write_text("{}")  # the notebook got as far as its results
        raise KeyboardInterrupt

    monkeypatch.setattr(papermill, "execute_notebook", interrupted)
    with pytest.raises(KeyboardInterrupt):
        rp.run_notebook(OK, tmp_path, {}, progress=False)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {
        "ok.ipynb": "previous report",
        "ok.html": "previous report",
        "ok.json": "previous report",
    }


def test_interrupted_first_run_leaves_nothing(tmp_path, monkeypatch):
    import papermill

    def interrupted(input_path, output_path, parameters, **kwargs):
        Path(output_path).write_text('{"half": ')
        Path(parameters["results_path"]).write_text("{}")
        raise KeyboardInterrupt

    monkeypatch.setattr(papermill, "execute_notebook", interrupted)
    with pytest.raises(KeyboardInterrupt):
        rp.run_notebook(OK, tmp_path, {}, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_failure_before_any_output_keeps_the_previous_report(tmp_path, monkeypatch):
    import papermill

    for name in ("ok.ipynb", "ok.html", "ok.json"):
        (tmp_path / name).write_text("previous report")

    def no_kernel(input_path, output_path, parameters, **kwargs):
        raise RuntimeError("no kernel named python3")

    monkeypatch.setattr(papermill, "execute_notebook", no_kernel)
    result = rp.run_notebook(OK, tmp_path, {}, progress=False)
    assert (result.status, result.error, result.html) == ("failed", "RuntimeError: no kernel named python3", None)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == dict.fromkeys(
        ["ok.ipynb", "ok.html", "ok.json"], "previous report"
    )


def test_kernels_run_on_this_python():
    manager = kernels.kernel_manager_class()(kernel_name="python3")
    assert manager.kernel_spec.argv[:3] == [sys.executable, "-m", "ipykernel_launcher"]


def test_a_finished_kernel_is_shut_down_without_a_sigint_but_can_still_be_interrupted():
    """jupyter_client sends SIGINT before every shutdown; one that lands in a message
    handler makes ipykernel print an ERROR line on the user's terminal. The signals the
    manager sends are recorded where it sends them."""
    import asyncio
    import signal

    async def session():
        manager = kernels.kernel_manager_class()(kernel_name="python3")
        sent = []
        send = manager._async_signal_kernel

        async def record(signum):
            sent.append(signum)
            await send(signum)

        manager._async_signal_kernel = record
        await manager.start_kernel()
        client = manager.client()
        client.start_channels()
        try:
            await client.wait_for_ready(timeout=60)   # an idle kernel, as after its last cell
            await manager.interrupt_kernel()          # what a cell's timeout does
            interrupted = list(sent)
            await manager.shutdown_kernel()
        finally:
            client.stop_channels()
            if await manager.is_alive():
                await manager.shutdown_kernel(now=True)
        return interrupted, sent, await manager.is_alive()

    interrupted, sent, alive = asyncio.run(session())
    assert interrupted == [signal.SIGINT]
    assert signal.SIGINT not in sent[1:] and not alive


# --------------------------------------------------------------------------
# Figures: inline whatever MPLBACKEND says, and never lost silently
# --------------------------------------------------------------------------


def _figures(path):
    """image/png outputs per code cell of a notebook, without the cell papermill injects."""
    nb = nbformat.read(path, as_version=4)
    return [sum("image/png" in o.get("data", {}) for o in c.outputs) for c in nb.cells
            if c.cell_type == "code" and "injected-parameters" not in c.metadata.get("tags", [])]


def test_figure_fixture_is_committed_with_its_figures():
    assert _figures(PLOTS) == [0, 1, 2]  # parameters, one plt.show(), two plt.show()


def test_report_shows_the_figures_with_mplbackend_agg(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    code, out, _ = run_cli("report", "--notebooks", PLOTS.parent, "--out", tmp_path, "--no-progress")
    assert code == 0, out
    assert _figures(tmp_path / "plots.ipynb") == [0, 1, 2]
    images = re.findall(r'<img [^>]*src="(_images/[^"]+\.png)"', (tmp_path / "plots.html").read_text())
    assert len(images) == 3 and all((tmp_path / i).is_file() for i in images)


def test_refresh_shows_the_figures_with_mplbackend_agg(tmp_path, monkeypatch):
    nb = nbformat.read(PLOTS, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None  # so that every figure comes from this run
    nbformat.write(nb, tmp_path / "plots.ipynb")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    assert run_cli("refresh", "--notebooks", tmp_path)[0] == 0
    assert _figures(tmp_path / "plots.ipynb") == [0, 1, 2]


def test_a_run_without_figures_shows_each_by_its_text_and_draws_none(tmp_path):
    """figures=False (the tests' short runs; nbval's kernels the same way): every figure the
    committed notebook shows is still shown, by the text nbval compares, with no PNG."""
    result = rp.run_notebook(PLOTS, tmp_path, {}, progress=False, figures=False)
    assert result.status == "ok", result.error
    nb = nbformat.read(tmp_path / "plots.ipynb", as_version=4)
    shown = [[o["data"] for o in c.outputs if o.get("output_type") == "display_data"] for c in nb.cells
             if c.cell_type == "code" and "injected-parameters" not in c.metadata.get("tags", [])]
    assert [len(d) for d in shown] == _figures(PLOTS) == [0, 1, 2]
    assert all(set(data) == {"text/plain"} and data["text/plain"].startswith("<Figure size")
               for cell in shown for data in cell)


def test_report_fails_a_notebook_that_loses_its_figures(tmp_path, monkeypatch):
    """Kernels on Agg (what MPLBACKEND=Agg did before KERNEL_ENV): every cell runs,
    no figure is shown, and the run must not call that ok."""
    monkeypatch.setitem(rp.KERNEL_ENV, "MPLBACKEND", "Agg")
    code, out, _ = run_cli("report", "--notebooks", PLOTS.parent, "--out", tmp_path, "--no-progress")
    assert code == cli.EXIT_FAILED
    # In [1] parameters, In [2] papermill's injected cell, In [3] and In [4] the plots
    assert ("FAILED plots: FiguresMissing: 3 of the 3 figures of the committed notebook were not produced, "
            "in cell(s) [3], [4]") in out
    row, = json.loads((tmp_path / "index.json").read_text())["notebooks"]
    assert (row["status"], row["error_cell"]) == ("failed", 3)
    assert _figures(tmp_path / "plots.ipynb") == [0, 0, 0] and (tmp_path / "plots.html").exists()


def test_nbval_shows_the_figures_with_mplbackend_agg():
    """smclab._nbval_setup gives nbval's kernels the inline backend."""
    assert sum(_figures(NOTEBOOKS / "00_template.ipynb")) >= 1, "the template shows a figure"
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "notebooks/00_template.ipynb"],
        cwd=ROOT, env={**os.environ, "MPLBACKEND": "Agg"}, capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stdout[-3000:]


# --------------------------------------------------------------------------
# write_results
# --------------------------------------------------------------------------


@dataclasses.dataclass
class _Gains:
    k1: float
    k2: np.float64


def test_write_results_converts_numpy_and_sorts_keys(tmp_path):
    path = tmp_path / "sub" / "r.json"
    rp.write_results(
        path,
        {
            "z": np.int64(3),
            "a": np.array([[1.0, 2.0]]),
            "flag": np.bool_(True),
            "pole": complex(-1.0, 2.0),
            "poles": np.array([-1 + 0j, -2 - 1j]),
            "gains": _Gains(1.5, np.float64(2.5)),
            "never": np.inf,
            "nan": float("nan"),
        },
    )
    assert path.read_text() == (
        '{\n  "a": [\n    [\n      1.0,\n      2.0\n    ]\n  ],\n  "flag": true,\n'
        '  "gains": {\n    "k1": 1.5,\n    "k2": 2.5\n  },\n  "nan": null,\n  "never": null,\n'
        '  "pole": {\n    "imag": 2.0,\n    "real": -1.0\n  },\n'
        '  "poles": [\n    {\n      "imag": 0.0,\n      "real": -1.0\n    },\n'
        '    {\n      "imag": -1.0,\n      "real": -2.0\n    }\n  ],\n  "z": 3\n}\n'
    )
    assert [p.name for p in path.parent.iterdir()] == ["r.json"]


def test_write_results_with_empty_path_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert rp.write_results("", {"K": 1.0}) is None
    assert rp.write_results(None, {"K": 1.0}) is None
    assert list(tmp_path.iterdir()) == []


def test_write_results_names_what_it_cannot_convert(tmp_path):
    with pytest.raises(TypeError, match=r"data\['law'\]\['sign'\] is a function"):
        rp.write_results(tmp_path / "r.json", {"law": {"sign": lambda s: s}})
    with pytest.raises(TypeError, match=r"key 3 in data has type int; keys must be str"):
        rp.write_results(tmp_path / "r.json", {3: 1.0})
    assert not list(tmp_path.iterdir()), "a failed write leaves no file"


def test_write_results_keeps_the_old_file_if_conversion_fails(tmp_path):
    path = tmp_path / "r.json"
    rp.write_results(path, {"K": 1.0})
    with pytest.raises(TypeError):
        rp.write_results(path, {"K": object()})
    assert json.loads(path.read_text()) == {"K": 1.0}


# --------------------------------------------------------------------------
# Refreshing committed outputs
# --------------------------------------------------------------------------


def test_refresh_writes_outputs_deterministically(tmp_path):
    folder = tmp_path / "notebooks"
    folder.mkdir()
    nb_path = folder / "ok.ipynb"
    shutil.copy(OK, nb_path)
    assert run_cli("refresh", "--notebooks", folder)[0] == 0
    first = nb_path.read_bytes()
    nb = nbformat.reads(first.decode(), as_version=4)
    assert [c.execution_count for c in nb.cells if c.cell_type == "code"] == [1, 2, 3]
    assert [o.text for c in nb.cells if c.cell_type == "code" for o in c.outputs] == ["demo: total 15.0\n"]
    assert "papermill" not in nb.metadata
    assert all("execution" not in c.metadata for c in nb.cells), "no run timestamps in committed notebooks"
    assert [c.id for c in nb.cells] == [c.id for c in nbformat.read(OK, as_version=4).cells]
    assert run_cli("refresh", "--notebooks", folder, "ok")[0] == 0
    assert nb_path.read_bytes() == first


def test_refresh_leaves_a_failing_notebook_unchanged(tmp_path):
    shutil.copy(FAILS, tmp_path / "fails.ipynb")
    before = (tmp_path / "fails.ipynb").read_bytes()
    code, _, err = run_cli("refresh", "--notebooks", tmp_path)
    assert code == cli.EXIT_FAILED
    assert "deliberate failure in a fixture" in err
    assert (tmp_path / "fails.ipynb").read_bytes() == before


# --------------------------------------------------------------------------
# nbval: the committed notebooks, strictly compared
# --------------------------------------------------------------------------


def _project_options():
    """The ``addopts`` of ``python -m pytest``, with the sanitize file made absolute."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    options = shlex.split(config["addopts"])
    i = options.index("--nbval-sanitize-with")
    options[i + 1] = str(ROOT / options[i + 1])
    return options


def test_pytest_runs_nbval_strictly_over_notebooks():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "notebooks" in config["testpaths"] and "tests" in config["testpaths"]
    options = shlex.split(config["addopts"])
    assert "--nbval" in options and "--nbval-lax" not in options


def _stale_copy(source, target):
    """Copy a notebook, changing one digit of its first printed number.

    Returns the code cell's index (nbval's "Cell N") and the changed line.
    """
    nb = nbformat.read(source, as_version=4)
    code_cells = [c for c in nb.cells if c.cell_type == "code"]
    for index, cell in enumerate(code_cells):
        for output in cell.outputs:
            digit = re.search(r"\d", output.get("text", "")) if output.output_type == "stream" else None
            if digit:
                output.text = output.text[: digit.start()] + str((int(digit.group()) + 1) % 10) + output.text[digit.end() :]
                nbformat.write(nb, target)
                return index, output.text[: digit.end()].splitlines()[-1]
    raise AssertionError(f"{source} prints no number to make stale")


def test_stale_committed_output_makes_nbval_fail(tmp_path):
    template = NOTEBOOKS / "00_template.ipynb"
    shutil.copy(template, tmp_path / "fresh.ipynb")
    stale_cell, stale_line = _stale_copy(template, tmp_path / "stale.ipynb")
    (tmp_path / "pytest.ini").write_text("[pytest]\n")  # keep the repository's ini file out (its options are passed below)
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-c", str(tmp_path / "pytest.ini"), "-p", "no:cacheprovider",
         *_project_options(), "-rA", "fresh.ipynb", "stale.ipynb"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, **rp.KERNEL_ENV},  # as smclab._nbval_setup would set
    )
    summary = [line for line in result.stdout.splitlines() if line.startswith(("PASSED", "FAILED", "ERROR"))]
    assert result.returncode == 1, result.stdout[-3000:]
    failed = [s.split(" - ")[0] for s in summary if not s.startswith("PASSED")]
    assert failed == [f"FAILED stale.ipynb::Cell {stale_cell}"], summary
    assert any(s.startswith("PASSED fresh.ipynb::Cell") for s in summary), "the unchanged copy passes"
    assert "mismatch 'stdout'" in result.stdout and stale_line in result.stdout


def _sanitize(text):
    from nbval.plugin import get_sanitize_patterns

    for regex, replace in get_sanitize_patterns((NOTEBOOKS / "nbval_sanitize.cfg").read_text()):
        text = re.sub(regex, replace, text)
    return text


@pytest.mark.parametrize(
    ("run1", "run2"),
    [
        ("<smclab.Law object at 0x7f3a2c1d9e10>", "<smclab.Law object at 0x7f00deadbeef>"),
        ("CPU times: user 1.2 s, sys: 3 ms, total: 1.2 s\nWall time: 1.25 s", "CPU times: user 9 ms\nWall time: 9 ms"),
        ("12.3 ms ± 45.6 µs per loop (mean ± std. dev. of 7 runs, 100 loops each)",
         "9.1 ms ± 2 µs per loop (mean ± std. dev. of 7 runs, 100 loops each)"),
        ("simulated 200 runs, elapsed 1.23 s", "simulated 200 runs, elapsed 0.98 s"),
        ("runs: 100%|##########| 50/50 [00:01<00:00, 45.67it/s]", "runs: 100%|##########| 50/50 [00:00<00:00, 99.10it/s]"),
    ],
)
def test_sanitize_hides_what_varies_between_runs(run1, run2):
    assert run1 != run2 and _sanitize(run1) == _sanitize(run2)


@pytest.mark.parametrize(
    ("run1", "run2"),
    [
        ("settling time 1.23 s", "settling time 1.24 s"),
        ("reaching time   0.535 s", "reaching time   0.536 s"),
        ("runs: 100%|##########| 50/50 [00:01<00:00, 45.67it/s]", "runs: 100%|##########| 49/50 [00:01<00:00, 45.67it/s]"),
        ("poles [-1. -2.]", "poles [-1. -3.]"),
    ],
)
def test_sanitize_keeps_results(run1, run2):
    assert _sanitize(run1) != _sanitize(run2)


# --------------------------------------------------------------------------
# Every notebook follows the template
# --------------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
def test_notebooks_follow_the_pattern(path):
    assert rp.lint_parameters(path) == []
    nb = nbformat.read(path, as_version=4)
    headings = [line for c in nb.cells if c.cell_type == "markdown" for line in c.source.splitlines()
                if line.startswith("#")]
    assert headings and headings[0].startswith("# "), "a title first"
    for section in ("Theory", "Things to try"):
        assert any(section.lower() in h.lower() for h in headings), f"a '{section}' section"
    counts = [c.execution_count for c in nb.cells if c.cell_type == "code"]
    assert counts == list(range(1, len(counts) + 1)), "committed executed in order: run `python -m smclab refresh`"
    assert nb.metadata.kernelspec.name == "python3"
    # A warning in the committed outputs is a bug to fix, and it names the install path of
    # the machine that made it, so nbval fails it on every other machine.
    stderr = [(i, o.text) for i, c in enumerate(nb.cells) for o in c.get("outputs", [])
              if o.get("name") == "stderr"]
    assert stderr == [], "committed outputs with stderr (a warning?)"
