"""``cornershot.eval.report`` and ``chart_draw``: per-group figures, published tables, the
chart."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from cornershot.eval.chart_draw import OURS, THEIRS, draw_pass_rates
from cornershot.eval.report import (
    ALL,
    format_comparison,
    format_table,
    read_published,
    summarise,
)
from cornershot.eval.results import Row
from cornershot.eval.tasks import EvalError

FIXTURE = Path(__file__).resolve().parent.parent / "fixtures" / "phyq_published_pass_rates.csv"


def _row(level: str, group: str, strategy: str, won: bool, score: int, shots: int,
         median: float | None, error: str = "") -> Row:
    return Row(level, group, strategy, 0, won, score, shots, 1, median,
               None if median is None else 2 * median, 1.0, error, "ab")


ROWS = [
    _row("phyq/2_4_1_1.xml", "2.4", "full", True, 30_000, 1, 0.5),
    _row("phyq/2_4_3_1.xml", "2.4", "full", False, 0, 3, 0.7),
    _row("phyq/2_4_1_1.xml", "2.4", "naive", False, 0, 3, 0.1),
    _row("phyq/2_4_3_1.xml", "2.4", "naive", False, 0, 0, None, "time limit"),
    _row("phyq/1_1_1_1.xml", "1.1", "naive", True, 5_000, 1, 0.05),
]


def test_pass_rate_score_shots_and_decision_time_per_group_and_strategy() -> None:
    stats = {(s.group, s.strategy): s for s in summarise(ROWS, ["full", "naive"])}
    full = stats[("2.4", "full")]
    assert (full.tasks, full.passed, full.pass_rate, full.mean_score, full.mean_shots) == (
        2, 1, 0.5, 15_000, 2.0)
    assert full.decision_median_s == pytest.approx(0.6) and full.decision_max_s == 1.4
    naive = stats[("2.4", "naive")]
    assert (naive.passed, naive.failed, naive.decision_median_s) == (0, 1, 0.1)
    every = stats[(ALL, "naive")]
    assert (every.tasks, every.passed, every.failed) == (3, 1, 1)
    assert ("1.1", "full") not in stats
    order = [(s.group, s.strategy) for s in summarise(ROWS, ["full", "naive"])]
    assert order == [("1.1", "naive"), ("2.4", "full"), ("2.4", "naive"), (ALL, "full"),
                     (ALL, "naive")]
    table = format_table(summarise(ROWS, ["full", "naive"]))
    assert "| 2.4 | full | 2 | 1 | 0.500 | 15000 | 2.00 | 0.600 | 1.400 | 0 |" in table


def test_the_published_fixture_is_the_phyq_readme_table(shared_dir: Path) -> None:
    readme = (shared_dir / "levels" / "phyq" / "README.md").read_text(encoding="utf-8")
    head = next(line for line in readme.splitlines() if line.startswith("| scenario"))
    agents = [c.strip() for c in head.strip("|").split("|")][1:]
    table = {}
    for line in readme.splitlines():
        m = re.match(r"\| (\d\.\d) ([^|]+) \|(.*)\|$", line)
        if m:
            table[m.group(1)] = (m.group(2).strip(),
                                 [float(c) for c in m.group(3).split("|")])
    published = read_published(FIXTURE)
    assert list(published.agents) == agents and len(table) == 15
    for scenario, (name, values) in table.items():
        assert published.names[scenario] == name
        assert [published.rates[scenario][a] for a in agents] == values


def test_bad_published_files_name_the_line(tmp_path: Path) -> None:
    bad = tmp_path / "p.csv"
    bad.write_text("# a comment\nscenario,Human\n1.1,0.9\n1.2,1.5\n")
    with pytest.raises(EvalError, match=r"p.csv:4: expected pass rates in 0-1"):
        read_published(bad)
    bad.write_text("level,Human\n")
    with pytest.raises(EvalError, match="header starting with 'scenario'"):
        read_published(bad)
    with pytest.raises(EvalError, match="cannot read"):
        read_published(tmp_path / "missing.csv")


def test_comparison_puts_ours_next_to_the_published_agents() -> None:
    published = read_published(FIXTURE)
    text = format_comparison(summarise(ROWS, ["full", "naive"]), published)
    lines = text.splitlines()
    assert lines[0].startswith("| scenario | full (ours) | naive (ours) | Human |")
    assert "| 2.4 bouncing | 0.500 (1/2) | 0.000 (0/2) | 0.805 |" in text
    assert len(lines) == 4  # the header, its rule, 1.1 and 2.4: only scenarios we played


def test_the_chart_is_a_png_with_a_bar_per_strategy_and_agent(tmp_path: Path) -> None:
    stats = summarise(ROWS, ["full", "naive"])
    alone = draw_pass_rates(stats, tmp_path / "alone.png")
    beside = draw_pass_rates(stats, tmp_path / "beside.png", read_published(FIXTURE))
    assert alone is not None and beside is not None
    a, b = (np.asarray(Image.open(p).convert("RGB")) for p in (alone, beside))
    assert a.shape[2] == 3 and a.shape[0] > 200

    def has(img: np.ndarray, hex_colour: str) -> bool:
        rgb = [int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)]
        return bool((np.abs(img.astype(int) - rgb).sum(axis=2) <= 6).sum() > 50)

    # our two strategies' bars in both; the published agents' (olive: the second) only beside them
    assert all(has(img, c) for img in (a, b) for c in OURS[:2])
    assert has(b, THEIRS[1]) and not has(a, THEIRS[1])
