"""``cornershot eval``: the agent on many levels × strategies × seeds (``docs/eval.md``).

Registered through ``COMMAND_MODULES`` in ``cornershot/cli.py``. The handler imports the
evaluation (and with it the agent, vision, the planner and the simulator) inside its body so
that ``cornershot --help`` and the other commands stay fast. Flags follow ``docs/cli.md``:
``--max-attempts`` as ``play`` (``--attempts`` is its deprecated spelling), every number checked
by the parser, the progress bar off with ``-q``, ``--no-progress`` or when stderr is not a
terminal.
"""

from __future__ import annotations

import argparse
import logging
import sys

from agent.commands import add_budget_flags
from game.cli_support import (
    LAUNCH_MODELS,
    UsageError,
    add_alias,
    bars_enabled,
    count,
    count_or_zero,
    number_type,
    seconds,
)

perturb_share = number_type(float, lo=0, hi=0.5, what="a share")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "eval",
        help="play many levels × strategies × seeds on every core or a Ray cluster",
        description="Each (level, strategy, seed) is one task: a fresh in-process simulated "
        "game and the agent. Rows stream to DIR/results.csv as tasks finish; running the "
        "same command again finishes only the missing tasks. At the end: a table per group "
        "(folder, or Phy-Q scenario for A_B_C_D.xml files), DIR/report.md, DIR/passrate.png "
        "and DIR/run.json (settings, version, seeds).",
    )
    p.add_argument("levels", nargs="+", metavar="LEVEL",
                   help="level files and folders (a folder: its *.xml)")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (resumed)")
    p.add_argument("--strategies", default="full", metavar="LIST",
                   help="comma-separated strategies (full, naive; default full)")
    p.add_argument("--max-attempts", dest="attempts", type=count, default=3, metavar="N",
                   help="losses on a level before the agent gives up, the same for every "
                   "strategy (default 3)")
    add_alias(p, "--attempts", "--max-attempts", type=count, dest="attempts")
    p.add_argument("--seeds", type=count, default=1, metavar="K",
                   help="seeds 0..K-1 per level and strategy (default 1)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=count_or_zero, default=None, metavar="N",
                       help="local worker processes (default: one per core; 0: in this "
                       "process)")
    where.add_argument("--ray", default=None, metavar="ADDRESS",
                       help="run on the Ray cluster at ADDRESS ('auto', 'ray://host:10001', "
                       "or 'local' to start one here); needs pip install 'cornershot[ray]'")
    p.add_argument("--task-timeout", type=seconds, default=600.0, metavar="S",
                   help="wall seconds before a task is stopped and recorded as failed "
                   "(default 600)")
    add_budget_flags(p)  # the agent's, as play's
    p.add_argument("--launch-model", choices=LAUNCH_MODELS, default=None,
                   help="the simulator's launch model (default: its own)")
    p.add_argument("--perturb", type=perturb_share, default=0.0, metavar="P",
                   help="perturb the simulator's physics by up to ±P (0-0.5), drawn from each "
                   "task's seed as cornershot serve --perturb P --seed SEED does")
    p.add_argument("--strict", action="store_true",
                   help="a bug the agent would survive with a fallback fails the task")
    p.add_argument("--published", default=None, metavar="FILE",
                   help="CSV of published pass rates per scenario to compare with, e.g. "
                   "fixtures/phyq_published_pass_rates.csv")
    p.add_argument("--retry-failed", action="store_true",
                   help="also run again the tasks that failed before")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (also off with -q or when stderr is not a terminal)")
    p.set_defaults(func=_eval)


def _eval(args: argparse.Namespace) -> int:
    # imported here: the evaluation pulls in the whole agent (414 ms measured, against ~75 ms
    # for the whole `cornershot` parser; see the module docstring)
    from agent.session import stop_on_signals
    from cornershot.eval.executors import make_executor
    from cornershot.eval.report import read_published
    from cornershot.eval.runner import run_eval
    from cornershot.eval.tasks import EvalError, Settings, make_tasks

    try:
        settings = Settings(attempts=args.attempts, plan_budget_s=args.plan_budget,
                            deep_budget_s=args.deep_budget, think_seconds=args.think_seconds,
                            launch_model=args.launch_model, perturb=args.perturb,
                            task_timeout_s=args.task_timeout, strict=args.strict)
        strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
        seeds = list(range(args.seeds))
        tasks = make_tasks(args.levels, strategies, seeds, settings)
        published = read_published(args.published) if args.published else None
        level = logging.getLogger().getEffectiveLevel()
        with stop_on_signals():  # SIGTERM stops the run as Ctrl-C does
            outcome = run_eval(
                tasks, args.out, lambda: make_executor(args.workers, args.ray, level),
                settings=settings, strategies=strategies, seeds=seeds, command=sys.argv[1:],
                published=published, retry_failed=args.retry_failed,
                progress=bars_enabled() and not args.no_progress)
    except EvalError as exc:
        raise UsageError(str(exc)) from None
    return 128 + outcome.interrupted if outcome.interrupted else 0
