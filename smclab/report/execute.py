"""Executing notebooks with papermill and publishing each one in the report folder.

:func:`run_notebook` runs one notebook and publishes its executed copy and JSON
results; :func:`run_report` runs several, rewrites ``index.json`` after each
and builds the book's site (:func:`smclab.report.site.build_site`) at the end.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .figures import missing_figures
from .files import atomic_path, set_aside
from .index import NotebookResult, now, write_index
from .kernels import kernel_manager_class, warm_matplotlib
from .notebooks import find_notebooks, notebook_aim, notebook_kind, notebook_title
from .parameters import RESULTS_PARAMETER, notebook_parameters, parameter_rows
from .site import build_site


def run_notebook(
    path: Path,
    out_dir: Path,
    parameters: Mapping[str, Any] | None = None,
    *,
    progress: bool = True,
    timeout: float | None = None,
    figures: bool = True,
) -> NotebookResult:
    """Execute one notebook with papermill and publish it in `out_dir`.

    Parameters
    ----------
    path : pathlib.Path
        The notebook; it runs with its own folder as working directory.
    out_dir : pathlib.Path
        Report folder; receives ``<name>.ipynb`` and, when the notebook
        declares ``results_path``, ``<name>.json``. Its page, ``<name>.html``,
        is written when the site is built (:func:`run_report`).
    parameters : mapping, optional
        Checked values from :func:`~smclab.report.resolve_parameters`.
        ``results_path`` is set to ``out_dir/<name>.json`` unless given here.
    progress : bool, optional
        Show papermill's per-cell progress bar (on a terminal only).
    timeout : float, optional
        Per-cell time limit in seconds; none by default.
    figures : bool, default True
        False: figures are shown as text and never drawn
        (:func:`~smclab.report.kernels.text_figures_env`), and no figure is
        counted missing; for runs whose results are read, not their figures.

    Returns
    -------
    NotebookResult
        ``status="failed"`` with the exception when the notebook raised, or
        with ``FiguresMissing`` (`figures` true) when a cell showed fewer figures (image/png
        outputs) than the committed notebook does; the executed copy is
        still written (the site shows it, marked failed).

    Notes
    -----
    The executed notebook is produced under a temporary name and renamed over
    the previous one only when complete; an interrupt (``KeyboardInterrupt``)
    leaves the previous report, JSON included, untouched.
    """
    import nbformat

    path, out_dir = Path(path).resolve(), Path(out_dir).resolve()  # papermill changes directory
    out_dir.mkdir(parents=True, exist_ok=True)
    source = nbformat.read(path, as_version=4)
    declared = notebook_parameters(path)
    values = dict(parameters or {})
    json_path = out_dir / f"{path.stem}.json"
    manage_json = RESULTS_PARAMETER in declared and RESULTS_PARAMETER not in values
    if manage_json:
        values[RESULTS_PARAMETER] = str(json_path)
    result = _new_result(path.stem, source, parameter_rows(declared, values))
    # The previous JSON is set aside so that a failed run does not leave it
    # next to the new report, and put back if the run is interrupted.
    aside = set_aside(json_path) if manage_json else None
    published = False
    try:
        published = _run_and_publish(
            path, source, out_dir, values, result, progress, timeout, figures
        )
    finally:
        if manage_json and not published:  # the previous report stays, and so does its JSON
            json_path.unlink(missing_ok=True)
            if aside is not None:
                os.replace(aside, json_path)
        elif aside is not None:
            aside.unlink(missing_ok=True)
    if manage_json and json_path.exists():
        result.json = json_path.name
    return result


def _new_result(name: str, source, parameters: list[dict[str, Any]]) -> NotebookResult:
    """The entry of notebook `source` called `name`, before it runs."""
    return NotebookResult(
        name=name,
        title=notebook_title(source) or name,
        kind=notebook_kind(name),
        status="ok",
        duration_s=0.0,
        started=now(),
        parameters=parameters,
        aim=notebook_aim(source),
    )


class _NothingToPublish(Exception):
    """papermill failed before writing the executed notebook: the previous report stays."""


def _run_and_publish(path, source, out_dir, values, result, progress, timeout, figures) -> bool:
    """Execute `path` and put its executed copy in `out_dir`; False if papermill wrote nothing."""
    import nbformat

    name = path.stem
    try:
        with atomic_path(out_dir / f"{name}.ipynb") as nb_tmp:
            _execute(path, nb_tmp, values, result, progress, timeout, figures)
            if not nb_tmp.exists():
                raise _NothingToPublish
            if (
                figures
                and result.status == "ok"
                and (lost := missing_figures(source, nbformat.read(nb_tmp, as_version=4)))
            ):
                result.status, (result.error_cell, result.error) = "failed", lost
    except _NothingToPublish:
        return False
    result.ipynb, result.html = f"{name}.ipynb", f"{name}.html"
    return True


def _execute(
    path: Path,
    nb_tmp: Path,
    values: Mapping[str, Any],
    result: NotebookResult,
    progress,
    timeout,
    figures,
) -> None:
    """Run `path` with papermill into `nb_tmp`, recording a failure and the run time in `result`."""
    import papermill
    from papermill.exceptions import PapermillExecutionError

    start = time.perf_counter()
    try:
        papermill.execute_notebook(
            str(path),
            str(nb_tmp),
            parameters=values,
            cwd=str(path.parent),
            progress_bar={"desc": f"  {path.stem}", "position": 1, "leave": False, "disable": None}
            if progress
            else False,
            execution_timeout=timeout,
            kernel_manager_class=kernel_manager_class(figures),
        )
    except PapermillExecutionError as exc:
        result.status, result.error = "failed", f"{exc.ename}: {exc.evalue}"
        result.error_cell = exc.exec_count
    except Exception as exc:  # kernel died, cell timeout, ...: papermill saved what ran
        result.status, result.error = "failed", f"{type(exc).__name__}: {exc}"
    result.duration_s = round(time.perf_counter() - start, 2)


def run_report(
    notebooks: Sequence[Path],
    out_dir: str | os.PathLike,
    parameters: Mapping[Path, Mapping[str, Any]] | None = None,
    *,
    progress: bool = True,
    timeout: float | None = None,
    echo: Callable[[str], None] | None = None,
    site: bool = True,
) -> list[NotebookResult]:
    """Execute and publish several notebooks, one after the other.

    Parameters
    ----------
    notebooks : sequence of pathlib.Path
        What to run, in order.
    out_dir : str or os.PathLike
        The report folder (created if needed).
    parameters : mapping, optional
        ``{notebook path: {name: value}}`` from :func:`~smclab.report.resolve_parameters`.
    progress : bool, optional
        Show a progress bar over notebooks with papermill's per-cell bar
        under it (only when stderr is a terminal).
    timeout : float, optional
        Per-cell time limit in seconds.
    echo : callable, optional
        Receives one line per finished notebook, and one for the site; default ``tqdm.write``.
    site : bool, optional
        Build the book's site once all have run (:func:`smclab.report.site.build_site`);
        its pages show every notebook of the folder, those of earlier runs included.

    Returns
    -------
    list of NotebookResult
        One per notebook, failed ones included. ``index.json`` is rewritten
        after each notebook, so an interrupted run still lists what completed;
        the site is built only when all have run.

    Raises
    ------
    smclab.report.site.SiteError
        If Sphinx cannot build the site (the notebooks and their JSON are written).
    """
    from tqdm.auto import tqdm

    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    warm_matplotlib()
    # Entries of notebooks not run this time are kept while they still exist.
    all_notebooks = sorted(
        {q for folder in {p.parent for p in notebooks} for q in find_notebooks(folder)}
    )
    echo = echo or tqdm.write
    results: list[NotebookResult] = []
    bar = tqdm(
        total=len(notebooks),
        desc="notebooks",
        unit="nb",
        position=0,
        disable=None if progress else True,
    )
    try:
        for i, path in enumerate(notebooks, 1):
            bar.set_postfix_str(path.stem)
            result = run_notebook(
                path, out, (parameters or {}).get(path), progress=progress, timeout=timeout
            )
            results.append(result)
            rows, meta = write_index(out, results, all_notebooks)
            detail = f"  {result.error} (cell [{result.error_cell}])" if result.error else ""
            echo(
                f"[{i}/{len(notebooks)}] {result.status:<6} {path.stem}  "
                f"{result.duration_s:.1f} s{detail}"
            )
            bar.update()
    finally:
        bar.close()
    if site and results:
        start = time.perf_counter()
        warnings = build_site(out, rows, meta)
        echo(
            f"site: {len(rows)} notebook page(s) in {time.perf_counter() - start:.1f} s"
            + (f", {len(warnings)} Sphinx warning(s):\n" + "\n".join(warnings) if warnings else "")
        )
    return results
