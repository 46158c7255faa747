"""The replay backend and ``cornershot serve``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from cornershot.cli import main
from protocol.client import AgentClient
from protocol.gamestate import GameState
from protocol.replay import ReplayBackend
from protocol.server import GameServer

COLOURS = {"b.png": (0, 200, 0), "a.png": (200, 0, 0), "c.png": (0, 0, 200)}


@pytest.fixture
def shots_dir(tmp_path: Path) -> Path:
    d = tmp_path / "run1"
    d.mkdir()
    for name, rgb in COLOURS.items():
        Image.new("RGB", (84, 48), rgb).save(d / name)
    Image.new("RGBA", (10, 10), (1, 2, 3, 4)).save(d / "d.PNG")  # any case, RGBA → RGB
    (d / "notes.txt").write_text("not a level")
    return d


def test_pngs_sorted_by_name_are_levels(shots_dir: Path) -> None:
    b = ReplayBackend(shots_dir)
    assert [p.name for p in b.paths] == ["a.png", "b.png", "c.png", "d.PNG"]
    assert b.number_of_levels() == 4 and b.current_level() == 1
    assert tuple(b.screenshot()[0, 0]) == (200, 0, 0)
    assert b.load_level(3) and tuple(b.screenshot()[5, 5]) == (0, 0, 200)
    assert b.load_level(0) and b.current_level() == 3
    assert not b.load_level(5) and not b.load_level(-1) and b.current_level() == 3
    assert b.load_level(4) and b.screenshot().shape == (10, 10, 3)
    assert b.state() is GameState.PLAYING
    assert b.my_scores() == [0] * 4 and b.current_level_score() == 0


def test_bad_folders_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="expected a directory"):
        ReplayBackend(tmp_path / "missing")
    with pytest.raises(ValueError, match="expected PNG files, found none"):
        ReplayBackend(tmp_path)
    (tmp_path / "broken.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match="cannot read screenshot .*broken.png"):
        ReplayBackend(tmp_path).screenshot()


def test_replay_over_loopback_logs_shots_as_json_lines(shots_dir: Path, tmp_path: Path,
                                                       monkeypatch) -> None:
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # the shot log goes to the working directory, never beside DIR
    with GameServer(lambda: ReplayBackend(shots_dir), port=0) as srv:
        with AgentClient(port=srv.address[1], timeout=5) as c:
            assert c.configure(42) == (1, 0, 4)
            assert c.load_level(2)
            image = c.do_screenshot()
            assert image.shape == (48, 84, 3) and tuple(image[10, 10]) == (0, 200, 0)
            assert c.shoot(188, 273, -725, 83, 0, 787) is True
            assert c.shoot(100, 300, 50, 0, 0, 0, fast=True, polar=True) is True
            assert c.get_my_score() == [0, 0, 0, 0]
            assert c.get_game_state() is GameState.PLAYING
    log = work / "run1.shots.jsonl"
    assert not (shots_dir.parent / "run1.shots.jsonl").exists()
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(lines) == 2
    assert lines[0]["level"] == 2 and lines[0]["screenshot"] == "b.png"
    assert (lines[0]["fx"], lines[0]["fy"], lines[0]["dx"], lines[0]["dy"]) == (188, 273, -725, 83)
    assert lines[0]["t2"] == 787 and lines[0]["release"] == [-537, 356] and not lines[0]["fast"]
    assert (lines[1]["dx"], lines[1]["dy"], lines[1]["fast"]) == (-50, 0, True)


def test_unwritable_shot_log_falls_back_to_logging(shots_dir: Path, caplog) -> None:
    b = ReplayBackend(shots_dir, shot_log=shots_dir.parent / "no" / "such" / "dir" / "log.jsonl")
    from protocol.backend import Shot

    assert b.shoot(Shot(1, 2, 3, 4)) and b.shoot(Shot(1, 2, 3, 4))
    warnings = [r for r in caplog.records if "cannot write the shot log" in r.getMessage()]
    assert len(warnings) == 1


def test_replays_the_shared_screenshots(shared_dir: Path, tmp_path: Path) -> None:
    folder = shared_dir / "screenshots"
    b = ReplayBackend(folder, shot_log=tmp_path / "shots.jsonl")
    assert b.number_of_levels() == len(list(folder.glob("*.png")))
    assert b.screenshot().shape == (480, 840, 3)


def test_serve_levels_without_simulator_or_levels_is_a_clear_error(capsys, tmp_path) -> None:
    assert main(["serve", "--levels", str(tmp_path / "nope.xml"), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("cornershot serve: ")
    assert "simulator" in err or "level" in err


def test_serve_replay_bad_folder(capsys, tmp_path) -> None:
    assert main(["serve", "--replay", str(tmp_path), "--port", "0"]) == 2
    assert "expected PNG files" in capsys.readouterr().err


@contextmanager
def serving(*args: str) -> Iterator[int]:
    """``cornershot serve --port 0 ARGS…`` as a child process; yields its port, then Ctrl-C
    (which must exit 0)."""
    exe = Path(sys.executable).parent / "cornershot"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "cornershot.cli"]
    proc = subprocess.Popen(
        [*cmd, "serve", "--port", "0", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        line = proc.stdout.readline()
        assert "on 127.0.0.1:" in line, line + proc.stderr.read()
        yield int(line.split("127.0.0.1:")[1].split()[0])
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_cornershot_serve_replay_end_to_end(shots_dir: Path) -> None:
    with serving("--replay", str(shots_dir), "--round", "3") as port:
        with AgentClient(port=port, timeout=5) as c:
            assert c.configure(7) == (3, 0, 4)
            assert np.array_equal(c.do_screenshot()[0, 0], [200, 0, 0])


def test_cornershot_serve_with_no_source_plays_the_bundled_levels_end_to_end() -> None:
    from simulator.levels import bundled_level_paths

    with serving() as port:
        with AgentClient(port=port, timeout=30) as c:
            assert c.configure(7) == (1, 0, len(bundled_level_paths()))
            assert c.load_level(1) and c.get_game_state() is GameState.PLAYING
            assert c.do_screenshot().shape == (480, 840, 3)
