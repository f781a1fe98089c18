"""The layout's rules (docs/architecture.md), read from the source with ``ast``: no import
cycle between modules at import time, and each layer imports only the layers below it."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "auvlab"

#: Which top-level parts of auvlab each part may import when it is loaded (function-local
#: imports, used for optional or heavy work, are not import-time dependencies).
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "settings": {"errors", "__init__"},
    "results": {"errors"},
    "model": {"errors", "settings", "results"},
    "planning": {"errors", "settings", "model"},
    "viz": {"errors", "settings", "results", "model", "planning"},
    "engine": {"errors", "settings", "results", "model", "fmu"},
    "fmu": {"errors", "settings", "results", "model", "__init__"},
    "studies": {"errors", "settings", "results", "model", "planning", "viz", "engine",
                "__init__"},
    "teaching": {"errors", "settings", "results", "model", "planning", "viz", "engine",
                 "fmu", "studies"},
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_time_imports(path: Path) -> set[str]:
    """auvlab modules imported at module level (not inside functions or TYPE_CHECKING)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: set[str] = set()

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.If):
                test = ast.unparse(node.test)
                if "TYPE_CHECKING" not in test:
                    visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body)
                for handler in node.handlers:
                    visit(handler.body)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module.split(".")[0] == "auvlab":
                    found.add(node.module)
                    found.update(f"{node.module}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.split(".")[0] == "auvlab")

    visit(tree.body)
    return found


@functools.cache  # one parse of the package for every test here
def graph() -> dict[str, set[str]]:
    """module -> the auvlab modules it needs loaded; ``from pkg import submodule`` needs the
    submodule, ``from pkg import name`` needs the package."""
    modules = {module_name(p): p for p in ROOT.rglob("*.py")}
    g: dict[str, set[str]] = {}
    for name, p in modules.items():
        found = import_time_imports(p)
        deps = {m for m in found if m in modules}
        for m in list(deps):
            named = {d for d in found if d.rpartition(".")[0] == m}
            if named and named <= deps:
                deps.discard(m)  # only submodules were imported from the package
        g[name] = deps - {name}
    return g


def test_no_import_cycle_between_modules() -> None:
    g = graph()
    state: dict[str, int] = {}

    def walk(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(g[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt] if nxt in stack else [node, nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                walk(nxt, [*stack, nxt])
        state[node] = 2

    for name in sorted(g):
        if name not in state:
            walk(name, [name])


@pytest.mark.parametrize("part", sorted(ALLOWED))
def test_each_part_imports_only_the_layers_below_it(part: str) -> None:
    wrong = []
    for name, deps in graph().items():
        parts = name.split(".")
        if len(parts) < 2 or parts[1] != part:
            continue
        for dep in deps:
            target = dep.split(".")[1] if "." in dep else "__init__"
            if target != part and target not in ALLOWED[part]:
                wrong.append(f"{name} imports {dep}")
    assert wrong == []


def test_the_rules_catch_a_wrong_import(tmp_path: Path) -> None:
    # the reader itself: a module-level import counts, a function-local one does not
    src = tmp_path / "m.py"
    src.write_text("from auvlab.cli import main\n"
                   "def f():\n    from auvlab.studies import reproduce\n", encoding="utf-8")
    assert import_time_imports(src) == {"auvlab.cli", "auvlab.cli.main"}
