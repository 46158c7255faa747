"""The agent's sub-commands: ``cornershot play``, ``cornershot demo``, ``cornershot replay``.

Registered by ``cornershot/cli.py``. The handlers import the agent (and with it vision, the
planner and the simulator: 364 ms measured, against ~75 ms for a whole ``cornershot --help``)
inside their bodies, so that ``cornershot --help`` and the other areas' commands stay fast.
``play`` reads its defaults for host, port and team from the environment (``CORNERSHOT_HOST``,
``CORNERSHOT_PORT``, ``CORNERSHOT_TEAM``), which is how the Docker image is pointed at a
server. Every numeric flag is checked by the parser (one line, exit 2, the flag named); a
records folder given with ``--out`` is resumed (and says so) unless ``--fresh`` moves it aside
first.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from agent.files import FolderLock, FolderLocked
from agent.levels import LevelSpecError, parse_level_spec
from game.cli_support import (
    LAUNCH_MODELS,
    UsageError,
    add_seed,
    count,
    input_dir,
    inside,
    number_type,
    output_dir,
    port,
    say,
    seconds,
    seconds_or_zero,
)

if TYPE_CHECKING:  # the handlers import the agent themselves (start-up time, see above)
    from agent.config import PlayConfig

#: The launch models' names (``game.launch.MODEL_NAMES``; ``tests/test_cli_conventions.py``
#: checks they agree).
MODEL_CHOICES = LAUNCH_MODELS
team_id = number_type(int, lo=0, hi=2**31 - 1, what="a team id")
minutes_or_zero = number_type(float, lo=0, what="minutes")


def level_spec(text: str) -> tuple[int, ...] | None:
    """``--levels``: "all" (None) or a list like 1-5,8 (argparse type)."""
    try:
        return parse_level_spec(text)
    except LevelSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def register(subparsers: argparse._SubParsersAction) -> None:
    _add_play(subparsers)
    _add_demo(subparsers)
    _add_replay(subparsers)


def add_budget_flags(p: argparse.ArgumentParser, think_default: float = 10.0) -> None:
    """How hard the agent thinks per shot (``play``, ``demo``, ``eval``): ``--plan-budget``,
    ``--deep-budget`` (seconds) and ``--think-seconds`` (the physics' budget, counted
    rollouts)."""
    p.add_argument("--plan-budget", type=seconds, default=1.0, metavar="S",
                   help="most seconds the rule planner may think per shot (default 1)")
    p.add_argument("--deep-budget", type=seconds_or_zero, default=5.0, metavar="S",
                   help="seconds for a second, deeper think when the quick plan found only "
                   "the naive shot or missed before (default 5; 0 = never)")
    p.add_argument("--think-seconds", type=seconds, default=think_default, metavar="S",
                   help="the physics policy's think budget per shot, turned into a count of "
                   f"simulated rollouts (default {think_default:g})")


def _add_round(p: argparse.ArgumentParser, think_default: float) -> None:
    """The flags play and demo share: what to play and how hard to think."""
    p.add_argument("--levels", type=level_spec, default="all", metavar="SPEC",
                   help="which levels: 'all' or a list like 1-5,8 (default all)")
    p.add_argument("--strategy", choices=("full", "naive"), default="full",
                   help="full: physics rollouts, rebound planner, direct shots and fallbacks; "
                   "naive: the official naive agent's shots and level order")
    p.add_argument("--max-attempts", type=count, default=3, metavar="N",
                   help="losses on a level before it is left (default 3; the official 2014 "
                   "naive agent's own limit is 4)")
    add_budget_flags(p, think_default)
    p.add_argument("--no-physics", action="store_true",
                   help="the full strategy decides by its rules, simulating nothing")
    add_seed(p, "the policy's random choices (the naive shots, the exploration shots)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="records folder: shots.jsonl, events.jsonl, summary.json, shots/*.png; "
                   "the same DIR again resumes it")
    p.add_argument("--fresh", action="store_true",
                   help="with --out: move the earlier records aside (DIR.old-TIME) and start "
                   "over instead of resuming")
    p.add_argument("--json", action="store_true",
                   help="print the result as one JSON line (the last line of output)")


def _add_play(subparsers: argparse._SubParsersAction) -> None:
    play = subparsers.add_parser(
        "play",
        help="play a round against an AIBirds server",
        description="Connect to an AIBirds server and play its levels until they are done, "
        "the time is up or the server ends the round. A status line per level on stderr; "
        "exit codes in docs/agent.md (0 played, 1 failed, 2 bad input, 3 records not "
        "written, 130/143 interrupted).",
    )
    play.add_argument("--host", default=os.environ.get("CORNERSHOT_HOST") or "127.0.0.1",
                      help="the server's address (default $CORNERSHOT_HOST, else 127.0.0.1)")
    play.add_argument("--port", type=port, default=os.environ.get("CORNERSHOT_PORT") or "2004",
                      help="the server's TCP port (default $CORNERSHOT_PORT, else 2004)")
    play.add_argument("--team", type=team_id,
                      default=os.environ.get("CORNERSHOT_TEAM") or "28888", metavar="ID",
                      help="team id sent with configure (default $CORNERSHOT_TEAM, else 28888)")
    _add_round(play, think_default=10.0)
    play.add_argument("--time-limit", type=minutes_or_zero, default=None, metavar="MIN",
                      help="our own cap on the round in minutes (default: none; the server's "
                      "limit applies too)")
    play.add_argument("--think-workers", type=count, default=1, metavar="N",
                      help="rollout processes of the physics policy (default 1: in-process)")
    play.add_argument("--ground-truth", choices=("auto", "on", "off"), default="auto",
                      help="rebuild each scene from the server's ground truth (Science Birds "
                      "and cornershot serve answer it); auto: ask once (default); off: vision")
    play.add_argument("--dialect", choices=("aibirds", "sciencebirds"), default="aibirds",
                      help="wire dialect: the 2014 AIBirds server or Science Birds/Phy-Q "
                      "(default aibirds)")
    play.add_argument("--timeout", type=seconds, default=60.0, metavar="S",
                      help="seconds to wait for one reply (default 60; safe shots take ~15 s "
                      "on real servers)")
    play.add_argument("--reconnect-tries", type=count, default=10, metavar="N",
                      help="reconnect attempts (backoff 0.5 s doubling to 30 s) before giving "
                      "up (default 10)")
    play.add_argument("--reconnect-budget", type=seconds_or_zero, default=180.0, metavar="S",
                      help="most seconds all reconnects of the round may take together "
                      "(default 180)")
    play.add_argument("--reconnect-timeout", type=seconds, default=15.0, metavar="S",
                      help="seconds to wait for a reply after a reconnect, until one comes "
                      "(default 15; capped by --timeout)")
    play.add_argument("--launch-model", choices=("auto", *MODEL_CHOICES), default="auto",
                      help="the game's launch model; auto: from the dialect, the screenshot "
                      "size and the first flight seen (default)")
    play.add_argument("--no-images", action="store_true", help="log shots without PNGs")
    play.set_defaults(func=_play)


def _add_demo(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser(
        "demo",
        help="play the bundled levels on the built-in simulator (no game needed)",
        description="Start the simulator's protocol server in-process on a free 127.0.0.1 "
        "port, play the bundled levels and print a table (a progress bar on stderr).",
    )
    _add_round(demo, think_default=3.0)
    demo.add_argument("--launch-model", choices=("default", *MODEL_CHOICES), default="default",
                      help="the launch model the simulator flies birds with, told to the agent "
                      "too (default: the simulator's)")
    demo.set_defaults(func=_demo)


def _add_replay(subparsers: argparse._SubParsersAction) -> None:
    replay = subparsers.add_parser(
        "replay",
        help="offline: vision and the chosen shot for every screenshot in a folder",
        description="For every PNG in DIR (or a play records folder's screenshots): run "
        "vision and the strategy's quick decision, write an overlay into --out and print a "
        "line (--json: one JSON object per screenshot). Nothing is written into DIR.",
    )
    replay.add_argument("dir", metavar="DIR", help="folder of PNG screenshots")
    replay.add_argument("--out", default=None, metavar="DIR",
                        help="where the overlays go (default out/replay/<DIR's name> in the "
                        "working directory; never inside DIR)")
    replay.add_argument("--strategy", choices=("full", "naive"), default="full",
                        help="the rule strategy that decides (default full)")
    replay.add_argument("--plan-budget", type=seconds, default=1.0, metavar="S",
                        help="most seconds the planner may think per screenshot (default 1)")
    add_seed(replay, "the naive strategy's random choices")
    replay.add_argument("--json", action="store_true",
                        help="one JSON object per screenshot instead of a text line")
    replay.set_defaults(func=_replay)


# --- handlers -------------------------------------------------------------------------------
def _config(args: argparse.Namespace) -> PlayConfig:
    from agent.config import PlayConfig
    from agent.connection import Backoff

    model = getattr(args, "launch_model", "auto")
    try:
        return PlayConfig(
            team_id=getattr(args, "team", 28888),
            levels=args.levels,
            max_attempts=args.max_attempts,
            time_limit_min=getattr(args, "time_limit", None),
            plan_budget_s=args.plan_budget,
            deep_budget_s=args.deep_budget,
            seed=args.seed,
            backoff=Backoff(max_tries=getattr(args, "reconnect_tries", 10)),
            reconnect_budget_s=getattr(args, "reconnect_budget", 180.0),
            launch_model=None if model in ("auto", "default") else model,
            think_seconds=args.think_seconds,
            think_workers=getattr(args, "think_workers", 1),
            ground_truth=getattr(args, "ground_truth", "auto"),
            physics=not args.no_physics,
        )
    except ValueError as exc:  # the parser checked every flag; this is a combination
        raise UsageError(str(exc)) from None


def records_folder(out: str | None, fresh: bool, prog: str) -> str | None:
    """``--out`` made ready: created; an earlier run's records said to be resumed, or with
    ``fresh`` moved aside to ``DIR.old-<time>`` (never deleted). :class:`UsageError` for a
    folder that cannot be written or (with ``fresh``) is in use by another run."""
    if out is None:
        if fresh:
            raise UsageError("--fresh: there is nothing to start over", "expected --out DIR")
        return None
    from agent.records import SHOTS_FILE, read_records

    folder = output_dir(out, "--out")
    n = len(read_records(folder)) if (folder / SHOTS_FILE).is_file() else 0
    if fresh and any(folder.iterdir()):
        aside = folder.with_name(f"{folder.name}.old-{time.strftime('%Y%m%d-%H%M%S')}")
        while aside.exists():
            aside = aside.with_name(aside.name + "-1")
        try:
            lock = FolderLock(folder)
        except FolderLocked as exc:
            raise UsageError(f"--fresh: {exc}") from None
        try:
            folder.rename(aside)  # the lock's inode moves along; released just below
        finally:
            lock.release()
        folder.mkdir()
        say(prog, f"--fresh: moved the earlier records ({n} shot(s)) to {aside}")
    elif n:
        say(prog, f"resuming {n} records from {folder} (--fresh starts over)")
    return str(folder)


def _play(args: argparse.Namespace) -> int:
    from agent.report import LevelStatus, report
    from agent.session import play_round, stop_on_signals
    from protocol.client import AgentClient

    config = _config(args)
    out = records_folder(args.out, args.fresh, args._prog)
    try:
        client = AgentClient(args.host, args.port, timeout=args.timeout, dialect=args.dialect,
                             reconnect_timeout=args.reconnect_timeout)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    status = LevelStatus(args._prog, desc="play", quiet=args.quiet)
    with stop_on_signals(), status:
        result = play_round(client, strategy=args.strategy, config=config, out=out,
                            save_images=not args.no_images, on_level=status.on_level)
    report(result, args.json)
    return result.exit_code


def _demo(args: argparse.Namespace) -> int:
    from agent.demo import run_demo

    config = _config(args)
    out = records_folder(args.out, args.fresh, args._prog)
    sim_model = None if args.launch_model == "default" else args.launch_model
    return run_demo(config, strategy=args.strategy, out=out, as_json=args.json,
                    sim_model=sim_model, quiet=args.quiet)


def _replay(args: argparse.Namespace) -> int:
    from agent.replay import replay_folder

    src = input_dir(args.dir, "DIR")
    dest = Path(args.out) if args.out is not None else Path("out") / "replay" / \
        src.resolve().name
    if inside(dest, src):
        raise UsageError(f"--out: {dest} is inside the input folder {src}",
                         "expected a folder outside DIR: replay never writes into its input")
    output_dir(dest, "--out")
    return replay_folder(src, out=dest, strategy=args.strategy, budget_s=args.plan_budget,
                         stream=sys.stdout, as_json=args.json, seed=args.seed)
