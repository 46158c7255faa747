"""The command line's conventions (issue 16, ``docs/cli.md``): every sub-command, fed bad input,
says one line ``cornershot <cmd>: …`` on stderr and exits with the documented code, never a
traceback; every flag has help; -v/-q/--log-file everywhere; old spellings still work and say
they are deprecated. Sub-commands run in-process (``cornershot.cli.main``)."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import pytest

from benchmarks.cli import BENCHMARKS, load_all
from cornershot.cli import build_parser, main, sub_parsers
from game.cli_support import LAUNCH_MODELS
from simulator.levels import bundled_level_paths

LEVEL = str(next(p for p in bundled_level_paths() if p.stem.startswith("std_01")))


@pytest.fixture(scope="module")
def parser() -> argparse.ArgumentParser:
    p = build_parser()
    load_all(p)
    return p


def _names(parser: argparse.ArgumentParser) -> list[str]:
    return [sub.prog for sub in sub_parsers(parser)]


def test_every_flag_of_every_command_has_help_and_the_common_flags(parser) -> None:
    missing, no_common = [], []
    for sub in [parser, *sub_parsers(parser)]:
        flags = {o for a in sub._actions for o in a.option_strings}
        if not {"-v", "--verbose", "-q", "--quiet", "--log-file"} <= flags:
            no_common.append(sub.prog)
        for action in sub._actions:
            if isinstance(action, argparse._SubParsersAction | argparse._HelpAction):
                continue
            if action.help is argparse.SUPPRESS:  # a hidden deprecated alias
                continue
            if not (action.help or "").strip():
                missing.append(f"{sub.prog} {'/'.join(action.option_strings) or action.dest}")
    assert not missing, f"flags without help: {missing}"
    assert not no_common, f"commands without -v/-q/--log-file: {no_common}"
    assert {f"cornershot bench {name}" for name in BENCHMARKS} <= set(_names(parser))


def test_help_shows_the_defaults(capsys) -> None:
    assert main(["render", "--help"]) == 0
    out = capsys.readouterr().out
    assert "(default 840x480" in out and "--log-file FILE" in out
    assert main(["plan", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "default 9.81)" in out and "1-64 (default 8)" in out  # --gravity, --edge
    assert main(["play", "--help"]) == 0  # a default the formatter adds: --host's
    assert "(default $CORNERSHOT_HOST, else 127.0.0.1)" in " ".join(capsys.readouterr().out.split())


def test_the_parsers_launch_model_names_are_the_games() -> None:
    from game.launch import MODEL_NAMES

    assert LAUNCH_MODELS == MODEL_NAMES


def _blocked(tmp_path: Path) -> Path:
    """A place nothing can be written (below a regular file), even by root."""
    f = tmp_path / "a-file"
    f.write_text("x")
    return f / "sub"


def _bad_inputs(tmp: Path) -> list[tuple[list[str], int, str]]:
    """(argv, exit code, a word the one line must hold) for every sub-command."""
    blocked = _blocked(tmp)
    png = tmp / "s.png"
    return [
        (["play", "--port", "99999"], 2, "--port"),
        (["play", "--plan-budget", "-1"], 2, "--plan-budget"),
        (["play", "--levels", "abc"], 2, "--levels"),
        (["play", "--timeout", "0"], 2, "--timeout"),
        (["play", "--out", str(blocked)], 2, "--out"),
        (["demo", "--think-seconds", "nan"], 2, "--think-seconds"),
        (["demo", "--out", str(blocked)], 2, "--out"),
        (["demo", "--fresh"], 2, "--fresh"),
        (["replay", str(tmp / "missing")], 2, "does not exist"),
        (["replay", str(tmp), "--out", str(tmp / "inside")], 2, "inside the input"),
        (["serve", "--port", "99999"], 2, "--port"),
        (["serve", "--levels", str(tmp / "nope.xml")], 2, "cannot load levels"),
        (["serve", "--replay", str(tmp), "--out", str(tmp / "x")], 2, "inside the replayed"),
        (["render", str(tmp / "nope.xml"), "-o", str(png)], 2, "does not exist"),
        (["render", LEVEL, "-o", str(blocked / "x.png")], 2, "-o"),
        (["render", LEVEL, "-o", str(png), "--size", "0x0"], 2, "--size"),
        (["sim", LEVEL, "--shot", "abc", "--out", str(tmp / "r")], 2, "--shot"),
        (["sim", LEVEL, "--shot", "30", "--out", str(blocked)], 2, "--out"),
        (["sim", str(tmp / "nope.xml"), "--sweep", "1:2"], 2, "does not exist"),
        (["vision", str(tmp / "nope.png")], 2, "does not exist"),
        (["vision", LEVEL, "--out", str(blocked)], 2, "--out"),
        (["plan", str(tmp / "nope.png"), "--origin", "1,1", "--target", "2,2",
          "--velocity", "70"], 2, "does not exist"),
        (["plan", LEVEL, "--origin", "1,1", "--target", "2,2", "--velocity", "-3"], 2,
         "--velocity"),
        (["trajectory", "--sling", "1,2,3", "--target", "5,6"], 2, "--sling"),
        (["trajectory", "--sling", "179,262,18,73", "--target", "5,6", "--tap-percent",
          "150"], 2, "tap percentage"),
        (["bench", "nosuch"], 2, "invalid choice"),
        (["bench", "sim", str(tmp / "nope.xml")], 2, "expected an existing file"),
        (["bench", "reconstruct", str(tmp / "nope.xml")], 2, "expected an existing file"),
        (["bench", "btc", "--out", str(blocked)], 2, "--out"),
        (["bench", "protocol", "--rounds", "x"], 2, "--rounds"),
        (["bench", "launch", "--step", "x"], 2, "--step"),
        (["bench", "fidelity", "--seeds", "x"], 2, "--seeds"),
        (["bench", "records", "--cycles", "x"], 2, "--cycles"),
        (["bench", "vision", "--screenshots", str(tmp / "nope")], 2, "truth.json"),
        (["bench", "agent", "--jobs", "x"], 2, "--jobs"),
        (["bench", "all", "--runs", "nosuch"], 2, "unknown run"),
        (["bench", "all", "--write", str(tmp / "nope.md")], 2, "does not exist"),
        (["eval", str(tmp / "nope.xml"), "--out", str(tmp / "e")], 2, "nope.xml"),
        (["play", "--log-file", str(blocked / "log")], 2, "--log-file"),
        (["play", "--bogus"], 2, "cornershot play: unrecognized arguments: --bogus"),
        (["bench", "btc", "--bogus"], 2, "cornershot bench btc: unrecognized"),
        (["render"], 2, "required: LEVEL.xml"),
    ]


def test_bad_input_is_one_line_and_the_documented_exit_code(tmp_path, capsys) -> None:
    failures = []
    for argv, code, word in _bad_inputs(tmp_path):
        rc = main(argv)
        err = capsys.readouterr().err
        lines = err.strip().splitlines()
        cmd = " ".join(a for a in argv[:2] if not a.startswith("/") and "." not in a)
        ok = (rc == code and len(lines) == 1 and "Traceback" not in err
              and lines[0].startswith("cornershot ") and word in lines[0])
        if not ok:
            failures.append(f"{cmd}: rc {rc} (expected {code}), stderr {err!r}")
    assert not failures, "\n".join(failures)
    assert not (tmp_path / "inside").exists() and not (tmp_path / "x").exists()


def test_an_unexpected_error_is_one_line_and_the_traceback_only_with_v(monkeypatch,
                                                                       capsys) -> None:
    import game.cli

    def boom(args: argparse.Namespace) -> int:
        raise RuntimeError("kaput")

    monkeypatch.setattr(game.cli, "_run", boom)
    argv = ["trajectory", "--sling", "179,262,18,73", "--target", "560,330"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        "cornershot trajectory: unexpected RuntimeError: kaput (a bug; -v shows the traceback)"]
    assert main([*argv, "-v"]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_quiet_verbose_and_log_file(tmp_path, capsys) -> None:
    log = tmp_path / "run.log"
    bad = tmp_path / "bad.xml"
    bad.write_text(Path(LEVEL).read_text().replace("<Pig ", "<Pgi "))
    # a warning line of the simulator's loader goes to stderr, and to the log file
    assert main(["serve", "--levels", LEVEL, str(bad), "--port", "99999", "--log-file",
                 str(log)]) == 2
    assert capsys.readouterr().err.startswith("cornershot serve: --port")
    logging.getLogger("cornershot.test").warning("a warning outside main")
    assert main(["trajectory", "--sling", "179,262,18,73", "--target", "560,330", "-q",
                 "--log-file", str(log)]) == 0
    out = capsys.readouterr()
    assert "low" in out.out and out.err == ""
    assert log.exists()
    # main leaves the root logger as it found it
    assert not any(getattr(h, "_cornershot", False) for h in logging.getLogger().handlers)


def test_deprecated_spellings_still_work_and_say_so(tmp_path, capsys) -> None:
    png = tmp_path / "x.png"
    assert main(["render", LEVEL, "--out", str(png)]) == 0
    err = capsys.readouterr().err
    assert "--out is deprecated; use --output" in err and png.is_file()
    assert main(["vision", str(png), "--overlay", str(tmp_path / "ov"), "--json"]) == 0
    assert "--overlay is deprecated; use --out" in capsys.readouterr().err
    assert (tmp_path / "ov" / "x.overlay.png").is_file()


def test_cornershot_help_does_not_import_the_heavy_areas() -> None:
    """The CLI starts fast: building the parser imports no numpy, OpenCV, pymunk or PIL and no
    benchmark module (they load only when their command runs)."""
    import subprocess
    import sys

    code = ("import sys; from cornershot.cli import build_parser; build_parser(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('numpy', 'cv2', 'pymunk', 'PIL', 'tqdm') or m.startswith('benchmarks.')"
            " and m != 'benchmarks.cli'))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == "[]"


def test_license_and_citation_are_there_and_agree_with_the_package() -> None:
    import tomllib

    repo = Path(__file__).resolve().parent.parent
    meta = tomllib.loads((repo / "pyproject.toml").read_text())["project"]
    assert meta["license"]["text"] == "MIT"
    assert (repo / "LICENSE").read_text().startswith("MIT License\n")
    cff = (repo / "CITATION.cff").read_text()
    assert "cff-version: 1.2.0" in cff and "license: MIT" in cff
    assert f"version: {meta['version']}" in cff
    assert "family-names: Haase" in cff and "Behind The Corner" in cff  # the paper
