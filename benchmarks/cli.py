"""``cornershot bench NAME``: one benchmark module per name, each in ``benchmarks/NAME.py``.

A benchmark module defines ``add_arguments(parser)`` and ``run(args) -> int``. Figures are
reported as ratios against a baseline measured in the same process, because the machines are
shared and noisy. ``cornershot bench all --write benchmarks/RESULTS.md`` reruns them all and
rewrites the generated blocks of RESULTS.md (:mod:`benchmarks.all`).

A benchmark's module is imported only when that benchmark is parsed (:class:`LazyBench`): the
modules pull in the simulator, vision and the agent (0.3 s measured with ``-X importtime``),
which ``cornershot --help`` and every other command would otherwise pay at start-up.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from game.cli_support import Parser

#: bench name -> (module implementing it, one line for ``cornershot bench --help``)
BENCHMARKS: dict[str, tuple[str, str]] = {
    "protocol": ("benchmarks.protocol", "screenshot round trips over loopback vs a bare socket; "
                 "--reliability: the server and client under abuse"),
    "btc": ("benchmarks.btc", "the paper's experiment: the rebound planner on the ten BTC "
            "scenes"),
    "vision": ("benchmarks.vision", "vision accuracy and speed: real screenshots, crops, "
               "renders"),
    "sim": ("benchmarks.sim", "simulator speed, rendering, the level loader on hostile input"),
    "agent": ("benchmarks.agent", "the acceptance benchmark: full vs naive on perturbed "
              "physics"),
    "fidelity": ("benchmarks.fidelity", "Phy-Q's Pig Shooter mirrored, next to its published "
                 "pass rates"),
    "launch": ("benchmarks.launch", "launch models: aim at a grid of targets, fly, the miss "
               "in px"),
    "records": ("benchmarks.records", "the agent's records and exits under kills, torn writes "
                "and dead servers"),
    "reconstruct": ("benchmarks.reconstruct", "scene -> world: rebuilt levels against the "
                    "originals, and their cost"),
    "all": ("benchmarks.all", "rerun every benchmark; --write FILE rewrites the generated "
            "blocks of benchmarks/RESULTS.md"),
}


class LazyBench(Parser):
    """A benchmark's parser that imports its module and adds its arguments the first time it
    parses (or shows its help)."""

    def __init__(self, *args: Any, module: str = "", **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._module_name = module
        self._module: ModuleType | None = None

    def load(self) -> ModuleType:
        """The benchmark's module, its arguments added to this parser (once)."""
        if self._module is None:
            self._module = importlib.import_module(self._module_name)
            self._module.add_arguments(self)
            self.set_defaults(func=self._module.run)
        return self._module

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None
                         ) -> tuple[argparse.Namespace, list[str]]:
        self.load()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self.load()
        return super().format_help()


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser(
        "bench", help="run a benchmark (protocol, btc, vision, sim, agent, …; all)",
        description="Run one benchmark; figures are ratios against a same-run baseline. "
        "Progress bars on stderr (off with -q or when stderr is not a terminal).",
    )
    inner = bench.add_subparsers(dest="benchmark", metavar="NAME", required=True,
                                 parser_class=LazyBench)
    for name, (module_name, line) in BENCHMARKS.items():
        inner.add_parser(name, help=line, description=line, module=module_name)


def load_all(parser: argparse.ArgumentParser) -> None:
    """Import every benchmark below ``parser`` (the help test looks at all their flags)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                if isinstance(sub, LazyBench):
                    sub.load()
                load_all(sub)
