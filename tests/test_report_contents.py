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
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import nbformat
import numpy as np
import pytest
from matplotlib.image import imread

from smclab import cli
from smclab import report as rp
from smclab.report import figures, index, notebooks, pages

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


class _Page(HTMLParser):
    """What an HTML page links to and loads."""

    def __init__(self):
        super().__init__()
        self.links, self.loads, self.images, self.scripts, self.styles = [], [], [], [], []
        self._inside = None

    def handle_starttag(self, tag, attrs):
        self._inside = tag if tag in ("script", "style") else None
        attrs = dict(attrs)
        if tag == "a" and attrs.get("href"):
            self.links.append((attrs.get("rel"), attrs["href"]))
        if tag == "img":
            self.images.append(attrs.get("src"))
        for name in ("src", "data", "poster"):  # what the browser fetches by itself
            if attrs.get(name):
                self.loads.append(attrs[name])
        if tag == "link" and attrs.get("href"):
            self.loads.append(attrs["href"])

    def handle_endtag(self, tag):
        self._inside = None

    def handle_data(self, data):
        if self._inside == "script":
            self.scripts.append(data)
        elif self._inside == "style":
            self.styles.append(re.sub(r"/\*.*?\*/", "", data, flags=re.S))  # comments cite sources, load nothing


def _page(path):
    parser = _Page()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def test_contents_lists_the_book_in_reading_order_with_each_aim(book):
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
    # The aim is rendered Markdown; its math is left to MathJax.
    assert "<code>res.t[-1]</code>" in page and "$t_r \\le |\\sigma_0| / \\eta$" in page
    headings = [page.index(h) for h in ("<h2>Chapters</h2>", "<h2>Appendices</h2>", "<h2>For authors")]
    entries = [page.index(f'id="{n}"') for n in READING_ORDER]
    assert headings == sorted(headings) and entries == sorted(entries)
    assert headings[0] < entries[0] and headings[1] < entries[2] and headings[2] < entries[3]


def test_contents_shows_status_run_time_and_parameters(book):
    page = (book.out / rp.INDEX_HTML).read_text()
    for row in book.rows.values():
        assert row["status"] == "ok" and row["duration_s"] > 0
        assert f"{row['duration_s']:.1f}&nbsp;s" in page
    assert "Parameters used (0)" not in page  # results_path is linked as json, not listed
    assert 'Start with <a href="03_first.html">03 · First chapter</a>' in page


def test_thumbnail_is_the_first_figure_scaled_down_and_linked_relatively(book):
    row = book.rows["03_first"]
    assert row["thumbnail"] == "03_first.thumb.png"
    thumb = imread(book.out / row["thumbnail"])
    executed = nbformat.read(book.out / "03_first.ipynb", as_version=4)
    rows, columns = _first_png_shape(executed)
    assert columns > figures.THUMBNAIL_WIDTH  # about 600 x 400 pixels: it has to shrink
    assert thumb.shape[:2] == (round(rows * figures.THUMBNAIL_WIDTH / columns), figures.THUMBNAIL_WIDTH)
    red = (thumb[..., 0] > 0.8) & (thumb[..., 1] < 0.3) & (thumb[..., 2] < 0.3)
    blue = (thumb[..., 2] > 0.8) & (thumb[..., 0] < 0.3) & (thumb[..., 1] < 0.3)
    assert red.mean() > 0.4 and not blue.any(), "the first figure is the red one"
    contents = _page(book.out / rp.INDEX_HTML)
    assert "03_first.thumb.png" in contents.images
    for src in contents.images:
        assert (book.out / src).is_file() and not Path(src).is_absolute(), src


def _first_png_shape(nb):
    import base64

    png = next(o.data["image/png"] for c in nb.cells if c.cell_type == "code" for o in c.outputs
               if "image/png" in o.get("data", {}))
    return imread(io.BytesIO(base64.b64decode(png))).shape[:2]


def test_notebook_without_a_figure_has_no_thumbnail(book):
    assert book.rows["04_second"]["thumbnail"] is None
    assert not (book.out / f"04_second{figures.THUMBNAIL_SUFFIX}").exists()
    assert len(_page(book.out / rp.INDEX_HTML).images) == 1


def _navigation(path):
    """(previous, next) hrefs of each navigation block of a page, and whether each links to the contents."""
    text = path.read_text(encoding="utf-8")
    blocks = text.split("<!-- smclab-nav -->")[1:]
    found = []
    for block in blocks:
        parser = _Page()
        parser.feed(block.split("<!-- /smclab-nav -->")[0])
        rels = dict(parser.links)
        found.append((rels.get("prev"), rels.get("next"), (None, "index.html") in parser.links))
    return found


def test_every_page_links_to_the_previous_and_next_notebook_and_the_contents(book):
    for i, name in enumerate(READING_ORDER):
        previous = f"{READING_ORDER[i - 1]}.html" if i > 0 else None
        following = f"{READING_ORDER[i + 1]}.html" if i + 1 < len(READING_ORDER) else None
        # one block above the notebook, one below
        assert _navigation(book.out / f"{name}.html") == [(previous, following, True)] * 2, name


def test_pages_and_contents_load_nothing_from_the_network(book):
    for path in [book.out / rp.INDEX_HTML, *(book.out / r["html"] for r in book.rows.values())]:
        page = _page(path)
        for url in page.loads:
            assert url.startswith("data:") or (book.out / url.split("?")[0]).is_file(), (path.name, url)
        for href in {h for _, h in page.links if not h.startswith(("#", "http"))}:
            assert (book.out / href).is_file(), (path.name, href)
        for code in page.scripts + page.styles:
            assert "http:" not in code and "https:" not in code and "@import" not in code, path.name
    assert rp.MATHJAX_URL in _page(book.out / rp.INDEX_HTML).loads


def test_remote_stylesheets_in_outputs_are_dropped(tmp_path):
    """matplotlib's animations link Font Awesome from a CDN; an offline page must not."""
    link = '<link rel="stylesheet"\nhref="https://maxcdn.bootstrapcdn.com/font-awesome/4.4.0/css/font-awesome.min.css">'
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x", outputs=[
        nbformat.v4.new_output("display_data", data={"text/html": f"{link}<div class='anim-buttons'>ok</div>",
                                                      "text/plain": "<HTML>"})])])
    nbformat.write(nb, tmp_path / "x.ipynb")
    body, error = pages.render_page(pages.html_exporter(), tmp_path / "x.ipynb", "x", "X")
    assert error is None and "maxcdn" not in body
    assert re.search(r"""<div class=["']anim-buttons["']>ok</div>""", body), "the rest of the output stays"


# --------------------------------------------------------------------------
# The links follow the book as runs add to it
# --------------------------------------------------------------------------


def _result(name, html=True):
    return index.NotebookResult(name=name, title=name.upper(), kind=notebooks.notebook_kind(name), status="ok",
                                duration_s=1.0, started="now", parameters=[], html=f"{name}.html" if html else None)


def _fake_page(folder, name):
    (folder / f"{name}.html").write_text(f"<html><body>{pages.navigation()}<p>{name}</p>{pages.navigation()}</body></html>")


def test_running_one_notebook_later_links_it_from_its_neighbours(tmp_path):
    book_paths = [tmp_path / f"{n}.ipynb" for n in READING_ORDER]
    _fake_page(tmp_path, "03_first")
    _fake_page(tmp_path, "90_appendix")
    index.write_index(tmp_path, [_result("03_first"), _result("90_appendix")], book_paths)
    assert _navigation(tmp_path / "03_first.html") == [(None, "90_appendix.html", True)] * 2
    # a later `--only 04`: its neighbours now point at it, the earlier entries stay
    _fake_page(tmp_path, "04_second")
    index.write_index(tmp_path, [_result("04_second")], book_paths)
    assert _navigation(tmp_path / "03_first.html") == [(None, "04_second.html", True)] * 2
    assert _navigation(tmp_path / "04_second.html") == [("03_first.html", "90_appendix.html", True)] * 2
    assert _navigation(tmp_path / "90_appendix.html") == [("04_second.html", None, True)] * 2
    rows = json.loads((tmp_path / rp.INDEX_JSON).read_text())["notebooks"]
    assert [r["name"] for r in rows] == ["03_first", "04_second", "90_appendix"]
    assert "<p>04_second</p>" in (tmp_path / "04_second.html").read_text(), "the page itself is kept"


def test_a_page_whose_notebook_is_gone_leaves_the_book(tmp_path):
    for name in ("03_first", "04_second"):
        _fake_page(tmp_path, name)
    index.write_index(tmp_path, [_result("03_first"), _result("04_second")], [tmp_path / "03_first.ipynb",
                                                                             tmp_path / "04_second.ipynb"])
    index.write_index(tmp_path, [], [tmp_path / "04_second.ipynb"])  # 03_first.ipynb was deleted
    assert _navigation(tmp_path / "04_second.html") == [(None, None, True)] * 2


def test_an_index_written_before_aims_and_thumbnails_still_reads(tmp_path):
    old = {k: v for k, v in vars(_result("90_appendix")).items() if k not in ("aim", "thumbnail")}
    old["kind"] = "chapter"  # what smclab said of 90_errata before appendices
    (tmp_path / rp.INDEX_JSON).write_text(json.dumps({"notebooks": [old]}))
    _fake_page(tmp_path, "90_appendix")
    index.write_index(tmp_path, [], [tmp_path / "90_appendix.ipynb"])
    (row,) = json.loads((tmp_path / rp.INDEX_JSON).read_text())["notebooks"]
    assert (row["aim"], row["thumbnail"], row["kind"]) == ("", None, "appendix")
    assert "<h2>Appendices</h2>" in (tmp_path / rp.INDEX_HTML).read_text()


# --------------------------------------------------------------------------
# Thumbnails are published with their report, and only then
# --------------------------------------------------------------------------


def _fake_papermill(monkeypatch, nb):
    """papermill.execute_notebook replaced by writing `nb` as the executed notebook."""
    import papermill

    def execute(input_path, output_path, parameters, **kwargs):
        nbformat.write(nb, output_path)

    monkeypatch.setattr(papermill, "execute_notebook", execute)


def test_a_rerun_without_figures_removes_the_old_thumbnail(tmp_path, monkeypatch):
    source = BOOK / "04_second.ipynb"
    (tmp_path / f"04_second{figures.THUMBNAIL_SUFFIX}").write_bytes(b"an earlier run's figure")
    _fake_papermill(monkeypatch, nbformat.read(source, as_version=4))
    result = rp.run_notebook(source, tmp_path, {}, progress=False)
    assert (result.status, result.thumbnail) == ("ok", None)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["04_second.html", "04_second.ipynb"]


def test_a_page_nbconvert_cannot_render_still_links_to_the_contents(tmp_path, monkeypatch):
    class Broken:
        def from_notebook_node(self, nb, resources):
            raise RuntimeError("no template")

    source = BOOK / "04_second.ipynb"
    _fake_papermill(monkeypatch, nbformat.read(source, as_version=4))
    result = rp.run_notebook(source, tmp_path, {}, exporter=Broken(), progress=False)
    assert (result.status, result.error) == ("failed", "HTML rendering failed: RuntimeError: no template")
    page = _page(tmp_path / "04_second.html")
    assert (None, "index.html") in page.links and (None, "04_second.ipynb") in page.links
    assert _navigation(tmp_path / "04_second.html") == [(None, None, True)] * 2


# --------------------------------------------------------------------------
# The templates ship with the package
# --------------------------------------------------------------------------


def test_every_template_is_package_data():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "smclab.report" in config["packages"]
    patterns = config["package-data"]["smclab.report"]
    folder = ROOT / "smclab" / "report"
    files = [p for p in pages.TEMPLATES.iterdir() if p.is_file()]
    assert files and all(any(p.relative_to(folder).match(g) for g in patterns) for p in files), patterns


def test_contents_page_thumbnail_width_matches_its_css():
    css = (pages.TEMPLATES / "report.css").read_text()
    assert f"width: {figures.THUMBNAIL_WIDTH // 2}px" in css, "thumbnails are shown at half their width"


def test_thumbnail_keeps_a_small_figure_at_its_size(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 1), dpi=100)
    fig.add_subplot().plot([0, 1])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    figures.write_thumbnail(buffer.getvalue(), tmp_path / "t.png")
    np.testing.assert_array_equal(imread(tmp_path / "t.png").shape[:2], (100, 200))
