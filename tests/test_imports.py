"""The package's import graph has no cycle: no module imports one that imports it back.

The graph is read from the source with :mod:`ast`, not by importing: every ``import`` and
``from ... import`` statement of a module counts, at module level or inside a function (an
import deferred to the first call still ties the two modules together), except those under
``if TYPE_CHECKING:``, which never run. ``from package import name`` is an edge to the
submodule ``package.name`` when there is one, else to the package. Importing ``a.b.c`` runs
``a/__init__`` and ``a/b/__init__`` first, so it is an edge to those packages too, except to
the importer's own (which are already being imported when it runs).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "smclab"


def module_names(root=PACKAGE):
    """``{dotted name: path}`` of every module of the package under `root`."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names[".".join(parts)] = path
    return names


def _type_checking_nodes(tree):
    """The statements under ``if TYPE_CHECKING:`` (imports for type checkers only)."""
    skipped = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skipped.update(id(n) for n in ast.walk(child))
    return skipped


def imports_of(name, path, modules):
    """The modules of the package that module `name` (its source at `path`) imports."""
    tree = ast.parse(path.read_text(), filename=str(path))
    skipped = _type_checking_nodes(tree)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module
            targets = [f"{origin}.{a.name}" if f"{origin}.{a.name}" in modules else origin
                       for a in node.names]
        else:
            continue
        for target in targets:
            # `import smclab.a.b` names smclab.a.b; keep the longest prefix that is a module
            while target and target not in modules:
                target = target.rpartition(".")[0]
            while target and not (name == target or name.startswith(target + ".")):
                found.add(target)
                target = target.rpartition(".")[0]
    return found


def import_graph(root=PACKAGE):
    """``{module: modules it imports}`` over the package under `root`."""
    modules = module_names(root)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def find_cycle(graph):
    """One cycle of `graph` as a list of modules (first repeated last), or None."""
    state = {}
    stack = []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        state[node] = "done"
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def test_the_package_imports_no_module_that_imports_it_back():
    graph = import_graph()
    assert "smclab.compiled.runner" in graph and "smclab.simulation.loop" in graph
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


@pytest.mark.parametrize("sources, cycle", [
    # the cycle the two backends had: the loop dispatching to the compiled runner, which
    # took its stop reasons from the loop (the second import inside a function)
    ({"loop.py": "from .runner import run\n",
      "runner.py": "def reason():\n    from .loop import singular_reason\n"},
     ["pkg.loop", "pkg.runner", "pkg.loop"]),
    ({"a.py": "import pkg.b\n", "b.py": "from pkg import c\n", "c.py": "from . import a\n"},
     ["pkg.a", "pkg.b", "pkg.c", "pkg.a"]),
    ({"a.py": "from . import b\n", "b.py": "from typing import TYPE_CHECKING\n"
      "if TYPE_CHECKING:\n    from .a import A\n"}, None),
    ({"a.py": "from .b import f\n", "b.py": "x = 1\n"}, None),
    # a dispatcher in the package whose result module the other backend imports: importing
    # sim.result runs sim/__init__, which imports the dispatcher, which imports comp again
    ({"sim/__init__.py": "from .disp import run\n", "sim/disp.py": "from ..comp import go\n",
      "sim/result.py": "R = 1\n", "comp/__init__.py": "from .runner import go\n",
      "comp/runner.py": "from ..sim.result import R\n"},
     ["pkg.comp", "pkg.comp.runner", "pkg.sim", "pkg.sim.disp", "pkg.comp"]),
    ({"disp.py": "from .comp import go\nfrom .sim import run\n",
      "sim/__init__.py": "from .result import R\n", "sim/result.py": "R = 1\n",
      "comp/__init__.py": "from .runner import go\n",
      "comp/runner.py": "from ..sim.result import R\n"}, None),
])
def test_the_graph_finds_module_level_and_deferred_cycles(tmp_path, sources, cycle):
    root = tmp_path / "pkg"
    root.mkdir()
    (root / "__init__.py").write_text("")
    for name, text in sources.items():
        (root / name).parent.mkdir(exist_ok=True)
        (root / name).write_text(text)
    assert find_cycle(import_graph(root)) == cycle
