"""The import layers: no cycles between modules, and no area imports one above it.

Layers, lowest first (README "Data flow"): ``game`` ← ``protocol``, ``vision``, ``planner`` ←
``simulator`` ← ``strategy`` ← ``agent`` ← ``benchmarks``. Every import counts — at module
top, inside a function, or through ``importlib.import_module("pkg.mod")`` with a literal name —
so an upward dependency cannot hide in a function body.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: What each area may import (besides itself and the standard library / third parties).
ALLOWED: dict[str, frozenset[str]] = {
    "game": frozenset(),
    "protocol": frozenset({"game"}),
    "vision": frozenset({"game"}),
    "planner": frozenset({"game"}),
    "simulator": frozenset({"game", "protocol"}),
    "strategy": frozenset({"game", "protocol", "vision", "planner", "simulator"}),
    "agent": frozenset({"game", "protocol", "vision", "planner", "simulator", "strategy"}),
    "benchmarks": frozenset(
        {"game", "protocol", "vision", "planner", "simulator", "strategy", "agent"}
    ),
    "cornershot": frozenset({"game", "protocol", "vision", "planner", "simulator", "strategy", "agent", "benchmarks"}),  # noqa: E501 - the top layer
}

#: Violations being removed right now (issue 12); whoever fixes one deletes its line here.
KNOWN: frozenset[str] = frozenset({
})


def _modules() -> dict[str, Path]:
    out: dict[str, Path] = {}
    for area in ALLOWED:
        for path in sorted((ROOT / area).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            name = ".".join(rel.parts).removesuffix(".__init__")
            out[name] = path
    return out


def _imports(path: Path, module: str, known: set[str]) -> Iterator[str]:
    """Project modules imported by ``path`` (``module`` is its dotted name)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in known]
            names = subs or [base]
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "import_module" and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            names = [node.args[0].value]
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id == "__import__" and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            names = [node.args[0].value]
        else:
            continue
        for name in names:
            # the longest known module that the name is or lies in
            while name and name not in known:
                name = name.rpartition(".")[0]
            if name and name != module:
                yield name


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    return {m: set(_imports(p, m, known)) for m, p in mods.items()}


def test_no_area_imports_a_higher_one(graph: dict[str, set[str]]) -> None:
    bad = sorted(
        f"{a} -> {b}" for a, deps in graph.items() for b in deps
        if b.split(".")[0] != a.split(".")[0]
        and b.split(".")[0] not in ALLOWED[a.split(".")[0]]
    )
    bad = [b for b in bad if b not in KNOWN]
    assert not bad, "upward imports (see tests/test_layers.py ALLOWED):\n" + "\n".join(bad)


def test_no_import_cycles(graph: dict[str, set[str]]) -> None:
    """No module reaches itself through its imports (any length of cycle)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    cycles = [c for c in cycles if " <-> ".join(c) not in KNOWN]
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_checker_sees_function_level_and_importlib_imports(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text(
        "import importlib\n"
        "def f():\n    from agent.loop import Agent\n"
        "def g():\n    return importlib.import_module('simulator.levels')\n",
        encoding="utf-8",
    )
    found = set(_imports(src, "protocol.m", {"agent.loop", "simulator.levels", "protocol.m"}))
    assert found == {"agent.loop", "simulator.levels"}
