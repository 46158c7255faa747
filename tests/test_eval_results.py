"""``cornershot.eval.results``: rows survive the CSV, a torn tail is cut, run.json guards
a resumed folder's settings."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from cornershot.eval.results import (
    FIELDS,
    RUN_JSON,
    ResultStore,
    Row,
    latest,
    run_record,
    start_session,
)
from cornershot.eval.tasks import EvalError, Settings, make_tasks
from simulator.levels import bundled_level_paths


def _row(level: str = "set/a.xml", seed: int = 0, won: bool = True, error: str = "") -> Row:
    return Row(level, "set", "naive", seed, won, 25_250, 2, 1, 0.0123, 0.02, 0.5, error,
               "0123456789ab")


def test_rows_round_trip_through_the_csv(tmp_path: Path) -> None:
    store = ResultStore(tmp_path)
    rows = [_row(), _row(seed=1, won=False, error='ValueError: a "quoted", comma'),
            Row("set/b.xml", "set", "full", 0, False, 0, 0, 0, None, None, 0.0, "x", "ff")]
    store.open()
    for r in rows:
        store.append(r)
    store.close()
    assert store.read() == rows
    assert store.path.read_text().splitlines()[0] == ",".join(FIELDS)


def test_a_torn_last_line_is_cut_and_a_bad_row_skipped(tmp_path: Path,
                                                       caplog: pytest.LogCaptureFixture) -> None:
    store = ResultStore(tmp_path)
    store.open()
    store.append(_row())
    store.append(_row(seed=1))
    store.close()
    text = store.path.read_text()
    lines = text.splitlines(keepends=True)
    # a bad middle row (a hand edit) and a torn tail (kill -9 in the middle of a write)
    store.path.write_text(lines[0] + lines[1].replace(",1,25250,", ",yes,25250,") + lines[2]
                          + lines[2][:17])
    with caplog.at_level(logging.WARNING):
        rows = store.read()
    assert rows == [_row(seed=1)]
    assert "torn last line" in caplog.text and "skipped a bad row" in caplog.text
    assert store.path.read_text().endswith("\n")
    store.open()
    store.append(_row(seed=2))
    store.close()
    assert [r.seed for r in store.read()] == [1, 2]


def test_the_last_row_of_a_key_counts() -> None:
    first, retried = _row(won=False, error="time limit"), _row(won=True)
    assert latest([first, retried]) == {first.key: retried}


def test_a_file_with_other_columns_is_refused(tmp_path: Path) -> None:
    (tmp_path / "results.csv").write_text("a,b\n1,2\n")
    with pytest.raises(EvalError, match="use another --out"):
        ResultStore(tmp_path).read()


def test_run_json_keeps_sessions_and_refuses_other_settings(tmp_path: Path) -> None:
    level = bundled_level_paths()[0]
    tasks = make_tasks([level], ["naive"], [0], Settings())
    record = run_record(Settings(), tasks, ["naive"], [0])
    start_session(tmp_path, record, {"started": "first"})
    more = make_tasks([level], ["full"], [0, 1], Settings())
    sessions = start_session(tmp_path, run_record(Settings(), more, ["full"], [0, 1]),
                             {"started": "second"})
    data = json.loads((tmp_path / RUN_JSON).read_text())
    assert [s["started"] for s in sessions] == ["first", "second"] == [
        s["started"] for s in data["sessions"]]
    assert data["strategies"] == ["naive", "full"] and data["seeds"] == [0, 1]
    assert data["levels"][0]["sha256"] == tasks[0].sha and data["cornershot"]
    other = run_record(Settings(attempts=2), tasks, ["naive"], [0])
    with pytest.raises(EvalError, match="attempts 2 here, 3 there"):
        start_session(tmp_path, other, {"started": "third"})
    # a folder written before an option existed resumes as if it had had its default
    del data["settings"]["perturb"]
    (tmp_path / RUN_JSON).write_text(json.dumps(data))
    assert len(start_session(tmp_path, record, {"started": "fourth"})) == 3
