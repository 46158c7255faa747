"""The shape the code base keeps (issue 12): short functions, no catch-all import guards,
imports at the top of the module.

A function over :data:`MAX_FUNCTION_LINES` lines (its ``def`` to its last line, docstring
included) is a sign that it mixes concerns; an ``except ImportError`` around a sibling package
would turn a broken refactor into a silently degraded agent and a green CI; an import inside a
function hides a module's dependencies (and its import cycles) until that function runs, so it
is allowed only in the modules of :data:`LAZY_IMPORTS`, each for a measured reason.
"""

from __future__ import annotations

import ast
import sys
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("game", "protocol", "vision", "planner", "simulator", "strategy", "agent",
            "benchmarks", "cornershot")
MAX_FUNCTION_LINES = 80
#: The only modules that may import inside a function, and why. The command-line modules are
#: all imported by ``cornershot/cli.py`` to build its parser (about 75 ms for ``cornershot
#: --help``), so their handlers import the heavy areas themselves (the figure measured is in
#: each module); the optional extras are imported where they are used, with one clear line
#: when missing. ``if TYPE_CHECKING:`` blocks are at module level, not in a function.
LAZY_IMPORTS: dict[str, str] = {
    "agent/commands.py": "start-up: the agent, 364 ms",
    "cornershot/eval_cli.py": "start-up: the evaluation and the agent, 414 ms",
    "game/cli.py": "start-up: the launch models (numpy), 95 ms",
    "game/cli_support.py": "start-up: tqdm, 4 ms, only when a progress bar is shown",
    "planner/cli.py": "start-up: the planner (numpy, OpenCV), 159 ms",
    "simulator/cli.py": "start-up: the simulator (numpy, pymunk, cv2, Pillow), 229 ms",
    "simulator/serve_cli.py": "start-up: the protocol server and the simulator, 214 ms",
    "vision/cli.py": "start-up: vision (OpenCV, numpy, Pillow), 157 ms",
    "cornershot/eval/chart_draw.py": "optional extra: matplotlib",
    "cornershot/eval/executors.py": "optional extra: ray",
    "cornershot/eval/results.py": "optional extra: pyarrow",
}


@cache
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


def _function_imports(tree: ast.Module) -> list[tuple[int, str]]:
    """(line, module) of every import statement inside a function body (nested ones too)."""
    found: list[tuple[int, str]] = []

    def walk(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if in_function and isinstance(child, ast.Import):
                found.extend((child.lineno, a.name) for a in child.names)
            elif in_function and isinstance(child, ast.ImportFrom):
                found.append((child.lineno, "." * child.level + (child.module or "")))
            walk(child, in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef))

    walk(tree, False)
    return found


def test_imports_are_at_the_top_outside_the_documented_lazy_modules() -> None:
    inside = [f"{name}:{line} {mod}" for p, tree in _trees()
              if (name := p.relative_to(ROOT).as_posix()) not in LAZY_IMPORTS
              for line, mod in _function_imports(tree)]
    assert not inside, ("imports inside functions (move them to the module's top, or add the "
                        "module to LAZY_IMPORTS with a measured reason):\n" + "\n".join(inside))


def test_lazy_imports_are_never_of_the_standard_library() -> None:
    # the standard library is (nearly) free to import, so a lazy one has no start-up reason
    stdlib = [f"{p.relative_to(ROOT).as_posix()}:{line} {mod}" for p, tree in _trees()
              for line, mod in _function_imports(tree)
              if mod.split(".")[0] in sys.stdlib_module_names]
    assert not stdlib, "standard-library imports inside functions:\n" + "\n".join(stdlib)


def test_every_lazy_import_module_still_needs_its_entry() -> None:
    lazy = {p.relative_to(ROOT).as_posix() for p, tree in _trees() if _function_imports(tree)}
    assert not set(LAZY_IMPORTS) - lazy, (
        f"LAZY_IMPORTS entries with no import inside a function: {set(LAZY_IMPORTS) - lazy}")


def test_the_import_check_sees_function_imports_and_not_type_checking_blocks() -> None:
    tree = ast.parse("from typing import TYPE_CHECKING\n"
                     "if TYPE_CHECKING:\n    import numpy as np\n"
                     "def f():\n    import json\n    class C:\n        from .sub import x\n"
                     "async def h():\n    if True:\n        from pathlib import Path\n")
    assert _function_imports(tree) == [(5, "json"), (7, ".sub"), (10, "pathlib")]
