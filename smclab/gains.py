"""The thesis' gain tables (4.2, 4.3, 4.4, 5.1) as validated gain sets.

Each row of a table becomes a :class:`GainSet` that can build its law::

    gs = smclab.gain_set("5.1", law="FOSMC", setting="simulation")
    law = gs.make_law(reference=0.22)

The thesis' column names are kept: ``c1..c3`` surface gains, ``k1..k4`` the
STA gains or ISMC's ``K0``, ``alpha, beta, p, q`` of FTSMC, ``K`` the
switching gain.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

from . import validation
from .data import DataFileError, read_table
from .laws import FOSMC, FTSMC, ISMC, SuperTwisting

__all__ = ["GainSet", "gain_sets", "gain_set", "table_5_1", "TABLES"]

TABLES = {
    "4.2": "table_4_2.csv",
    "4.3": "table_4_3.csv",
    "4.4": "table_4_4.csv",
    "5.1": "table_5_1.csv",
}

_COLUMNS = ("c1", "c2", "c3", "k1", "k2", "k3", "k4", "alpha", "beta", "p", "q", "K")

# law -> (columns it needs, how they map onto the law's arguments)
_LAWS = {
    "FOSMC": (
        ("c1", "c2", "c3", "K"),
        lambda v: FOSMC,
        lambda v: dict(c=(v["c1"], v["c2"], v["c3"]), K=v["K"]),
    ),
    "STA": (
        ("c1", "c2", "c3", "k1", "k2", "k3", "k4"),
        lambda v: SuperTwisting,
        lambda v: dict(c=(v["c1"], v["c2"], v["c3"]), k=(v["k1"], v["k2"], v["k3"], v["k4"])),
    ),
    "ISMC": (
        ("c1", "c2", "c3", "k1", "k2", "k3", "k4", "K"),
        lambda v: ISMC,
        lambda v: dict(
            c=(v["c1"], v["c2"], v["c3"]), k0=(v["k1"], v["k2"], v["k3"], v["k4"]), K=v["K"]
        ),
    ),
    "FTSMC": (
        ("c1", "c2", "alpha", "beta", "p", "q", "K"),
        lambda v: FTSMC,
        lambda v: dict(
            c=(v["c1"], v["c2"]), alpha=v["alpha"], beta=v["beta"], p=v["p"], q=v["q"], K=v["K"]
        ),
    ),
}
_SETTINGS = ("simulation", "implementation")


@dataclass(frozen=True)
class GainSet:
    """One row of a gain table.

    Attributes
    ----------
    table : str
        Thesis table, e.g. ``"5.1"``.
    law : {"FOSMC", "STA", "ISMC", "FTSMC"}
    setting : {"simulation", "implementation"}
    values : dict
        Column name -> value, for the non-empty cells.
    source : str
        File and row the values come from.
    reading : str, default "printed"
        How the row is read: ``"printed"``, or the groups :meth:`reversed`
        reversed (``"k reversed"``, ...), as :meth:`hurwitz_reading` chooses.
    """

    table: str
    law: str
    setting: str
    values: dict
    source: str
    reading: str = "printed"

    @property
    def label(self) -> str:
        """Short name, e.g. ``"Table 5.1 FOSMC (simulation)"``."""
        tail = "" if self.reading == "printed" else f", {self.reading}"
        return f"Table {self.table} {self.law} ({self.setting}{tail})"

    @property
    def unused(self) -> tuple:
        """Columns the table fills but the law's equations have no place for."""
        needed = _LAWS[self.law][0]
        return tuple(k for k in self.values if k not in needed)

    def law_arguments(self) -> dict:
        """Keyword arguments of the law class, from the table's columns."""
        return _LAWS[self.law][2](self.values)

    def reversed(self, groups=("c", "k")):
        """The same row with the indices of each gain group reversed.

        Several printed rows are Hurwitz only when read the other way round
        (``k1`` on the highest error derivative, as MATLAB's ``poly`` orders
        coefficients; see the errata): ``gs.reversed("k")`` swaps
        ``k1 <-> k4`` and ``k2 <-> k3``, ``gs.reversed("c")`` the filled
        ``c`` columns.

        Parameters
        ----------
        groups : str or sequence of {"c", "k"}, default ("c", "k")

        Returns
        -------
        GainSet
            With ``reading`` naming the groups reversed, e.g. ``"k reversed"``.

        Examples
        --------
        >>> gs = gain_set("5.1", "ISMC", "simulation").reversed("k")
        >>> [gs.values[k] for k in ("k1", "k2", "k3", "k4")]
        [4.1, 60.0, 250.18, 402.98]
        """
        groups = (groups,) if isinstance(groups, str) else tuple(groups)
        for g in groups:
            validation.one_of("GainSet.reversed", "groups", g, ("c", "k"))
        values = dict(self.values)
        for g in groups:
            cols = [k for k in _COLUMNS if k[0] == g and k[1:].isdigit() and k in values]
            values.update(zip(cols, [values[k] for k in reversed(cols)]))
        done = ", ".join(sorted(set(groups)))
        reading = (
            f"{done} reversed" if self.reading == "printed" else f"{self.reading}; {done} reversed"
        )
        return GainSet(self.table, self.law, self.setting, values, self.source, reading)

    def replace(self, **values):
        """The same row with some of its columns set, e.g. ``gs.replace(c1=20.0, K=8.0)``.

        What a notebook's parameters change: the values replace the row's (in the
        reading it is in, so ``c1`` of a reversed row is the reversed row's ``c1``), and
        :attr:`reading` says which columns were set. The law's own checks (Hurwitz,
        ``p < q`` ...) apply when :meth:`make_law` builds it.

        Parameters
        ----------
        **values : float
            Column names (``c1`` .. ``c3``, ``k1`` .. ``k4``, ``alpha``, ``beta``, ``p``,
            ``q``, ``K``) and their new values; None leaves a column as it is.

        Returns
        -------
        GainSet

        Raises
        ------
        ValueError
            For a column the law has no place for, or a value that is not a number.

        Examples
        --------
        >>> gs = gain_set("5.1", "FTSMC", "simulation").replace(beta=2.0, p=3, q=5, K=None)
        >>> gs.values["beta"], gs.values["p"], gs.values["K"], gs.reading
        (2.0, 3.0, 1.0, 'printed; set beta, p, q')
        """
        values = {k: v for k, v in values.items() if v is not None}
        needed = _LAWS[self.law][0]
        bad = sorted(set(values) - set(needed))
        if bad:
            raise ValueError(
                f"GainSet.replace: {self.label} has no column(s) {bad} that its law uses; "
                f"its columns are {list(needed)}"
            )
        for name, value in values.items():
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"GainSet.replace: {name} = {value!r} must be a number")
        if not values:
            return self
        new = {**self.values, **{k: float(v) for k, v in values.items()}}
        reading = f"{self.reading}; set {', '.join(k for k in needed if k in values)}"
        return GainSet(self.table, self.law, self.setting, new, self.source, reading)

    def hurwitz_reading(self):
        """This row as printed if its law is Hurwitz, else the first reversal that is.

        Tries the printed row, then ``reversed("k")``, ``reversed("c")`` and
        both: the rule the chapter notebooks use to turn a printed row that
        fails (errata E14, E15) into one that can be compared.

        Raises
        ------
        ValueError
            If no reading gives a Hurwitz nominal loop.
        """
        tried = [self, self.reversed("k"), self.reversed("c"), self.reversed(("c", "k"))]
        for gs in tried:
            if gs.make_law(strict=False).is_hurwitz:
                return gs
        raise ValueError(
            f"GainSet.hurwitz_reading: {self.label} is Hurwitz in none of the "
            f"readings {[g.reading for g in tried]}"
        )

    def make_law(self, reference=0.0, strict=True, **overrides):
        """The law with this row's gains (``overrides`` replace arguments).

        Parameters
        ----------
        reference : float, callable or Reference
        strict : bool, default True
            Passed to the law: with True a non-Hurwitz printed gain set raises.
        **overrides
            Law arguments to replace, e.g. ``K=10``.
        """
        cls = _LAWS[self.law][1](self.values)
        kwargs = {**self.law_arguments(), **overrides}
        return cls(reference=reference, strict=strict, **kwargs)


def gain_sets(table=None, law=None, setting=None):
    """All gain sets, optionally filtered by table, law and setting.

    Parameters
    ----------
    table : {"4.2", "4.3", "4.4", "5.1"}, optional
        A thesis table (the keys of :data:`TABLES`).
    law : {"FOSMC", "STA", "ISMC", "FTSMC"}, optional
    setting : {"simulation", "implementation"}, optional

    Returns
    -------
    list of GainSet
        In the tables' order, rows in file order.

    Raises
    ------
    DataFileError
        If a table file is malformed (see :func:`smclab.data.read_table`).
    ValueError
        If a filter names an unknown table, law or setting.
    """
    for name, value, allowed in (
        ("table", table, TABLES),
        ("law", law, _LAWS),
        ("setting", setting, _SETTINGS),
    ):
        if value is not None:
            validation.one_of("gain_sets", name, value, allowed)
    out = []
    for tab, fname in TABLES.items():
        if table is not None and tab != table:
            continue
        for row in read_table(fname, required=("law", "setting"), numeric=_COLUMNS):
            gs = _gain_set(tab, fname, row)
            if (law is None or gs.law == law) and (setting is None or gs.setting == setting):
                out.append(gs)
    return out


def table_5_1(setting, reading="hurwitz"):
    """The four laws' rows of Table 5.1 for one setting, in the thesis' order.

    Parameters
    ----------
    setting : {"simulation", "implementation"}
    reading : {"hurwitz", "printed"}, default "hurwitz"
        ``"printed"``: the rows as printed; ``"hurwitz"``: each row through
        :meth:`GainSet.hurwitz_reading` (what Chapters 5 and 6 compare).

    Returns
    -------
    dict of str -> GainSet
        ``{"FOSMC": ..., "STA": ..., "ISMC": ..., "FTSMC": ...}``.
    """
    validation.one_of("table_5_1", "setting", setting, _SETTINGS)
    validation.one_of("table_5_1", "reading", reading, ("hurwitz", "printed"))
    rows = {law: gain_set("5.1", law, setting) for law in _LAWS}
    return rows if reading == "printed" else {k: g.hurwitz_reading() for k, g in rows.items()}


def gain_set(table, law=None, setting=None) -> GainSet:
    """The one gain set matching ``table``, ``law`` and ``setting``.

    Parameters
    ----------
    table : str
        A thesis table, e.g. ``"5.1"``.
    law, setting : str, optional
        As for :func:`gain_sets`; needed where the table has several rows.

    Returns
    -------
    GainSet

    Raises
    ------
    ValueError
        If none or several rows match (the message lists the candidates).
    """
    found = gain_sets(table, law, setting)
    if len(found) != 1:
        options = [f"({g.law!r}, {g.setting!r})" for g in gain_sets(table)]
        raise ValueError(
            f"gain_set: table {table!r}, law {law!r}, setting {setting!r} "
            f"matches {len(found)} rows; table {table} has {', '.join(options)}"
        )
    return found[0]


def _gain_set(table, fname, row):
    where = f"{fname}, row {row['_row']}"
    law, setting = row["law"], row["setting"]
    if law not in _LAWS:
        raise DataFileError(f"{where}, column 'law': {law!r} is not one of {list(_LAWS)}")
    if setting not in _SETTINGS:
        raise DataFileError(
            f"{where}, column 'setting': {setting!r} is not one of {list(_SETTINGS)}"
        )
    values = {k: row[k] for k in _COLUMNS if row.get(k) is not None}
    for col in _LAWS[law][0]:
        if col not in values:
            raise DataFileError(f"{where}, column {col!r}: empty, but {law} needs it")
    return GainSet(table, law, setting, values, where)
