"""``cornershot demo``: the whole agent against the built-in simulator, no game needed.

Starts ``protocol.server.GameServer`` with a ``simulator.backend.SimulatorBackend`` over the
bundled levels on a free 127.0.0.1 port, plays them through a real ``AgentClient`` (real
sockets, real protocol bytes), shows a progress bar on stderr and prints the result table.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from tqdm import tqdm

from agent.config import PlayConfig
from agent.levels import LevelStats, select_levels
from agent.report import report
from agent.session import play_round, simulator_server
from protocol.client import AgentClient
from simulator.levels import bundled_level_paths


def run_demo(
    config: PlayConfig,
    *,
    strategy: str = "full",
    out: str | Path | None = None,
    as_json: bool = False,
) -> int:
    """Play the bundled levels in-process; print the table (or one JSON line); exit code."""
    paths = list(bundled_level_paths())
    if not paths:
        print("cornershot demo: no bundled levels in fixtures/levels", file=sys.stderr)
        return 1
    n_levels = len(select_levels(config.levels, len(paths)))
    done: set[int] = set()
    won: set[int] = set()
    start = time.monotonic()
    with simulator_server(paths) as server, tqdm(
        total=n_levels, desc="demo", unit="level", file=sys.stderr, leave=False
    ) as bar:

        def on_level(stats: LevelStats) -> None:
            if stats.won:
                won.add(stats.level)
            if not stats.open and stats.level not in done:
                done.add(stats.level)
                bar.update(1)
            bar.set_postfix(won=len(won), level=stats.level)

        host, port = server.address
        client = AgentClient(host, port, timeout=120.0)
        result = play_round(client, strategy=strategy, config=config, out=out,
                            on_level=on_level)
        bar.update(n_levels - bar.n)
    report(result, as_json, title=f"cornershot demo ({strategy}) on {n_levels} bundled levels")
    if not as_json:
        print(f"{time.monotonic() - start:.1f} s")
    return result.exit_code
