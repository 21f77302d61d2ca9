"""Run the chapter notebooks with papermill and publish them as HTML reports.

This module is what ``python -m smclab report`` and ``python -m smclab
refresh`` call (see :mod:`smclab.cli`), and it holds :func:`write_results`,
the one function the notebooks themselves import.

A report run does, for every selected notebook in ``notebooks/``:

1. check the requested parameters against the notebook's tagged
   ``parameters`` cell (:func:`resolve_parameters`) -- before anything runs;
2. execute it with papermill, in the notebook's own folder, writing the
   executed notebook to a temporary file (:func:`run_notebook`), in a kernel
   whose figures are inline whatever ``MPLBACKEND`` says (:data:`KERNEL_ENV`),
   and fail it if it shows fewer figures than the committed notebook;
3. render that notebook to HTML with nbconvert, MathJax served from the
   report folder so equations render offline;
4. move the executed ``.ipynb`` and the ``.html`` over the previous report
   only once both are complete, and rewrite ``index.html``.

A notebook that raises is still written and rendered (papermill marks the
failing cell) and the run carries on with the next notebook.

Only the standard library and numpy are imported at module level, so that
``from smclab.report import write_results`` stays cheap inside notebooks;
papermill, nbconvert and jupyter_client are imported where they are used.
"""

from __future__ import annotations

import ast
import dataclasses
import datetime
import difflib
import functools
import html
import json
import math
import os
import secrets
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ParameterError",
    "ReportError",
    "NotebookResult",
    "find_notebooks",
    "select_notebooks",
    "notebook_parameters",
    "lint_parameters",
    "format_parameter_table",
    "parse_cli_value",
    "load_parameter_file",
    "check_value",
    "resolve_parameters",
    "run_notebook",
    "run_report",
    "refresh_notebook",
    "write_results",
]

#: Notebooks whose name starts with this are authoring templates, not chapters.
TEMPLATE_PREFIX = "00_"
#: Name of the parameter through which the runner asks for JSON results.
RESULTS_PARAMETER = "results_path"
#: Where MathJax is copied inside the report folder, and how pages load it.
#: The jupyter-server-mathjax build ships this single combined configuration.
MATHJAX_DIR = "mathjax"
MATHJAX_URL = f"{MATHJAX_DIR}/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
INDEX_JSON = "index.json"
INDEX_HTML = "index.html"


class ReportError(Exception):
    """A problem with the request (bad name, bad file), found before running."""


class ParameterError(ReportError, ValueError):
    """A parameter is unknown to a notebook or has a value of the wrong type."""


# --------------------------------------------------------------------------
# JSON results (imported by the notebooks)
# --------------------------------------------------------------------------


def write_results(path: str | os.PathLike | None, data: Mapping[str, Any]) -> None:
    """Write a notebook's key numbers to a JSON file, atomically.

    Every notebook declares ``results_path: str = ""``; the report runner sets
    it to ``<report folder>/<notebook>.json``. With the default empty path
    this function does nothing, so a notebook can call it unconditionally.

    Parameters
    ----------
    path : str or os.PathLike or None
        Destination file. ``""`` or ``None`` means "don't write". Missing
        parent folders are created.
    data : mapping
        The results, with ``str`` keys. Values may be ``None``, ``bool``,
        ``int``, ``float``, ``str``, numpy scalars and arrays, complex
        numbers (written as ``{"imag": ..., "real": ...}``), dataclass
        instances, and lists, tuples or mappings of these. NaN and
        infinities are written as ``null``, since JSON has no such values.

    Returns
    -------
    None
        Nothing, so that a call ending a cell adds no output to it.

    Raises
    ------
    TypeError
        If `data` is not a mapping, a key is not a ``str``, or a value has no
        JSON form; the message names the offending entry.

    Notes
    -----
    The file is written to a temporary name in the same folder and then
    renamed, so a reader never sees half a file. Keys are sorted and the
    layout is fixed, so the same results give byte-identical files.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "r.json"
    >>> write_results(out, {"K": np.float64(5.0), "poles": np.array([-1.0, -2.0])})
    >>> print(out.read_text(), end="")
    {
      "K": 5.0,
      "poles": [
        -1.0,
        -2.0
      ]
    }
    >>> write_results("", {"K": 5.0})  # the notebook default: nothing written
    """
    if path is None or os.fspath(path) == "":
        return
    if not isinstance(data, Mapping):
        raise TypeError(f"write_results: data must be a mapping of names to values, got {type(data).__name__}")
    text = json.dumps(_to_json(data, "data"), indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False)
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with _atomic_path(target) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")


def _to_json(obj: Any, where: str) -> Any:
    """Convert `obj` to plain JSON types; `where` names it in error messages."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.generic):  # numpy scalar: bool_, float64, complex128, ...
        return _to_json(obj.item(), where)
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, complex):
        return {"real": _to_json(obj.real, where), "imag": _to_json(obj.imag, where)}
    if isinstance(obj, np.ndarray):
        return _to_json(obj.tolist(), where)
    if isinstance(obj, Mapping):
        out = {}
        for key, value in obj.items():
            if not isinstance(key, str):
                raise TypeError(f"write_results: key {key!r} in {where} has type {type(key).__name__}; keys must be str")
            out[key] = _to_json(value, f"{where}[{key!r}]")
        return out
    if isinstance(obj, (list, tuple)):
        return [_to_json(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _to_json(dataclasses.asdict(obj), where)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(
        f"write_results: {where} is a {type(obj).__name__}, which has no JSON form; "
        "convert it to a number, str, list or dict first"
    )


@contextmanager
def _atomic_path(target: Path):
    """Yield an unused temporary path beside `target`; rename it over `target` on success.

    The caller creates the file (so it gets the usual permissions). On any
    exception, KeyboardInterrupt included, the temporary file is removed and
    `target` is left as it was.
    """
    # Hidden, and keeping the extension: papermill warns about other suffixes.
    tmp = target.with_name(f".{target.stem}.{secrets.token_hex(4)}.tmp{target.suffix}")
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


# --------------------------------------------------------------------------
# Finding notebooks
# --------------------------------------------------------------------------


def find_notebooks(folder: str | os.PathLike) -> list[Path]:
    """Return the notebooks directly inside `folder`, sorted by name.

    Parameters
    ----------
    folder : str or os.PathLike
        Usually the repository's ``notebooks/``.

    Returns
    -------
    list of pathlib.Path
        Absolute paths; hidden files (``.name.ipynb``) are skipped.

    Raises
    ------
    ReportError
        If `folder` does not exist.
    """
    folder = Path(folder).resolve()
    if not folder.is_dir():
        raise ReportError(f"notebook folder {folder} does not exist (run from the repository root, or pass --notebooks)")
    return sorted(p for p in folder.glob("*.ipynb") if not p.name.startswith("."))


def _match_notebook(name: str, notebooks: Sequence[Path]) -> Path | None:
    """The notebook called `name` (stem, file name or unique number prefix)."""
    exact = [p for p in notebooks if name in (p.stem, p.name)]
    if exact:
        return exact[0]
    if name.isdigit():
        prefixed = [p for p in notebooks if p.stem.startswith(name + "_")]
        if len(prefixed) == 1:
            return prefixed[0]
    return None


def select_notebooks(notebooks: Sequence[Path], names: Iterable[str] | None) -> list[Path]:
    """Pick the notebooks named in `names` (all of them when `names` is empty).

    Parameters
    ----------
    notebooks : sequence of pathlib.Path
        The candidates, as returned by :func:`find_notebooks`.
    names : iterable of str or None
        Each a notebook's stem (``03_fundamentals``), file name
        (``03_fundamentals.ipynb``) or unique number (``03``).

    Returns
    -------
    list of pathlib.Path
        In the order given, without duplicates.

    Raises
    ------
    ReportError
        If a name matches no notebook; the message lists the valid names.
    """
    if not names:
        return list(notebooks)
    chosen: list[Path] = []
    for name in names:
        match = _match_notebook(name, notebooks)
        if match is None:
            valid = ", ".join(p.stem for p in notebooks) or "(none)"
            raise ReportError(f"no notebook called {name!r}; the notebooks are: {valid}")
        if match not in chosen:
            chosen.append(match)
    return chosen


def _notebook_title(nb) -> str:
    """The first Markdown heading of notebook `nb`, without the '#'s."""
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return ""


def _now() -> str:
    """Local time to the minute, for people reading the index."""
    return datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")


def _kind(path: Path) -> str:
    return "template" if path.stem.startswith(TEMPLATE_PREFIX) else "chapter"


# --------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------


def notebook_parameters(path: str | os.PathLike) -> dict[str, dict[str, str]]:
    """The parameters a notebook declares in its ``parameters``-tagged cell.

    Parameters
    ----------
    path : str or os.PathLike
        The notebook.

    Returns
    -------
    dict
        ``{name: {"name", "inferred_type_name", "default", "help"}}`` as
        given by :func:`papermill.inspect_notebook`, which reads lines of
        the form ``name: type = default  # help``. A line it cannot parse
        (for instance ``x: float | None = None``) is not a parameter.
    """
    import papermill

    return papermill.inspect_notebook(str(path))


def lint_parameters(path: str | os.PathLike) -> list[str]:
    """Check a notebook's ``parameters`` cell against the notebook pattern.

    Each assignment in the cell must be readable by papermill and have a
    type annotation and a help comment, and ``results_path: str = ""`` must
    be among them. A line papermill cannot parse (an ``=`` or ``#`` in the
    help, an annotation such as ``float | None``) would silently not be a
    parameter at all.

    Parameters
    ----------
    path : str or os.PathLike
        The notebook.

    Returns
    -------
    list of str
        One message per problem; empty when the cell conforms.
    """
    import nbformat

    nb = nbformat.read(path, as_version=4)
    cells = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    if not cells:
        return ["no cell is tagged 'parameters'"]
    declared = notebook_parameters(path)
    problems = []
    for node in ast.parse(cells[0].source).body:
        targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
        for target in targets:
            if not isinstance(target, ast.Name):
                problems.append(f"line {node.lineno}: only `name: type = value  # help` lines belong here")
            elif target.id not in declared:
                problems.append(
                    f"line {node.lineno}: papermill cannot read the parameter {target.id!r} "
                    "(no '=' or '#' in its help comment, and a simple type such as float or Optional[float])"
                )
            elif not _is_expression(declared[target.id]["default"]):
                problems.append(
                    f"line {node.lineno}: papermill reads the default of {target.id!r} as "
                    f"{declared[target.id]['default']!r} (a '#' inside the value?)"
                )
            elif declared[target.id]["inferred_type_name"] == "None":
                problems.append(f"line {node.lineno}: {target.id!r} has no type annotation")
            elif not declared[target.id]["help"]:
                problems.append(f"line {node.lineno}: {target.id!r} has no help comment")
    results = declared.get(RESULTS_PARAMETER)
    if results is None or (results["inferred_type_name"], results["default"]) != ("str", '""'):
        problems.append(f'no `{RESULTS_PARAMETER}: str = ""` parameter')
    return problems


def _is_expression(text: str) -> bool:
    try:
        ast.parse(text, mode="eval")
    except SyntaxError:
        return False
    return True


def format_parameter_table(params: Mapping[str, Mapping[str, str]]) -> str:
    """Format parameters from :func:`notebook_parameters` as an aligned table.

    Parameters
    ----------
    params : mapping
        As returned by :func:`notebook_parameters`.

    Returns
    -------
    str
        One header line and one line per parameter: name, type, default,
        help. Unannotated parameters show the type ``any``.
    """
    if not params:
        return "  (no parameters: the notebook has no cell tagged 'parameters')"
    rows = [("name", "type", "default", "help")]
    for p in params.values():
        type_name = p["inferred_type_name"]
        rows.append((p["name"], "any" if type_name == "None" else type_name, p["default"], p["help"]))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    return "\n".join(
        "  " + "  ".join(cell.ljust(w) for cell, w in zip(row[:3], widths)) + "  " + row[3] for row in rows
    ).rstrip()


def parse_cli_value(text: str) -> Any:
    """Type a ``-p NAME VALUE`` value the way papermill's command line does.

    ``True``/``False``/``None`` become those constants, then an ``int`` is
    tried, then a ``float``; anything else stays a ``str``.

    Parameters
    ----------
    text : str
        The value as typed.

    Returns
    -------
    bool or None or int or float or str

    Examples
    --------
    >>> [parse_cli_value(s) for s in ("8", "8.0", "1e-3", "True", "None", "sta")]
    [8, 8.0, 0.001, True, None, 'sta']
    """
    if text in ("True", "False"):
        return text == "True"
    if text == "None":
        return None
    for convert in (int, float):
        try:
            return convert(text)
        except ValueError:
            pass
    return text


def load_parameter_file(path: str | os.PathLike, notebooks: Sequence[Path]) -> tuple[dict, dict[Path, dict]]:
    """Read a ``-f params.yaml`` file into shared and per-notebook parameters.

    A top-level key that names a notebook (stem, file name or unique number,
    as for ``--only``) opens a section of parameters for that notebook only;
    every other top-level key is a parameter for all notebooks that declare
    it::

        T: 10.0               # every notebook with a parameter T
        04_ismc_ball_beam:    # this notebook only
          K: 8.0

    Parameters
    ----------
    path : str or os.PathLike
        The YAML file.
    notebooks : sequence of pathlib.Path
        All notebooks that sections may name.

    Returns
    -------
    shared : dict
        Parameters for every notebook.
    sections : dict
        ``{notebook path: {name: value}}``.

    Raises
    ------
    ReportError
        If the file is missing, is not YAML, is not a mapping, or a
        notebook's section is not a mapping.
    """
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"parameter file {path} does not exist") from None
    except yaml.YAMLError as exc:
        raise ReportError(f"parameter file {path} is not valid YAML: {exc}") from None
    if data is None:
        return {}, {}
    if not isinstance(data, dict):
        raise ReportError(f"parameter file {path} must be a mapping of names to values, not a {type(data).__name__}")
    shared: dict[str, Any] = {}
    sections: dict[Path, dict] = {}
    for key, value in data.items():
        key = str(key)
        notebook = _match_notebook(key, notebooks)
        if notebook is None:
            shared[key] = value
        elif isinstance(value, dict):
            sections.setdefault(notebook, {}).update({str(k): v for k, v in value.items()})
        else:
            raise ReportError(
                f"parameter file {path}: {key!r} names the notebook {notebook.name}, so its value must be "
                f"a mapping of parameters, not {value!r}"
            )
    return shared, sections


_TYPES: dict[str, tuple[type, ...]] = {
    "float": (int, float),  # an int is a fine float: `-p K 8` for `K: float`
    "int": (int,),
    "str": (str,),
    "bool": (bool,),
    "dict": (dict,),
    "Dict": (dict,),
    "list": (list, tuple),  # YAML has no tuples; papermill injects lists
    "List": (list, tuple),
    "tuple": (list, tuple),
    "Tuple": (list, tuple),
    "Sequence": (list, tuple),
}


def _conforms(value: Any, annotation: ast.expr) -> bool:
    """Whether `value` fits `annotation`; annotations we can't read pass."""
    if isinstance(annotation, ast.Constant) and annotation.value is None:
        return value is None
    if isinstance(annotation, ast.Name):
        types = _TYPES.get(annotation.id)
        if types is None:
            return True
        if isinstance(value, bool):  # bool subclasses int, but True is no gain
            return bool in types
        return isinstance(value, types)
    if isinstance(annotation, ast.Subscript) and isinstance(annotation.value, ast.Name):
        base, args = annotation.value.id, annotation.slice
        members = list(args.elts) if isinstance(args, ast.Tuple) else [args]
        if base == "Optional":
            return value is None or _conforms(value, members[0])
        if base == "Union":
            return any(_conforms(value, m) for m in members)
        if not _conforms(value, ast.Name(id=base)):
            return False
        if base in ("list", "List", "Sequence") or (len(members) == 2 and _is_ellipsis(members[1])):
            return all(_conforms(v, members[0]) for v in value)
        if base in ("tuple", "Tuple"):
            return len(value) == len(members) and all(_conforms(v, m) for v, m in zip(value, members))
        if base in ("dict", "Dict") and len(members) == 2:
            return all(_conforms(k, members[0]) and _conforms(v, members[1]) for k, v in value.items())
    return True


def _is_ellipsis(node: ast.expr) -> bool:
    return isinstance(node, ast.Constant) and node.value is Ellipsis


def check_value(name: str, value: Any, type_name: str, notebook: str = "the notebook") -> None:
    """Check a parameter value against the notebook's type annotation.

    Parameters
    ----------
    name : str
        The parameter.
    value : object
        The value requested (already typed by YAML or :func:`parse_cli_value`).
    type_name : str
        The annotation text from :func:`notebook_parameters`, such as
        ``"float"``, ``"list[float]"`` or ``"Optional[int]"``; ``"None"``
        (no annotation) and annotations this check does not understand
        accept anything.
    notebook : str, optional
        The notebook's name, for the message.

    Raises
    ------
    ParameterError
        If the value does not fit. An ``int`` fits ``float``; ``True`` and
        ``False`` fit only ``bool``.
    """
    if type_name == "None":
        return
    try:
        annotation = ast.parse(type_name, mode="eval").body
    except SyntaxError:
        return
    if _conforms(value, annotation):
        return
    message = (
        f"parameter {name!r} of {notebook} is declared `{name}: {type_name}`, "
        f"but got {value!r} ({type(value).__name__})"
    )
    if isinstance(value, str) and type_name in ("float", "int") and _looks_numeric(value):
        message += "; YAML reads a number like 1e-3 as a string: write 1.0e-3"
    elif type_name == "str" and not isinstance(value, str):
        message += "; -p types numbers and True/False/None, use -r NAME VALUE to pass the text as a str"
    raise ParameterError(message)


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _unknown_message(name: str, notebooks: Sequence[Path], declared: Mapping[Path, Mapping]) -> str:
    """Say that `name` is no parameter of `notebooks`, and list theirs."""
    where = notebooks[0].name if len(notebooks) == 1 else "any of " + ", ".join(p.name for p in notebooks)
    known = sorted({n for p in notebooks for n in declared[p]})
    close = [n for n in known if n.lower() == name.lower()] or difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    tables = "\n".join(f"{p.name}:\n{format_parameter_table(declared[p])}" for p in notebooks)
    return f"unknown parameter {name!r} for {where}{hint}. Valid parameters:\n{tables}"


def resolve_parameters(
    notebooks: Sequence[Path],
    shared: Mapping[str, Any] | None = None,
    sections: Mapping[Path, Mapping[str, Any]] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> dict[Path, dict[str, Any]]:
    """Work out, and check, the parameters each notebook will run with.

    Precedence, lowest first: `shared` (top level of ``-f`` files), the
    notebook's section in `sections`, `overrides` (``-p``/``-r``). A shared
    or override name is passed only to the notebooks that declare it, and
    must be declared by at least one of them; a section name must be
    declared by its notebook.

    Parameters
    ----------
    notebooks : sequence of pathlib.Path
        The notebooks about to run.
    shared, overrides : mapping, optional
        ``{name: value}`` for all notebooks.
    sections : mapping, optional
        ``{notebook path: {name: value}}``.

    Returns
    -------
    dict
        ``{notebook path: {name: value}}``, only the requested values (the
        rest keep their defaults). An ``int`` given for a ``float``
        parameter is converted, so the notebook sees ``8.0`` for ``8``.

    Raises
    ------
    ParameterError
        Listing every unknown name (with the valid parameters, their types,
        defaults and help) and every value of the wrong type.
    """
    shared, sections, overrides = dict(shared or {}), dict(sections or {}), dict(overrides or {})
    declared = {p: notebook_parameters(p) for p in notebooks}
    problems: list[str] = []
    for name in {**shared, **overrides}:
        if not any(name in declared[p] for p in notebooks):
            problems.append(_unknown_message(name, notebooks, declared))
    resolved: dict[Path, dict[str, Any]] = {}
    for p in notebooks:
        section = dict(sections.get(p, {}))
        for name in section:
            if name not in declared[p]:
                problems.append(_unknown_message(name, [p], declared))
        chosen = {
            **{k: v for k, v in shared.items() if k in declared[p]},
            **{k: v for k, v in section.items() if k in declared[p]},
            **{k: v for k, v in overrides.items() if k in declared[p]},
        }
        for name, value in chosen.items():
            type_name = declared[p][name]["inferred_type_name"]
            try:
                check_value(name, value, type_name, p.name)
            except ParameterError as exc:
                problems.append(str(exc))
            # `-p K 8` for `K: float`: the notebook should see 8.0, as with the default.
            if type_name in ("float", "Optional[float]") and isinstance(value, int) and not isinstance(value, bool):
                chosen[name] = float(value)
        resolved[p] = chosen
    if problems:
        raise ParameterError("\n".join(problems))
    return resolved


# --------------------------------------------------------------------------
# Kernels: always this environment's Python, always inline figures
# --------------------------------------------------------------------------

#: Set in the environment of every kernel the suite starts: ``smclab report``,
#: ``smclab refresh`` and nbval (the pytest plugin smclab/_nbval_setup.py). With ``MPLBACKEND=Agg``
#: exported, as on many headless servers and CI systems, ``plt.show()`` in a
#: kernel would display nothing and the figures would silently be lost; this is
#: the backend ipykernel chooses when MPLBACKEND is unset.
KERNEL_ENV = {"MPLBACKEND": "module://matplotlib_inline.backend_inline"}


@functools.cache
def _kernel_manager_class():
    """A jupyter_client kernel manager for the suite's kernels.

    It starts ``python3`` with ``sys.executable``: a ``python3`` kernelspec
    found first on the Jupyter path (say in ``~/.local/share/jupyter``) may
    point at another interpreter, where smclab or the pinned versions are
    missing; nbval's ``--nbval-current-env`` does the same for the tests. And
    every kernel it starts has :data:`KERNEL_ENV` in its environment.
    """
    import zmq
    from ipykernel.kernelspec import RESOURCES, get_kernel_dict
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME, KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager
    from traitlets import default

    class CurrentEnvKernelSpecManager(KernelSpecManager):
        def get_kernel_spec(self, kernel_name):
            if kernel_name == NATIVE_KERNEL_NAME:
                spec = self.kernel_spec_class(resource_dir=RESOURCES, **get_kernel_dict())
            else:
                spec = super().get_kernel_spec(kernel_name)
            # jupyter_client lays a kernelspec's env over os.environ when it launches
            spec.env = {**spec.env, **KERNEL_ENV}
            return spec

    class CurrentEnvKernelManager(AsyncKernelManager):
        @default("kernel_spec_manager")
        def _kernel_spec_manager_default(self):
            return CurrentEnvKernelSpecManager(data_dir=self.data_dir)

        # Encrypt the local kernel's sockets when pyzmq can; without keys
        # ipykernel 7.4 prints a plain-TCP warning for every notebook.
        @default("transport_encryption")
        def _transport_encryption_default(self):
            return "auto" if zmq.has("curve") else "disabled"

    return CurrentEnvKernelManager


def _warm_matplotlib() -> None:
    """Build matplotlib's font cache here, not inside a notebook.

    On a fresh machine the first import prints "Matplotlib is building the
    font cache" to stderr, which would land in the first notebook's outputs.
    """
    import matplotlib.font_manager  # noqa: F401


# --------------------------------------------------------------------------
# Executing and rendering one notebook
# --------------------------------------------------------------------------


@dataclasses.dataclass
class NotebookResult:
    """What happened to one notebook in a report run (one row of the index).

    Attributes
    ----------
    name : str
        Notebook stem, e.g. ``"03_fundamentals"``.
    title : str
        Its first Markdown heading.
    kind : str
        ``"chapter"`` or ``"template"``.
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


def _parameter_rows(declared: Mapping[str, Mapping[str, str]], values: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per declared parameter, for the index (results_path is linked, not listed)."""
    return [
        {
            "name": name,
            "type": p["inferred_type_name"],
            "default": p["default"],
            "value": repr(values[name]) if name in values else p["default"],
            "overridden": name in values,
            "help": p["help"],
        }
        for name, p in declared.items()
        if name != RESULTS_PARAMETER
    ]


def run_notebook(
    path: Path,
    out_dir: Path,
    parameters: Mapping[str, Any] | None = None,
    *,
    exporter=None,
    progress: bool = True,
    timeout: float | None = None,
) -> NotebookResult:
    """Execute one notebook with papermill and publish it in `out_dir`.

    Parameters
    ----------
    path : pathlib.Path
        The notebook; it runs with its own folder as working directory.
    out_dir : pathlib.Path
        Report folder; receives ``<name>.ipynb``, ``<name>.html`` and, when
        the notebook declares ``results_path``, ``<name>.json``.
    parameters : mapping, optional
        Checked values from :func:`resolve_parameters`. ``results_path`` is
        set to ``out_dir/<name>.json`` unless given here.
    exporter : nbconvert.HTMLExporter, optional
        Reused across notebooks; made by :func:`_html_exporter` if omitted.
    progress : bool, optional
        Show papermill's per-cell progress bar (on a terminal only).
    timeout : float, optional
        Per-cell time limit in seconds; none by default.

    Returns
    -------
    NotebookResult
        ``status="failed"`` with the exception when the notebook raised, or
        with ``FiguresMissing`` when a cell showed fewer figures (image/png
        outputs) than the committed notebook does; the executed copy and
        HTML are still written.

    Notes
    -----
    The executed notebook and its HTML are produced under temporary names
    and renamed over the previous report only when both are complete; an
    interrupt (``KeyboardInterrupt``) leaves the previous report, JSON
    included, untouched.
    """
    import nbformat
    import papermill
    from papermill.exceptions import PapermillExecutionError

    path, out_dir = Path(path).resolve(), Path(out_dir).resolve()  # papermill changes directory
    out_dir.mkdir(parents=True, exist_ok=True)
    name = path.stem
    declared = notebook_parameters(path)
    values = dict(parameters or {})
    json_path = out_dir / f"{name}.json"
    manage_json = RESULTS_PARAMETER in declared and RESULTS_PARAMETER not in values
    if manage_json:
        values[RESULTS_PARAMETER] = str(json_path)
    result = NotebookResult(
        name=name,
        title=_notebook_title(nbformat.read(path, as_version=4)) or name,
        kind=_kind(path),
        status="ok",
        duration_s=0.0,
        started=_now(),
        parameters=_parameter_rows(declared, values),
    )
    exporter = exporter or _html_exporter()
    # The previous JSON is set aside so that a failed run does not leave it
    # next to the new report, and put back if the run is interrupted.
    aside = _set_aside(json_path) if manage_json else None
    published = False
    try:
        with _atomic_path(out_dir / f"{name}.ipynb") as nb_tmp, _atomic_path(out_dir / f"{name}.html") as html_tmp:
            start = time.perf_counter()
            try:
                papermill.execute_notebook(
                    str(path),
                    str(nb_tmp),
                    parameters=values,
                    cwd=str(path.parent),
                    progress_bar={"desc": f"  {name}", "position": 1, "leave": False, "disable": None}
                    if progress
                    else False,
                    execution_timeout=timeout,
                    kernel_manager_class=_kernel_manager_class(),
                )
            except PapermillExecutionError as exc:
                result.status, result.error = "failed", f"{exc.ename}: {exc.evalue}"
                result.error_cell = exc.exec_count
            except Exception as exc:  # kernel died, cell timeout, ...: papermill saved what ran
                result.status, result.error = "failed", f"{type(exc).__name__}: {exc}"
            result.duration_s = round(time.perf_counter() - start, 2)
            if not nb_tmp.exists():
                raise _NothingToPublish  # papermill failed before writing anything
            if result.status == "ok":
                _check_figures(path, nb_tmp, result)
            html_tmp.write_text(_render_html(exporter, nb_tmp, result), encoding="utf-8")
        published = True
        result.ipynb, result.html = f"{name}.ipynb", f"{name}.html"
    except _NothingToPublish:
        pass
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


class _NothingToPublish(Exception):
    """papermill failed before writing the executed notebook."""


def _figures_per_cell(nb) -> list[tuple[int | None, int]]:
    """``(execution count, number of image/png outputs)`` of each cell of `nb`
    that its author wrote (the cells papermill adds are left out)."""
    return [
        (cell.get("execution_count"), sum("image/png" in out.get("data", {}) for out in cell.get("outputs", [])))
        for cell in nb.cells
        if not _RUN_TAGS & set(cell.metadata.get("tags", []))
    ]


def _check_figures(committed: Path, executed: Path, result: NotebookResult) -> None:
    """Mark `result` failed if a cell of `executed` shows fewer figures than in `committed`.

    A run can complete without error and still lose its figures (a kernel
    whose matplotlib backend is not inline shows none); the committed
    notebook says how many each cell should show.
    """
    import nbformat

    before = _figures_per_cell(nbformat.read(committed, as_version=4))
    after = _figures_per_cell(nbformat.read(executed, as_version=4))
    lost = [(count, want - got) for (_, want), (count, got) in zip(before, after) if got < want]
    if not lost:
        return
    cells = ", ".join(f"[{count}]" for count, _ in lost)
    result.status, result.error_cell = "failed", lost[0][0]
    result.error = (
        f"FiguresMissing: {sum(n for _, n in lost)} of the {sum(n for _, n in before)} figures of the committed "
        f"notebook were not produced, in cell(s) {cells}; a kernel whose matplotlib backend is not inline shows none"
    )


def _set_aside(path: Path) -> Path | None:
    """Rename `path` to a hidden backup beside it; return the backup, if any."""
    if not path.exists():
        return None
    backup = path.with_name(f".{path.name}.previous")
    os.replace(path, backup)
    return backup


# The lab template without require.js (fetched from a CDN, and nothing in
# these notebooks needs it), with MathJax's HTML-CSS output told to use the
# STIX-Web fonts, the only ones jupyter-server-mathjax ships, and with a
# link back to the index.
_REPORT_TEMPLATE = """\
{%- extends 'index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}
<script type="text/x-mathjax-config">
MathJax.Hub.Config({
  "HTML-CSS": {availableFonts: [], webFont: "STIX-Web", imageFont: null, linebreaks: {automatic: true}},
  TeX: {equationNumbers: {autoNumber: "AMS", useLabelIds: true}},
  tex2jax: {inlineMath: [['$', '$'], ['\\\\(', '\\\\)']], displayMath: [['$$', '$$'], ['\\\\[', '\\\\]']],
            processEscapes: true, processEnvironments: true},
  displayAlign: "center",
  messageStyle: "none"
});
</script>
<script src="{{ resources.mathjax_url }}"></script>
{%- endblock html_head_js_mathjax -%}
{%- block body_header -%}
{{ super() }}
<nav class="smclab-nav" style="padding: 8px 16px; font-family: sans-serif;">
<a href="index.html">&larr; all reports</a></nav>
{%- endblock body_header -%}
"""


def _html_exporter():
    """An nbconvert HTML exporter (lab template) that loads MathJax from the report folder."""
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter

    exporter = HTMLExporter(
        template_name="lab",
        extra_loaders=[DictLoader({"smclab_report.html.j2": _REPORT_TEMPLATE})],
    )
    exporter.template_file = "smclab_report.html.j2"
    exporter.mathjax_url = MATHJAX_URL
    return exporter


def _render_html(exporter, nb_path: Path, result: NotebookResult) -> str:
    """The HTML page of an executed notebook; a stub page if nbconvert fails."""
    import nbformat

    try:
        nb = nbformat.read(nb_path, as_version=4)
        body, _ = exporter.from_notebook_node(nb, resources={"metadata": {"name": result.title}})
    except Exception as exc:  # keep the executed notebook; say why there is no page
        result.status, result.error = "failed", f"HTML rendering failed: {type(exc).__name__}: {exc}"
        body = (
            f"<!DOCTYPE html><meta charset='utf-8'><title>{html.escape(result.title)}</title>"
            f"<p><a href='{INDEX_HTML}'>&larr; all reports</a></p><p>{html.escape(result.error)}</p>"
            f"<p>The executed notebook is <a href='{html.escape(result.name)}.ipynb'>{html.escape(result.name)}.ipynb</a>.</p>"
        )
    return body


def _ensure_mathjax(out_dir: Path) -> None:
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


# --------------------------------------------------------------------------
# The index
# --------------------------------------------------------------------------


def _merge_index(out_dir: Path, results: Sequence[NotebookResult], notebooks: Sequence[Path]) -> list[dict]:
    """This run's rows plus earlier rows whose notebook and HTML still exist."""
    try:
        earlier = json.loads((out_dir / INDEX_JSON).read_text(encoding="utf-8"))["notebooks"]
    except (FileNotFoundError, KeyError, ValueError):
        earlier = []
    rows = {r["name"]: r for r in earlier}
    rows.update({r.name: dataclasses.asdict(r) for r in results})
    existing = {p.stem for p in notebooks}
    return [
        rows[n]
        for n in sorted(rows)
        if n in existing and (rows[n].get("html") is None or (out_dir / rows[n]["html"]).exists())
    ]


def _write_index(out_dir: Path, results: Sequence[NotebookResult], notebooks: Sequence[Path]) -> Path:
    """Write ``index.json`` and ``index.html`` for the report folder."""
    from . import __version__

    rows = _merge_index(out_dir, results, notebooks)
    meta = {
        "generated": _now(),
        "smclab_version": __version__,
    }
    with _atomic_path(out_dir / INDEX_JSON) as tmp:
        tmp.write_text(json.dumps({**meta, "notebooks": rows}, indent=2) + "\n", encoding="utf-8")
    with _atomic_path(out_dir / INDEX_HTML) as tmp:
        tmp.write_text(_index_html(rows, meta), encoding="utf-8")
    return out_dir / INDEX_HTML


_INDEX_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; width: 100%; }
th, td { border-bottom: 1px solid #ddd; padding: 6px 10px; text-align: left; vertical-align: top; }
th { background: #f4f4f4; }
.ok { color: #1a7f37; font-weight: bold; }
.failed { color: #cf222e; font-weight: bold; }
tr.failed-row { background: #fff5f5; }
.kind { color: #666; font-size: 85%; }
code { font-size: 90%; }
.set { font-weight: bold; }
.err { font-family: monospace; white-space: pre-wrap; color: #cf222e; }
"""


def _index_html(rows: Sequence[Mapping], meta: Mapping) -> str:
    e = html.escape
    failed = sum(r["status"] != "ok" for r in rows)
    body = []
    for r in rows:
        title = e(r["title"])
        link = f'<a href="{e(r["html"])}">{title}</a>' if r.get("html") else title
        kind = " &middot; template" if r["kind"] == "template" else ""
        status = f'<span class="{e(r["status"])}">{e(r["status"])}</span>'
        if r.get("error"):
            cell = f" in cell [{r['error_cell']}]" if r.get("error_cell") is not None else ""
            status += f'<div class="err">{e(r["error"])}{e(cell)}</div>'
        params = "<br>".join(
            f'<code{" class=set" if p["overridden"] else ""} title="{e(p["help"])}">{e(p["name"])} = {e(p["value"])}</code>'
            + (f' <span class="kind">(default {e(p["default"])})</span>' if p["overridden"] else "")
            for p in r["parameters"]
        )
        files = " ".join(
            f'<a href="{e(r[k])}">{k}</a>' for k in ("html", "ipynb", "json") if r.get(k)
        )
        body.append(
            f'<tr class="{"failed-row" if r["status"] != "ok" else ""}">'
            f'<td>{link}<div class="kind">{e(r["name"])}.ipynb{kind}</div></td>'
            f"<td>{status}</td><td>{r['duration_s']:.1f}&nbsp;s<div class=kind>{e(r['started'])}</div></td>"
            f"<td>{params or '&mdash;'}</td><td>{files}</td></tr>"
        )
    summary = f"{len(rows)} notebook{'s' if len(rows) != 1 else ''}: {len(rows) - failed} ok, {failed} failed"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>smclab reports</title>
<style>{_INDEX_CSS}</style></head>
<body>
<h1>smclab reports</h1>
<p>{e(summary)} &middot; generated {e(meta["generated"])} by smclab {e(meta["smclab_version"])}.
Parameters in <b>bold</b> were set for the run; hover a parameter for its meaning.</p>
<table>
<thead><tr><th>Notebook</th><th>Status</th><th>Run time</th><th>Parameters used</th><th>Files</th></tr></thead>
<tbody>
{chr(10).join(body)}
</tbody></table>
</body></html>
"""


# --------------------------------------------------------------------------
# A whole report run
# --------------------------------------------------------------------------


def run_report(
    notebooks: Sequence[Path],
    out_dir: str | os.PathLike,
    parameters: Mapping[Path, Mapping[str, Any]] | None = None,
    *,
    progress: bool = True,
    timeout: float | None = None,
    echo: Callable[[str], None] | None = None,
) -> list[NotebookResult]:
    """Execute and publish several notebooks, one after the other.

    Parameters
    ----------
    notebooks : sequence of pathlib.Path
        What to run, in order.
    out_dir : str or os.PathLike
        The report folder (created if needed).
    parameters : mapping, optional
        ``{notebook path: {name: value}}`` from :func:`resolve_parameters`.
    progress : bool, optional
        Show a progress bar over notebooks with papermill's per-cell bar
        under it (only when stderr is a terminal).
    timeout : float, optional
        Per-cell time limit in seconds.
    echo : callable, optional
        Receives one line per finished notebook; default ``tqdm.write``.

    Returns
    -------
    list of NotebookResult
        One per notebook, failed ones included. The index is rewritten after
        each notebook, so an interrupted run still lists what completed.
    """
    from tqdm.auto import tqdm

    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    _ensure_mathjax(out)
    _warm_matplotlib()
    # Index rows of notebooks not run this time are kept while they still exist.
    all_notebooks = sorted({q for folder in {p.parent for p in notebooks} for q in find_notebooks(folder)})
    echo = echo or tqdm.write
    exporter = _html_exporter()
    results: list[NotebookResult] = []
    bar = tqdm(total=len(notebooks), desc="notebooks", unit="nb", position=0, disable=None if progress else True)
    try:
        for i, path in enumerate(notebooks, 1):
            bar.set_postfix_str(path.stem)
            result = run_notebook(
                path, out, (parameters or {}).get(path), exporter=exporter, progress=progress, timeout=timeout
            )
            results.append(result)
            _write_index(out, results, all_notebooks)
            detail = f"  {result.error} (cell [{result.error_cell}])" if result.error else ""
            echo(f"[{i}/{len(notebooks)}] {result.status:<6} {path.stem}  {result.duration_s:.1f} s{detail}")
            bar.update()
    finally:
        bar.close()
    return results


# --------------------------------------------------------------------------
# Refreshing committed outputs
# --------------------------------------------------------------------------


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
    _warm_matplotlib()
    nb = nbformat.read(path, as_version=4)
    _strip_run_records(nb)
    NotebookClient(
        nb,
        timeout=timeout,
        record_timing=False,
        resources={"metadata": {"path": str(path.parent)}},
        kernel_manager_class=_kernel_manager_class(),
    ).execute()
    with _atomic_path(path) as tmp:
        nbformat.write(nb, tmp)


_RUN_TAGS = {"injected-parameters", "papermill-error-cell-tag"}


def _strip_run_records(nb) -> None:
    """Drop what papermill or a timed run left in a notebook (in place)."""
    nb.metadata.pop("papermill", None)
    nb.cells = [c for c in nb.cells if not _RUN_TAGS & set(c.metadata.get("tags", []))]
    for cell in nb.cells:
        cell.metadata.pop("papermill", None)
        cell.metadata.pop("execution", None)
