"""``cornershot demo``: the whole agent against the built-in simulator, no game needed.

Starts ``protocol.server.GameServer`` with a ``simulator.backend.SimulatorBackend`` over the
bundled levels on a free 127.0.0.1 port, plays them through a real ``AgentClient`` (real
sockets, real protocol bytes), shows a progress bar on stderr and prints the result table.
The simulator's launch model (its default, or ``--launch-model``) is said on the first line
and given to the agent, so the agent aims with the physics it is played with.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from agent.config import PlayConfig
from agent.levels import select_levels
from agent.report import LevelStatus, report
from agent.session import play_round, simulator_model, simulator_server, stop_on_signals
from game.cli_support import RunFailed
from protocol.client import AgentClient
from simulator.levels import bundled_level_paths


def run_demo(
    config: PlayConfig,
    *,
    strategy: str = "full",
    out: str | Path | None = None,
    as_json: bool = False,
    sim_model: str | None = None,
    quiet: bool = False,
) -> int:
    """Play the bundled levels in-process; print the table (or one JSON line); exit code.

    ``sim_model`` the simulator's launch model (None: its default); the agent is given the
    same one. ``quiet`` no progress bar (:class:`agent.report.LevelStatus`)."""
    paths = list(bundled_level_paths())
    if not paths:
        raise RunFailed("no bundled levels", "expected simulator/data/levels/*.xml in the "
                        "installed package")
    model = simulator_model(sim_model)
    config = replace(config, launch_model=model.name)
    n_levels = len(select_levels(config.levels, len(paths)))
    start = time.monotonic()
    title = (f"cornershot demo ({strategy}) on {n_levels} bundled levels, simulator launch "
             f"model {model.name}")
    status = LevelStatus("cornershot demo", total=n_levels, desc="demo", quiet=quiet)
    with simulator_server(paths, launch_model=model) as server, status, stop_on_signals():
        host, port = server.address
        client = AgentClient(host, port, timeout=120.0)
        result = play_round(client, strategy=strategy, config=config, out=out,
                            on_level=status.on_level)
        status.finish()
    report(result, as_json, title=title)
    if not as_json:
        print(f"{time.monotonic() - start:.1f} s")
    return result.exit_code
