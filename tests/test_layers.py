"""The package's layers: no import reaches up a layer, and no two modules import each other.

Every import counts, at module level or inside a function (a lazy import to keep torch off a
fast path is still a dependency); only imports under `if TYPE_CHECKING:` are left out.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "backend" / "rdlnav"

# Bottom to top. A module may import its own package and any package of a lower layer.
LAYERS: list[set[str]] = [
    {"settings", "_gl", "_numerics", "_net", "_ray", "_lazy"},
    {"world", "perception"},
    {"sim"},
    {"control", "data"},
    {"learning", "collect"},
    {"evaluation", "live", "gym"},
    {"jobs", "viewer"},
    {"bench", "api"},
    {"cli"},
]
RANK = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The rdlnav modules `path` imports (a submodule where `from pkg import sub` names one)."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("rdlnav"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("rdlnav"):
                for a in node.names:
                    sub = f"{node.module}.{a.name}"
                    found.add(sub if sub in modules else node.module)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(), filename=str(path)))
    return found


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in ROOT.rglob("*.py") if "migrations" not in p.parts}
    names = set(files)
    return {m: _imports(p, names) - {m} for m, p in files.items()}


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_every_package_has_a_layer() -> None:
    packages = {_package(m) for m in _graph()} - {""}
    assert packages <= set(RANK), f"packages without a layer: {sorted(packages - set(RANK))}"


def test_no_import_reaches_up_or_sideways() -> None:
    bad = []
    for module, deps in sorted(_graph().items()):
        src = _package(module)
        for dep in sorted(deps):
            dst = _package(dep)
            if dst and src and dst != src and RANK[dst] >= RANK[src]:
                bad.append(f"{module} -> {dep}")
    assert not bad, "imports up or across a layer:\n" + "\n".join(bad)


def test_no_import_cycle() -> None:
    graph = _graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for dep in sorted(graph.get(m, ())):
            if state.get(dep) == 1:
                return stack[stack.index(dep) :] + [dep]
            if dep not in state and (cycle := visit(dep)):
                return cycle
        stack.pop()
        state[m] = 2
        return None

    for module in sorted(graph):
        if module not in state and (cycle := visit(module)):
            pytest.fail("import cycle: " + " -> ".join(cycle))
