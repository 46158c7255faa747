"""records: the agent's records and exits under abuse — kills, torn writes, two runs, dead servers.

Three probes (issue 14, items 5–8, 10), each against the simulator's protocol server or a
hostile one on 127.0.0.1, in this process or in ``cornershot play`` subprocesses:

- **kill-resume**: ``--cycles`` times, a ``cornershot play`` run on one ``--out`` is killed
  with SIGKILL at a random moment after it has logged a shot, and (half the time) a torn line —
  a random prefix of a record — is appended to ``shots.jsonl`` and/or ``events.jsonl``, as a
  kill in mid-write leaves it; then the run is started again on the same folder. A last run
  plays to the end. Reported: shots logged, torn lines repaired, gaps, duplicate numbers,
  lines that do not parse, whether ``summary.json`` agrees with the log, duplicate attempts;
- **one writer**: a second run started on the folder of a running one: its exit code, what it
  says, how long it took to refuse;
- **a server that accepts reconnects and never answers** (configure is answered, nothing
  else, as the 2014 server's loadLevel after a drop): the time ``play_round`` takes to give
  up, with the reconnect budget ``--budget`` and without one (the old behaviour: three drops
  per level, every level), in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.session import bundled_levels, play_round, simulator_server
from game.cli_support import add_alias, track
from protocol.client import AgentClient


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cycles", type=int, default=10, help="kill-resume cycles (10)")
    parser.add_argument("--seed", type=int, default=0, help="the kills' random moments (0)")
    parser.add_argument("--budget", type=float, default=8.0, metavar="S",
                        help="the reconnect budget of the dead-server probe (8 s)")
    parser.add_argument("--server-levels", dest="levels", type=int, default=10, metavar="N",
                        help="levels the dead server claims to have (10)")
    add_alias(parser, "--levels", "--server-levels", type=int, dest="levels")
    parser.add_argument("--before", metavar="DIR", default=None,
                        help="also run the kill-resume probe with the agent/ package in DIR "
                        "(e.g. git archive HEAD agent | tar -x -C DIR), a same-run before/after")
    parser.add_argument("--json", action="store_true", help="one JSON line with every figure")


# --------------------------------------------------------------------------- kill-resume
def _play_cmd(port: int, out: Path, *extra: str) -> list[str]:
    # the naive strategy: many shots and lost attempts, so every cycle has something to cut
    return [sys.executable, "-m", "cornershot.cli", "play", "--port", str(port), "--out", str(out),
            "--strategy", "naive", "--max-attempts", "3", *extra]


def _lines(path: Path) -> list[str]:
    return path.read_text(encoding="utf-8", errors="replace").splitlines() if path.exists() \
        else []


def _wait_for_shot(out: Path, before: int, proc: subprocess.Popen, limit_s: float) -> bool:
    """Until the log has more lines than ``before`` (True) or the run ended (False)."""
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline and proc.poll() is None:
        if len(_lines(out / "shots.jsonl")) > before:
            return True
        time.sleep(0.05)
    return False


def _tear(path: Path, rng: random.Random) -> bool:
    """Append a random prefix of the log's last line (no newline): a write cut short."""
    lines = _lines(path)
    if not lines:
        return False
    line = lines[-1]
    with path.open("ab") as fh:
        fh.write(line[: rng.randrange(1, max(2, len(line) - 1))].encode())
    return True


def _parse(path: Path) -> tuple[list[dict[str, Any]], int]:
    """A log's JSON lines, and how many lines are not JSON (torn, or glued to a torn one)."""
    parsed, bad = [], 0
    for line in _lines(path):
        try:
            parsed.append(json.loads(line))
        except json.JSONDecodeError:
            bad += 1
    return parsed, bad


def _check(out: Path) -> dict[str, Any]:
    """The invariants of a records folder after the cycles."""
    parsed, bad = _parse(out / "shots.jsonl")
    events, bad_events = _parse(out / "events.jsonl")
    numbers = [r.get("shot") for r in parsed]
    expected = list(range(1, len(parsed) + 1))
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else None
    # the per-level shot counts add up to the log (and so does shots_logged, where written)
    agrees = summary is not None and summary.get("shots_logged", len(parsed)) == len(parsed) \
        and sum(lv["shots"] for lv in summary["levels"]) == len(parsed)
    starts = [(r["level"], r["attempt"]) for r in parsed if r.get("shot_in_attempt") == 1]
    return {
        "shots_logged": len(parsed),
        "lines_not_json": bad,
        "event_lines_not_json": bad_events,
        "gaps": len(set(expected) - set(numbers)),
        "duplicates": len(numbers) - len(set(numbers)),
        "out_of_order": int(numbers != expected),
        "summary_agrees": agrees,
        "duplicate_attempts": len(starts) - len(set(starts)),
        "torn_repaired": sum(1 for e in events if e.get("event") == "records_repaired"),
        "resumed": sum(1 for e in events if e.get("event") == "resumed"),
        "interrupted_shots": sum(1 for r in parsed if r.get("state_after") == "INTERRUPTED"),
    }


def _kill_resume(args: argparse.Namespace, before: str | None = None) -> dict[str, Any]:
    """The kill-resume probe; ``before`` a folder whose ``agent/`` package the runs use."""
    with tempfile.TemporaryDirectory(prefix="bench-records-") as tmp:
        # ``python -m`` puts the working folder first on sys.path: there, agent/ is DIR's
        return _kill_resume_in(args, Path(tmp) / "records", before)


def _kill_resume_in(args: argparse.Namespace, out: Path, cwd: str | None) -> dict[str, Any]:
    rng = random.Random(args.seed)
    torn = killed = 0
    start = time.monotonic()
    with simulator_server(bundled_levels()) as server:
        port = server.address[1]
        for _ in track(range(args.cycles), desc="kill-resume", unit="cycle"):
            before = len(_lines(out / "shots.jsonl"))
            proc = subprocess.Popen(_play_cmd(port, out), stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL, cwd=cwd)
            if _wait_for_shot(out, before, proc, 60.0):
                time.sleep(rng.uniform(0.0, 0.8))  # anywhere in the next shot
            if proc.poll() is None:
                proc.send_signal(signal.SIGKILL)
                killed += 1
            proc.wait()
            if rng.random() < 0.5:
                torn += _tear(out / "shots.jsonl", rng)
            if rng.random() < 0.3:
                torn += _tear(out / "events.jsonl", rng)
        final = subprocess.run(_play_cmd(port, out, "--max-attempts", "1"),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               timeout=600, cwd=cwd)
    return {"cycles": args.cycles, "killed": killed, "torn_lines_written": torn,
            "final_exit": final.returncode, "wall_s": round(time.monotonic() - start, 1),
            **_check(out)}


# ----------------------------------------------------------------------------- one writer
def _second_run(args: argparse.Namespace) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="bench-lock-") as tmp:
        return _second_run_in(Path(tmp) / "records")


def _second_run_in(out: Path) -> dict[str, Any]:
    with simulator_server(bundled_levels()) as server:  # all of them: the first run lasts
        port = server.address[1]
        first = subprocess.Popen(_play_cmd(port, out), stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
        try:
            _wait_for_shot(out, 0, first, 60.0)
            t = time.monotonic()
            second = subprocess.run(_play_cmd(port, out), capture_output=True, text=True,
                                    timeout=120)
            refused_s = time.monotonic() - t
        finally:
            first.kill()
            first.wait()
    said = [x for x in second.stderr.splitlines() if "in use by" in x]
    says = said[0].split(": ", 1)[-1] if said else second.stderr.strip()[-200:]
    return {"exit": second.returncode, "refused_s": round(refused_s, 2),
            "says": says.replace(str(out), "DIR")}


# -------------------------------------------------------------------------- a dead server
class _Mute:
    """Accepts connections, answers configure (round 1, no limit, ``levels`` levels), then
    reads every request and answers nothing."""

    def __init__(self, levels: int) -> None:
        self.levels = levels
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.address = self.listener.getsockname()
        self.connections = 0
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            self.connections += 1
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        with conn:
            try:
                head = conn.recv(5)  # configure: MID 1 + the team id
                if head[:1] == b"\x01":
                    conn.sendall(bytes([1, 0, self.levels]))
                while conn.recv(4096):
                    pass
            except OSError:
                pass

    def close(self) -> None:
        self.listener.close()


def _dead_server(budget: float | None, levels: int) -> dict[str, Any]:
    mute = _Mute(levels)
    try:
        host, port = mute.address[0], int(mute.address[1])
        client = AgentClient(host, port, timeout=4.0, reconnect_timeout=1.0)
        config = PlayConfig(reconnect_budget_s=budget,
                            backoff=Backoff(initial_s=0.1, factor=2.0, max_delay_s=1.0,
                                            max_tries=10))
        t = time.monotonic()
        result = play_round(client, config=config)
        wall = time.monotonic() - t
    finally:
        mute.close()
    return {"budget_s": budget, "gave_up_s": round(wall, 1), "exit": result.exit_code,
            "stop_reason": result.stop_reason[:80], "connections": mute.connections}


def run(args: argparse.Namespace) -> int:
    load = os.getloadavg()[0]
    kill = _kill_resume(args)
    old = _kill_resume(args, args.before) if args.before else None
    lock = _second_run(args)
    bounded = _dead_server(args.budget, args.levels)
    unbounded = _dead_server(None, args.levels)
    ratio = round(bounded["gave_up_s"] / max(0.1, unbounded["gave_up_s"]), 2)
    report = {"load": round(load, 2), "kill_resume": kill, "kill_resume_before": old,
              "second_run": lock,
              "dead_server": {"bounded": bounded, "unbounded": unbounded, "ratio": ratio}}
    if args.json:
        print(json.dumps(report, separators=(",", ":")))
        return 0
    print(f"bench records (load {load:.2f})")
    print("kill-resume: " + ", ".join(f"{k} {v}" for k, v in kill.items()))
    if old is not None:
        print(f"kill-resume, agent/ of {args.before}: " +
              ", ".join(f"{k} {v}" for k, v in old.items()))
    print("second run on the same --out: " + ", ".join(f"{k} {v}" for k, v in lock.items()))
    for name, row in (("with", bounded), ("without", unbounded)):
        print(f"dead server, {name} a reconnect budget: " +
              ", ".join(f"{k} {v}" for k, v in row.items()))
    print(f"dead server: bounded / unbounded give-up time {ratio}")
    return 0
