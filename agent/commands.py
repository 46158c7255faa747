"""The agent's sub-commands: ``cornershot play``, ``cornershot demo``, ``cornershot replay``.

Registered by ``agent/cli.py``; heavy modules are imported inside the handlers so that
``cornershot --help`` stays fast. ``play`` reads its defaults for host, port and team from the
environment (``CORNERSHOT_HOST``, ``CORNERSHOT_PORT``, ``CORNERSHOT_TEAM``), which is how the
Docker image is pointed at a server.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any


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


# --- output ---------------------------------------------------------------------------------
def format_table(levels: list[dict[str, Any]], decision_by_level: dict[int, float]) -> str:
    """The demo/play table: level, won, score, shots, solving method, median think time.

    >>> print(format_table([{"level": 1, "won": True, "score": 30000, "shots": 2,
    ...                      "methods": ["direct", "rebound"]}], {1: 0.42}))
    level  won    score  shots  solved by  think s
        1  yes    30000      2  rebound       0.42
    """
    head = f"{'level':>5}  {'won':<3}  {'score':>7}  {'shots':>5}  {'solved by':<9}  {'think s':>7}"
    rows = [head]
    for lv in levels:
        solved = lv["methods"][-1] if lv["won"] and lv["methods"] else "-"
        think = decision_by_level.get(lv["level"])
        rows.append(
            f"{lv['level']:>5}  {'yes' if lv['won'] else 'no':<3}  {lv['score']:>7}  "
            f"{lv['shots']:>5}  {solved:<9}  {'-' if think is None else f'{think:.2f}':>7}"
        )
    return "\n".join(rows)


def _median_by_level(records: list[Any]) -> dict[int, float]:
    import statistics

    by: dict[int, list[float]] = {}
    for rec in records:
        by.setdefault(rec.level, []).append(rec.vision_s + rec.decision_s)
    return {lv: statistics.median(v) for lv, v in by.items()}


def _report(result: Any, as_json: bool, title: str = "") -> None:
    if as_json:
        print(json.dumps(result.to_json(), separators=(",", ":")))
        return
    if title:
        print(title)
    print(format_table(result.levels, _median_by_level(result.records)))
    print(
        f"levels won {result.levels_won}/{len(result.levels)}, total score {result.total_score}, "
        f"stopped: {result.stop_reason}"
    )


# --- handlers -------------------------------------------------------------------------------
def _config(args: argparse.Namespace, **extra: Any):
    from agent.levels import LevelSpecError, parse_level_spec
    from agent.loop import PlayConfig
    from agent.reconnect import Backoff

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
            **extra,
        )
    except ValueError as exc:
        raise SystemExit(f"cornershot: {exc}") from None


def _play(args: argparse.Namespace) -> int:
    from agent.session import play_round
    from protocol.client import AgentClient

    config = _config(args)
    client = AgentClient(args.host, args.port, timeout=args.timeout, dialect=args.dialect)
    result = play_round(
        client, strategy=args.strategy, config=config, out=args.out,
        save_images=not args.no_images,
    )
    _report(result, args.json)
    return result.exit_code


def _demo(args: argparse.Namespace) -> int:
    from agent.demo import run_demo

    config = _config(args)
    return run_demo(config, strategy=args.strategy, out=args.out, as_json=args.json)


def _replay(args: argparse.Namespace) -> int:
    from agent.replay import replay_folder

    return replay_folder(args.dir, out=args.out, strategy=args.strategy,
                         budget_s=args.plan_budget, stream=sys.stdout)
