"""What the commands tell the user and where they write (issue 16): play's status and
reconnect lines, resuming and --fresh, serve --replay's shot log outside its input, sim and
replay's human and --json output, and the documented client snippet shooting a real bird
against ``cornershot serve``'s game."""

from __future__ import annotations

import json
import logging
import re
import socket
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import protocol.server
from cornershot.cli import main
from protocol.server import GameServer
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level

REPO = Path(__file__).resolve().parent.parent
LEVELS = {p.stem: p for p in bundled_level_paths()}
OPEN_PIG = LEVELS["std_01_open_pig"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_play_says_each_reconnect_attempt_and_gives_up_with_exit_1(capsys) -> None:
    port = _free_port()  # nothing listens there
    assert main(["play", "--port", str(port), "--reconnect-tries", "2"]) == 1
    out = capsys.readouterr()
    err = out.err.splitlines()
    assert any(line.startswith("cornershot play: warning: could not connect") for line in err)
    assert [line for line in err if "reconnect attempt" in line] == [
        f"cornershot play: info: reconnect attempt {i}/2 failed: could not connect to "
        f"127.0.0.1:{port}: Connection refused" for i in (1, 2)]
    assert "no level was played" in out.out and "stopped: connection lost" in out.out


def test_play_prints_a_status_line_per_level_without_a_terminal(capsys) -> None:
    levels = [load_level(OPEN_PIG)]
    with GameServer(lambda: SimulatorBackend(levels), port=0).start() as server:
        code = main(["play", "--port", str(server.address[1]), "--strategy", "naive",
                     "--max-attempts", "1", "--no-physics"])
    assert code == 0
    err = capsys.readouterr().err
    assert re.search(r"^cornershot play: level 1 (won|left): score \d+, \d+ shot\(s\), 1 "
                     r"attempt\(s\)", err, re.M)


def test_a_second_run_says_it_resumes_and_fresh_moves_the_records_aside(tmp_path, capsys
                                                                        ) -> None:
    out = tmp_path / "d1"
    argv = ["demo", "--levels", "10", "--max-attempts", "1", "--strategy", "naive", "--out",
            str(out)]
    assert main(argv) == 0
    first = (out / "shots.jsonl").read_text()
    n = len(first.splitlines())
    assert n >= 1
    capsys.readouterr()
    assert main(argv) == 0
    assert f"cornershot demo: resuming {n} records from {out} (--fresh starts over)" in \
        capsys.readouterr().err
    assert main([*argv, "--fresh"]) == 0
    err = capsys.readouterr().err
    aside = [p for p in tmp_path.iterdir() if p.name.startswith("d1.old-")]
    assert len(aside) == 1 and f"moved the earlier records ({n} shot(s)) to {aside[0]}" in err
    assert (aside[0] / "shots.jsonl").read_text() == first  # kept whole, never deleted
    assert len((out / "shots.jsonl").read_text().splitlines()) >= 1  # a new run's records


class _NoServe:
    """GameServer's stand-in: keeps the factory, then "Ctrl-C" at once."""

    made: list[_NoServe] = []

    def __init__(self, factory, **kw: object) -> None:
        self.factory = factory
        _NoServe.made.append(self)

    address = ("127.0.0.1", 0)

    def serve_forever(self) -> None:
        raise KeyboardInterrupt

    def stop(self) -> None:
        pass


def test_serve_replay_logs_shots_in_the_working_directory_or_out_never_beside_dir(
        tmp_path, monkeypatch, capsys) -> None:
    from protocol.backend import Shot

    shots = tmp_path / "data" / "screens"
    shots.mkdir(parents=True)
    Image.fromarray(np.zeros((48, 84, 3), np.uint8)).save(shots / "a.png")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(protocol.server, "GameServer", _NoServe)
    for extra, expected in (([], work / "screens.shots.jsonl"),
                            (["--out", str(tmp_path / "logs")],
                             tmp_path / "logs" / "screens.shots.jsonl")):
        _NoServe.made.clear()
        assert main(["serve", "--replay", str(shots), *extra]) == 0
        assert f"shots logged to {expected}" in capsys.readouterr().out
        backend = _NoServe.made[0].factory()
        assert backend.shoot(Shot(188, 273, -725, 83))
        assert json.loads(expected.read_text())["screenshot"] == "a.png"
    assert sorted(p.name for p in shots.parent.iterdir()) == ["screens"]  # nothing beside DIR
    assert [p.name for p in shots.iterdir()] == ["a.png"]  # nor inside it


def test_sim_prints_a_line_or_json_and_the_sweep_its_ranges(tmp_path, capsys) -> None:
    level = str(OPEN_PIG)
    assert main(["sim", level, "--shot", "6.1", "--out", str(tmp_path / "r"), "--every",
                 "0"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{level}: WON, 0 pig(s) left, score ")
    assert main(["sim", level, "--shot", "6.1", "--out", str(tmp_path / "r"), "--every",
                 "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["state"] == "WON"
    assert main(["sim", level, "--sweep", "5:7:1", "--json", "--launch-model",
                 "aibirds2014"]) == 0
    found = json.loads(capsys.readouterr().out)
    assert found["shots"] == 3 and found["won"]
    assert main(["sim", level, "--sweep", "5:7:1", "--launch-model", "aibirds2014"]) == 0
    assert "won at " in capsys.readouterr().out


def test_replay_prints_text_lines_or_json_and_writes_outside_its_input(tmp_path, monkeypatch,
                                                                       capsys) -> None:
    src = tmp_path / "in"
    src.mkdir()
    Image.fromarray(np.zeros((48, 84, 3), np.uint8)).save(src / "black.png")
    monkeypatch.chdir(tmp_path)
    assert main(["replay", str(src)]) == 0
    assert capsys.readouterr().out.strip().startswith("black.png: no shot (no sling")
    assert main(["replay", str(src), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["file"] == "black.png"
    assert (tmp_path / "out" / "replay" / "in" / "black-overlay.png").is_file()
    assert [p.name for p in src.iterdir()] == ["black.png"]


# --- the documented client snippet ---------------------------------------------------------
def _client_snippets() -> list[tuple[str, str]]:
    """Every Python block of the README and docs that connects an ``AgentClient`` to port 2004
    and shoots: (where, code)."""
    found = []
    for path in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        for code in re.findall(r"```python\n(.*?)```", path.read_text(), re.S):
            if "AgentClient(" in code and ".shoot(" in code and "2004" in code:
                found.append((path.name, code))
    return found


@pytest.mark.parametrize("where, code", _client_snippets())
def test_the_documented_client_snippet_launches_a_bird_on_cornershot_serve(where, code,
                                                                            caplog) -> None:
    """Against the game ``cornershot serve`` serves (the simulator, its default launch model),
    the snippet's shot starts on the bird and launches it; a shot that does not is logged."""
    made: list[SimulatorBackend] = []

    def factory() -> SimulatorBackend:
        made.append(SimulatorBackend([load_level(OPEN_PIG)]))
        return made[-1]

    with GameServer(factory, port=0).start() as server:
        code = code.replace("2004", str(server.address[1]))
        with caplog.at_level(logging.WARNING, logger="simulator.backend"):
            exec(compile(code, where, "exec"), {})
    assert made and made[0].last_launch is not None, f"{where}: the snippet launched nothing"
    assert "shot not taken" not in caplog.text


def test_there_is_a_client_snippet_to_check() -> None:
    assert _client_snippets(), "docs/cli.md holds the client snippet the README quotes"


def test_a_shot_that_misses_the_bird_is_logged(caplog) -> None:
    from protocol.backend import Shot

    backend = SimulatorBackend([load_level(OPEN_PIG)])
    with caplog.at_level(logging.WARNING, logger="simulator.backend"):
        assert backend.shoot(Shot(120, 200, -725, 83)) is True  # accepted, as the game does
    assert backend.last_launch is None
    assert "shot not taken, nothing launched" in caplog.text
