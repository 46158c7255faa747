"""The ``cornershot`` command line: every area's sub-commands, collected; one error convention.

Each area contributes its commands from a module of its own (``simulator/serve_cli.py``,
``planner/cli.py``, ...) defining ``register(subparsers)``; this module (the top layer: it may
import every area) only collects them, so no two areas edit one file to add a command. A
handler is stored with ``parser.set_defaults(func=handler)``, takes the parsed
``argparse.Namespace`` and returns the exit code. The conventions (``docs/cli.md``,
:mod:`game.cli_support`) are applied here, to every sub-command alike:

- ``-v/-q/--log-file`` on every sub-command (and before it: ``cornershot -v play``);
- usage errors are one line on stderr and exit 2 (:class:`game.cli_support.Parser`);
  :func:`main` returns the code (also after ``--help``: 0) rather than raising
  ``SystemExit``, so in-process callers get it as the shell would;
- a handler's :class:`game.cli_support.UsageError` / :class:`~game.cli_support.RunFailed` is
  printed as ``cornershot <cmd>: <what> (<expected>)`` and exits 2 / 1; an ``OSError`` or an
  unexpected exception is one line too and exits 1 (``-v`` adds the traceback); Ctrl-C exits
  130.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence

from cornershot import package_version
from game.cli_support import (
    EXIT_FAILED,
    EXIT_USAGE,
    CommandError,
    Parser,
    add_common_flags,
    configure_logging,
    error_line,
    reset_logging,
)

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


def build_parser() -> Parser:
    """The full ``cornershot`` parser: every area's sub-commands, the common flags on each."""
    parser = Parser(
        prog="cornershot",
        description="Cornershot: an AIBirds agent with a qualitative rebound planner. "
        "Errors are one line on stderr; exit 0 done, 1 a failed run, 2 bad input "
        "(docs/cli.md).",
    )
    parser.add_argument("--version", action="version",
                        version=f"cornershot {package_version()}")
    add_common_flags(parser, top=True)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND",
                                       parser_class=Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    for sub in sub_parsers(parser):
        add_common_flags(sub)
        sub.set_defaults(_prog=sub.prog)
    return parser


def sub_parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """Every sub-parser below ``parser`` (``play``, ``bench``, ``bench btc``, …), once each."""
    seen: set[int] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                if id(sub) not in seen:
                    seen.add(id(sub))
                    yield sub
                    yield from sub_parsers(sub)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cornershot`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:  # said by the sub-command's parser, so the line names the command
            prog = getattr(args, "_prog", "cornershot")
            sub = next((s for s in sub_parsers(parser) if s.prog == prog), parser)
            sub.error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:  # a usage error (its line is out), --help or --version
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    prog = getattr(args, "_prog", "cornershot")
    root = logging.getLogger()
    saved = root.level
    try:
        configure_logging(args.verbose, args.quiet, args.log_file, prog=prog)
        func = getattr(args, "func", None)
        if func is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        return _run(func, args, prog)
    except CommandError as exc:  # a bad --log-file
        print(error_line(prog, str(exc)), file=sys.stderr)
        return exc.code
    finally:  # in-process callers (tests) get their logging back as it was
        reset_logging()
        root.setLevel(saved)


def _run(func: Callable[[argparse.Namespace], int | None], args: argparse.Namespace,
         prog: str) -> int:
    """The handler, every way it can end turned into an exit code and at most one line."""
    try:
        return int(func(args) or 0)
    except CommandError as exc:
        print(error_line(prog, str(exc)), file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        print(error_line(prog, "interrupted"), file=sys.stderr)
        return 130
    except ImportError:  # a broken installation must fail loudly, traceback and all
        raise
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename else ""
        print(error_line(prog, f"{exc.strerror or exc}{where}"), file=sys.stderr)
        return EXIT_FAILED
    except Exception as exc:  # a bug: one line, the traceback with -v
        if args.verbose:
            traceback.print_exc()
        print(error_line(prog, f"unexpected {type(exc).__name__}: {exc} (a bug; -v shows the "
                               "traceback)"), file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
