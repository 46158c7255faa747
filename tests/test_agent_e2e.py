"""End to end: the agent against the simulator's protocol server, in-process, on a free port.

Real sockets and protocol bytes, real vision, planner and physics. Also servers that misbehave:
one whose connection is cut mid-level (a raw-socket proxy), one that sends garbage screenshots,
one whose round ends (the termination byte) — the agent survives each and its log is complete.
Every round here is strict: a bug that a resilience boundary would swallow fails the test.
"""

from __future__ import annotations

import json
import socket
import threading
from pathlib import Path

import numpy as np
import pytest

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.session import play_round, simulator_model
from protocol import errors
from protocol.client import AgentClient
from protocol.server import GameServer

pytestmark = pytest.mark.slow

FAST_BACKOFF = Backoff(initial_s=0.05, factor=2.0, max_delay_s=0.2, max_tries=5)


def _bundled(pattern: str) -> list[Path]:
    from simulator.levels import bundled_level_paths

    return sorted(p for p in bundled_level_paths() if p.match(pattern))


@pytest.fixture(scope="module")
def plain_levels() -> list[Path]:
    """The ordinary bundled levels (``fixtures/levels/std_*.xml``)."""
    paths = _bundled("std_*.xml")
    assert len(paths) >= 2, "the bundled ordinary levels fixtures/levels/std_*.xml are missing"
    return paths


#: The launch model the simulator flies with: its default, Science Birds (the strategy test
#: plays the 2014 model too); every round here is told it.
SIM_MODEL = simulator_model()
assert SIM_MODEL.name == "sciencebirds"


def _server(paths, backend_cls=None, model: str | None = None, **kw) -> GameServer:
    from simulator.backend import SimulatorBackend
    from simulator.levels import load_levels

    levels = load_levels(paths)
    cls = backend_cls or SimulatorBackend
    flies = simulator_model(model)
    return GameServer(lambda: cls(levels, launch_model=flies), port=0, **kw).start()


def _config(**kw) -> PlayConfig:
    # the resilience tests play by the rules (fast); the strategy test thinks with the physics
    base = dict(max_attempts=1, plan_budget_s=1.0, backoff=FAST_BACKOFF, settle_poll_s=0.05,
                strict=True, launch_model=SIM_MODEL.name, physics=False)
    base.update(kw)
    return PlayConfig(**base)


def _lines(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def _counting(base):
    """A backend class that counts the shots every instance was asked for."""

    class Counting(base):
        shots: list[int] = []

        def shoot(self, shot, fast=False):
            Counting.shots.append(self.current_level())
            return super().shoot(shot, fast)

    Counting.shots = []
    return Counting


# --- the point of it all --------------------------------------------------------------------
@pytest.mark.parametrize("model", ["sciencebirds", "aibirds2014"])
def test_full_strategy_clears_behind_the_corner_levels_naive_cannot(tmp_path, model):
    btc = _bundled("btc_*.xml")[:4]  # keep the test short; the benchmark plays them all
    results = {}
    for strategy in ("full", "naive"):
        with _server(btc, model=model) as server:
            client = AgentClient(*server.address, timeout=120.0)
            results[strategy] = play_round(
                client, strategy=strategy,
                config=_config(max_attempts=1, physics=True, think_seconds=2.0,
                               launch_model=model),
                out=tmp_path / strategy, save_images=False,
            )
    full, naive = results["full"], results["naive"]
    won_full = {lv["level"] for lv in full.levels if lv["won"]}
    won_naive = {lv["level"] for lv in naive.levels if lv["won"]}
    by_rebound = {lv["level"] for lv in full.levels if lv["won"] and lv["methods"][-1] == "rebound"}
    assert len(won_full) >= 0.75 * len(btc), full.levels
    assert by_rebound - won_naive, (full.levels, naive.levels)  # rebound wins naive can't match
    assert full.total_score > naive.total_score


# --- misbehaving servers --------------------------------------------------------------------
class _Proxy:
    """Forwards TCP to ``upstream``, misbehaving once on its first connection.

    ``cut_at``: drop the connection at the n-th shot request (the reply never comes);
    ``corrupt_at``: replace the n-th screenshot reply's size header with an absurd one.
    """

    def __init__(self, upstream: tuple[str, int], *, cut_at: int = 0, corrupt_at: int = 0):
        self.upstream, self.cut_at, self.corrupt_at = upstream, cut_at, corrupt_at
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(4)
        self.address = self.listener.getsockname()
        self.connections = 0
        self.cut = self.corrupted = False
        self._corrupt_next = threading.Event()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                down, _ = self.listener.accept()
            except OSError:
                return
            self.connections += 1
            up = socket.create_connection(self.upstream)
            first = self.connections == 1
            threading.Thread(target=self._requests, args=(down, up, first), daemon=True).start()
            threading.Thread(target=self._replies, args=(up, down, first), daemon=True).start()

    @staticmethod
    def _close(*socks: socket.socket) -> None:
        for s in socks:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()

    def _requests(self, src: socket.socket, dst: socket.socket, watch: bool) -> None:
        counts = {31: 0, 11: 0}
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                mid = data[0]  # one request per sendall: the MID comes first
                if watch and mid in counts:
                    counts[mid] += 1
                    if mid == 31 and counts[31] == self.cut_at:
                        self.cut = True
                        break  # drop it: the reply never comes
                    if mid == 11 and counts[11] == self.corrupt_at:
                        self._corrupt_next.set()
                dst.sendall(data)
        except OSError:
            pass
        self._close(src, dst)

    def _replies(self, src: socket.socket, dst: socket.socket, watch: bool) -> None:
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                if watch and self._corrupt_next.is_set():
                    self._corrupt_next.clear()
                    self.corrupted = True
                    data = b"\x7f\xff\xff\xff\x00\x00\x00\x05" + data[8:]
                dst.sendall(data)
        except OSError:
            pass
        self._close(src, dst)

    def close(self) -> None:
        self.listener.close()


def test_connection_cut_mid_level_reconnects_resumes_and_logs_every_shot(plain_levels, tmp_path):
    from simulator.backend import SimulatorBackend

    backend = _counting(SimulatorBackend)
    with _server(plain_levels[:1], backend) as server:
        proxy = _Proxy(server.address, cut_at=1)
        try:
            client = AgentClient(*proxy.address, timeout=30.0)
            result = play_round(client, config=_config(max_attempts=1), out=tmp_path,
                                save_images=False)
        finally:
            proxy.close()
    assert proxy.cut and proxy.connections == 2
    assert result.exit_code == 0 and result.stop_reason == "done"
    events = [e["event"] for e in _lines(tmp_path / "events.jsonl")]
    assert "connection_lost" in events and "reconnected" in events
    shots = _lines(tmp_path / "shots.jsonl")
    # every shot is logged; the cut one, which never reached the server, says so
    assert len(shots) == len(backend.shots) + 1 >= 2
    assert [s["state_after"] for s in shots].count("CONNECTION_LOST") == 1
    assert shots[0]["state_after"] == "CONNECTION_LOST" and not shots[0]["accepted"]
    assert result.levels[0]["shots"] == len(shots)


def test_a_garbled_screenshot_reply_is_survived_by_reconnecting(plain_levels, tmp_path):
    with _server(plain_levels[:1]) as server:
        proxy = _Proxy(server.address, corrupt_at=1)
        try:
            result = play_round(AgentClient(*proxy.address, timeout=30.0),
                                config=_config(max_attempts=1), out=tmp_path, save_images=False)
        finally:
            proxy.close()
    assert proxy.corrupted and proxy.connections == 2
    assert result.exit_code == 0 and result.levels[0]["shots"] >= 1
    lost = [e for e in _lines(tmp_path / "events.jsonl") if e["event"] == "connection_lost"]
    assert len(lost) == 1 and issubclass(getattr(errors, lost[0]["error"]), errors.ProtocolError)


class _GarbageScreens:
    """Mixin: the first ``n_bad`` screenshots of a connection are noise of an odd size."""

    n_bad = 3

    def screenshot(self):
        self._bad = getattr(self, "_bad", 0) + 1
        if self._bad <= self.n_bad:
            rng = np.random.default_rng(self._bad)
            return rng.integers(0, 256, size=(37, 101, 3), dtype=np.uint8)
        return super().screenshot()


def test_garbage_screenshots_are_survived(plain_levels, tmp_path):
    from simulator.backend import SimulatorBackend

    class Garbage(_GarbageScreens, SimulatorBackend):
        pass

    with _server(plain_levels[:1], Garbage) as server:
        result = play_round(AgentClient(*server.address, timeout=30.0),
                            config=_config(max_attempts=1, sling_retries=3), out=tmp_path,
                            save_images=False)
    assert result.exit_code == 0 and result.levels[0]["shots"] >= 1
    events = [e["event"] for e in _lines(tmp_path / "events.jsonl")]
    assert events.count("no_sling") == 3
    first = _lines(tmp_path / "shots.jsonl")[0]
    assert len(first["fallbacks"]) == 3
    assert all(f.startswith("no sling (") for f in first["fallbacks"])


def test_termination_byte_ends_the_round_cleanly_with_a_complete_log(plain_levels, tmp_path):
    from simulator.backend import SimulatorBackend

    backend = _counting(SimulatorBackend)
    # a 2-second round: the server answers 0xFF to everything after that
    levels = plain_levels + _bundled("btc_*.xml")
    with _server(levels, backend, time_limit_min=2 / 60) as server:
        result = play_round(AgentClient(*server.address, timeout=30.0),
                            config=_config(max_attempts=3), out=tmp_path, save_images=False)
    assert result.exit_code == 0 and result.stop_reason == "terminated"
    assert _lines(tmp_path / "events.jsonl")[-1]["event"] == "terminated"
    shots = _lines(tmp_path / "shots.jsonl")
    # every shot the server made is logged; one whose request met the termination byte too,
    # marked TERMINATED and not accepted
    unmade = [s for s in shots if s["state_after"] == "TERMINATED" and not s["accepted"]]
    assert len(shots) - len(unmade) == len(backend.shots) >= 1 and len(unmade) <= 1
    assert all(s["state_after"] != "TERMINATED" for s in shots[:-1])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["stop_reason"] == "terminated"


def test_play_command_json_last_line(plain_levels, capsys, tmp_path):
    from cornershot.cli import main

    with _server(plain_levels[:1]) as server:
        code = main(["play", "--port", str(server.address[1]), "--levels", "1",
                     "--max-attempts", "1", "--plan-budget", "0.5", "--out", str(tmp_path),
                     "--launch-model", SIM_MODEL.name, "--json"])
    assert code == 0
    last = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(last) == {"levels_won", "total_score", "levels"}
    assert set(last["levels"][0]) == {"level", "won", "score", "shots", "methods"}
    shots = _lines(tmp_path / "shots.jsonl")
    assert len(shots) == last["levels"][0]["shots"]
    assert all((tmp_path / s["overlay"]).is_file() for s in shots)


def test_demo_plays_bundled_levels_and_prints_a_table(capsys):
    from cornershot.cli import main

    assert main(["demo", "--levels", "1", "--max-attempts", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    head = out.index(next(x for x in out if x.startswith("level  won")))
    row = out[head + 1].split()
    assert row[0] == "1" and row[1] in ("yes", "no")
    assert out[head + 2].startswith("levels won ")
