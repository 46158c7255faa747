"""all: rerun every benchmark and, with ``--write FILE``, rewrite RESULTS.md's generated blocks.

``cornershot bench all --write benchmarks/RESULTS.md`` runs each entry of :data:`RUNS` as its
own ``cornershot`` process (the documented command of its RESULTS.md section), one after the
other, and replaces the body of the block ``<!-- BEGIN name:generated -->`` … ``<!-- END
name:generated -->`` with the command, when and where it ran (date, wall time, load, cores,
commit) and its output (:mod:`benchmarks.results_md`); the hand-written analysis around the
blocks stays as it is. A run that fails keeps its block as it was and makes the exit code 1.
Every block asked for must exist in FILE before anything runs (exit 2 otherwise).
``--runs``/``--skip`` choose runs by name; ``--list`` prints them. The whole set takes about
11.5 minutes on the project's 2-core machine, 5 without ``bench agent`` (``docs/cli.md``).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from benchmarks.results_md import ResultsError, as_markdown, replace_blocks
from game.cli_support import RunFailed, UsageError, input_file, progress, say, shared_path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Run:
    """One block of RESULTS.md: its name, the ``cornershot`` arguments that make it (``{tmp}``
    is a scratch folder), and the file under ``{tmp}`` to take instead of stdout, if any."""

    name: str
    argv: tuple[str, ...]
    file: str | None = None

    @property
    def command(self) -> str:
        shown = " ".join(a if "{tmp}" not in a else a.replace("{tmp}", "TMP") for a in self.argv)
        return f"cornershot {shown}"


#: Every generated block, in RESULTS.md's order, with the command its section documents.
RUNS: tuple[Run, ...] = (
    Run("protocol", ("bench", "protocol", "--rounds", "300", "--repeats", "5", "--markdown")),
    Run("reliability", ("bench", "protocol", "--reliability")),
    Run("reliability-agent", ("bench", "records")),
    Run("btc", ("bench", "btc", "--out", "{tmp}/btc"), file="btc/btc.md"),
    Run("vision", ("bench", "vision")),
    Run("sim", ("bench", "sim")),
    Run("demo", ("demo",)),
    Run("launch", ("bench", "launch")),
    Run("fidelity", ("bench", "fidelity", "--seeds", "10")),
    Run("agent", ("bench", "agent", "--sets", "bundled,shared,phyq", "--perturb", "0.05,0",
                  "--jobs", "2", "--safety-factor", "100")),
    Run("reconstruct", ("bench", "reconstruct", "--shots", "12")),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--write", metavar="FILE", default=None,
                        help="rewrite the generated blocks of FILE (benchmarks/RESULTS.md); "
                        "without it the outputs are only printed")
    parser.add_argument("--runs", metavar="NAMES", default="",
                        help="comma-separated run names (see --list); default: every run")
    parser.add_argument("--skip", metavar="NAMES", default="",
                        help="comma-separated run names to leave out")
    parser.add_argument("--list", action="store_true",
                        help="print the runs (name and command) and exit")


def _chosen(args: argparse.Namespace) -> list[Run]:
    names = {r.name for r in RUNS}
    only = {n.strip() for n in args.runs.split(",") if n.strip()}
    skip = {n.strip() for n in args.skip.split(",") if n.strip()}
    unknown = sorted((only | skip) - names)
    if unknown:
        raise UsageError(f"--runs/--skip: unknown run {', '.join(unknown)}",
                         f"expected names from {', '.join(r.name for r in RUNS)}")
    return [r for r in RUNS if (not only or r.name in only) and r.name not in skip]


def _commit() -> str:
    """The source's commit (``+`` when the tree has local changes), or "" outside git."""
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain"],
                               capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return ""
    return head.stdout.strip() + ("+" if dirty.stdout.strip() else "")


def _load() -> float:
    return os.getloadavg()[0]


def _now() -> str:
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())


def _execute(run: Run, tmp: Path) -> tuple[int, str, str, float, float, float]:
    """Run one entry: exit code, its output, stderr's tail, wall seconds, load before/after."""
    argv = [a.replace("{tmp}", str(tmp)) for a in run.argv]
    env = {**os.environ, "CORNERSHOT_SHARED": str(shared_path())}
    load0, t0 = _load(), time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "cornershot.cli", *argv], cwd=tmp, env=env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True)
    wall = time.monotonic() - t0
    output = proc.stdout
    if proc.returncode == 0 and run.file is not None:
        path = tmp / run.file
        output = path.read_text(encoding="utf-8") if path.is_file() else ""
    tail = "\n".join(proc.stderr.strip().splitlines()[-5:])
    return proc.returncode, output, tail, wall, load0, _load()


def render(run: Run, output: str, wall: float, load0: float, load1: float, commit: str) -> str:
    """A block's body: the command and where and when it ran, then its output as Markdown."""
    when = _now()
    where = (f"{os.cpu_count()} cores, {platform.system()} {platform.machine()}, CPython "
             f"{platform.python_version()}" + (f", commit {commit}" if commit else ""))
    head = (f"Generated by `cornershot bench all` — `{run.command}` ({when}; {wall:.0f} s wall; "
            f"load {load0:.2f} → {load1:.2f}; {where}):")
    return f"{head}\n\n{as_markdown(output)}\n"


def run(args: argparse.Namespace) -> int:
    runs = _chosen(args)
    if args.list:
        for r in runs:
            print(f"{r.name:<18} {r.command}")
        return 0
    target = input_file(args.write, "--write") if args.write else None
    if target is not None:
        try:  # every block must be there before 15 minutes are spent
            replace_blocks(target.read_text(encoding="utf-8"), {r.name: "" for r in runs})
        except ResultsError as exc:
            raise UsageError(f"--write {target}: {exc}") from None
    commit, bodies, failed = _commit(), {}, []
    with tempfile.TemporaryDirectory(prefix="cornershot-bench-") as scratch, progress(
            len(runs), desc="bench all", unit="run") as bar:
        for r in runs:
            bar.set_postfix(run=r.name)
            tmp = Path(scratch) / r.name
            tmp.mkdir()
            code, output, tail, wall, load0, load1 = _execute(r, tmp)
            bar.update(1)
            if code != 0:
                failed.append(r.name)
                say("cornershot bench all", f"{r.name} failed (exit {code}, {wall:.0f} s): "
                    f"{tail or 'no error output'}")
                continue
            say("cornershot bench all", f"{r.name} done in {wall:.0f} s")
            bodies[r.name] = render(r, output, wall, load0, load1, commit)
            if target is None:
                print(f"## {r.name}\n\n{bodies[r.name]}")
    if target is not None and bodies:
        _write(target, bodies)
        say("cornershot bench all", f"rewrote {len(bodies)} block(s) of {target}")
    if failed:
        raise RunFailed(f"{len(failed)} run(s) failed: {', '.join(failed)}",
                        "their blocks were left as they were")
    return 0


def _write(target: Path, bodies: dict[str, str]) -> None:
    """Rewrite the blocks of ``target`` atomically (write beside it, then rename)."""
    text = replace_blocks(target.read_text(encoding="utf-8"), bodies)
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, target)
