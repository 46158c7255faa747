"""Records that cannot be torn (issue 14, items 5–7): real torn files, a disk that fills up,
two runs on one folder, killed attempts on resume, SIGTERM.

The full disk is a wrapper around the file system (``pathlib.Path.open``): every file opened
for writing under the records folder shares a byte quota; a write beyond it writes what fits
and raises ``OSError(ENOSPC)``, as a full disk does. Nothing of the agent's own logic is
replaced.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image
from test_agent_fakes import (
    REBOUND_DX,
    FakeClient,
    FakeClock,
    decide_full,
    fake_policy,
    fake_see,
    make_plan,
)

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.files import FolderLock, repair_tail
from agent.levels import LevelChooser
from agent.loop import Agent
from agent.records import ShotLog, read_records
from agent.session import bundled_levels, play_round, simulator_server

FAST = Backoff(initial_s=0.01, factor=2.0, max_delay_s=0.05, max_tries=4)


def _run(client, out, **cfg):
    clock = FakeClock()
    config = PlayConfig(**{"backoff": FAST, "settle_poll_s": 0.01, "strict": True, **cfg})
    agent = Agent(client, fake_policy(decide_full), see=fake_see, config=config,
                  shot_log=ShotLog(out), draw=lambda image, scene, plan, label: image,
                  clock=clock, sleep=clock.sleep)
    return agent.play()


def _check_consistent(folder: Path) -> list[dict]:
    """Every line of the log is JSON; shot numbers run 1..N; images are unique and whole;
    summary.json, if there, agrees with the log."""
    text = (folder / "shots.jsonl").read_text()
    assert text == "" or text.endswith("\n")
    lines = [json.loads(x) for x in text.splitlines()]  # raises on a torn or glued line
    assert [r["shot"] for r in lines] == list(range(1, len(lines) + 1))
    images = [r[k] for r in lines for k in ("screenshot", "overlay") if r.get(k)]
    assert len(images) == len(set(images))
    for name in images:
        Image.open(folder / name).verify()  # a whole PNG, not half of one
    assert not list((folder / "shots").glob("*.part"))
    summary_path = folder / "summary.json"
    if summary_path.exists():
        summary = json.loads(summary_path.read_text())
        assert summary["shots_logged"] == len(lines)
        assert sum(lv["shots"] for lv in summary["levels"]) == len(lines)
    return lines


# --- torn lines -------------------------------------------------------------------------------
def test_a_torn_last_line_does_not_swallow_the_next_record(tmp_path):
    """A kill mid-write left half a record (no newline). Before: the next record was appended
    onto it, so both were lost to the reader. Now the torn bytes are cut off first."""
    _run(FakeClient([None, REBOUND_DX], birds=2), tmp_path, max_attempts=1)
    whole = (tmp_path / "shots.jsonl").read_bytes()
    with (tmp_path / "shots.jsonl").open("ab") as fh:
        fh.write(b'{"shot": 4, "level": 2, "attempt": 1, "sta')  # the kill
    with (tmp_path / "events.jsonl").open("ab") as fh:
        fh.write(b'{"event": "reconn')
    result = _run(FakeClient([None, REBOUND_DX], birds=2), tmp_path, max_attempts=2)
    lines = _check_consistent(tmp_path)
    assert (tmp_path / "shots.jsonl").read_bytes().startswith(whole)
    assert len(lines) == 3 + 2 and lines[3]["level"] == 1  # level 1's second attempt
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    repaired = [e["file"] for e in events if e["event"] == "records_repaired"]
    assert repaired == ["shots.jsonl", "events.jsonl"]
    assert result.exit_code == 0


def test_repair_tail_cuts_only_bytes_after_the_last_newline(tmp_path):
    p = tmp_path / "log.jsonl"
    p.write_bytes(b"a\nb\n")
    assert repair_tail(p) == 0 and p.read_bytes() == b"a\nb\n"
    p.write_bytes(b"no newline at all")
    assert repair_tail(p) == 17 and p.read_bytes() == b""
    big = b"x" * 10_000 + b"\n" + b"y" * 9_000  # the last newline is more than a block back
    p.write_bytes(big)
    assert repair_tail(p) == 9_000 and p.read_bytes() == b"x" * 10_000 + b"\n"


# --- a full disk --------------------------------------------------------------------------------
class FullDisk:
    """``Path.open`` for writing under ``root`` shares ``quota`` bytes, then ENOSPC."""

    def __init__(self, monkeypatch, root: Path, quota: int) -> None:
        self.root, self.left = root.resolve(), quota
        real_open = Path.open
        disk = self

        class Limited:
            def __init__(self, fh) -> None:
                self._fh = fh

            def write(self, data) -> int:
                room = max(0, disk.left)
                if len(data) > room:
                    self._fh.write(data[:room])  # what fits lands, as on a real disk
                    disk.left = 0
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                disk.left -= len(data)
                return self._fh.write(data)

            def __getattr__(self, name):
                return getattr(self._fh, name)

            def __enter__(self):
                return self

            def __exit__(self, *exc) -> None:
                self._fh.close()

        def open_(path, mode="r", *args, **kwargs):
            fh = real_open(path, mode, *args, **kwargs)
            writing = any(c in mode for c in "wa+")
            if writing and Path(path).resolve().is_relative_to(disk.root):
                return Limited(fh)
            return fh

        monkeypatch.setattr(Path, "open", open_)


@pytest.mark.parametrize("quota", [2_000, 9_000, 25_000])
def test_a_full_disk_stops_the_round_loudly_and_numbering_stays_consistent(
        tmp_path, monkeypatch, caplog, quota):
    """Before: the failed appends were logged and play went on; shot numbers stopped
    advancing, so images overwrote each other, and the summary disagreed with the log."""
    out = tmp_path / "records"
    ShotLog(out).close()  # the folder exists before the disk fills
    FullDisk(monkeypatch, out, quota)
    client = FakeClient([None] * 4, birds=3)
    result = _run(client, out, max_attempts=3)
    assert result.exit_code == 3 and result.stop_reason.startswith("records failed")
    assert "the disk is full" in result.stop_reason
    assert any("the disk is full" in r.getMessage() for r in caplog.records)
    lines = _check_consistent(out)
    # the round stopped at the first record it could not keep: one shot at most unlogged
    assert len(client.shots) - 1 <= len(lines) < 3 * 3 * 4
    assert [r.shot for r in result.records] == [r["shot"] for r in lines]


def test_a_full_disk_for_images_turns_images_off_but_keeps_the_records(tmp_path, monkeypatch):
    out = tmp_path / "records"
    ShotLog(out).close()
    shots_dir = (out / "shots").resolve()
    real_open = Path.open

    def open_(path, mode="r", *args, **kwargs):
        if "w" in mode and Path(path).resolve().parent == shots_dir:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(Path, "open", open_)
    result = _run(FakeClient([None, REBOUND_DX], birds=2), out, max_attempts=1)
    monkeypatch.undo()
    lines = _check_consistent(out)
    assert result.exit_code == 0 and len(lines) == 3
    assert all(r["screenshot"] is None and r["overlay"] is None for r in lines)
    assert list((out / "shots").iterdir()) == []


def test_summary_is_written_atomically_and_a_stale_one_is_removed_if_it_cannot_be(tmp_path,
                                                                                 monkeypatch):
    slog = ShotLog(tmp_path)
    slog.write_summary({"levels_won": 1})
    assert json.loads((tmp_path / "summary.json").read_text()) == {"levels_won": 1}
    FullDisk(monkeypatch, tmp_path, 5)
    with pytest.raises(Exception, match="the disk is full"):
        slog.write_summary({"levels_won": 2, "padding": "x" * 100})
    assert not (tmp_path / "summary.json").exists()  # neither the stale nor a half one
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lock", "shots"]
    slog.close()


# --- one writer per folder ------------------------------------------------------------------
def test_a_second_run_on_the_same_folder_is_refused_naming_the_holder(tmp_path):
    """Before: two runs sharing one --out both appended, with duplicate shot numbers."""
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from agent.files import FolderLock; FolderLock(Path(sys.argv[1])); print('held', "
         "flush=True); time.sleep(30)", str(tmp_path)],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        client = FakeClient([REBOUND_DX])
        result = play_round(client, config=PlayConfig(backoff=FAST, strict=True),
                            out=tmp_path, see=fake_see, policy=fake_policy(decide_full))
        assert result.exit_code == 2 and f"pid {holder.pid}" in result.stop_reason
        assert client.calls == {}  # nothing was played into someone else's records
    finally:
        holder.kill()
        holder.wait()
    # the holder is gone (killed, not closed): the kernel released its lock
    FolderLock(tmp_path).release()


# --- resume -------------------------------------------------------------------------------------
def test_a_killed_attempt_counts_as_a_loss_on_resume():
    """Before: the killed attempt's shots were counted but the attempt was not, so the next
    run replayed it as the same attempt number, for free."""
    ch = LevelChooser([1, 2], max_attempts=2)
    ch.restore([
        {"level": 1, "attempt": 1, "shot_in_attempt": 1, "state_after": "PLAYING"},
        {"level": 1, "attempt": 1, "shot_in_attempt": 2, "state_after": "LOST"},
        {"level": 1, "attempt": 2, "shot_in_attempt": 1, "state_after": "PLAYING"},  # killed
    ])
    assert (ch.stats[1].attempts, ch.stats[1].losses) == (2, 2)
    assert ch.next_level(None, None) == 2  # level 1 is out of attempts
    cut = LevelChooser([1], max_attempts=2)
    cut.restore([{"level": 1, "attempt": 1, "shot_in_attempt": 1,
                  "state_after": "CONNECTION_LOST"}])
    assert (cut.stats[1].attempts, cut.stats[1].losses) == (1, 0)  # a drop is no loss


def test_attempt_numbers_stay_unique_across_drops_and_resumes(tmp_path):
    client = FakeClient([None, REBOUND_DX], birds=3, faults={"shoot": [2]})
    _run(client, tmp_path, max_attempts=2)
    lines = read_records(tmp_path)
    starts = [(r["level"], r["attempt"]) for r in lines if r["shot_in_attempt"] == 1]
    assert len(starts) == len(set(starts))
    assert starts[:3] == [(1, 1), (1, 2), (1, 3)]  # 1: cut by the drop, 2 and 3: lost


# --- SIGTERM ------------------------------------------------------------------------------------
@pytest.mark.slow
def test_sigterm_ends_the_run_like_ctrl_c_with_a_summary(tmp_path):
    """Before: SIGTERM killed the process with no summary.json (Ctrl-C wrote one)."""
    out = tmp_path / "records"
    with simulator_server(bundled_levels("std_*.xml")) as server:
        proc = subprocess.Popen(
            [sys.executable, "-m", "cornershot.cli", "play", "--port", str(server.address[1]),
             "--out", str(out), "--no-images", "--plan-budget", "0.3", "--deep-budget", "0"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not read_records(out):
                time.sleep(0.1)
            assert read_records(out), "no shot within 60 s"
            proc.send_signal(signal.SIGTERM)
            _, err = proc.communicate(timeout=60)
        finally:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] == "interrupted" and summary["exit_code"] == 143
    lines = _check_consistent(out)
    assert lines and summary["shots_logged"] == len(lines)
    events = [json.loads(x)["event"] for x in (out / "events.jsonl").read_text().splitlines()]
    assert events[-1] == "interrupted"
    FolderLock(out).release()  # released at exit


def test_a_resumed_run_does_not_fire_the_shots_that_missed_before(tmp_path):
    """Before: the resumed run forgot its misses and fired the identical missed shot again."""
    def decide(scene, budget):  # the quick plan misses; the deep think finds the winner
        return make_plan("rebound", -100 if budget < 2 else -60)

    def play(client, **cfg):
        clock = FakeClock()
        policy = fake_policy(decide, memory=True, deep_budget_s=4.0)
        config = PlayConfig(backoff=FAST, settle_poll_s=0.01, strict=True, plan_budget_s=1.0,
                            deep_budget_s=4.0, **cfg)
        return Agent(client, policy, see=fake_see, config=config, shot_log=ShotLog(tmp_path),
                     draw=lambda *a: a[0], clock=clock, sleep=clock.sleep).play()

    first = FakeClient([-60], birds=1)
    play(first, max_attempts=1)
    assert [s[2] for s in first.shots] == [-100]  # missed: the level is lost
    again = FakeClient([-60], birds=1)
    result = play(again, max_attempts=2)
    assert [s[2] for s in again.shots] == [-60] and result.levels[0]["won"]
    assert [r.choice for r in result.records] == ["deep"]
    resumed = [e for e in map(json.loads, (tmp_path / "events.jsonl").read_text().splitlines())
               if e["event"] == "resumed"]
    assert resumed[-1]["remembered"] == 1
