"""``cornershot eval`` end to end: an eval task plays as ``cornershot play`` against
``cornershot serve``; the pool, a second run and Ray give the same rows; a killed run resumes
with only the missing tasks; failures are rows, not crashes."""

from __future__ import annotations

import errno
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, TimeoutError
from pathlib import Path
from typing import Any

import pebble
import pytest

from cornershot.cli import main
from cornershot.eval.executors import InProcess, LocalPool, RayCluster
from cornershot.eval.report import summarise
from cornershot.eval.results import RUN_JSON, ResultStore, Row
from cornershot.eval.runner import run_eval
from cornershot.eval.tasks import EvalError, Settings, Task, load_tasks, make_tasks
from cornershot.eval.worker import run_task
from simulator.levels import bundled_level_paths

CLI = [sys.executable, "-m", "cornershot.cli"]
LEVELS = {p.name: p for p in bundled_level_paths()}
#: naive wins the open pig and loses the ground tunnel (benchmarks/RESULTS.md, agent)
WON, LOST = LEVELS["std_01_open_pig.xml"], LEVELS["btc_01_ground_tunnel.xml"]
FEW = [WON, LOST, LEVELS["std_02_wood_hut.xml"], LEVELS["btc_06_tower_bounce.xml"]]


def _tasks(levels: Sequence[Path], seeds: Sequence[int] = (0,), **settings: Any) -> list[Task]:
    return load_tasks(make_tasks(levels, ["naive"], list(seeds), Settings(**settings)))


def _outcomes(rows: Sequence[Row]) -> list[tuple]:
    return sorted(r.outcome() for r in rows)


def _stats_without_times(rows: Sequence[Row]) -> list[tuple]:
    return [(s.group, s.strategy, s.tasks, s.passed, s.failed, s.mean_score, s.mean_shots)
            for s in summarise(rows, ["naive"])]


def _eval(tasks: Sequence[Task], out: Path, executor: object) -> object:
    return run_eval(tasks, out, lambda: executor, settings=tasks[0].settings,
                    strategies=["naive"], seeds=sorted({t.seed for t in tasks}),
                    progress=False, stream=open(os.devnull, "w"))


@pytest.mark.slow
def test_an_eval_task_gives_the_row_of_cornershot_play_against_cornershot_serve() -> None:
    ramp = LEVELS["btc_05_slope_ramp.xml"]  # naive: 1 shot; perturbed by 0.3 (seed 0): 9
    for level, perturb in ((LOST, 0.0), (ramp, 0.3)):
        serve = subprocess.Popen([*CLI, "serve", "--levels", str(level), "--port", "0",
                                  "--perturb", str(perturb), "--seed", "0"],
                                 stdout=subprocess.PIPE, text=True)
        try:
            line = serve.stdout.readline() if serve.stdout else ""
            port = re.search(r"on 127\.0\.0\.1:(\d+)", line)
            assert port, f"cornershot serve said {line!r}"
            play = subprocess.run([*CLI, "play", "--port", port.group(1), "--strategy", "naive",
                                   "--max-attempts", "3", "--json", "--no-images"],
                                  capture_output=True, text=True, timeout=300)
        finally:
            serve.terminate()
            serve.wait(timeout=30)
        assert play.returncode == 0, play.stderr[-2000:]
        played = json.loads(play.stdout.strip().splitlines()[-1])["levels"][0]
        row = run_task(_tasks([level], perturb=perturb)[0])
        assert (row.won, row.score, row.shots, row.error) == (
            played["won"], played["score"], played["shots"], ""), (level.name, perturb)
        if perturb:  # the perturbation reached the game: it plays differently
            assert row.outcome() != run_task(_tasks([level])[0]).outcome()
        else:
            assert not row.won


@pytest.mark.slow
def test_the_same_command_twice_gives_the_same_rows_and_table(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["eval", *map(str, FEW[:3]), "--strategies", "naive", "--seeds", "2", "--workers", "2",
            "--no-progress"]
    tables = []
    for run in ("a", "b"):
        assert main([*args, "--out", str(tmp_path / run)]) == 0
        out = capsys.readouterr().out
        # the table without its two decision-time columns (measured, not results)
        tables.append([re.sub(r"\| [\d.–]+ \| [\d.–]+ \| (\d+) \|$", r"| \1 |", line)
                       for line in out.splitlines() if line.startswith("|")])
    a, b = (ResultStore(tmp_path / run).read() for run in ("a", "b"))
    assert len(a) == 6 and _outcomes(a) == _outcomes(b)
    assert tables[0] == tables[1] and len(tables[0]) == 2 + 2  # the folder's line, all
    assert sum(r.won for r in a) >= 2 and not any(r.failed for r in a)
    # the pool gives what this process gives
    here = _eval(_tasks(FEW[:3], (0, 1)), tmp_path / "here", InProcess())
    assert _outcomes(here.rows) == _outcomes(a)
    record = json.loads((tmp_path / "a" / RUN_JSON).read_text())
    assert record["seeds"] == [0, 1] and record["settings"]["attempts"] == 3
    assert record["sessions"][0]["executor"] == "local pool, 2 workers"


@pytest.mark.slow
def test_a_killed_run_finishes_only_the_missing_tasks_when_run_again(tmp_path: Path) -> None:
    out = tmp_path / "run"
    levels = [str(p) for p in bundled_level_paths()[:6]]
    cmd = [*CLI, "eval", *levels, "--strategies", "naive", "--seeds", "2", "--workers", "1",
           "--out", str(out), "--no-progress"]
    first = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    csv_file = out / "results.csv"
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and first.poll() is None:
            if csv_file.exists() and csv_file.read_text().count("\n") >= 4:  # header + 3
                break
            time.sleep(0.05)
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # the run and its pool, mid-task
        first.wait(timeout=30)
    before = ResultStore(out).read()
    assert 3 <= len(before) < 12, "the first run should be killed part-way"
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    rows = ResultStore(out).read()
    assert len(rows) == 12 and len({r.key for r in rows}) == 12
    assert rows[:len(before)] == before  # finished tasks were kept, not redone
    session = json.loads((out / RUN_JSON).read_text())["sessions"][-1]
    assert session["to_run"] == session["ran"] == 12 - len(before)
    assert f"{12 - len(before)} task(s) run, {len(before)} finished before" in again.stdout


def test_a_broken_level_and_a_timeout_are_failed_rows_and_the_run_goes_on(
        tmp_path: Path) -> None:
    broken = tmp_path / "levels" / "broken.xml"
    broken.parent.mkdir()
    broken.write_text(WON.read_text()[:200])
    tasks = _tasks([broken, WON])
    outcome = _eval(tasks, tmp_path / "out", InProcess())
    bad, good = outcome.rows
    assert bad.failed and bad.error.startswith("LevelError: ") and not bad.won
    assert good.won and not good.failed
    slow = run_task(_tasks([LOST], task_timeout_s=0.05)[0])
    assert slow.error == "time limit: the task ran more than 0.05 s" and not slow.won


def test_the_pool_turns_a_killed_or_dead_worker_into_a_failed_row() -> None:
    task = _tasks([WON])[0]

    def failed(exc: BaseException) -> Row:
        future: Future = Future()
        future.set_exception(exc)
        return LocalPool._row(future, task)

    assert failed(TimeoutError()).error == "time limit: the worker was killed after 630 s"
    died = failed(pebble.ProcessExpired("Abnormal termination", code=-11))
    assert died.error == "the worker process died (exit code -11)" and died.key == task.key


class _Interrupted:
    """An executor that finishes one task, then gets Ctrl-C."""

    description = "stub"

    def run(self, tasks: Sequence[Task]) -> Iterator[Row]:
        yield run_task(tasks[0])
        raise KeyboardInterrupt

    def close(self) -> None:
        pass


def test_ctrl_c_keeps_the_finished_rows_and_says_how_to_finish(tmp_path: Path) -> None:
    tasks = _tasks([WON, LOST])
    outcome = _eval(tasks, tmp_path, _Interrupted())
    assert outcome.interrupted == signal.SIGINT and len(outcome.rows) == 1 and outcome.ran == 1
    assert json.loads((tmp_path / RUN_JSON).read_text())["sessions"][0]["interrupted"]
    rest = _eval(tasks, tmp_path, InProcess())
    assert (rest.ran, rest.skipped, len(rest.rows)) == (1, 1, 2)


def test_a_full_disk_stops_the_run_with_one_clear_error(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    def full(self: ResultStore, row: Row) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(ResultStore, "append", full)
    with pytest.raises(EvalError, match="No space left on device.*run the same command again"):
        _eval(_tasks([WON]), tmp_path, InProcess())


@pytest.mark.slow
def test_ray_gives_the_table_of_the_local_pool(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="the optional Ray extra is not installed "
                        "(pip install 'cornershot[ray]')")
    tasks = _tasks(FEW)
    local = _eval(tasks, tmp_path / "local", LocalPool(2))
    on_ray = _eval(tasks, tmp_path / "ray", RayCluster("local"))
    assert _outcomes(on_ray.rows) == _outcomes(local.rows)
    assert _stats_without_times(on_ray.rows) == _stats_without_times(local.rows)


def test_a_ray_address_where_nothing_answers_is_one_clear_error() -> None:
    pytest.importorskip("ray", reason="the optional Ray extra is not installed "
                        "(pip install 'cornershot[ray]')")
    with pytest.raises(EvalError, match=r"127.0.0.1:1: nothing answers there"):
        RayCluster("127.0.0.1:1")
