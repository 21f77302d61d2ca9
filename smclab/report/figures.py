"""The figures of an executed notebook: none may be lost, and the first one becomes a thumbnail.

A run can complete without error and still lose its figures (a kernel whose
matplotlib backend is not inline shows none); the committed notebook says how
many each cell should show (:func:`missing_figures`). The contents page shows
a small copy of each notebook's first figure (:func:`write_thumbnail`).
"""

from __future__ import annotations

import base64
import io
from pathlib import Path

from .notebooks import RUN_TAGS

#: What a notebook's thumbnail is called in the report folder, after the notebook's name.
THUMBNAIL_SUFFIX = ".thumb.png"
#: Width in pixels of the thumbnails on the contents page (shown at half that, sharp on high-density screens).
THUMBNAIL_WIDTH = 360


def figures_per_cell(nb) -> list[tuple[int | None, int]]:
    """``(execution count, number of image/png outputs)`` of each cell of `nb`
    that its author wrote (the cells papermill adds are left out)."""
    return [
        (cell.get("execution_count"), sum("image/png" in out.get("data", {}) for out in cell.get("outputs", [])))
        for cell in nb.cells
        if not RUN_TAGS & set(cell.metadata.get("tags", []))
    ]


def missing_figures(committed, executed) -> tuple[int | None, str] | None:
    """Compare the figures of notebook `executed` with those of `committed`, cell by cell.

    Returns
    -------
    tuple or None
        ``None`` when no cell of `executed` shows fewer figures than in
        `committed`; else the execution count of the first such cell and a
        ``"FiguresMissing: ..."`` message naming them all.
    """
    before, after = figures_per_cell(committed), figures_per_cell(executed)
    lost = [(count, want - got) for (_, want), (count, got) in zip(before, after) if got < want]
    if not lost:
        return None
    cells = ", ".join(f"[{count}]" for count, _ in lost)
    return lost[0][0], (
        f"FiguresMissing: {sum(n for _, n in lost)} of the {sum(n for _, n in before)} figures of the committed "
        f"notebook were not produced, in cell(s) {cells}; a kernel whose matplotlib backend is not inline shows none"
    )


def first_figure(nb) -> bytes | None:
    """The PNG bytes of the first image/png output of notebook `nb`, if it shows one."""
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            png = output.get("data", {}).get("image/png")
            if png:
                return base64.b64decode(png)
    return None


def write_thumbnail(png: bytes, target: Path, width: int = THUMBNAIL_WIDTH) -> None:
    """Write a copy of the PNG image `png`, scaled to `width` pixels wide, to the PNG file `target`.

    An image narrower than `width` keeps its size. (What matplotlib.image.thumbnail
    did before its deprecation in matplotlib 3.11, without adding Pillow to the
    suite's dependencies.)
    """
    from matplotlib.figure import Figure
    from matplotlib.image import imread

    image = imread(io.BytesIO(png))
    rows, columns = image.shape[:2]
    scale = min(1.0, width / columns)
    dpi = 100  # cancels out: the figure is the image's size in pixels, scaled
    fig = Figure(figsize=(columns * scale / dpi, rows * scale / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1), frameon=False, xticks=[], yticks=[])
    # 'auto' smooths (antialiases) when shrinking, so thin lines survive.
    ax.imshow(image, aspect="auto", interpolation="auto")
    fig.savefig(target, dpi=dpi, format="png")
