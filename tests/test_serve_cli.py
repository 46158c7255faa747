"""``cornershot serve`` (simulator/serve_cli.py) and ``cornershot --version``: defaults,
options reaching the server and the game, bad input as one clear line and exit 2."""

from __future__ import annotations

import socket
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import protocol.server
from cornershot.cli import main
from simulator.levels import bundled_level_paths

BROKEN = """<?xml version="1.0" encoding="utf-16"?>
<Level width="2">
  <Camera x="0" y="2" minWidth="20" maxWidth="30" />
  <Birds>
    <Bird type="BirdRed"/>
  </Birds>
  <Slingshot x="-8" y="-2.5" />
  <GameObjects>
    <Block type="RectBig" material="wod" x="1" y="-3" rotation="0" />
  </GameObjects>
</Level>
"""


def _cornershot() -> list[str]:
    exe = Path(sys.executable).parent / "cornershot"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "cornershot.cli"]


class _NoServe:
    """Stands in for GameServer: records what ``serve`` built, then "Ctrl-C" at once."""

    made: list[_NoServe] = []

    def __init__(self, factory, **kw: object) -> None:
        self.factory, self.kw = factory, kw
        _NoServe.made.append(self)

    @property
    def address(self) -> tuple[str, int]:
        return ("127.0.0.1", 0)

    def serve_forever(self) -> None:
        raise KeyboardInterrupt

    def stop(self) -> None:
        pass


@pytest.mark.parametrize("argv", [["serve"], ["serve", "--levels"]])
def test_serve_without_paths_serves_the_bundled_levels(argv, monkeypatch, capsys) -> None:
    monkeypatch.setattr(protocol.server, "GameServer", _NoServe)
    _NoServe.made.clear()
    assert main([*argv, "--port", "0"]) == 0
    assert "the bundled levels" in capsys.readouterr().out
    (server,) = _NoServe.made
    backend = server.factory()  # one simulated game per connection
    try:
        assert backend.number_of_levels() == len(bundled_level_paths()) >= 8
        assert [Path(lv.source).name for lv in backend.levels] == [
            p.name for p in bundled_level_paths()]
    finally:
        backend.close()


def test_serve_a_level_with_a_typo_names_file_line_element(tmp_path, capsys) -> None:
    bad = tmp_path / "broken.xml"
    bad.write_text(BROKEN)
    assert main(["serve", "--levels", str(bad), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("cornershot serve: cannot load levels: ")
    assert f"{bad}:9: <Block> unknown material 'wod'" in err
    assert "Traceback" not in err


def test_serve_a_broken_level_from_the_shell_exits_non_zero_without_a_traceback(tmp_path) -> None:
    bad = tmp_path / "broken.xml"
    bad.write_text(BROKEN.replace("<Bird type", "<Brid type"))
    done = subprocess.run([*_cornershot(), "serve", "--levels", str(bad), "--port", "0"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert f"{bad}:5: <Brid> unknown element" in done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""


def test_version(capsys) -> None:
    assert main(["--version"]) == 0  # main returns the exit code, as the shell sees it
    assert capsys.readouterr().out.strip() == f"cornershot {version('cornershot')}"


def _served(argv: list[str], monkeypatch) -> _NoServe:
    monkeypatch.setattr(protocol.server, "GameServer", _NoServe)
    _NoServe.made.clear()
    assert main(["serve", *argv, "--port", "0"]) == 0
    (server,) = _NoServe.made
    return server


def test_serve_options_reach_the_server_and_the_game(monkeypatch, capsys) -> None:
    server = _served(["--dialect", "sciencebirds", "--size", "640x480", "--max-clients", "7",
                      "--idle-timeout", "30"], monkeypatch)
    assert server.kw["max_clients"] == 7 and server.kw["idle_timeout"] == 30.0
    assert server.kw["dialect"] == "sciencebirds"
    assert "640x480, dev labels" in capsys.readouterr().out
    backend = server.factory()
    try:
        assert backend.screenshot().shape == (480, 640, 3)
        assert backend.labels == "dev"  # the sciencebirds dialect's default, as Phy-Q reads it
    finally:
        backend.close()


def test_serve_aibirds_defaults_to_plain_labels_and_never_idles_out_with_0(monkeypatch) -> None:
    server = _served(["--idle-timeout", "0"], monkeypatch)
    assert server.kw["idle_timeout"] is None
    backend = server.factory()
    try:
        assert backend.labels == "plain" and backend.screenshot().shape == (480, 840, 3)
    finally:
        backend.close()


@pytest.mark.parametrize("argv,message", [
    (["--port", "99999"], "--port: got 99999 (expected a TCP port 0-65535; 0 = any free port)"),
    (["--port", "-1"], "--port: got -1 (expected a TCP port 0-65535"),
    (["--size", "640by480"], "--size: got '640by480' (expected WxH such as 840x480 or 640x480)"),
    (["--size", "100000x480"], "--size: got 100000x480 (expected sides 16-4096 px)"),
    (["--max-clients", "0"], "--max-clients: got 0 (expected a whole number >= 1)"),
    (["--round", "255"], "--round: got 255 (expected a round number 1-254)"),
    (["--replay", ".", "--size", "640x480"], "--size applies to the simulator, not to --replay"),
])
def test_bad_serve_options_are_one_line_and_exit_2(argv, message, capsys) -> None:
    assert main(["serve", *argv]) == 2
    err = capsys.readouterr().err
    assert err == f"cornershot serve: {message}\n" or err.startswith(f"cornershot serve: {message}")
    assert err.count("\n") == 1 and "Traceback" not in err


def test_serve_port_99999_from_the_shell_is_one_line_exit_2() -> None:
    done = subprocess.run([*_cornershot(), "serve", "--port", "99999"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "cornershot serve: --port: got 99999 (expected a TCP port 0-65535; 0 = any free port)"]


def test_serve_on_a_port_in_use_is_one_line_exit_2(capsys) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        assert main(["serve", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"cornershot serve: cannot serve on 127.0.0.1:{port}: ")
    assert err.count("\n") == 1
