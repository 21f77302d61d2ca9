"""Reading the thesis' tables from ``data/``.

Every number the thesis prints in a table lives in a plain file under
``data/``; code and notebooks load it from there instead of retyping it.
This module reads those files and refuses malformed ones with an error that
names the file, the row and the column.
"""

from __future__ import annotations

import csv
import importlib.resources
import math
import os
import tomllib
from pathlib import Path

__all__ = ["DataFileError", "data_dir", "read_table", "read_scenarios", "scenario", "errata"]


#: Where a built wheel keeps the repository's ``data/`` (pyproject.toml maps it there).
_SHIPPED = "_data"


class DataFileError(ValueError):
    """A file under ``data/`` is missing, malformed or holds a bad value."""


def data_dir() -> Path:
    """Folder holding the thesis' tables.

    In this order: ``$SMCLAB_DATA`` if set; the tables shipped inside the
    installed package (a wheel or ``pip install .`` holds the repository's
    ``data/`` as ``smclab/_data``, found with :mod:`importlib.resources`);
    the repository's ``data/`` next to the package (an editable install,
    where ``data/`` stays at the top of the checkout).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    DataFileError
        If ``$SMCLAB_DATA`` names no folder, or neither place holds the tables.
    """
    env = os.environ.get("SMCLAB_DATA")
    if env:
        path = Path(env)
        if not path.is_dir():
            raise DataFileError(
                f"SMCLAB_DATA = {env!r} is not a folder; it must name the "
                "folder of the thesis' tables"
            )
        return path
    shipped = importlib.resources.files(__package__) / _SHIPPED
    if shipped.is_dir():
        return Path(str(shipped))
    checkout = Path(__file__).resolve().parent.parent / "data"
    if checkout.is_dir():
        return checkout
    raise DataFileError(
        f"the thesis' tables are missing: neither {shipped} (an installed smclab) nor {checkout} "
        "(a checkout) exists; reinstall smclab, or set SMCLAB_DATA to a folder holding them"
    )


def _resolve(name: str | os.PathLike) -> Path:
    """A bare file name is looked up in :func:`data_dir`, whatever the working
    folder holds; a path with a folder part is used as given."""
    path = Path(name)
    if path.name == os.fspath(name):
        path = data_dir() / path
    if not path.is_file():
        raise DataFileError(f"{path}: no such data file")
    return path


def read_table(name, *, required, numeric, optional=()):
    """Read a CSV table and validate its columns and values.

    Parameters
    ----------
    name : str or path-like
        File name inside ``data/`` (or a path).
    required : sequence of str
        Columns that must be present.
    numeric : sequence of str
        Columns whose non-empty cells must be finite numbers; they are
        returned as ``float``, empty cells as ``None``.
    optional : sequence of str
        Further columns that may be present.

    Returns
    -------
    rows : list of dict
        One dict per data row, with the key ``"_row"`` holding the row's line
        number in the file (the header is line 1).

    Raises
    ------
    DataFileError
        If the file is missing, has no header, lacks a required column, has an
        unknown column, a row with the wrong number of cells, an empty
        required cell, or a non-numeric value in a numeric column.
    """
    path = _resolve(name)
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise DataFileError(f"{path}: file is empty, expected a header row") from None
        missing = [c for c in required if c not in header]
        if missing:
            raise DataFileError(f"{path}, row 1: missing column(s) {missing}; found {header}")
        known = set(required) | set(numeric) | set(optional)
        unknown = [c for c in header if c not in known]
        if unknown:
            raise DataFileError(
                f"{path}, row 1: unknown column(s) {unknown}; allowed {sorted(known)}"
            )
        rows = []
        for line_no, cells in enumerate(reader, start=2):
            if not any(c.strip() for c in cells):
                continue
            if len(cells) != len(header):
                raise DataFileError(
                    f"{path}, row {line_no}: {len(cells)} cells, the header has {len(header)}"
                )
            row = {"_row": line_no}
            for col, raw in zip(header, cells):
                raw = raw.strip()
                if col in numeric:
                    row[col] = _number(raw, path, line_no, col)
                else:
                    row[col] = raw
                if col in required and raw == "":
                    raise DataFileError(
                        f"{path}, row {line_no}, column {col!r}: empty, a value is required"
                    )
            rows.append(row)
    return rows


def _number(raw, path, line_no, col):
    if raw == "":
        return None
    try:
        value = float(raw)
    except ValueError:
        raise DataFileError(
            f"{path}, row {line_no}, column {col!r}: {raw!r} is not a number"
        ) from None
    if not math.isfinite(value):
        raise DataFileError(
            f"{path}, row {line_no}, column {col!r}: {raw!r} is not a finite number"
        )
    return value


def read_scenarios(name="scenarios.toml") -> dict:
    """Scenarios stated in the thesis' text (initial states, references, rig).

    Parameters
    ----------
    name : str or path-like, default "scenarios.toml"
        A TOML file inside ``data/`` (or a path).

    Returns
    -------
    dict
        ``{scenario name: {key: value}}`` as written in ``data/scenarios.toml``.

    Raises
    ------
    DataFileError
        If the file is missing or is not valid TOML.
    """
    path = _resolve(name)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise DataFileError(f"{path}: {exc}") from None


def scenario(name: str, file="scenarios.toml") -> dict:
    """One scenario of :func:`read_scenarios`, with a clear error if absent.

    Parameters
    ----------
    name : str
        The scenario's section in the file, e.g. ``"section_5_4"``.
    file : str or path-like, default "scenarios.toml"
        As `name` of :func:`read_scenarios`.

    Returns
    -------
    dict
        A copy of the scenario's keys and values.

    Raises
    ------
    DataFileError
        If the file has no such scenario (the message lists those it has).
    """
    all_ = read_scenarios(file)
    if name not in all_:
        raise DataFileError(f"{_resolve(file)}: no scenario {name!r}; available: {sorted(all_)}")
    return dict(all_[name])


_ERRATUM_KEYS = ("id", "kind", "where", "printed", "correct", "effect", "evidence")
_ERRATUM_OPTIONAL = ("reproduce", "review")
#: Kinds of entry in ``data/errata.toml`` and what each means; only the first two
#: count as errata.
ERRATUM_KINDS = {
    "error": "a printed formula, number or sign that is wrong",
    "inconsistency": "two places of the thesis disagree",
    "gap": "something the thesis needs and does not state",
    "remark": "our reading, or a claim of the thesis we dispute; not an error",
}


def errata(name="errata.toml") -> list:
    """The thesis' errata, gaps and disputed readings, from ``data/errata.toml``.

    Parameters
    ----------
    name : str or path-like, default "errata.toml"
        A TOML file inside ``data/`` (or a path) with ``[[erratum]]`` entries.

    Returns
    -------
    list of dict
        One per entry, with keys id, kind, where, printed, correct, effect,
        evidence and optionally reproduce and review. ``kind`` is one of
        ``"error"``, ``"inconsistency"``, ``"gap"``, ``"remark"``, the keys of
        :data:`ERRATUM_KINDS`, whose values say what each means.

    Raises
    ------
    DataFileError
        If an entry lacks a key, has an unknown one, repeats an id or has a
        ``kind`` that is not one of the four; the message names the file,
        the entry and the field.
    """
    path = _resolve(name)
    entries = read_scenarios(path).get("erratum", [])
    seen = set()
    for i, e in enumerate(entries, start=1):
        label = f"erratum {e['id']!r}" if isinstance(e.get("id"), str) else f"erratum #{i}"
        missing = [k for k in _ERRATUM_KEYS if k not in e]
        if missing:
            raise DataFileError(f"{path}, {label}: missing field(s) {missing}")
        unknown = [k for k in e if k not in _ERRATUM_KEYS + _ERRATUM_OPTIONAL]
        if unknown:
            raise DataFileError(
                f"{path}, {label}: unknown field(s) {unknown}; allowed "
                f"{list(_ERRATUM_KEYS + _ERRATUM_OPTIONAL)}"
            )
        if not isinstance(e["kind"], str) or e["kind"] not in ERRATUM_KINDS:
            raise DataFileError(
                f"{path}, {label}, field 'kind': {e['kind']!r} is not one of "
                + ", ".join(repr(k) for k in ERRATUM_KINDS)
            )
        if e["id"] in seen:
            raise DataFileError(f"{path}, {label}: the id repeats")
        seen.add(e["id"])
    return entries
