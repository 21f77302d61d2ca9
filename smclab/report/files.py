"""Writing report files so that a reader never sees half of one."""

from __future__ import annotations

import os
import secrets
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(target: Path, *, optional: bool = False):
    """Yield an unused temporary path beside `target`; rename it over `target` on success.

    The caller creates the file (so it gets the usual permissions). On any
    exception, KeyboardInterrupt included, the temporary file is removed and
    `target` is left as it was. With `optional`, the caller may create no
    file, and `target` is then removed on success.
    """
    # Hidden, and keeping the extension: papermill warns about other suffixes.
    tmp = target.with_name(f".{target.stem}.{secrets.token_hex(4)}.tmp{target.suffix}")
    try:
        yield tmp
        if optional and not tmp.exists():
            target.unlink(missing_ok=True)
        else:
            os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(target: Path, text: str) -> None:
    """Write `text` to `target` (UTF-8) through :func:`atomic_path`."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")


def set_aside(path: Path) -> Path | None:
    """Rename `path` to a hidden backup beside it; return the backup, if any."""
    if not path.exists():
        return None
    backup = path.with_name(f".{path.name}.previous")
    os.replace(path, backup)
    return backup
