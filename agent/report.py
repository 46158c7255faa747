"""The round on the terminal: a status line per level while it plays, then the per-level
table or one JSON line.

Shared by ``cornershot play`` and ``cornershot demo``. The live status
(:class:`LevelStatus`) is a progress bar on stderr when stderr is a terminal, else one line
per finished level (what a competition log keeps); ``-q`` silences both.
"""

from __future__ import annotations

import json
import statistics
from types import TracebackType
from typing import Any

from agent.config import RoundResult
from agent.levels import LevelStats
from agent.records import ShotRecord
from game.cli_support import bars_enabled, progress, say, show_info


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
    if result.levels:
        print(format_table(result.levels, median_by_level(result.records)))
    else:
        print("no level was played")
    print(f"levels won {result.levels_won}/{len(result.levels)}, total score "
          f"{result.total_score}, stopped: {result.stop_reason}")


class LevelStatus:
    """The live status of a round: ``on_level`` (the agent's callback) moves a bar over the
    levels, or says each finished level in one line when there is no bar; the connection's
    reconnect attempts (its INFO lines) are said as they happen, also without ``-v``.

    Use as a context manager; ``total`` the levels to play when known (the demo), else None.
    """

    def __init__(self, prog: str, *, total: int | None = None, desc: str = "levels",
                 quiet: bool = False) -> None:
        self.prog, self.total, self.desc, self.quiet = prog, total, desc, quiet
        self.done: set[int] = set()
        self.won: set[int] = set()
        self._bar: Any = None
        self._bar_cm: Any = None

    def __enter__(self) -> LevelStatus:
        if not self.quiet:
            show_info("agent.connection")
            self._bar_cm = progress(self.total, desc=self.desc, unit="level")
            self._bar = self._bar_cm.__enter__()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._bar_cm is not None:
            self._bar_cm.__exit__(kind, exc, tb)

    def on_level(self, stats: LevelStats) -> None:
        """The agent's ``on_level`` callback: after every attempt of ``stats.level``."""
        if stats.won:
            self.won.add(stats.level)
        if self._bar is None:
            return
        if not stats.open and stats.level not in self.done:
            self.done.add(stats.level)
            self._bar.update(1)
            if not bars_enabled():
                say(self.prog, f"level {stats.level} {'won' if stats.won else 'left'}: score "
                    f"{stats.score}, {stats.shots} shot(s), {stats.attempts} attempt(s) "
                    f"({len(self.won)} won so far)")
        self._bar.set_postfix(level=stats.level, won=len(self.won))

    def finish(self) -> None:
        """Fill the bar (levels the round did not reach count as done)."""
        if self._bar is not None and self.total is not None:
            self._bar.update(max(0, self.total - self._bar.n))
