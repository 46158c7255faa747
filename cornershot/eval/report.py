"""A run's results per group: pass rate, mean score, shots, decision time; published figures.

:func:`summarise` turns rows (the last of each task) into one :class:`GroupStat` per (group,
strategy) plus an ``all`` line per strategy; :func:`format_table` prints them as a Markdown
table. A failed task counts as not passed (and is counted in ``failed``); its score and
shots count as what it reached before it failed.

Published figures (``--published FILE``) are a CSV with a ``scenario`` column (the group,
e.g. ``2.4``), an optional ``name`` column, and one column of pass rates (0–1) per agent;
lines starting with ``#`` are comments. ``fixtures/phyq_published_pass_rates.csv`` is the
Phy-Q paper's table in this form.
"""

from __future__ import annotations

import csv
import io
import math
import re
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from cornershot.eval.results import Row
from cornershot.eval.tasks import EvalError

ALL = "all"


@dataclass(frozen=True)
class GroupStat:
    """One (group, strategy): ``tasks`` played, ``passed`` won, ``failed`` with an error; mean
    score and shots per task; the median of the tasks' median decision times and the worst
    decision (seconds; None without shots)."""

    group: str
    strategy: str
    tasks: int
    passed: int
    failed: int
    mean_score: float
    mean_shots: float
    decision_median_s: float | None
    decision_max_s: float | None

    @property
    def pass_rate(self) -> float:
        return self.passed / self.tasks if self.tasks else 0.0


def group_order(group: str) -> tuple:
    """Sort key: numbered groups (Phy-Q ``1.1`` … ``3.9``) by number, then the others by
    name, ``all`` last.

    >>> sorted(["levels", "3.10", "3.9", "all", "1.1"], key=group_order)
    ['1.1', '3.9', '3.10', 'levels', 'all']
    """
    if group == ALL:
        return (2,)
    if re.fullmatch(r"\d+(\.\d+)*", group):
        return (0, tuple(int(p) for p in group.split(".")))
    return (1, group)


def _stat(group: str, strategy: str, rows: Sequence[Row]) -> GroupStat:
    medians = [r.decision_median_s for r in rows if r.decision_median_s is not None]
    worst = [r.decision_max_s for r in rows if r.decision_max_s is not None]
    return GroupStat(
        group, strategy, len(rows), sum(r.won for r in rows), sum(r.failed for r in rows),
        statistics.fmean(r.score for r in rows), statistics.fmean(r.shots for r in rows),
        statistics.median(medians) if medians else None, max(worst) if worst else None)


def summarise(rows: Iterable[Row], strategies: Sequence[str] = ()) -> list[GroupStat]:
    """One stat per (group, strategy) — groups in :func:`group_order`, strategies in the
    order of ``strategies`` (then any others by name) — and an ``all`` line per strategy."""
    rows = list(rows)
    order = list(dict.fromkeys([*strategies, *sorted({r.strategy for r in rows})]))
    groups = sorted({r.group for r in rows}, key=group_order)
    out = []
    for group in [*groups, ALL]:
        for strategy in order:
            mine = [r for r in rows if r.strategy == strategy and group in (ALL, r.group)]
            if mine:
                out.append(_stat(group, strategy, mine))
    return out


def _num(value: float | None, digits: int) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def format_table(stats: Sequence[GroupStat]) -> str:
    """The stats as a Markdown table (one line per group and strategy)."""
    lines = ["| group | strategy | tasks | passed | pass rate | mean score | mean shots | "
             "decision median s | decision max s | failed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s in stats:
        group = f"**{s.group}**" if s.group == ALL else s.group
        lines.append(f"| {group} | {s.strategy} | {s.tasks} | {s.passed} | {s.pass_rate:.3f} | "
                     f"{s.mean_score:.0f} | {s.mean_shots:.2f} | {_num(s.decision_median_s, 3)} "
                     f"| {_num(s.decision_max_s, 3)} | {s.failed} |")
    return "\n".join(lines)


@dataclass(frozen=True)
class Published:
    """Published pass rates: ``agents`` in the file's column order, ``rates[group][agent]``
    in 0–1, ``names[group]`` the scenario's name ("" when the file has none)."""

    agents: tuple[str, ...]
    rates: dict[str, dict[str, float]]
    names: dict[str, str]


def read_published(path: str | Path) -> Published:
    """Read a published-figures CSV (module docstring); :class:`EvalError` naming the file and
    line of the first problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise EvalError(f"--published {path}: cannot read ({exc})") from None
    lines = [(n, line) for n, line in enumerate(text.splitlines(), 1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise EvalError(f"--published {path}: no header line")
    rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines))))
    header = [h.strip() for h in rows[0]]
    if not header or header[0] != "scenario":
        raise EvalError(f"{path}:{lines[0][0]}: expected a header starting with 'scenario', "
                        f"got {','.join(header)[:60]!r}")
    named = len(header) > 1 and header[1] == "name"
    agents = tuple(header[2 if named else 1:])
    if not agents:
        raise EvalError(f"{path}:{lines[0][0]}: expected one column per agent after scenario")
    rates: dict[str, dict[str, float]] = {}
    names: dict[str, str] = {}
    for (n, _), row in zip(lines[1:], rows[1:]):
        if len(row) != len(header):
            raise EvalError(f"{path}:{n}: expected {len(header)} fields, got {len(row)}")
        group = row[0].strip()
        values = row[2 if named else 1:]
        try:
            got = {a: float(v) for a, v in zip(agents, values)}
        except ValueError:
            raise EvalError(f"{path}:{n}: expected pass rates (numbers 0-1)") from None
        if not all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in got.values()):
            raise EvalError(f"{path}:{n}: expected pass rates in 0-1, got {values}")
        rates[group] = got
        names[group] = row[1].strip() if named else ""
    return Published(agents, rates, names)


def strategies_of(stats: Sequence[GroupStat]) -> list[str]:
    """The strategies of ``stats`` in their order (that of the ``all`` lines)."""
    return list(dict.fromkeys(s.strategy for s in sorted(stats, key=lambda s: s.group != ALL)))


def format_comparison(stats: Sequence[GroupStat], published: Published) -> str:
    """Pass rate per published scenario: ours per strategy next to the published agents."""
    ours = {(s.group, s.strategy): s for s in stats}
    strategies = strategies_of(stats)
    groups = [g for g in sorted(published.rates, key=group_order)
              if any((g, st) in ours for st in strategies)]
    head = ["scenario", *(f"{st} (ours)" for st in strategies), *published.agents]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in groups:
        label = f"{g} {published.names.get(g, '')}".strip()
        cells = [label]
        for st in strategies:
            s = ours.get((g, st))
            cells.append("–" if s is None else f"{s.pass_rate:.3f} ({s.passed}/{s.tasks})")
        cells += [f"{published.rates[g][a]:.3f}" for a in published.agents]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
