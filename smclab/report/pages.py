"""HTML pages of a report folder: a notebook's page, MathJax beside it, and the links between pages.

Every page is self-contained in the report folder: MathJax is copied there
(:func:`ensure_mathjax`), figures are embedded, and nothing is fetched from the
network. Each page links to the previous and next notebook in reading order
(:func:`smclab.report.notebooks.reading_order`) and to the contents page;
those links are rewritten whenever the contents page is
(:func:`update_navigation`), since running one notebook can give its
neighbours a new neighbour.

The templates are files in ``templates/`` beside this module, shipped as
package data: ``smclab_page.html.j2`` extends nbconvert's lab template,
the others are rendered with :func:`environment`.
"""

from __future__ import annotations

import functools
import os
import re
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

from .files import write_text

#: Where MathJax is copied inside the report folder, and how pages load it.
#: The jupyter-server-mathjax build ships this single combined configuration.
MATHJAX_DIR = "mathjax"
MATHJAX_URL = f"{MATHJAX_DIR}/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
#: The folder of the page templates (package data).
TEMPLATES = Path(__file__).with_name("templates")
_PAGE_TEMPLATE, _MATHJAX_TEMPLATE = "smclab_page.html.j2", "smclab_mathjax.html.j2"
# The block that nav.html.j2 renders, found again when the neighbours change.
_NAV_BLOCK = re.compile(r"<!-- smclab-nav -->.*?<!-- /smclab-nav -->", re.S)
# A <link> in an output that fetches from the network (matplotlib's animations link Font Awesome).
_REMOTE_LINK = re.compile(r"""<link\b[^>]*\bhref\s*=\s*["']?(?:https?:)?//[^>]*>""", re.I)


@functools.cache
def environment():
    """The jinja2 environment of smclab's own templates: HTML-escaped, strict about missing names.

    Its filter ``markdown`` renders Markdown (a notebook's aim) with nbconvert,
    leaving ``$math$`` to MathJax.
    """
    import jinja2
    from nbconvert.filters import markdown2html

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["markdown"] = markdown2html
    return env


def html_exporter():
    """An nbconvert HTML exporter (lab template) for report pages that load MathJax from the report folder."""
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter

    sources = {name: (TEMPLATES / name).read_text(encoding="utf-8") for name in (_PAGE_TEMPLATE, _MATHJAX_TEMPLATE)}
    exporter = HTMLExporter(template_name="lab", extra_loaders=[DictLoader(sources)])
    exporter.template_file = _PAGE_TEMPLATE
    exporter.mathjax_url = MATHJAX_URL
    return exporter


def navigation(previous: Mapping | None = None, following: Mapping | None = None) -> str:
    """A page's navigation block: links to the `previous` and `following` entries (each with
    ``html`` and ``title``), when given, and to the contents."""
    return environment().get_template("nav.html.j2").render(previous=previous, next=following)


def render_page(exporter, nb_path: Path, name: str, title: str) -> tuple[str, str | None]:
    """The HTML page of the executed notebook `nb_path`.

    Returns
    -------
    html : str
        The page, linking to the contents only (:func:`update_navigation` adds
        the neighbours).
    error : str or None
        ``None``, or why nbconvert failed; `html` then is a short page that
        says so and links to the executed notebook.
    """
    import nbformat

    nav = navigation()
    try:
        nb = _offline(nbformat.read(nb_path, as_version=4))
        resources = {"metadata": {"name": title}, "smclab_nav": nav, "smclab_css": _css()}
        body, _ = exporter.from_notebook_node(nb, resources=resources)
        return body, None
    except Exception as exc:  # keep the executed notebook; say why there is no page
        error = f"HTML rendering failed: {type(exc).__name__}: {exc}"
        page = environment().get_template("unrendered.html.j2").render(title=title, name=name, error=error, nav=nav)
        return page, error


def _offline(nb):
    """Notebook `nb` with every ``<link>`` to the network dropped from its HTML outputs (in place).

    The page must work without a network; report.css stands in for the icons
    that matplotlib's animation controls take from the Font Awesome they link.
    """
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            if "text/html" in data:
                data["text/html"] = _REMOTE_LINK.sub("", data["text/html"])
    return nb


def _css() -> str:
    return (TEMPLATES / "report.css").read_text(encoding="utf-8")


def update_navigation(out_dir: Path, rows: Sequence[Mapping]) -> None:
    """Point every page of `rows` (in reading order) at its neighbours among them.

    Parameters
    ----------
    out_dir : pathlib.Path
        The report folder.
    rows : sequence of mapping
        The contents page's entries, in reading order; those with an ``html``
        page take part. A page is rewritten (atomically) only if its links change.
    """
    pages = [r for r in rows if r.get("html") and (out_dir / r["html"]).is_file()]
    for i, row in enumerate(pages):
        nav = navigation(pages[i - 1] if i > 0 else None, pages[i + 1] if i + 1 < len(pages) else None)
        path = out_dir / row["html"]
        text = path.read_text(encoding="utf-8")
        updated = _NAV_BLOCK.sub(lambda _: nav, text)
        if updated != text:
            write_text(path, updated)


def ensure_mathjax(out_dir: Path) -> None:
    """Copy jupyter-server-mathjax's MathJax into `out_dir`, once."""
    import jupyter_server_mathjax

    target = out_dir / MATHJAX_DIR
    if (target / "MathJax.js").exists():
        return
    source = Path(jupyter_server_mathjax.__file__).parent / "static"
    staging = Path(tempfile.mkdtemp(dir=out_dir, prefix=f".{MATHJAX_DIR}."))
    try:
        shutil.copytree(source, staging, dirs_exist_ok=True)
        shutil.rmtree(target, ignore_errors=True)  # an incomplete earlier copy
        os.replace(staging, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
