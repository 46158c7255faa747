"""The agent's sub-commands: ``cornershot play``, ``cornershot demo``, ``cornershot replay``.

Registered by ``agent/cli.py``. The handlers import the agent (and with it vision, the planner
and the simulator: 0.3–0.5 s) inside their bodies, so that ``cornershot --help`` and the
other areas' commands stay fast. ``play`` reads its defaults for host, port and team from the
environment (``CORNERSHOT_HOST``, ``CORNERSHOT_PORT``, ``CORNERSHOT_TEAM``), which is how the
Docker image is pointed at a server.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import TYPE_CHECKING, NoReturn

if TYPE_CHECKING:  # the handlers import the agent themselves (start-up time, see above)
    from agent.config import PlayConfig

#: The launch models' names (``game.launch.MODEL_NAMES``, spelled out here so that the parser
#: does not import the game package; ``tests/test_agent_parts.py`` checks they agree).
MODEL_CHOICES = ("aibirds2014", "sciencebirds")


def _bad(message: str) -> NoReturn:
    """Bad input: one line on stderr, exit code 2 (as argparse does)."""
    print(f"cornershot: {message}", file=sys.stderr)
    raise SystemExit(2)


def _env_int(name: str, default: int) -> int:
    raw = os.environ.get(name)
    if raw is None or raw.strip() == "":
        return default
    try:
        return int(raw)
    except ValueError:
        _bad(f"${name} must be an integer, got {raw!r}")


def register(subparsers: argparse._SubParsersAction) -> None:
    _add_play(subparsers)
    _add_demo(subparsers)
    _add_replay(subparsers)


def _add_play(subparsers: argparse._SubParsersAction) -> None:
    play = subparsers.add_parser(
        "play",
        help="play a round against an AIBirds server",
        description="Connect to an AIBirds server and play its levels until they are done, "
        "the time is up or the server ends the round. Host, port and team default to "
        "$CORNERSHOT_HOST, $CORNERSHOT_PORT and $CORNERSHOT_TEAM.",
    )
    play.add_argument("--host", default=os.environ.get("CORNERSHOT_HOST") or "127.0.0.1")
    play.add_argument("--port", type=int, default=_env_int("CORNERSHOT_PORT", 2004))
    play.add_argument("--team", type=int, default=_env_int("CORNERSHOT_TEAM", 28888),
                      help="team id sent with configure")
    play.add_argument("--levels", default="all", help="'all' or a list like 1-5,8")
    play.add_argument("--strategy", choices=("full", "naive"), default="full",
                      help="full: rebound planner + direct + fallback; naive: the official "
                      "naive agent's shots and level order")
    play.add_argument("--max-attempts", type=int, default=3, metavar="N",
                      help="losses on a level before it is left (default 3; the official 2014 "
                      "naive agent's own limit is 4)")
    play.add_argument("--time-limit", type=float, default=None, metavar="MIN",
                      help="our own cap on the round in minutes (the server's limit applies too)")
    play.add_argument("--plan-budget", type=float, default=1.0, metavar="S",
                      help="most seconds the planner may think per shot (default 1)")
    play.add_argument("--deep-budget", type=float, default=5.0, metavar="S",
                      help="seconds for a second, deeper think when the quick plan found only "
                      "the naive shot or missed before (default 5; 0 = never)")
    play.add_argument("--think-seconds", type=float, default=10.0, metavar="S",
                      help="the physics policy's think budget per shot, turned into a count "
                      "of simulated rollouts (default 10)")
    play.add_argument("--think-workers", type=int, default=1, metavar="N",
                      help="rollout processes of the physics policy (default 1: in-process)")
    play.add_argument("--ground-truth", choices=("auto", "on", "off"), default="auto",
                      help="rebuild each scene from the server's ground truth (Science Birds "
                      "and cornershot serve answer it); auto: ask once (default); off: vision")
    play.add_argument("--no-physics", action="store_true",
                      help="the full strategy decides by its rules, simulating nothing")
    play.add_argument("--dialect", choices=("aibirds", "sciencebirds"), default="aibirds")
    play.add_argument("--timeout", type=float, default=60.0, metavar="S",
                      help="seconds to wait for one reply (safe shots take ~15 s on real servers)")
    play.add_argument("--reconnect-tries", type=int, default=10, metavar="N",
                      help="reconnect attempts (backoff 0.5 s doubling to 30 s) before giving up")
    play.add_argument("--reconnect-budget", type=float, default=180.0, metavar="S",
                      help="most seconds all reconnects of the round may take together "
                      "(default 180)")
    play.add_argument("--reconnect-timeout", type=float, default=15.0, metavar="S",
                      help="seconds to wait for a reply after a reconnect, until one comes "
                      "(default 15; capped by --timeout)")
    play.add_argument("--launch-model", choices=("auto", *MODEL_CHOICES), default="auto",
                      help="the game's launch model; auto: from the dialect, the screenshot "
                      "size and the first flight seen (default)")
    play.add_argument("--out", default=None, metavar="DIR",
                      help="records folder: shots.jsonl, events.jsonl, screenshots, overlays; "
                      "running again with the same DIR resumes")
    play.add_argument("--no-images", action="store_true", help="log shots without PNGs")
    play.add_argument("--json", action="store_true",
                      help="print the result as one JSON line (the last line of output)")
    play.set_defaults(func=_play)


def _add_demo(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser(
        "demo",
        help="play the bundled levels on the built-in simulator (no game needed)",
        description="Start the simulator's protocol server in-process on a free port, play "
        "the bundled levels with --strategy full and print a table.",
    )
    demo.add_argument("--levels", default="all", help="'all' or a list like 1-5,8")
    demo.add_argument("--strategy", choices=("full", "naive"), default="full")
    demo.add_argument("--max-attempts", type=int, default=3, metavar="N")
    demo.add_argument("--plan-budget", type=float, default=1.0, metavar="S")
    demo.add_argument("--deep-budget", type=float, default=5.0, metavar="S")
    demo.add_argument("--think-seconds", type=float, default=3.0, metavar="S",
                      help="the physics policy's think budget per shot (default 3: a quick "
                      "demo; play's default is 10)")
    demo.add_argument("--no-physics", action="store_true",
                      help="the full strategy decides by its rules, simulating nothing")
    demo.add_argument("--launch-model", choices=("default", *MODEL_CHOICES), default="default",
                      help="the launch model the simulator flies birds with, told to the agent "
                      "too (default: the simulator's)")
    demo.add_argument("--out", default=None, metavar="DIR", help="also keep the records here")
    demo.add_argument("--json", action="store_true", help="print the result as one JSON line")
    demo.set_defaults(func=_demo)


def _add_replay(subparsers: argparse._SubParsersAction) -> None:
    replay = subparsers.add_parser(
        "replay",
        help="offline: vision and the chosen shot for every screenshot in a folder",
        description="For every PNG in DIR: run vision and the strategy, write an overlay "
        "and print one JSON line.",
    )
    replay.add_argument("dir", metavar="DIR")
    replay.add_argument("--out", default=None, metavar="DIR", help="where overlays go")
    replay.add_argument("--strategy", choices=("full", "naive"), default="full")
    replay.add_argument("--plan-budget", type=float, default=1.0, metavar="S")
    replay.set_defaults(func=_replay)


# --- handlers -------------------------------------------------------------------------------
def _config(args: argparse.Namespace) -> PlayConfig:
    from agent.config import PlayConfig
    from agent.connection import Backoff
    from agent.levels import LevelSpecError, parse_level_spec

    try:
        levels = parse_level_spec(args.levels)
    except LevelSpecError as exc:
        _bad(f"--levels: {exc}")
    model = getattr(args, "launch_model", "auto")
    try:
        return PlayConfig(
            team_id=getattr(args, "team", 28888),
            levels=levels,
            max_attempts=args.max_attempts,
            time_limit_min=getattr(args, "time_limit", None),
            plan_budget_s=args.plan_budget,
            deep_budget_s=args.deep_budget,
            backoff=Backoff(max_tries=getattr(args, "reconnect_tries", 10)),
            reconnect_budget_s=getattr(args, "reconnect_budget", 180.0),
            launch_model=None if model in ("auto", "default") else model,
            think_seconds=getattr(args, "think_seconds", 10.0),
            think_workers=getattr(args, "think_workers", 1),
            ground_truth=getattr(args, "ground_truth", "auto"),
            physics=not getattr(args, "no_physics", False),
        )
    except ValueError as exc:
        _bad(str(exc))


def _play(args: argparse.Namespace) -> int:
    from agent.report import report
    from agent.session import play_round, stop_on_signals
    from protocol.client import AgentClient

    config = _config(args)
    try:
        client = AgentClient(args.host, args.port, timeout=args.timeout, dialect=args.dialect,
                             reconnect_timeout=args.reconnect_timeout)
    except ValueError as exc:
        _bad(f"play: {exc}")
    with stop_on_signals():
        result = play_round(
            client, strategy=args.strategy, config=config, out=args.out,
            save_images=not args.no_images,
        )
    report(result, args.json)
    return result.exit_code


def _demo(args: argparse.Namespace) -> int:
    from agent.demo import run_demo

    config = _config(args)
    sim_model = None if args.launch_model == "default" else args.launch_model
    return run_demo(config, strategy=args.strategy, out=args.out, as_json=args.json,
                    sim_model=sim_model)


def _replay(args: argparse.Namespace) -> int:
    from agent.replay import replay_folder

    return replay_folder(args.dir, out=args.out, strategy=args.strategy,
                         budget_s=args.plan_budget, stream=sys.stdout)
