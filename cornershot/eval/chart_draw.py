"""The PNG bar chart of a run: pass rate per group (Phy-Q scenario) per strategy, next to the
published agents' pass rates where a published table is given.

Drawn with matplotlib (extra ``eval``: ``pip install 'cornershot[eval]'``) through its Agg
canvas, without pyplot's global state. Without matplotlib :func:`draw_pass_rates` returns
None and the run says so in one line; every other output is written all the same.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib.util import find_spec
from pathlib import Path

from cornershot.eval.report import ALL, GroupStat, Published, group_order, strategies_of

#: Our strategies in strong colours, the published agents in muted hatched ones.
OURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")
THEIRS = ("#7f7f7f", "#bcbd22", "#17becf", "#8c564b", "#e377c2", "#c7c7c7", "#aec7e8")
#: The height of a bar with no figure (a strategy not played on a group): none is drawn.
NONE = float("nan")


def draw_pass_rates(stats: Sequence[GroupStat], path: str | Path,
                    published: Published | None = None) -> Path | None:
    """Write the chart to ``path`` (PNG); None when matplotlib is not installed."""
    if find_spec("matplotlib") is None:
        return None
    # optional dependency (extra "eval"), and the CLI's start-up: imported only to draw
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    groups = sorted({s.group for s in stats if s.group != ALL}, key=group_order)
    strategies = strategies_of(stats)
    ours = {(s.group, s.strategy): s.pass_rate for s in stats}
    series: list[tuple[str, list[float], str, str]] = [
        (f"{st} (ours)", [ours.get((g, st), NONE) for g in groups], OURS[i % len(OURS)], "")
        for i, st in enumerate(strategies)]
    if published is not None and any(g in published.rates for g in groups):
        for i, agent in enumerate(published.agents):
            values = [published.rates.get(g, {}).get(agent, NONE) for g in groups]
            series.append((agent, values, THEIRS[i % len(THEIRS)], "//"))
    n = len(series)
    fig = Figure(figsize=(min(18.0, max(8.0, 1.5 + len(groups) * (0.12 * n + 0.3))), 6.0),
                 dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / n
    for k, (label, values, colour, hatch) in enumerate(series):
        xs = [g + (k - (n - 1) / 2) * width for g in range(len(groups))]
        ax.bar(xs, values, width, label=label, color=colour, hatch=hatch,
               edgecolor="white" if hatch else colour, linewidth=0.5)
    names = published.names if published is not None else {}
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels([f"{g} {names.get(g, '')}".strip() for g in groups], rotation=35,
                       ha="right", fontsize=8)
    ax.set_ylim(0.0, 1.3)  # the legend sits above the bars
    ax.set_yticks([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_ylabel("pass rate")
    ax.set_title("Pass rate per group" + (" next to the published agents"
                                          if n > len(strategies) else ""))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=min(n, 4), loc="upper center", frameon=False)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    return out
