"""One round wired up: a client, a strategy and a records folder make an :class:`Agent`.

Shared by ``cornershot play``, ``cornershot demo``, ``cornershot bench agent`` and the
end-to-end tests, so they all play the same way. Also starts the offline simulator's protocol
server in-process (:func:`simulator_server`) for the demo, the benchmark and the tests.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from agent.config import PlayConfig, RoundResult
from agent.connection import GameClient
from agent.levels import LevelStats
from agent.loop import Agent
from agent.observe import See
from agent.records import ShotLog
from protocol.server import GameServer
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_levels
from strategy.policy import Policy, make_policy

__all__ = ["PlayConfig", "RoundResult", "bundled_levels", "play_round", "simulator_server"]

log = logging.getLogger(__name__)


def play_round(
    client: GameClient,
    *,
    strategy: str = "full",
    config: PlayConfig | None = None,
    out: str | Path | None = None,
    save_images: bool = True,
    on_level: Callable[[LevelStats], None] | None = None,
    see: See | None = None,
    policy: Policy | None = None,
) -> RoundResult:
    """Play a round on ``client`` (unconnected; the agent connects) and return the result.

    ``strategy`` "full" or "naive" picks the shot policy (:func:`strategy.policy.make_policy`)
    and the level order (the naive strategy uses the official naive agent's order); ``out`` the
    records folder (``None``: no files). ``see``/``policy`` override vision and the policy
    (tests).
    """
    config = config or PlayConfig()
    if strategy == "naive" and config.order == "gain":
        config = replace(config, order="naive")
    shot_log = None
    if out is not None:
        try:
            shot_log = ShotLog(out, save_images=save_images)
        except OSError as exc:  # playing matters more than the records: go on without them
            log.error("cannot write records to %s (%s); playing without records", out, exc)
    policy = policy or make_policy(strategy, seed=config.seed, deep_budget_s=config.deep_budget_s)
    agent = Agent(client, policy, see=see, config=config, shot_log=shot_log, on_level=on_level)
    return agent.play()


def bundled_levels(pattern: str = "*.xml") -> list[Path]:
    """The bundled level files (``fixtures/levels``) whose names match ``pattern``, sorted."""
    paths = [Path(p) for p in bundled_level_paths()]
    return sorted(p for p in paths if p.match(pattern))


def simulator_server(level_paths: Sequence[str | Path] | None = None,
                     **server_args: Any) -> GameServer:
    """A started ``protocol.server.GameServer`` on a free 127.0.0.1 port serving the simulator.

    ``level_paths`` default to every bundled level; ``server_args`` go to ``GameServer`` (e.g.
    ``time_limit_min``). Each connection gets a fresh ``SimulatorBackend``. Use as a context
    manager or call ``.stop()``; its port is ``.address[1]``.
    """
    paths = list(level_paths) if level_paths is not None else list(bundled_level_paths())
    levels = load_levels(paths)
    if not levels:
        raise FileNotFoundError(f"no level files to serve (looked at {paths or 'fixtures/levels'})")
    server = GameServer(lambda: SimulatorBackend(levels), port=0, **server_args)
    return server.start()
