"""No import circle anywhere in ste_bench: the module-level import graph of the package is acyclic.

The graph is built from the source (``ast``), not by importing: an edge A -> B for every import that
runs when A is imported (module level, including ``try`` / ``if`` blocks, but not inside functions or
classes, and not under ``if TYPE_CHECKING:``).  ``from pkg import name`` is an edge to ``pkg.name`` when
that is a module of the package, else to ``pkg`` (its ``__init__`` must provide ``name``).  Parent
packages are not edges of their submodules: Python imports a submodule of a package that is still
initialising without trouble, so only the named module counts.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import ste_bench

ROOT = Path(ste_bench.__file__).resolve().parent
PACKAGE = "ste_bench"


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _module_level_imports(tree: ast.Module):
    """Import statements that run at import time (not in functions, classes or TYPE_CHECKING blocks)."""
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        elif isinstance(node, ast.If):
            if not _is_type_checking(node.test):
                stack.extend(node.body)
            stack.extend(node.orelse)
        elif isinstance(node, ast.Try):
            stack.extend([*node.body, *node.orelse, *node.finalbody])
            for handler in node.handlers:
                stack.extend(handler.body)
        elif isinstance(node, ast.With):
            stack.extend(node.body)


def import_graph(statements=_module_level_imports) -> dict[str, set[str]]:
    """module -> the ste_bench modules its import runs (see the module docstring); ``statements(tree)``
    picks the import statements that count (``tests/test_layers.py`` passes every one, at any depth)."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        package = name if is_package else name.rpartition(".")[0]
        for node in statements(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                if node.level:
                    base_parts = package.split(".")
                    base_parts = base_parts[: len(base_parts) - (node.level - 1)]
                    base = ".".join(base_parts + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                targets = []
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    targets.append(sub if sub in modules else base)
            for target in targets:
                if target == PACKAGE or target.startswith(PACKAGE + "."):
                    while target not in modules and "." in target:  # `import a.b.c` of a name inside a module
                        target = target.rpartition(".")[0]
                    if target != name:
                        graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as [a, b, ..., a], or None (iterative depth-first search)."""
    WHITE, GREY, BLACK = 0, 1, 2
    colour = dict.fromkeys(graph, WHITE)
    for start in sorted(graph):
        if colour[start] != WHITE:
            continue
        path = [start]
        iters = [iter(sorted(graph[start]))]
        colour[start] = GREY
        while iters:
            nxt = next(iters[-1], None)
            if nxt is None:
                colour[path.pop()] = BLACK
                iters.pop()
            elif colour[nxt] == GREY:
                return path[path.index(nxt):] + [nxt]
            elif colour[nxt] == WHITE:
                colour[nxt] = GREY
                path.append(nxt)
                iters.append(iter(sorted(graph[nxt])))
    return None


def test_the_graph_sees_the_package():
    graph = import_graph()
    assert "ste_bench.envs" in graph["ste_bench"]
    assert "ste_bench.planner" in graph["ste_bench.registry"]
    assert "ste_bench.runner.episode" in graph["ste_bench.checker"]
    assert len(graph) > 30


def test_the_package_serves_the_planner_interface_lazily():
    """``import ste_bench`` loads neither Numba nor the planner interface until a name of it is used
    (``ste_bench/__init__.py``: a refused CLI command stays fast); every public name still resolves."""
    code = ("import sys, ste_bench\n"
            "assert 'numba' not in sys.modules and 'ste_bench.planner' not in sys.modules\n"
            "from ste_bench import STOP, Planner, check_planner, make_planner, register, registered\n"
            "assert 'numba' in sys.modules and set(ste_bench.__all__) <= set(dir(ste_bench))\n"
            "assert all(getattr(ste_bench, n) is not None for n in ste_bench.__all__)\n"
            "try:\n    ste_bench.no_such_name\nexcept AttributeError as err:\n    assert 'no_such_name' in str(err)\n"
            "else:\n    raise SystemExit('no AttributeError')\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(ROOT.parent)})
    assert res.returncode == 0, res.stderr


def test_find_cycle_names_the_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_in_ste_bench():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
