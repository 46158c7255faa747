"""The round's result on the terminal: the per-level table, or one JSON line.

Shared by ``cornershot play`` and ``cornershot demo``.
"""

from __future__ import annotations

import json
import statistics
from typing import Any

from agent.config import RoundResult
from agent.records import ShotRecord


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


def median_by_level(records: list[ShotRecord]) -> dict[int, float]:
    """The median think time (vision + decision, seconds) of each level's shots."""
    by: dict[int, list[float]] = {}
    for rec in records:
        by.setdefault(rec.level, []).append(rec.vision_s + rec.decision_s)
    return {lv: statistics.median(v) for lv, v in by.items()}


def report(result: RoundResult, as_json: bool, title: str = "") -> None:
    """Print the result: one JSON line (``--json``), else the table and a summary line."""
    if as_json:
        print(json.dumps(result.to_json(), separators=(",", ":")))
        return
    if title:
        print(title)
    print(format_table(result.levels, median_by_level(result.records)))
    print(f"levels won {result.levels_won}/{len(result.levels)}, total score "
          f"{result.total_score}, stopped: {result.stop_reason}")
