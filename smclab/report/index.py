"""The contents page of a report folder (``index.html``), its data (``index.json``) and its entries.

One entry per notebook that has a report in the folder, in reading order
(chapters, appendices, the template), each with its aim, a thumbnail of its
first figure, its status, run time and parameters. An entry from an earlier run
stays while its notebook and page still exist, so ``--only`` runs add to the
book instead of replacing it.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .files import write_text
from .notebooks import notebook_kind, reading_order
from .pages import MATHJAX_URL, environment, update_navigation

INDEX_JSON = "index.json"
INDEX_HTML = "index.html"
#: Headings of the contents page, by kind of notebook, in reading order.
SECTIONS = (("chapter", "Chapters"), ("appendix", "Appendices"), ("template", "For authors: the notebook template"))


@dataclasses.dataclass
class NotebookResult:
    """What happened to one notebook in a report run (one entry of the contents page).

    Attributes
    ----------
    name : str
        Notebook stem, e.g. ``"03_fundamentals"``.
    title : str
        Its first Markdown heading.
    kind : str
        ``"chapter"``, ``"appendix"`` or ``"template"``
        (:func:`smclab.report.notebooks.notebook_kind`).
    status : str
        ``"ok"`` or ``"failed"``.
    duration_s : float
        Execution time in seconds (rendering excluded).
    started : str
        Local date and time of the start, to the minute.
    parameters : list of dict
        Each ``{"name", "type", "default", "value", "overridden", "help"}``;
        ``value`` is the requested value's repr, or the default's text.
    error : str or None
        ``"ExceptionName: message"`` when failed.
    error_cell : int or None
        Execution count (``In [n]``) of the failing cell.
    html, ipynb, json : str or None
        File names inside the report folder, ``None`` when absent.
    aim : str
        The notebook's aim in one sentence, Markdown
        (:func:`smclab.report.notebooks.notebook_aim`).
    thumbnail : str or None
        File name of the small copy of its first figure, ``None`` if it showed none.
    """

    name: str
    title: str
    kind: str
    status: str
    duration_s: float
    started: str
    parameters: list[dict[str, Any]]
    error: str | None = None
    error_cell: int | None = None
    html: str | None = None
    ipynb: str | None = None
    json: str | None = None
    aim: str = ""
    thumbnail: str | None = None


# Fields an entry written by an earlier smclab may lack.
_DEFAULTS = {f.name: f.default for f in dataclasses.fields(NotebookResult) if f.default is not dataclasses.MISSING}


def now() -> str:
    """Local time to the minute, for people reading the contents page."""
    return datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")


def merge_index(out_dir: Path, results: Sequence[NotebookResult], notebooks: Sequence[Path]) -> list[dict]:
    """This run's entries plus earlier ones whose notebook and page still exist, in reading order."""
    try:
        earlier = json.loads((out_dir / INDEX_JSON).read_text(encoding="utf-8"))["notebooks"]
    except (FileNotFoundError, KeyError, ValueError):
        earlier = []
    rows = {r["name"]: {**_DEFAULTS, **r} for r in earlier}
    rows.update({r.name: dataclasses.asdict(r) for r in results})
    existing = {p.stem for p in notebooks}
    kept = [r for n, r in rows.items() if n in existing and (r["html"] is None or (out_dir / r["html"]).is_file())]
    for row in kept:
        row["kind"] = notebook_kind(row["name"])  # an entry of an older smclab may say "chapter" for 90_errata
        if row["thumbnail"] and not (out_dir / row["thumbnail"]).is_file():
            row["thumbnail"] = None
    by_name = {r["name"]: r for r in kept}
    return [by_name[n] for n in reading_order(by_name)]


def write_index(out_dir: Path, results: Sequence[NotebookResult], notebooks: Sequence[Path]) -> Path:
    """Write ``index.json`` and ``index.html``, and update every page's previous/next links.

    Parameters
    ----------
    out_dir : pathlib.Path
        The report folder.
    results : sequence of NotebookResult
        This run's notebooks so far.
    notebooks : sequence of pathlib.Path
        Every notebook of the book (entries of others are dropped).

    Returns
    -------
    pathlib.Path
        The contents page.
    """
    from .. import __version__

    rows = merge_index(out_dir, results, notebooks)
    meta = {"generated": now(), "smclab_version": __version__}
    write_text(out_dir / INDEX_JSON, json.dumps({**meta, "notebooks": rows}, indent=2) + "\n")
    write_text(out_dir / INDEX_HTML, contents_page(rows, meta))
    update_navigation(out_dir, rows)
    return out_dir / INDEX_HTML


def contents_page(rows: Sequence[Mapping], meta: Mapping) -> str:
    """The HTML of the contents page for entries `rows` (from :func:`merge_index`)."""
    failed = sum(r["status"] != "ok" for r in rows)
    summary = f"{len(rows)} notebook{'s' if len(rows) != 1 else ''}: {len(rows) - failed} ok, {failed} failed"
    return environment().get_template("contents.html.j2").render(
        rows=rows,
        start=next((r for r in rows if r["html"]), None),
        sections=SECTIONS,
        summary=summary,
        generated=meta["generated"],
        version=meta["smclab_version"],
        mathjax_url=MATHJAX_URL,
    )
