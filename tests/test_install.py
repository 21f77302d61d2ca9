"""What an install of smclab needs: every imported package declared and pinned, the
tables shipped in the wheel, and an ``import smclab`` that loads nothing heavy.

That a regular (not editable) install works from outside the checkout is shown by
.ci/run, which installs the package into a fresh virtual environment and runs
.ci/check_install.py from another folder.
"""

import ast
import importlib.metadata
import inspect
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import nbformat
import pytest

import smclab
from smclab import data, gains

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
HEAVY = {"control", "sympy", "matplotlib", "scipy", "papermill", "nbconvert"}


def _name(requirement):
    """PEP 503 name of a requirement string ("Jinja2==3.1.6" -> "jinja2")."""
    return re.sub(r"[-_.]+", "-", re.match(r"[A-Za-z0-9._-]+", requirement).group()).lower()


def _declared(*extras):
    project = PYPROJECT["project"]
    names = {_name(r) for r in project["dependencies"]}
    for extra in extras:
        names |= {_name(r) for r in project["optional-dependencies"][extra] if not r.startswith("smclab[")}
    return names


def _imports(sources):
    """Top-level names of the modules imported by these Python sources (relative imports left out)."""
    names = set()
    for source in sources:
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                names |= {a.name.partition(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.partition(".")[0])
    return names


def _distributions(modules):
    """The distributions providing these top-level modules; the standard library and smclab left out."""
    provided = importlib.metadata.packages_distributions()
    found = set()
    for module in modules - set(sys.stdlib_module_names) - {"smclab", "__future__", "conftest", "helpers"}:
        assert module in provided, f"{module} is imported but no installed distribution provides it"
        found |= {_name(d) for d in provided[module]}
    return found


def _python_files(*folders):
    return [p.read_text() for folder in folders for p in sorted((ROOT / folder).rglob("*.py"))]


@pytest.mark.parametrize(("where", "extras"), [
    ("the package outside report/, cli.py and explorer.py", ()),
    ("smclab/report/ and smclab/cli.py", ("report",)),
    ("smclab/explorer.py", ("report", "notebooks")),
    ("tests/ and smclab/_nbval_setup.py", ("report", "test")),
    ("the notebooks (the report run executes them)", ("report",)),
])
def test_every_imported_package_is_declared(where, extras):
    if where.startswith("the package"):
        report = {*(ROOT / "smclab" / "report").rglob("*.py"), ROOT / "smclab" / "cli.py",
                  ROOT / "smclab" / "explorer.py"}
        sources = [p.read_text() for p in sorted((ROOT / "smclab").rglob("*.py")) if p not in report and p.name != "_nbval_setup.py"]
    elif where == "smclab/explorer.py":
        sources = [(ROOT / "smclab" / "explorer.py").read_text()]
    elif where.startswith("smclab/"):
        sources = [*_python_files("smclab/report"), (ROOT / "smclab" / "cli.py").read_text()]
    elif where.startswith("tests"):
        sources = [*_python_files("tests"), (ROOT / "smclab" / "_nbval_setup.py").read_text()]
    else:
        sources = [c.source for p in sorted((ROOT / "notebooks").glob("*.ipynb"))
                   for c in nbformat.read(p, as_version=4).cells if c.cell_type == "code"]
    missing = _distributions(_imports(sources)) - _declared(*extras)
    assert not missing, f"{where} import(s) {sorted(missing)}, not declared in pyproject.toml"


def test_every_declared_package_is_pinned():
    pins = {}
    for line in (ROOT / "environment.txt").read_text().splitlines():
        if line.strip() and not line.startswith(("#", "-")):
            name, _, version = line.partition("==")
            assert version, f"environment.txt: {line!r} is not pinned with =="
            pins[_name(name)] = version
    extras = [e for e in PYPROJECT["project"]["optional-dependencies"]]
    assert not _declared(*extras) - set(pins), "declared in pyproject.toml but not pinned in environment.txt"
    for name, version in pins.items():  # the pins are what this environment runs
        assert importlib.metadata.version(name) == version, name
    assert "-e .[" + ",".join(extras) + "]" in (ROOT / "environment.txt").read_text()


def test_the_wheel_holds_every_package_and_every_table():
    setuptools = PYPROJECT["tool"]["setuptools"]
    on_disk = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "smclab").rglob("__init__.py")}
    assert set(setuptools["packages"]) == on_disk | {"smclab._data"}
    assert setuptools["package-dir"] == {"smclab._data": "data"}
    patterns = setuptools["package-data"]["smclab._data"]
    tables = [p for p in (ROOT / "data").iterdir() if p.is_file()]
    assert tables and all(any(p.match(g) for g in patterns) for p in tables), "a file of data/ would not ship"


def test_a_bare_table_name_means_the_data_folder_whatever_the_working_folder_holds(tmp_path, monkeypatch):
    (tmp_path / "table_4_3.csv").write_text("law,setting,c1,c2,c3,k1,k2,k3,k4,K\nISMC,simulation,1,1,1,1,4,6,4,9\n")
    monkeypatch.chdir(tmp_path)
    values = gains.gain_set("4.3").values
    with (data.data_dir() / "table_4_3.csv").open() as fh:
        header, row = fh.readline().strip().split(","), fh.readline().strip().split(",")
    assert values == {k: float(v) for k, v in zip(header, row) if k not in ("law", "setting")}


def test_smclab_data_must_name_a_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("SMCLAB_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(data.DataFileError, match=r"SMCLAB_DATA = '.*nowhere' is not a folder"):
        data.data_dir()


def _modules_after(code):
    """Modules loaded by `code` in a fresh interpreter, run outside the checkout."""
    result = subprocess.run([sys.executable, "-c", f"{code}\nimport sys; print(' '.join(sys.modules))"],
                            capture_output=True, text=True, check=True, cwd=ROOT.parent)
    return set(result.stdout.splitlines()[-1].split())


@pytest.mark.parametrize("code", [
    "import smclab",
    "from smclab.report import write_results",  # what every notebook imports
    "import runpy, sys; sys.argv = ['smclab', '--help']\ntry: runpy.run_module('smclab', run_name='__main__')\nexcept SystemExit: pass",
])
def test_import_loads_nothing_heavy(code):
    loaded = {m.partition(".")[0] for m in _modules_after(code)}
    assert "smclab" in loaded and not loaded & HEAVY, sorted(loaded & HEAVY)


def test_public_names_load_on_first_use_and_are_listed():
    assert set(smclab.__all__) <= set(dir(smclab))
    assert {"gains", "report", "phase", "data"} <= set(dir(smclab))
    names = {}
    exec("from smclab import *", names)
    for name in smclab.__all__:
        obj = getattr(smclab, name)
        assert names[name] is obj
        assert (obj.__name__ if inspect.ismodule(obj) else obj.__module__).startswith("smclab."), name
    assert smclab.BallBeam is sys.modules["smclab.models.ball_beam"].BallBeam
    with pytest.raises(AttributeError, match="module 'smclab' has no attribute 'BallBeem'"):
        smclab.BallBeem  # noqa: B018


def test_every_module_is_importable_by_its_name_and_none_is_shadowed():
    """``import smclab.x.y`` gives a module, bound as the attribute y of smclab.x, in a fresh
    interpreter that imports them all; smclab.simulate stays the function."""
    code = """
import importlib, pkgutil, sys, types
import smclab
names = [m.name for m in pkgutil.walk_packages(smclab.__path__, "smclab.") if not m.name.endswith("__main__")]
assert "smclab.simulation" in names and "smclab.validation" in names, names
for name in names:
    module = importlib.import_module(name)
    parent, _, leaf = name.rpartition(".")
    assert isinstance(module, types.ModuleType) and getattr(sys.modules[parent], leaf) is module, name
assert isinstance(smclab.simulate, types.FunctionType) and smclab.simulate.__module__ == "smclab.simulator"
print(len(names))
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT.parent)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout) > 20
