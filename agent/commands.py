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
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the handlers import the agent themselves (start-up time, see above)
    from agent.config import PlayConfig


def _env_int(name: str, default: int) -> int:
    raw = os.environ.get(name)
    if raw is None or raw.strip() == "":
        return default
    try:
        return int(raw)
    except ValueError:
        raise SystemExit(f"cornershot: ${name} must be an integer, got {raw!r}") from None


def register(subparsers: argparse._SubParsersAction) -> None:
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
                      help="losses on a level before moving on (default 3)")
    play.add_argument("--time-limit", type=float, default=None, metavar="MIN",
                      help="our own cap on the round in minutes (the server's limit applies too)")
    play.add_argument("--plan-budget", type=float, default=1.0, metavar="S",
                      help="most seconds the planner may think per shot (default 1)")
    play.add_argument("--deep-budget", type=float, default=5.0, metavar="S",
                      help="seconds for a second, deeper think when the quick plan found only "
                      "the naive shot or missed before (default 5; 0 = never)")
    play.add_argument("--dialect", choices=("aibirds", "sciencebirds"), default="aibirds")
    play.add_argument("--timeout", type=float, default=60.0, metavar="S",
                      help="seconds to wait for one reply (safe shots take ~15 s on real servers)")
    play.add_argument("--reconnect-tries", type=int, default=10, metavar="N",
                      help="reconnect attempts (backoff 0.5 s doubling to 30 s) before giving up")
    play.add_argument("--out", default=None, metavar="DIR",
                      help="records folder: shots.jsonl, events.jsonl, screenshots, overlays; "
                      "running again with the same DIR resumes")
    play.add_argument("--no-images", action="store_true", help="log shots without PNGs")
    play.add_argument("--json", action="store_true",
                      help="print the result as one JSON line (the last line of output)")
    play.set_defaults(func=_play)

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
    demo.add_argument("--out", default=None, metavar="DIR", help="also keep the records here")
    demo.add_argument("--json", action="store_true", help="print the result as one JSON line")
    demo.set_defaults(func=_demo)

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
        raise SystemExit(f"cornershot: --levels: {exc}") from None
    try:
        return PlayConfig(
            team_id=getattr(args, "team", 28888),
            levels=levels,
            max_attempts=args.max_attempts,
            time_limit_min=getattr(args, "time_limit", None),
            plan_budget_s=args.plan_budget,
            deep_budget_s=args.deep_budget,
            backoff=Backoff(max_tries=getattr(args, "reconnect_tries", 10)),
        )
    except ValueError as exc:
        raise SystemExit(f"cornershot: {exc}") from None


def _play(args: argparse.Namespace) -> int:
    from agent.report import report
    from agent.session import play_round
    from protocol.client import AgentClient

    config = _config(args)
    client = AgentClient(args.host, args.port, timeout=args.timeout, dialect=args.dialect)
    result = play_round(
        client, strategy=args.strategy, config=config, out=args.out,
        save_images=not args.no_images,
    )
    report(result, args.json)
    return result.exit_code


def _demo(args: argparse.Namespace) -> int:
    from agent.demo import run_demo

    config = _config(args)
    return run_demo(config, strategy=args.strategy, out=args.out, as_json=args.json)


def _replay(args: argparse.Namespace) -> int:
    from agent.replay import replay_folder

    return replay_folder(args.dir, out=args.out, strategy=args.strategy,
                         budget_s=args.plan_budget, stream=sys.stdout)
