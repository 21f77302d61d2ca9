"""The contents page of a report folder and the links between its pages.

tests/fixtures/report/book holds four small notebooks written for these tests:
``03_first`` (an aim with an abbreviation, math and code, then a red figure and a
blue one), ``04_second`` (no aim label, no figure), ``90_appendix`` (a title only)
and ``00_template``. The expected aims below are read off their first cells by
hand, following the rule in :func:`smclab.report.notebooks.notebook_aim`.
"""

import contextlib
import io
import json
import re
import tomllib
from pathlib import Path
from types import SimpleNamespace

import nbformat
import pytest

from smclab import cli
from smclab import report as rp
from smclab.report import index, notebooks, pages, site

ROOT = Path(__file__).resolve().parents[1]
BOOK = Path(__file__).parent / "fixtures" / "report" / "book"
READING_ORDER = ["03_first", "04_second", "90_appendix", "00_template"]


def run_cli(*args):
    """Run ``smclab ARGS`` in-process; return (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def _notebook(markdown):
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(markdown), nbformat.v4.new_code_cell("1")])


# --------------------------------------------------------------------------
# The aim of a notebook, and its place in the book
# --------------------------------------------------------------------------


@pytest.mark.parametrize(("markdown", "aim"), [
    ("# T\n\n**Aim.** One. Two.", "One."),
    ("# T\n\nIntro.\n\n**Aim.** The labelled paragraph wins. Not this.", "The labelled paragraph wins."),
    ("# T\n\n**Aim:** Also with a colon! Then more.", "Also with a colon!"),
    ("# T\n\n**Aim.** See Fig. 4.2 and Eqs. (3.1)–(3.3), e.g. for $\\sigma$. Next.",
     "See Fig. 4.2 and Eqs. (3.1)–(3.3), e.g. for $\\sigma$."),
    ("# T\n\n**Aim.** Math $a. B$ and code `x. Y` end nothing. Next.", "Math $a. B$ and code `x. Y` end nothing."),
    ("# T\n\n**Aim.** A unit, 2 s. and then more? Yes.", "A unit, 2 s. and then more?"),
    ("# T\n\n**Aim.** Lines\nare joined\n  into one. Next.", "Lines are joined into one."),
    ("# T\n\n**Aim.** No final period", "No final period"),
    ("# T\n\nNo label: the first paragraph. Not this.", "No label: the first paragraph."),
    ("# T only", ""),
    ("", ""),
])
def test_aim_is_the_first_sentence_of_the_aim_paragraph(markdown, aim):
    assert notebooks.notebook_aim(_notebook(markdown)) == aim


def test_aim_comes_from_the_first_markdown_cell_only():
    nb = _notebook("# Title")
    nb.cells.append(nbformat.v4.new_markdown_cell("**Aim.** Too late."))
    assert notebooks.notebook_aim(nb) == ""


def test_every_notebook_of_the_suite_states_its_aim():
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        aim = notebooks.notebook_aim(nbformat.read(path, as_version=4))
        assert 20 < len(aim) < 400 and aim.endswith("."), (path.name, aim)


def test_reading_order_puts_chapters_then_appendices_then_the_template():
    assert notebooks.reading_order(["00_template", "90_appendix", "04_second", "03_first"]) == READING_ORDER
    assert [notebooks.notebook_kind(n) for n in READING_ORDER] == ["chapter", "chapter", "appendix", "template"]


# --------------------------------------------------------------------------
# A report run over the book fixture
# --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    out = tmp_path_factory.mktemp("book")
    code, stdout, stderr = run_cli("report", "--notebooks", BOOK, "--out", out, "--no-progress")
    assert code == 0, stdout + stderr
    rows = json.loads((out / rp.INDEX_JSON).read_text())["notebooks"]
    return SimpleNamespace(out=out, rows={r["name"]: r for r in rows}, order=[r["name"] for r in rows])


def _text(path):
    """The text of an HTML page, tags dropped and spaces collapsed."""
    return " ".join(re.sub(r"<[^>]+>", " ", path.read_text(encoding="utf-8")).split())


def test_the_home_page_lists_the_book_in_book_order_with_each_aim(book):
    assert book.order == READING_ORDER
    assert {n: r["aim"] for n, r in book.rows.items()} == {
        "03_first": "Check that Eq. (3.7) bounds the reaching time by $t_r \\le |\\sigma_0| / \\eta$ s. "
                    "and that `res.t[-1]` is 1.5, i.e. the horizon.",
        "04_second": "A notebook without an aim label: its first paragraph stands in.",
        "90_appendix": "",
        "00_template": "Show where the template goes in the book.",
    }
    assert [book.rows[n]["kind"] for n in READING_ORDER] == ["chapter", "chapter", "appendix", "template"]
    page = (book.out / rp.INDEX_HTML).read_text()
    # The aim is rendered Markdown (MyST); its math is left to MathJax.
    assert '<span class="pre">res.t[-1]</span>' in page and "\\(t_r \\le |\\sigma_0| / \\eta\\)" in page
    headings = [page.index(f">{h}<") for h in ("Chapters", "Appendices", "For authors")]
    main = page[page.index('<article'):]
    entries = [main.index(f'href="{n}.html"') for n in READING_ORDER]
    assert entries == sorted(entries)
    order = [main.index(f">{h}<") for h in ("Chapters", "Appendices", "For authors")]
    assert order == sorted(order) and order[0] < entries[0] and order[1] < entries[2] < order[2] < entries[3]
    assert headings


def test_the_run_page_shows_status_run_time_and_parameters(book):
    text = _text(book.out / "run.html")
    for row in book.rows.values():
        assert row["status"] == "ok" and row["duration_s"] > 0
        assert f"{row['duration_s']:.1f} s" in text
    assert "4 notebooks: 4 ok, 0 failed" in text


def test_remote_stylesheets_in_outputs_are_dropped():
    """matplotlib's animations link Font Awesome from a CDN; an offline page must not."""
    link = '<link rel="stylesheet"\nhref="https://maxcdn.bootstrapcdn.com/font-awesome/4.4.0/css/font-awesome.min.css">'
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x", outputs=[
        nbformat.v4.new_output("display_data", data={"text/html": f"{link}<div class='anim-buttons'>ok</div>",
                                                      "text/plain": "<HTML>"})])])
    row = {"name": "x", "title": "X", "status": "ok", "ipynb": "x.ipynb", "json": None}
    shown = site.site_notebook(nb, row, site.load_book(), {"x"})
    (html,) = [o.data["text/html"] for c in shown.cells for o in c.get("outputs", [])]
    assert "maxcdn" not in html and "<div class='anim-buttons'>ok</div>" in html
    assert "maxcdn" in nb.cells[0].outputs[0].data["text/html"], "the executed notebook is left as it was"


# --------------------------------------------------------------------------
# The entries follow the book as runs add to it
# --------------------------------------------------------------------------


def _result(name, ipynb=True):
    return index.NotebookResult(name=name, title=name.upper(), kind=notebooks.notebook_kind(name), status="ok",
                                duration_s=1.0, started="now", parameters=[], html=f"{name}.html",
                                ipynb=f"{name}.ipynb" if ipynb else None)


def _executed(folder, name):
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(f"# {name}")]),
                   folder / f"{name}.ipynb")


def test_running_one_notebook_later_adds_it_to_the_book(tmp_path):
    book_paths = [tmp_path / f"{n}.ipynb" for n in READING_ORDER]
    for name in ("03_first", "90_appendix"):
        _executed(tmp_path, name)
    index.write_index(tmp_path, [_result("03_first"), _result("90_appendix")], book_paths)
    _executed(tmp_path, "04_second")  # a later `--only 04`: the earlier entries stay
    rows, meta = index.write_index(tmp_path, [_result("04_second")], book_paths)
    assert [r["name"] for r in rows] == ["03_first", "04_second", "90_appendix"]
    assert json.loads((tmp_path / rp.INDEX_JSON).read_text())["notebooks"] == rows
    assert site.build_site(tmp_path, rows, meta, jobs=1) == []
    sidebar = (tmp_path / "03_first.html").read_text()
    sidebar = sidebar[sidebar.index("bd-docs-nav"):]
    assert sidebar.index('href="04_second.html"') < sidebar.index('href="90_appendix.html"')


def test_an_entry_whose_notebook_is_gone_leaves_the_book(tmp_path):
    for name in ("03_first", "04_second"):
        _executed(tmp_path, name)
    index.write_index(tmp_path, [_result("03_first"), _result("04_second")], [tmp_path / "03_first.ipynb",
                                                                             tmp_path / "04_second.ipynb"])
    rows, _ = index.write_index(tmp_path, [], [tmp_path / "04_second.ipynb"])  # 03_first.ipynb was deleted
    assert [r["name"] for r in rows] == ["04_second"]


def test_an_index_written_before_aims_or_with_thumbnails_still_reads(tmp_path):
    old = {k: v for k, v in vars(_result("90_appendix")).items() if k != "aim"}
    old["kind"] = "chapter"  # what smclab said of 90_errata before appendices
    old["thumbnail"] = "90_appendix.thumb.png"  # what smclab wrote before the site
    (tmp_path / rp.INDEX_JSON).write_text(json.dumps({"notebooks": [old]}))
    _executed(tmp_path, "90_appendix")
    rows, _ = index.write_index(tmp_path, [], [tmp_path / "90_appendix.ipynb"])
    (row,) = rows
    assert (row["aim"], row["kind"], "thumbnail" in row) == ("", "appendix", False)


# --------------------------------------------------------------------------
# The templates and the book's order ship with the package
# --------------------------------------------------------------------------


def test_every_template_and_the_book_order_are_package_data():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "smclab.report" in config["packages"]
    patterns = config["package-data"]["smclab.report"]
    folder = ROOT / "smclab" / "report"
    files = [p for p in pages.TEMPLATES.iterdir() if p.is_file()] + [site.BOOK_TOML]
    assert files and all(any(p.relative_to(folder).match(g) for g in patterns) for p in files), patterns


def test_the_book_order_names_real_notebooks():
    real = {p.stem for p in rp.find_notebooks(ROOT / "notebooks")}
    book = site.load_book()
    listed = [n for part in book["part"] for n in part["notebooks"]]
    linked = [n for about in book["notebook"].values() for n in about.get("builds_on", [])]
    assert set(listed) | set(book["notebook"]) | set(linked) <= real
    assert len(listed) == len(set(listed))
