"""Refreshing committed outputs: ``smclab refresh`` re-executes a notebook in place.

This is how the outputs committed with a notebook are made to match what
nbval will compute; unlike a report run it injects no parameters and records
nothing that changes from run to run.
"""

from __future__ import annotations

import os
from pathlib import Path

from .files import atomic_path
from .kernels import kernel_manager_class, warm_matplotlib
from .notebooks import RUN_TAGS


def refresh_notebook(path: str | os.PathLike, *, timeout: float | None = None) -> None:
    """Re-execute a notebook in place with its default parameters.

    This is how committed outputs are made to match what nbval will compute:
    same kernel (this environment's ``python3``, inline figures), same
    working directory (the notebook's folder), no injected parameters.

    Parameters
    ----------
    path : str or os.PathLike
        The notebook, rewritten only if every cell runs.
    timeout : float, optional
        Per-cell time limit in seconds.

    Raises
    ------
    nbclient.exceptions.CellExecutionError
        If a cell raises; the file is left unchanged.

    Notes
    -----
    Nothing that changes from run to run is recorded: no execution
    timestamps, no papermill metadata. Cell ids, tags and other metadata are
    kept, so a refresh that changes no output changes no byte.
    """
    import nbformat
    from nbclient import NotebookClient

    path = Path(path).resolve()
    warm_matplotlib()
    nb = nbformat.read(path, as_version=4)
    _strip_run_records(nb)
    NotebookClient(
        nb,
        timeout=timeout,
        record_timing=False,
        resources={"metadata": {"path": str(path.parent)}},
        kernel_manager_class=kernel_manager_class(),
    ).execute()
    with atomic_path(path) as tmp:
        nbformat.write(nb, tmp)


def _strip_run_records(nb) -> None:
    """Drop what papermill or a timed run left in a notebook (in place)."""
    nb.metadata.pop("papermill", None)
    nb.cells = [c for c in nb.cells if not RUN_TAGS & set(c.metadata.get("tags", []))]
    for cell in nb.cells:
        cell.metadata.pop("papermill", None)
        cell.metadata.pop("execution", None)
