"""Where tasks run: a local process pool (the default), a Ray cluster, or this process.

Every executor takes the whole list of tasks at once and yields one
:class:`~cornershot.eval.results.Row` per task as it finishes, in any order; the scheduling
is the library's (pebble's pool, Ray's scheduler), not ours.

* :class:`LocalPool` — ``pebble.ProcessPool`` of ``workers`` processes, started once (spawned:
  no state shared with this process). Over plain ``concurrent.futures`` it adds what an
  evaluation needs: a task that passes its time limit has its worker killed and replaced, and
  a worker that dies (a crash in C code, the OOM killer) fails that one task — not the pool.
  The hard limit is ``task_timeout_s`` + :data:`KILL_GRACE_S`; the task's own limit
  (:class:`cornershot.eval.worker.TimedBackend`) ends it first in all but a call that never
  returns.
* :class:`RayCluster` — the same :func:`~cornershot.eval.worker.run_task` as Ray tasks
  (one CPU each, no retries: a task that crashed is recorded, not re-run) on the cluster at
  ``address`` (``"auto"``, ``"ray://host:10001"``, …) or on a Ray instance started here
  (``"local"``). The cluster's workers need the ``cornershot`` package, not the level files.
  The time limit is the task's own (:class:`~cornershot.eval.worker.TimedBackend`).
* :class:`InProcess` — one task after the other in this process (``--workers 0``: debugging).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import socket
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, TimeoutError, as_completed
from typing import Any, Protocol

import pebble

from cornershot.eval.results import Row
from cornershot.eval.tasks import EvalError, Task
from cornershot.eval.worker import init_worker, run_task

log = logging.getLogger(__name__)

#: Seconds a local task may overrun its own time limit before its worker is killed.
KILL_GRACE_S = 30.0


class Executor(Protocol):
    """Runs tasks; :meth:`run` yields each task's row as it finishes."""

    description: str

    def run(self, tasks: Sequence[Task]) -> Iterator[Row]: ...

    def close(self) -> None: ...


class InProcess:
    """Tasks one after the other in this process."""

    description = "this process"

    def run(self, tasks: Sequence[Task]) -> Iterator[Row]:
        for task in tasks:
            yield run_task(task)

    def close(self) -> None:
        pass


class LocalPool:
    """A pool of ``workers`` local processes (module docstring)."""

    def __init__(self, workers: int, log_level: int = logging.WARNING) -> None:
        if workers < 1:
            raise EvalError(f"workers: expected at least 1, got {workers}")
        self.workers = workers
        self.description = f"local pool, {workers} worker{'s' if workers != 1 else ''}"
        self._pool = pebble.ProcessPool(max_workers=workers, initializer=init_worker,
                                        initargs=(log_level,),
                                        context=multiprocessing.get_context("spawn"))

    def run(self, tasks: Sequence[Task]) -> Iterator[Row]:
        futures: dict[Future, Task] = {}
        for task in tasks:
            limit = task.settings.task_timeout_s + KILL_GRACE_S
            futures[self._pool.schedule(run_task, args=(task,), timeout=limit)] = task
        for future in as_completed(futures):
            yield self._row(future, futures.pop(future))

    @staticmethod
    def _row(future: Future, task: Task) -> Row:
        try:
            return future.result()
        except TimeoutError:
            limit = task.settings.task_timeout_s + KILL_GRACE_S
            return Row.failure(task, f"time limit: the worker was killed after {limit:g} s",
                               limit)
        except pebble.ProcessExpired as exc:
            return Row.failure(task, f"the worker process died (exit code {exc.exitcode})")
        except Exception as exc:  # e.g. the task could not be sent to the worker
            return Row.failure(task, f"{type(exc).__name__}: {exc}")

    def close(self) -> None:
        self._pool.stop()
        self._pool.join(timeout=10)


class RayCluster:
    """Ray tasks on the cluster at ``address`` or a local instance ("local"); module
    docstring. Needs the optional extra: ``pip install 'cornershot[ray]'``."""

    def __init__(self, address: str, log_level: int = logging.WARNING) -> None:
        try:
            # optional extra, and importing it costs about a second: only when asked for
            import ray
        except ImportError:
            raise EvalError("--ray needs Ray: pip install 'cornershot[ray]'") from None
        self._ray = ray
        where = None if address == "local" else address
        if where is not None and where != "auto":
            _check_reachable(where)  # ray.init retries an unreachable address for minutes
        try:
            ray.init(address=where, include_dashboard=False, logging_level=log_level,
                     log_to_driver=log_level <= logging.INFO)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise EvalError(f"--ray {address}: cannot connect ({exc})") from None
        cpus = int(ray.cluster_resources().get("CPU", 0))
        self.description = f"ray {address} ({cpus} CPUs)"
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
        self._log_level = log_level

    def run(self, tasks: Sequence[Task]) -> Iterator[Row]:
        ray = self._ray
        pending: dict[Any, Task] = {self._remote.remote(t, self._log_level): t for t in tasks}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                task = pending.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:
                    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                    yield Row.failure(task, f"ray: {type(exc).__name__}: {first}")

    def close(self) -> None:
        self._ray.shutdown()


#: Seconds to wait for a Ray head's port to answer before saying it is not there.
CONNECT_TIMEOUT_S = 5.0


def _check_reachable(address: str) -> None:
    """Raise :class:`EvalError` unless ``[ray://]host:port`` accepts a TCP connection."""
    hostport = address.removeprefix("ray://")
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise EvalError(f"--ray {address}: expected auto, local, HOST:PORT or "
                        "ray://HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise EvalError(f"--ray {address}: nothing answers there ({exc.strerror or exc}); "
                        "is `ray start --head` running?") from None


_ready = False


def _ray_task(task: Task, log_level: int) -> Row:
    """A Ray worker's side: set the worker up once, then play the task."""
    global _ready
    if not _ready:
        init_worker(log_level, ignore_sigint=False)
        _ready = True
    return run_task(task)


def make_executor(workers: int | None, ray_address: str | None,
                  log_level: int = logging.WARNING) -> Executor:
    """``--ray ADDRESS`` → :class:`RayCluster`; ``--workers 0`` → :class:`InProcess`; else a
    :class:`LocalPool` of ``workers`` (None: one per core this process may use)."""
    if ray_address is not None:
        return RayCluster(ray_address, log_level)
    if workers == 0:
        return InProcess()
    return LocalPool(workers if workers is not None else cores(), log_level)


def cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
