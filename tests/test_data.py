"""Loading the thesis' tables: values, derived parameters and clear errors."""

import math

import numpy as np
import pytest

import smclab
from smclab.data import DataFileError, read_table, scenario
from smclab.gains import gain_set, gain_sets


def test_table_4_1_values_and_derived_parameters():
    p = smclab.BallBeamParams.from_table()
    rows = {r["symbol"]: r["value"] for r in read_table(
        "ball_beam_params.csv", required=("symbol", "value"), numeric=("value",),
        optional=("quantity", "unit", "source"))}
    assert len(rows) == 11
    for sym, value in rows.items():
        assert getattr(p, sym) == value
    # (4.43) written out here, on the table's raw values
    v = rows
    assert math.isclose(p.T1, v["R_m"] * v["J_m"] * v["L"] / (v["C_m"] * v["C_b"] * v["d"])
                        + v["J_1"])
    assert math.isclose(p.T2, v["L"] / v["d"] * (v["C_m"] * v["C_b"] / v["R_m"] + v["C_b"]
                                                 + v["R_m"] * v["J_m"] / (v["C_m"] * v["C_g"])))
    assert math.isclose(p.T3, 1 + v["C_m"] / v["R_m"])
    assert p.T4 == pytest.approx(7 / 5)


def test_perturbed_copy_recomputes_derived_parameters():
    p = smclab.BallBeamParams.from_table()
    q = p.replace(m=2 * p.m)
    assert q.m == 2 * p.m and q.T1 == p.T1
    r = p.replace(J_m=2 * p.J_m)
    assert r.T1 > p.T1 and r.T2 > p.T2
    with pytest.raises(ValueError, match="unknown parameter.*T1"):
        p.replace(T1=3.0)
    with pytest.raises(ValueError, match="'m' = -1.*finite positive"):
        p.replace(m=-1)


def _write(tmp_path, text, name="bad.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_missing_column_names_file_row_and_column(tmp_path):
    path = _write(tmp_path, "symbol,quantity\ng,gravity\n")
    with pytest.raises(DataFileError, match=r"bad\.csv, row 1: missing column\(s\) \['value'\]"):
        smclab.BallBeamParams.from_table(path)


def test_non_numeric_value_names_file_row_and_column(tmp_path):
    path = _write(tmp_path, "symbol,value\ng,9.81\nm,abc\n")
    with pytest.raises(DataFileError, match=r"bad\.csv, row 3, column 'value': 'abc' is not a number"):
        smclab.BallBeamParams.from_table(path)


def test_malformed_row_is_reported(tmp_path):
    path = _write(tmp_path, "symbol,value\ng,9.81,extra\n")
    with pytest.raises(DataFileError, match=r"row 2: 3 cells, the header has 2"):
        smclab.BallBeamParams.from_table(path)


def test_missing_and_unknown_symbols_are_reported(tmp_path):
    path = _write(tmp_path, "symbol,value\ng,9.81\nq,1\n")
    with pytest.raises(DataFileError, match=r"missing \['m', 'M'.*unknown \['q'\]"):
        smclab.BallBeamParams.from_table(path)


def test_empty_file(tmp_path):
    with pytest.raises(DataFileError, match="empty"):
        smclab.BallBeamParams.from_table(_write(tmp_path, ""))


def test_gain_tables_load_every_row():
    sets = gain_sets()
    assert {(g.table, g.law, g.setting) for g in sets} >= {
        ("4.2", "ISMC", "simulation"), ("4.3", "ISMC", "simulation"),
        ("4.4", "ISMC", "implementation"), ("5.1", "FOSMC", "simulation"),
        ("5.1", "FTSMC", "implementation")}
    assert len(gain_sets(table="5.1")) == 8
    gs = gain_set("5.1", law="FTSMC", setting="simulation")
    law = gs.make_law(reference=0.22)
    assert (law.p, law.q) == (3, 9)
    assert gs.unused == ("c3",)     # (5.49) has no place for Table 5.1's C3


def test_gain_set_errors_list_the_alternatives():
    with pytest.raises(ValueError, match="matches 2 rows.*'FOSMC', 'simulation'"):
        gain_set("5.1", law="FOSMC")
    with pytest.raises(ValueError, match="table = '9.9' is not one of"):
        gain_sets(table="9.9")


def test_gain_row_missing_a_needed_value(tmp_path, monkeypatch):
    src = smclab.data.data_dir()
    for f in src.iterdir():
        (tmp_path / f.name).write_bytes(f.read_bytes())
    (tmp_path / "table_4_2.csv").write_text(
        "law,setting,c1,c2,c3,k1,k2,k3,k4,K\nISMC,simulation,1.2,1.2,0.11,402.98,250.18,60,4.1,\n")
    monkeypatch.setenv("SMCLAB_DATA", str(tmp_path))
    with pytest.raises(DataFileError, match=r"table_4_2\.csv, row 2, column 'K': empty, but ISMC needs it"):
        gain_sets(table="4.2")


def test_scenarios():
    sq = scenario("square_wave")
    assert sq["levels"] == [0.20, 0.14, 0.20] and np.shape(sq["x0"]) == (4,)
    with pytest.raises(DataFileError, match="no scenario 'nope'"):
        scenario("nope")


def test_errata_point_at_evidence_that_exists():
    """Every test an erratum cites as evidence exists, so the errata cannot go stale."""
    import ast
    import re
    from pathlib import Path
    from smclab.data import errata
    root = Path(__file__).resolve().parent.parent
    entries = errata()
    assert len(entries) >= 20 and len({e["id"] for e in entries}) == len(entries)
    cited = 0
    for e in entries:
        file = None
        for path, name in re.findall(r"(tests/\w+\.py)?::(\w+)", e["evidence"]):
            file = path or file          # "a.py::x, ::y" cites two tests of a.py
            tree = ast.parse((root / file).read_text())
            names = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
            assert name in names, f"{e['id']} cites {file}::{name}, which does not exist"
            cited += 1
    assert cited >= 10
