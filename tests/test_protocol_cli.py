"""``cornershot serve`` and ``cornershot --version``: defaults; bad input is a clear error."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import protocol.server
from agent.cli import main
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
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "agent.cli"]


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
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"cornershot {version('cornershot')}"
