"""The ``cornershot`` command line.

Each area of the code base contributes its own sub-commands from a module of its own
(``simulator/serve_cli.py``, ``planner/cli.py``, ...) that defines ``register(subparsers)``.
This module only collects them, so that no two areas edit the same file to add a command.
A command's handler is stored with ``parser.set_defaults(func=handler)``; the handler takes the
parsed ``argparse.Namespace`` and returns the process exit code.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version

#: Modules that contribute sub-commands, in the order they appear in ``--help``.
COMMAND_MODULES: tuple[str, ...] = (
    "agent.commands",
    "simulator.serve_cli",
    "simulator.cli",
    "vision.cli",
    "planner.cli",
    "game.cli",
    "benchmarks.cli",
    "cornershot.eval_cli",
)


def _version() -> str:
    try:
        return version("cornershot")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0+unknown"


def build_parser() -> argparse.ArgumentParser:
    """Return the full ``cornershot`` parser with every area's sub-commands registered."""
    parser = argparse.ArgumentParser(
        prog="cornershot",
        description="Cornershot: an AIBirds agent with a qualitative rebound planner.",
    )
    parser.add_argument("--version", action="version", version=f"cornershot {_version()}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)"
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cornershot`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    return int(func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
