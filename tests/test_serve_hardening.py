"""A server that cannot be knocked over (issue 14, items 1 and 4): a connection cap, the
file-descriptor limit, idle connections, lazy backends, a flood of unknown bytes."""

from __future__ import annotations

import logging
import socket
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from protocol.client import AgentClient
from protocol.gamestate import GameState
from protocol.server import GameServer
from protocol.static import StaticBackend

IMAGE = np.zeros((24, 32, 3), np.uint8)


@pytest.fixture
def thread_errors(monkeypatch: pytest.MonkeyPatch) -> list[BaseException]:
    errors: list[BaseException] = []
    monkeypatch.setattr(threading, "excepthook", lambda args: errors.append(args.exc_value))
    return errors


def _state_or_eof(sock: socket.socket, timeout: float = 5.0) -> bytes:
    """Ask getState; the reply byte, or b"" when the server closed the connection."""
    sock.settimeout(timeout)
    try:
        sock.sendall(b"\x0c")
        return sock.recv(1)
    except (ConnectionResetError, BrokenPipeError):
        return b""


def _recv_n(sock: socket.socket, n: int) -> bytes:
    got = b""
    while len(got) < n and (chunk := sock.recv(n - len(got))):
        got += chunk
    return got


def _wait_until(predicate, limit_s: float = 5.0) -> bool:
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


def test_beyond_max_clients_connections_are_closed_politely_with_one_log_line(
        thread_errors, caplog: pytest.LogCaptureFixture) -> None:
    with GameServer(lambda: StaticBackend(IMAGE), port=0, max_clients=2) as srv:
        kept = [socket.create_connection(srv.address) for _ in range(2)]
        assert all(_state_or_eof(s) == b"\x05" for s in kept)
        with caplog.at_level(logging.WARNING, logger="protocol.server"):
            extra = [socket.create_connection(srv.address) for _ in range(10)]
            assert [_state_or_eof(s) for s in extra] == [b""] * 10  # EOF: refused, not hung
        lines = [r for r in caplog.records if "refused" in r.getMessage()]
        assert len(lines) == 1 and "(--max-clients)" in lines[0].getMessage()
        assert srv.connections_refused == 10
        kept[0].close()
        assert _wait_until(lambda: srv.active_connections == 1)
        with AgentClient(port=srv.address[1], timeout=5) as again:  # a free place is served
            assert again.get_game_state() is GameState.PLAYING
        for s in kept[1:] + extra:
            s.close()
    assert not thread_errors


def test_an_idle_connection_is_closed_after_idle_timeout(thread_errors) -> None:
    with GameServer(lambda: StaticBackend(IMAGE), port=0, idle_timeout=0.3) as srv:
        with socket.create_connection(srv.address, timeout=5) as idle:
            assert _state_or_eof(idle) == b"\x05"
            t0 = time.monotonic()
            assert idle.recv(1) == b""  # closed by the server
            assert 0.2 < time.monotonic() - t0 < 3.0
        with AgentClient(port=srv.address[1], timeout=5) as busy:  # activity keeps it open
            for _ in range(4):
                time.sleep(0.15)
                assert busy.get_game_state() is GameState.PLAYING
    assert not thread_errors


def test_a_connection_builds_its_backend_at_its_first_request_not_at_accept() -> None:
    built: list[StaticBackend] = []

    def factory() -> StaticBackend:
        built.append(StaticBackend(IMAGE))
        return built[-1]

    with GameServer(factory, port=0) as srv:
        silent = [socket.create_connection(srv.address) for _ in range(5)]
        assert _wait_until(lambda: srv.active_connections == 5)
        assert built == []  # five connections, no game yet
        with socket.create_connection(srv.address, timeout=5) as junk:
            junk.sendall(b"\x63\x63")  # unknown MIDs need no game either
            assert _recv_n(junk, 2) == b"\x00\x00"
        assert built == []
        with AgentClient(port=srv.address[1], timeout=5) as c:
            c.get_game_state()
        assert len(built) == 1
        for s in silent:
            s.close()
    assert built[0].closed


def test_a_flood_of_unknown_bytes_logs_a_few_lines_then_closes(
        thread_errors, caplog: pytest.LogCaptureFixture) -> None:
    junk = bytes([99]) * 100_000  # 100 KB of an unknown MID: once 100 000 log lines
    with GameServer(lambda: StaticBackend(IMAGE), port=0, max_junk=4096) as srv:
        with caplog.at_level(logging.DEBUG, logger="protocol.server"):
            with socket.create_connection(srv.address, timeout=10) as s:
                try:
                    s.sendall(junk)
                except (ConnectionResetError, BrokenPipeError):
                    pass  # the server may close while we still send
                answered = bytearray()
                try:
                    while chunk := s.recv(65536):
                        answered += chunk
                except ConnectionResetError:
                    pass
            assert _wait_until(lambda: srv.active_connections == 0)
        # ERR for each until max_junk in a row (the close may reset the last few in flight)
        assert 0 < len(answered) <= 4096 and not any(answered)
        lines = [r.getMessage() for r in caplog.records if "unknown" in r.getMessage()]
        assert len(lines) == 3, lines  # the first byte, the closing, the count
        assert "4096 unknown bytes in a row" in lines[1]
        assert sum(len(r.getMessage()) for r in caplog.records) < 2000
        with AgentClient(port=srv.address[1], timeout=5) as c:
            assert c.get_game_state() is GameState.PLAYING
    assert not thread_errors


def test_unknown_bytes_between_requests_are_counted_not_fatal(
        caplog: pytest.LogCaptureFixture) -> None:
    with GameServer(lambda: StaticBackend(IMAGE), port=0, max_junk=3) as srv:
        with caplog.at_level(logging.INFO, logger="protocol.server"):
            with socket.create_connection(srv.address, timeout=5) as s:
                for _ in range(5):  # two unknown, one request: never three in a row
                    s.sendall(b"\x63\x63\x0c")
                    assert _recv_n(s, 3) == b"\x00\x00\x05"
            assert _wait_until(lambda: srv.active_connections == 0)
    assert "10 unknown bytes were answered ERR in all" in caplog.text


SERVER_AT_FD_LIMIT = textwrap.dedent("""
    import resource, sys
    import numpy as np
    from protocol.server import GameServer
    from protocol.static import StaticBackend
    limit = int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_NOFILE, (limit, limit))
    srv = GameServer(lambda: StaticBackend(np.zeros((8, 8, 3), np.uint8)), port=0,
                     max_clients=int(sys.argv[2]), backlog=256)
    print(srv.address[1], flush=True)
    srv.serve_forever()
""")


@pytest.fixture
def fd_limited_server() -> Iterator[tuple[subprocess.Popen, int]]:
    """A server process with 64 file descriptors and a cap (1000) it cannot reach."""
    proc = subprocess.Popen([sys.executable, "-c", SERVER_AT_FD_LIMIT, "64", "1000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        port = int(proc.stdout.readline())
        yield proc, port
    finally:
        proc.kill()
        proc.wait(10)


def test_at_the_file_descriptor_limit_the_server_sheds_clients_and_goes_on(
        fd_limited_server: tuple[subprocess.Popen, int]) -> None:
    proc, port = fd_limited_server
    socks = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(150)]
    try:
        answers = [_state_or_eof(s, timeout=10) for s in socks]
        served = answers.count(b"\x05")
        assert served + answers.count(b"") == 150  # every client answered or closed: none hung
        assert 20 < served < 64  # as many as the descriptors hold
        assert proc.poll() is None  # the server lives (before: a traceback at EMFILE)
    finally:
        for s in socks:
            s.close()
    time.sleep(0.5)
    with AgentClient(port=port, timeout=10) as c:  # descriptors freed: served again
        assert c.get_game_state() is GameState.PLAYING
    assert proc.poll() is None
