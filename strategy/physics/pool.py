"""Rollouts on every core: a process pool started once per game, each worker holding the worlds.

:class:`RolloutPool` with ``workers == 1`` flies everything in the calling process. With more,
it starts that many worker processes (``spawn``: no state forked from a threaded agent) the
first time a decision needs them and keeps them for the game. :meth:`RolloutPool.open` sends
each worker the decision's sight, model and seed once; every worker builds and settles the
same worlds from them (the simulator is deterministic), so a rollout's outcome does not depend
on which worker flew it. Candidates are dealt round-robin, results put back in order.

A broken worker (it died, its pipe broke, it raised, or it did not answer within
:data:`WORKER_TIMEOUT_S` — a safety net only) is replaced by a fresh one, which gets the
decision again and its unanswered candidates; a candidate that fails twice is flown in the
calling process. The shot is always chosen.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

from game.launch.base import LaunchModel
from simulator.levels import Level
from simulator.world import World
from strategy.physics.candidates import candidates, sweep_angles, targets_of
from strategy.physics.rollout import DEFAULT_RANGES, Candidate, Outcome, Ranges, Rollouts
from strategy.physics.sight import Sight
from strategy.physics.truth import level_now

log = logging.getLogger(__name__)

#: A worker that does not answer one batch within this many seconds is replaced (safety net).
WORKER_TIMEOUT_S = 60.0
#: The look-ahead's sweep of the next bird's launch angles: a coarse step (degrees).
LOOKAHEAD_SWEEP_STEP_DEG = 10.0


def _worker(conn: Connection) -> None:
    """A worker process: ("open", sight, model, seed, ranges) then ("fly", [(i, cand, k)…]) batches
    answered with [(i, outcome)…]; ("crash",) exits at once (tests); None ends it."""
    rollouts: Rollouts | None = None
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        if msg[0] == "crash":
            raise SystemExit(3)
        if msg[0] == "open":
            rollouts = Rollouts(msg[1], msg[2], seed=msg[3], ranges=msg[4])
            continue
        if rollouts is None:
            conn.send(("error", "fly before open"))
            continue
        try:
            conn.send(("ok", [(i, rollouts.fly(c, k)) for i, c, k in msg[1]]))
        except Exception as exc:  # noqa: BLE001 - reported back, the parent flies it itself
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


class _Proc:
    """One worker process and the parent's end of its pipe."""

    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child,), daemon=True)
        self.proc.start()
        child.close()

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except (OSError, ValueError):
            pass
        self.proc.join(timeout=2.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(timeout=2.0)
        self.conn.close()


class Job:
    """One decision's rollouts: the sight's worlds here (for targets, look-ahead, fallbacks)
    and in the workers."""

    def __init__(self, pool: RolloutPool, sight: Sight, model: LaunchModel, seed: int,
                 ranges: Ranges = DEFAULT_RANGES) -> None:
        self.pool = pool
        self.sight = sight
        self.model = model
        self.seed = seed
        self.ranges = ranges
        self.local = Rollouts(sight, model, seed=seed, ranges=ranges)
        self.replaced = 0

    def nominal_world(self) -> World:
        return self.local.world(0)[0]

    def fly_many(self, cands: Sequence[Candidate], k: int, deadline: float,
                 clock: Callable[[], float]) -> list[Outcome]:
        """The outcomes of ``cands`` in variant ``k``, in order (none started past
        ``deadline``: the rest are cut off and the list is shorter)."""
        if not cands:
            return []
        if self.pool.workers == 1:
            out: list[Outcome] = []
            for c in cands:
                if clock() > deadline:
                    log.warning("think budget's safety net: %d rollouts not flown",
                                len(cands) - len(out))
                    break
                out.append(self.local.fly(c, k))
            return out
        return self.pool.fly(self, cands, k)

    def after(self, cand: Candidate) -> Level | None:
        """The nominal world after ``cand`` (as a level), or None when it wins or no bird is
        left (one more rollout, counted)."""
        _, world = self.local.fly_world(cand, 0)
        if world is None or world.pigs_left == 0:
            return None
        return level_now(world)

    def follow(self, sight: Sight, model: LaunchModel, n: int, deadline: float) -> float:
        """The best nominal value of the next bird's first ``n`` candidates in ``sight``."""
        roll = Rollouts(sight, model, seed=self.seed)
        world = roll.world(0)[0]
        cands = candidates(model, sight.sling, sight.bird, targets_of(world, sight.camera),
                           sweep=sweep_angles(model, sight.sling, world, sight.camera,
                                              LOOKAHEAD_SWEEP_STEP_DEG))[:n]
        return max((roll.fly(c, 0).value for c in cands), default=0.0)


class RolloutPool:
    """``workers`` rollout processes (1: none, in-process); see the module docstring."""

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ValueError(f"expected at least 1 worker, got {workers}")
        self.workers = workers
        self._ctx = mp.get_context("spawn")
        self._procs: list[_Proc] = []
        self._job: Job | None = None
        self.replaced = 0

    def open(self, sight: Sight, model: LaunchModel, seed: int,
             ranges: Ranges = DEFAULT_RANGES) -> Job:
        """A decision's job; the workers get the sight (started on first use)."""
        job = Job(self, sight, model, seed, ranges)
        self._job = job
        if self.workers > 1:
            while len(self._procs) < self.workers:
                self._procs.append(_Proc(self._ctx))
            for i in range(len(self._procs)):
                self._send_open(i, job)
        return job

    def _send_open(self, i: int, job: Job) -> None:
        try:
            self._procs[i].conn.send(("open", job.sight, job.model, job.seed, job.ranges))
        except (OSError, ValueError):
            self._replace(i, job, "its pipe broke")

    def _replace(self, i: int, job: Job, why: str) -> None:
        log.warning("rollout worker %d broken (%s): replaced", i, why)
        self.replaced += 1
        job.replaced += 1
        old = self._procs[i]
        try:
            old.proc.kill()
        except (OSError, ValueError):
            pass
        old.proc.join(timeout=2.0)
        self._procs[i] = _Proc(self._ctx)
        self._procs[i].conn.send(("open", job.sight, job.model, job.seed, job.ranges))

    def _ask(self, i: int, batch: list[tuple[int, Candidate, int]]) -> list[tuple[int, Outcome]]:
        """Send one batch to worker ``i`` and wait for its answer; raises on any breakage."""
        proc = self._procs[i]
        proc.conn.send(("fly", batch))
        if not proc.conn.poll(WORKER_TIMEOUT_S):
            raise TimeoutError(f"no answer in {WORKER_TIMEOUT_S:.0f} s")
        status, payload = proc.conn.recv()
        if status != "ok":
            raise RuntimeError(str(payload))
        return list(payload)

    def fly(self, job: Job, cands: Sequence[Candidate], k: int) -> list[Outcome]:
        """Deal ``cands`` to the workers, gather the outcomes in order."""
        batches: list[list[tuple[int, Candidate, int]]] = [[] for _ in self._procs]
        for i, c in enumerate(cands):
            batches[i % len(self._procs)].append((i, c, k))
        for i, batch in enumerate(batches):
            if batch:
                try:
                    self._procs[i].conn.send(("fly", batch))
                except (OSError, ValueError):
                    pass  # found broken when the answer is read
        results: dict[int, Outcome] = {}
        for i, batch in enumerate(batches):
            if not batch:
                continue
            try:
                proc = self._procs[i]
                if not proc.conn.poll(WORKER_TIMEOUT_S):
                    raise TimeoutError(f"no answer in {WORKER_TIMEOUT_S:.0f} s")
                status, payload = proc.conn.recv()
                if status != "ok":
                    raise RuntimeError(str(payload))
                results.update(dict(payload))
            except (OSError, EOFError, ValueError, RuntimeError, TimeoutError) as exc:
                self._replace(i, job, str(exc) or type(exc).__name__)
                try:
                    results.update(dict(self._ask(i, batch)))
                except (OSError, EOFError, ValueError, RuntimeError, TimeoutError) as again:
                    log.warning("rollout worker %d failed again (%s): flying %d here", i,
                                again, len(batch))
                    self._replace(i, job, str(again) or type(again).__name__)
                    results.update({j: job.local.fly(c, kk) for j, c, kk in batch})
        job.local.rollouts += len(cands)
        return [results[i] for i in range(len(cands))]

    def crash_worker(self, i: int = 0) -> None:
        """Make worker ``i`` exit at once (tests of the replacement)."""
        if i < len(self._procs):
            self._procs[i].conn.send(("crash",))
            self._procs[i].proc.join(timeout=5.0)

    def close(self) -> None:
        """Stop the workers (the pool starts them again if used later)."""
        for p in self._procs:
            p.stop()
        self._procs = []
