"""One round wired up: a client, a strategy and a records folder make an :class:`Agent`.

Shared by ``cornershot play``, ``cornershot demo``, ``cornershot bench agent`` and the
end-to-end tests, so they all play the same way. Also starts the offline simulator's protocol
server in-process (:func:`simulator_server`) for the demo, the benchmark and the tests, and
turns SIGTERM into the same orderly stop as Ctrl-C (:func:`stop_on_signals`).
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from types import FrameType
from typing import Any

from agent.config import PlayConfig, RoundResult
from agent.connection import GameClient
from agent.files import FolderLocked, RecordsError
from agent.levels import LevelStats
from agent.loop import Agent, Interrupted, note_signal
from agent.observe import See
from agent.records import ShotLog
from game.launch import LaunchModel, get_model, pick_model
from protocol.server import GameServer
from simulator.backend import SimulatorBackend
from simulator.launch import resolve_model
from simulator.levels import bundled_level_paths, load_levels
from strategy.physics.think import ThinkConfig
from strategy.policy import Policy, make_policy

__all__ = ["PlayConfig", "RoundResult", "bundled_levels", "play_round", "simulator_model",
           "simulator_server", "stop_on_signals"]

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
    (tests). A records folder that another run holds, or that cannot be created, is not
    played into: the result has exit code 2 and says why (nothing was played).
    """
    config = config or PlayConfig()
    if strategy == "naive" and config.order == "gain":
        config = replace(config, order="naive")
    shot_log = None
    if out is not None:
        try:
            shot_log = ShotLog(out, save_images=save_images)
        except (FolderLocked, RecordsError) as exc:  # asked for records it cannot keep
            log.error("%s", exc)
            return RoundResult(levels=[], stop_reason=str(exc), exit_code=2, decision_s=[],
                               seconds=0.0, records=[])
    own_policy = policy is None
    if policy is None:
        model = (get_model(config.launch_model) if config.launch_model
                 else pick_model(str(client.dialect))[0])  # the agent refines it as it plays
        think = ThinkConfig(think_seconds=config.think_seconds,
                            think_workers=config.think_workers)
        policy = make_policy(strategy, seed=config.seed, model=model, think=think,
                             deep_budget_s=config.deep_budget_s)
    agent = Agent(client, policy, see=see, config=config, shot_log=shot_log, on_level=on_level)
    try:
        return agent.play()
    finally:
        if own_policy:
            policy.close()  # its rollout workers


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """While inside: SIGTERM raises :class:`agent.loop.Interrupted` like Ctrl-C raises
    ``KeyboardInterrupt``, so ``kill`` and ``docker stop`` end a round in order (summary
    written, exit code 143). A second SIGTERM while the round is being wrapped up is ignored
    (SIGKILL still ends it). Only the main thread can take signals: elsewhere this does
    nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = False

    def on_signal(signum: int, frame: FrameType | None) -> None:
        nonlocal fired
        if not fired:
            fired = True
            note_signal(signum)  # raised again by the loop if a C callback drops this one
            raise Interrupted(signum)

    previous = signal.signal(signal.SIGTERM, on_signal)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def bundled_levels(pattern: str = "*.xml") -> list[Path]:
    """The bundled level files (``fixtures/levels``) whose names match ``pattern``, sorted."""
    paths = [Path(p) for p in bundled_level_paths()]
    return sorted(p for p in paths if p.match(pattern))


def simulator_model(launch_model: str | LaunchModel | None = None) -> LaunchModel:
    """The launch model the simulator flies birds with: ``launch_model`` (a name or a model),
    or the simulator's default (:data:`simulator.launch.DEFAULT_LAUNCH_MODEL`, Science Birds).
    In-process runners pass this same model to the agent (``PlayConfig(launch_model=….name)``):
    an agent left to pick its own would take the 2014 model for the ``aibirds`` dialect until
    its first flight's fit says otherwise."""
    return resolve_model(launch_model)


def simulator_server(level_paths: Sequence[str | Path] | None = None, *,
                     launch_model: str | LaunchModel | None = None,
                     **server_args: Any) -> GameServer:
    """A started ``protocol.server.GameServer`` on a free 127.0.0.1 port serving the simulator.

    ``level_paths`` default to every bundled level; ``launch_model`` the model birds fly with
    (default: the simulator's, :func:`simulator_model`); ``server_args`` go to ``GameServer``
    (e.g. ``time_limit_min``). Each connection gets a fresh ``SimulatorBackend``. Use as a
    context manager or call ``.stop()``; its port is ``.address[1]``.
    """
    paths = list(level_paths) if level_paths is not None else list(bundled_level_paths())
    levels = load_levels(paths)
    if not levels:
        raise FileNotFoundError(
            f"no level files to serve (looked at {paths or 'the bundled levels'})")
    model = simulator_model(launch_model)
    server = GameServer(lambda: SimulatorBackend(levels, launch_model=model), port=0,
                        **server_args)
    log.info("the simulator flies birds with the %s launch model", model.name)
    return server.start()
