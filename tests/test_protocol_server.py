"""Server robustness: bad and truncated requests, hang-ups, random bytes, load, time limit."""

from __future__ import annotations

import logging
import random
import socket
import struct
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from protocol.backend import Shot
from protocol.client import AgentClient
from protocol.errors import ConnectionLost, ServerTerminated
from protocol.gamestate import GameState
from protocol.messages import MID
from protocol.server import GameServer
from protocol.static import StaticBackend

IMAGE = np.random.default_rng(3).integers(0, 256, (48, 84, 3), dtype=np.uint8)


@pytest.fixture
def thread_errors(monkeypatch: pytest.MonkeyPatch) -> list[BaseException]:
    """Exceptions that escape any thread (a server thread must never die of one)."""
    errors: list[BaseException] = []
    monkeypatch.setattr(threading, "excepthook", lambda args: errors.append(args.exc_value))
    return errors


@pytest.fixture
def server(thread_errors: list[BaseException]) -> Iterator[GameServer]:
    s = GameServer(lambda: StaticBackend(IMAGE, n_levels=5), port=0, io_timeout=2.0).start()
    yield s
    s.stop()
    assert not thread_errors


def _drain(sock: socket.socket, limit_s: float = 5.0) -> bytes:
    """Everything the server sends until it closes (bounded)."""
    sock.settimeout(limit_s)
    out = bytearray()
    while True:
        chunk = sock.recv(65536)
        if not chunk:
            return bytes(out)
        out += chunk


def test_truncated_request_closes_only_that_connection_with_one_log_line(
    server: GameServer, caplog: pytest.LogCaptureFixture
) -> None:
    with AgentClient(port=server.address[1], timeout=5) as other:
        assert other.load_level(2)
        with caplog.at_level(logging.INFO, logger="protocol.server"):
            with socket.create_connection(server.address) as bad:
                bad.sendall(b"\x1f\x00\x01")  # a cshoot with 2 of its 24 body bytes
                bad.shutdown(socket.SHUT_WR)
                assert _drain(bad) == b""  # closed without a reply
        lines = [r for r in caplog.records if "truncated" in r.getMessage()]
        assert len(lines) == 1 and lines[0].levelno == logging.WARNING
        message = lines[0].getMessage()
        assert "cshoot (31) request: expected 24 body bytes, got 2 then EOF" in message
        assert other.get_current_level() == 2  # undisturbed


def test_a_body_that_never_comes_times_out_on_the_server(thread_errors) -> None:
    with GameServer(lambda: StaticBackend(IMAGE), port=0, io_timeout=0.3) as srv:
        with socket.create_connection(srv.address) as bad:
            bad.sendall(b"\x33")  # loadLevel without its level byte, then silence
            assert _drain(bad) == b""
        with AgentClient(port=srv.address[1], timeout=5) as ok:
            assert ok.get_game_state() is GameState.PLAYING


def test_client_hanging_up_mid_reply_does_not_disturb_others(server: GameServer) -> None:
    big = GameServer(lambda: StaticBackend(), port=0).start()  # 840×480 screenshots
    try:
        for _ in range(5):
            with socket.create_connection(big.address) as s:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                s.sendall(b"\x0b" * 20)  # 20 screenshots requested, none read: reset
        with AgentClient(port=big.address[1], timeout=5) as c:
            assert c.do_screenshot().shape == (480, 840, 3)
    finally:
        big.stop()


def test_unknown_mids_get_one_err_byte_each(server: GameServer) -> None:
    with socket.create_connection(server.address, timeout=5) as s:
        s.sendall(bytes([0, 3, 99, 200, 255]))
        got = b""
        while len(got) < 5:
            got += s.recv(5)
        assert got == b"\x00" * 5
        s.sendall(b"\x0c")
        assert s.recv(1) == b"\x05"


def test_random_byte_streams_never_crash_the_server(server: GameServer) -> None:
    rng = random.Random(20261213)
    deadline = time.monotonic() + 60.0  # bounded in time as well as count (a hang, not speed)
    streams = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 1500)))
               for _ in range(40)]
    # every MID followed by garbage, and the shapes that need care
    streams += [bytes([m]) + bytes(rng.randrange(256) for _ in range(40)) for m in MID]
    streams += [b"\x21\xff" + b"\x1f" * 100, b"\x21\x05" + b"\x63" * 125, b"\x01" * 3]
    for data in streams:
        assert time.monotonic() < deadline
        with socket.create_connection(server.address, timeout=5) as s:
            try:  # the server may close first: a count inside a 66/67 body that cannot be
                s.sendall(data)
                s.shutdown(socket.SHUT_WR)
                _drain(s)
            except OSError:
                pass
    # still serving, every connection thread gone
    with AgentClient(port=server.address[1], timeout=5) as c:
        assert c.get_game_state() is GameState.PLAYING
        assert np.array_equal(c.do_screenshot(), IMAGE)
    for _ in range(200):  # threads leave after closing their backend: generous under load
        if len(server._conns) <= 1:
            break
        time.sleep(0.05)
    assert len(server._conns) <= 1


def test_eight_clients_times_100_requests_in_order_and_complete(server: GameServer) -> None:
    n_clients, n_requests = 8, 100
    failures: list[str] = []

    def agent(i: int) -> None:
        try:
            with AgentClient(port=server.address[1], timeout=10) as c:
                c.configure(1000 + i)
                level = i % 5 + 1
                assert c.load_level(level)
                for k in range(n_requests):
                    op = k % 5
                    if op == 0:
                        assert np.array_equal(c.do_screenshot(), IMAGE)
                    elif op == 1:
                        assert c.shoot(i, k, -k, i, 0, k)
                    elif op == 2:
                        assert c.get_current_level() == level
                    elif op == 3:
                        assert c.get_game_state() is GameState.PLAYING
                    else:
                        assert c.get_current_level_score() == 100 * (k // 5 + 1)
        except Exception as exc:  # collected, the test asserts none
            failures.append(f"client {i}: {exc!r}")

    threads = [threading.Thread(target=agent, args=(i,)) for i in range(n_clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert not failures
    assert not any(t.is_alive() for t in threads)


def test_shots_reach_each_clients_own_backend_in_order(thread_errors) -> None:
    backends: list[StaticBackend] = []
    lock = threading.Lock()

    def factory() -> StaticBackend:
        b = StaticBackend(IMAGE)
        with lock:
            backends.append(b)
        return b

    with GameServer(factory, port=0) as srv:
        def agent(i: int) -> None:
            with AgentClient(port=srv.address[1], timeout=10) as c:
                c.configure(i)
                for k in range(30):
                    c.shoot(100, 300, -k, i, 0, 0, fast=True)

        threads = [threading.Thread(target=agent, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
    by_team = {b.team_id: b for b in backends}
    assert sorted(by_team) == [0, 1, 2, 3]
    for i, b in by_team.items():
        assert [s for s, _ in b.shots] == [Shot(100, 300, -k, i, 0, 0) for k in range(30)]


def test_time_limit_switches_to_termination_bytes_then_drops_clients(thread_errors) -> None:
    limit_min = 0.4 / 60  # 0.4 s
    srv = GameServer(lambda: StaticBackend(IMAGE), port=0, time_limit_min=limit_min,
                     drop_after_s=0.6).start()
    try:
        c = AgentClient(port=srv.address[1], timeout=5).connect()
        assert c.configure(1) == (1, 1, 3)  # the time-limit byte is rounded up to 1 minute
        raw = socket.create_connection(srv.address, timeout=5)
        time.sleep(0.5)
        assert srv.time_up()
        with pytest.raises(ServerTerminated, match="0xFF"):
            c.get_game_state()
        cshoot = bytes.fromhex("1f000000bc00000111fffffd2b000000530000000000000313")
        for request in (b"\x0b", cshoot, b"\x63", b"\x33\x01"):
            raw.sendall(request)
            assert raw.recv(16) == b"\xff"  # one termination byte per request, body consumed
        assert _drain(raw, 5.0) == b""  # dropped once time limit + drop_after_s passed
        raw.close()
        srv._thread.join(5)
        assert not srv._thread.is_alive()  # the round is over: the server stopped
    finally:
        srv.stop()


def test_stop_drops_idle_clients_promptly(thread_errors) -> None:
    srv = GameServer(lambda: StaticBackend(IMAGE), port=0).start()
    clients = [AgentClient(port=srv.address[1], timeout=5).connect() for _ in range(4)]
    assert all(c.get_game_state() is GameState.PLAYING for c in clients)
    t0 = time.monotonic()
    srv.stop()
    assert time.monotonic() - t0 < 5.0
    for c in clients:
        with pytest.raises(ConnectionLost):
            c.get_game_state()


def test_port_is_reusable_right_after_stop(thread_errors) -> None:
    srv = GameServer(lambda: StaticBackend(IMAGE), port=0).start()
    port = srv.address[1]
    with AgentClient(port=port, timeout=5) as c:
        c.get_game_state()
    srv.stop()
    again = GameServer(lambda: StaticBackend(IMAGE), port=port).start()  # SO_REUSEADDR
    try:
        with AgentClient(port=port, timeout=5) as c:
            assert c.get_game_state() is GameState.PLAYING
    finally:
        again.stop()
