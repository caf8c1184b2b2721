"""The layering rules of docs/design.md, section 2, checked on the source: every import, those inside
functions included (a lazy import is still an arrow), but not those under ``if TYPE_CHECKING:``.

* No import circle, lazy or not.
* No upward arrow: a module imports only modules of its own layer or of a lower one (``LAYERS``).
* A planner's module (a registry target) is imported by no other module but its own package's
  ``__init__``: one planner uses another through the registry.
* Agents never import each other; ``agents/common`` imports no agent.
* Every Numba kernel compiles through ``ste_bench/_jit.py``, the one place that sets the JIT flags: no
  ``numba.njit`` / ``jit`` / ``vectorize`` / ``guvectorize`` / ``cfunc`` anywhere else.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import ste_bench

from .test_imports import _is_type_checking, _modules, find_cycle, import_graph

ROOT = Path(ste_bench.__file__).resolve().parent
PACKAGE = "ste_bench"

#: Layers, lowest first: a module may import its own layer and those before it, never a later one.
#: A name is a module or a package (its submodules included); the root package counts as ``ste_bench``.
LAYERS: tuple[tuple[str, ...], ...] = (
    # leaves: no import but each other
    ("_jit", "_arrays", "errors", "names", "config_values", "config_records", "protocol"),
    ("envs",),                                                 # env presets as data
    ("ste_bench", "gym_registration", "provenance"),           # the lazy package facade, run metadata
    ("sim",),                                                  # plume, sensor, scenarios
    ("belief",),                                               # the filter and what is computed from it
    ("planner",),                                              # the interface
    ("registry",),                                             # names -> planner classes (by string)
    ("runner",),                                               # episodes, evaluations, results folders
    ("checker", "report"),                                     # the contract test; tables, figures
    ("baselines",),                                            # training-free planners
    ("agents",),                                               # learned planners
    ("sweep", "audit", "curve", "warm_kernels"),               # table cells, reward audits, curves, JIT cache
    ("cli",),                                                  # the command line
    ("__main__",),
)
FORBIDDEN_JIT = {"njit", "jit", "vectorize", "guvectorize", "cfunc", "stencil"}


def _all_imports(tree: ast.Module):
    """Every import statement, at any depth (functions and classes included), but not the body of an
    ``if TYPE_CHECKING:`` block."""
    stack: list[ast.AST] = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
            continue
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        stack.extend(child for child in ast.iter_child_nodes(node) if isinstance(child, ast.stmt | ast.excepthandler))


def full_import_graph() -> dict[str, set[str]]:
    """module -> every ste_bench module it imports, anywhere in its source."""
    return import_graph(_all_imports)


def layer_of(module: str) -> int:
    """The index in ``LAYERS`` of a ste_bench module (by its first component under ``ste_bench``)."""
    first = module.split(".")[1] if "." in module else PACKAGE
    for i, names in enumerate(LAYERS):
        if first in names:
            return i
    raise AssertionError(f"{module} is in no layer of LAYERS: add its package to docs/design.md and here")


def registry_targets() -> set[str]:
    """The modules the registry names as planner classes (``"module:Class"`` strings in registry.py)."""
    text = (ROOT / "registry.py").read_text()
    found = {m.group(1) for m in re.finditer(r"[\"'](ste_bench(?:\.\w+)+):\w+[\"']", text)}
    assert len(found) >= 8, f"expected the 8+ registered planners in registry.py, found {sorted(found)}"
    return found


def _agent_of(module: str) -> str | None:
    """``ste_bench.agents.<x>...`` -> ``x`` (``common`` included); None outside agents."""
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[1] == "agents" else None


GRAPH = full_import_graph()


def test_the_full_graph_sees_lazy_imports():
    # sb3_planner imports the training loop only inside ``learn`` (torch); the edge is still there.
    assert "ste_bench.agents.common.training" in GRAPH["ste_bench.agents.common.sb3_planner"]
    assert "ste_bench.runner.ray_backend" in GRAPH["ste_bench.runner.backend_choice"]


def test_no_import_cycle_lazy_or_not():
    cycle = find_cycle(GRAPH)
    assert cycle is None, "import cycle (function-level imports included): " + " -> ".join(cycle)


def test_every_module_is_in_a_layer_and_no_arrow_climbs():
    upward = [f"{a} (layer {layer_of(a)}) imports {b} (layer {layer_of(b)})"
              for a, targets in sorted(GRAPH.items()) for b in sorted(targets) if layer_of(b) > layer_of(a)]
    assert upward == [], "upward imports:\n" + "\n".join(upward)


def test_a_planner_module_is_imported_only_by_its_own_package():
    targets = registry_targets()
    offenders = []
    for importer, imported in sorted(GRAPH.items()):
        for target in sorted(imported & targets):
            own_package = target.rpartition(".")[0]
            if not (importer == own_package and _modules()[importer].name == "__init__.py"):
                offenders.append(f"{importer} imports the planner module {target}")
    assert offenders == [], "use the registry (make_planner) instead:\n" + "\n".join(offenders)


def test_agents_never_import_each_other():
    offenders = [f"{a} imports {b}" for a, targets in sorted(GRAPH.items()) for b in sorted(targets)
                 if _agent_of(a) and _agent_of(b) and _agent_of(a) != _agent_of(b) and _agent_of(b) != "common"]
    assert offenders == [], "\n".join(offenders)


def test_common_holds_what_two_or_more_agents_use():
    """Each module of ``agents/common`` is imported by at least two agents, directly or through another
    common module (else it belongs in that agent's package)."""
    common = [m for m in GRAPH if m.startswith("ste_bench.agents.common.")]
    agents = {m for m in GRAPH if _agent_of(m) not in (None, "common")}

    def users(module: str, seen=None) -> set[str]:
        seen = seen or set()
        out = set()
        for importer, imported in GRAPH.items():
            if module in imported and importer not in seen:
                seen.add(importer)
                if importer in agents:
                    out.add(_agent_of(importer))
                elif importer.startswith("ste_bench.agents.common"):
                    out |= users(importer, seen)
        return out

    # sb3_planner and what it imports serve every agent; checkpoint, profiles and training serve the CLI
    # and the sweep too, which is why they are shared.
    lonely = {m: sorted(users(m)) for m in common if len(users(m)) < 2}
    assert lonely == {}, f"agents/common modules used by fewer than two agents: {lonely}"


def _jit_calls(tree: ast.Module) -> list[str]:
    numba_names = {"numba"}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            numba_names |= {a.asname or a.name for a in node.names if a.name == "numba"}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "numba":
            found += [f"from {node.module} import {a.name}" for a in node.names if a.name in FORBIDDEN_JIT]
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and node.attr in FORBIDDEN_JIT and isinstance(node.value, ast.Name)
                and node.value.id in numba_names):
            found.append(f"{node.value.id}.{node.attr} (line {node.lineno})")
    return found


def test_every_kernel_compiles_through_the_one_place_that_sets_the_jit_flags():
    bare = {str(p.relative_to(ROOT)): calls for p in sorted(ROOT.rglob("*.py")) if p.name != "_jit.py"
            and (calls := _jit_calls(ast.parse(p.read_text())))}
    assert bare == {}, f"use ste_bench._jit.njit instead: {bare}"


@pytest.mark.parametrize("code, bad", [
    ("import numba\n@numba.njit\ndef f(): pass\n", True),
    ("import numba as nb\nf = nb.jit(lambda x: x)\n", True),
    ("from numba import njit\n", True),
    ("from numba.extending import intrinsic\n", False),
    ("from .._jit import njit\n", False),
])
def test_the_jit_check_catches_bare_decorators(code, bad):
    assert bool(_jit_calls(ast.parse(code))) is bad
