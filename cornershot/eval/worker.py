"""One task played: a fresh in-process game, the agent, a :class:`~cornershot.eval.results.Row`.

:func:`run_task` is what every executor runs (a local pool process, a Ray worker, this
process). The game is a :class:`simulator.backend.SimulatorBackend` over the task's one level
behind a :class:`protocol.local.LocalClient` — the same replies as ``cornershot serve`` gives
over a socket, without the socket — and the agent is :func:`agent.session.play_round`, so a
task plays exactly as ``cornershot play`` against ``cornershot serve`` on that level. Two
differences, neither of which changes a result: the agent does not wait between its polls
for the scene to settle (the simulator answers a safe shot once the world is at rest, so the
two screenshots agree at once), and it keeps no records folder.

Nothing here raises: a task whose level is broken, whose game or agent raises, or that passes
its time limit (``Settings.task_timeout_s``, wall seconds, checked by the game at each of the
agent's requests: :class:`TimedBackend`) comes back as a failed row with the error.
"""

from __future__ import annotations

import logging
import signal
import statistics
import time
from typing import Any

import cv2
import numpy as np

from agent.config import PlayConfig, RoundResult
from agent.levels import LevelStats
from agent.loop import Interrupted
from agent.session import play_round
from cornershot.eval.results import Row
from cornershot.eval.tasks import Task
from protocol.backend import Shot
from protocol.gamestate import GameState
from protocol.local import LocalClient
from simulator.backend import SimulatorBackend

log = logging.getLogger(__name__)


class TaskTimeout(BaseException):
    """A task's time limit passed. A ``BaseException``, like ``KeyboardInterrupt``: the
    agent's resilience boundaries catch ``Exception`` and must not turn this into a fallback."""


def init_worker(log_level: int = logging.WARNING, ignore_sigint: bool = True) -> None:
    """Set up a worker process: its log level, OpenCV on one thread (every worker is one task
    on one core; OpenCV's own pool per worker would oversubscribe the cores), and Ctrl-C left
    to the parent where ``ignore_sigint`` (a local pool's workers: the parent stops the pool;
    a worker's agent would record its task as interrupted; Ray handles its own)."""
    if ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    logging.basicConfig(level=log_level,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.getLogger().setLevel(log_level)
    cv2.setNumThreads(1)


class TimedBackend(SimulatorBackend):
    """The task's game, which ends the task once its wall-time ``deadline``
    (``time.monotonic()``) has passed: every screenshot, state poll and shot checks it first
    and raises :class:`TaskTimeout`. The agent asks for one of these between any two steps of
    its work, so the limit holds without signals (an exception raised by a ``SIGALRM`` handler
    inside pymunk's C callbacks would be dropped) and on any thread (Ray's too); a single
    call that never returns is the local pool's to kill."""

    def __init__(self, *args: Any, deadline: float, limit_s: float, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.deadline, self.limit_s = deadline, limit_s

    def _check(self) -> None:
        if time.monotonic() > self.deadline:
            raise TaskTimeout(f"time limit: the task ran more than {self.limit_s:g} s")

    def screenshot(self) -> np.ndarray:
        self._check()
        return super().screenshot()

    def state(self) -> GameState:
        self._check()
        return super().state()

    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        self._check()
        return super().shoot(shot, fast)


def play_config(task: Task) -> PlayConfig:
    """The agent's configuration for ``task``: its settings and seed, no wait between polls,
    and the physics think in the agent's own process (``think_workers=1``: the evaluation
    already runs one task per core; rollout processes of their own would oversubscribe). The
    agent picks the launch model as ``play`` does against ``cornershot serve`` (the server
    answers ground truth: Science Birds), so a task's row is that game's."""
    s = task.settings
    return PlayConfig(max_attempts=s.attempts, plan_budget_s=s.plan_budget_s,
                      deep_budget_s=s.deep_budget_s, think_seconds=s.think_seconds,
                      think_workers=1, seed=task.seed, settle_poll_s=0.0, strict=s.strict)


def run_task(task: Task) -> Row:
    """Play ``task`` and return its row (a failed row instead of raising; module docstring)."""
    start = time.monotonic()
    if task.error:
        return Row.failure(task, task.error)
    if task.parsed is None:
        return Row.failure(task, "the task's level was not loaded (cornershot.eval.tasks."
                           "load_tasks)")
    seen: list[LevelStats] = []
    try:
        result = _play(task, seen, start)
    except TaskTimeout as exc:
        return _partial(task, seen, str(exc), time.monotonic() - start)
    except Exception as exc:  # the task's boundary: one failed row, the run goes on
        log.debug("task %s failed", task.key, exc_info=True)
        return _partial(task, seen, f"{type(exc).__name__}: {exc}", time.monotonic() - start)
    if result.stop_reason == "interrupted":  # the agent caught Ctrl-C/SIGTERM: stop the run
        raise Interrupted(result.exit_code - 128)
    return _row(task, result, seen, time.monotonic() - start)


def _play(task: Task, seen: list[LevelStats], start: float) -> RoundResult:
    assert task.parsed is not None  # run_task checked
    levels = [task.parsed]
    s = task.settings
    client = LocalClient(lambda: TimedBackend(
        levels, noise_seed=task.seed, launch_model=s.launch_model, perturb=s.perturb,
        seed=task.seed, deadline=start + s.task_timeout_s, limit_s=s.task_timeout_s))

    def keep(stats: LevelStats) -> None:
        if not seen:
            seen.append(stats)

    return play_round(client, strategy=task.strategy, config=play_config(task), out=None,
                      save_images=False, on_level=keep)


def _row(task: Task, result: RoundResult, seen: list[LevelStats], seconds: float) -> Row:
    if not result.levels:
        return _partial(task, seen, f"the agent played no level ({result.stop_reason})",
                        seconds)
    level = result.levels[0]
    error = "" if result.exit_code == 0 else f"the agent stopped: {result.stop_reason}"
    times = result.decision_s
    return Row(task.level, task.group, task.strategy, task.seed, bool(level["won"]) and not error,
               int(level["score"]), int(level["shots"]), seen[0].attempts if seen else 0,
               round(statistics.median(times), 4) if times else None,
               round(max(times), 4) if times else None, round(seconds, 3), error, task.sha)


def _partial(task: Task, seen: list[LevelStats], error: str, seconds: float) -> Row:
    """A failed row, with what was played before it failed."""
    row = Row.failure(task, error, seconds)
    if not seen:
        return row
    st = seen[0]
    times = st.decision_s
    return Row(row.level, row.group, row.strategy, row.seed, False, st.score, st.shots,
               st.attempts, round(statistics.median(times), 4) if times else None,
               round(max(times), 4) if times else None, row.seconds, error, row.level_sha)
