"""The shape the code base keeps (issue 12): short functions, no catch-all import guards.

A function over :data:`MAX_FUNCTION_LINES` lines (its ``def`` to its last line, docstring
included) is a sign that it mixes concerns; an ``except ImportError`` around a sibling package
would turn a broken refactor into a silently degraded agent and a green CI.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("game", "protocol", "vision", "planner", "simulator", "strategy", "agent",
            "benchmarks", "cornershot")
MAX_FUNCTION_LINES = 80


def _trees() -> list[tuple[Path, ast.Module]]:
    return [(p, ast.parse(p.read_text(encoding="utf-8"), filename=str(p)))
            for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))]


def test_no_function_is_longer_than_80_lines() -> None:
    long = [f"{p.relative_to(ROOT)}:{n.lineno} {n.name} ({n.end_lineno - n.lineno + 1} lines)"
            for p, tree in _trees() for n in ast.walk(tree)
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
            and (n.end_lineno or n.lineno) - n.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, "functions over 80 lines:\n" + "\n".join(long)


def test_no_sibling_package_is_imported_under_an_import_error_guard() -> None:
    guarded = []
    for p, tree in _trees():
        for node in ast.walk(tree):
            if not isinstance(node, ast.Try):
                continue
            catches = {getattr(h.type, "id", None) for h in node.handlers}
            if not catches & {"ImportError", "ModuleNotFoundError"}:
                continue
            for inner in ast.walk(ast.Module(body=node.body, type_ignores=[])):
                mod = (inner.module if isinstance(inner, ast.ImportFrom)
                       else inner.names[0].name if isinstance(inner, ast.Import) else None)
                if mod and mod.split(".")[0] in PACKAGES:
                    guarded.append(f"{p.relative_to(ROOT)}:{node.lineno} {mod}")
    assert not guarded, "sibling imports under an ImportError guard:\n" + "\n".join(guarded)
