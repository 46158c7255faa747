"""agent: full vs naive strategy on the bundled levels — levels won, score, decision times.

Both strategies play the same levels on the in-process simulator server (real sockets, a fresh
game per strategy), one after the other in this process. Reported per strategy: levels won
(all, and the behind-the-corner ``btc_*`` ones), total score, median and worst decision time
(vision + planning, per shot; "fresh": only shots planned afresh, not replayed from memory),
shots and wall time; then full/naive ratios. Targets: full wins
≥ 75 % of the btc levels, beats naive on total score, median decision ≤ 1 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--pattern", default="*.xml",
                        help="which bundled levels (a glob on the file name; default all)")
    parser.add_argument("--max-attempts", type=int, default=3, metavar="N")
    parser.add_argument("--plan-budget", type=float, default=1.0, metavar="S")
    parser.add_argument("--deep-budget", type=float, default=5.0, metavar="S")
    parser.add_argument("--strategies", default="full,naive")
    parser.add_argument("--json", action="store_true", help="one JSON line with every figure")


def _play(strategy: str, paths: list[Path], args: argparse.Namespace) -> dict[str, Any]:
    # imported here, not at the top: `cornershot --help` imports every bench module
    from agent.config import PlayConfig
    from agent.session import play_round, simulator_server
    from protocol.client import AgentClient

    config = PlayConfig(max_attempts=args.max_attempts, plan_budget_s=args.plan_budget,
                        deep_budget_s=args.deep_budget)
    start = time.monotonic()
    with simulator_server(paths) as server:
        host, port = server.address
        result = play_round(AgentClient(host, port, timeout=120.0), strategy=strategy,
                            config=config)
    wall = time.monotonic() - start
    names = {i + 1: p.name for i, p in enumerate(paths)}
    btc = [lv for lv in result.levels if names[lv["level"]].startswith("btc_")]
    think = result.decision_s or [float("nan")]
    # decisions that planned afresh (not a remembered shot, not a random exploration)
    fresh = [r.vision_s + r.decision_s for r in result.records
             if r.choice in ("quick", "deep", "fan")] or [float("nan")]
    methods: dict[str, int] = {}
    for lv in result.levels:
        if lv["won"] and lv["methods"]:
            methods[lv["methods"][-1]] = methods.get(lv["methods"][-1], 0) + 1
    # how each won level fell: the winning shot's attempt, choice and method
    how = {}
    for r in result.records:
        if r.state_after == "WON":
            how[names[r.level]] = f"attempt {r.attempt}, {r.choice}/{r.method}"
    return {
        "strategy": strategy,
        "levels": len(result.levels),
        "levels_won": result.levels_won,
        "btc_levels": len(btc),
        "btc_won": sum(1 for lv in btc if lv["won"]),
        "total_score": result.total_score,
        "shots": len(result.records),
        "median_decision_s": round(statistics.median(think), 3),
        "worst_decision_s": round(max(think), 3),
        "median_fresh_decision_s": round(statistics.median(fresh), 3),
        "wall_s": round(wall, 1),
        "solved_by": methods,
        "won": [names[lv["level"]] for lv in result.levels if lv["won"]],
        "won_how": how,
        "stop_reason": result.stop_reason,
    }


def run(args: argparse.Namespace) -> int:
    from agent.session import bundled_levels

    paths = bundled_levels(args.pattern)
    if not paths:
        print(f"bench agent: no bundled levels match {args.pattern!r}")
        return 1
    rows = [_play(s.strip(), paths, args) for s in args.strategies.split(",") if s.strip()]
    by = {r["strategy"]: r for r in rows}
    ratios: dict[str, Any] = {}
    if "full" in by and "naive" in by:
        full, naive = by["full"], by["naive"]
        ratios = {
            "score_full_over_naive": round(full["total_score"] / max(1, naive["total_score"]), 2),
            "won_full_minus_naive": full["levels_won"] - naive["levels_won"],
            "btc_win_rate_full": round(full["btc_won"] / max(1, full["btc_levels"]), 2),
            "btc_win_rate_naive": round(naive["btc_won"] / max(1, naive["btc_levels"]), 2),
        }
    if args.json:
        print(json.dumps({"rows": rows, "ratios": ratios}, separators=(",", ":")))
        return 0
    print(f"bench agent: {len(paths)} bundled levels, max {args.max_attempts} attempts, "
          f"plan budget {args.plan_budget} s, deep budget {args.deep_budget} s")
    head = (f"{'strategy':<8} {'won':>7} {'btc won':>8} {'score':>8} {'shots':>6} "
            f"{'median s':>9} {'fresh s':>8} {'worst s':>8} {'wall s':>7}  solved by")
    print(head)
    for r in rows:
        print(f"{r['strategy']:<8} {r['levels_won']:>3}/{r['levels']:<3} "
              f"{r['btc_won']:>4}/{r['btc_levels']:<3} {r['total_score']:>8} {r['shots']:>6} "
              f"{r['median_decision_s']:>9.3f} {r['median_fresh_decision_s']:>8.3f} "
              f"{r['worst_decision_s']:>8.3f} {r['wall_s']:>7.1f}"
              f"  {r['solved_by']}")
    for r in rows:
        for name in sorted(r["won_how"]):
            print(f"  {r['strategy']:<6} {name:<24} won: {r['won_how'][name]}")
    for key, value in ratios.items():
        print(f"{key}: {value}")
    return 0
