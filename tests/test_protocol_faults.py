"""The client against misbehaving servers: termination bytes, stalls, hang-ups mid-reply."""

from __future__ import annotations

import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator

import pytest

from protocol.client import AgentClient
from protocol.errors import ConnectionLost, ProtocolError, RequestTimeout, ServerTerminated

Script = Callable[[socket.socket], None]


class FakeServer:
    """Accepts one connection and runs ``script(conn)`` on it."""

    def __init__(self, script: Script) -> None:
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.port = self.listener.getsockname()[1]
        self.script = script
        self.received = bytearray()
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        conn, _ = self.listener.accept()
        conn.settimeout(5)
        try:
            self.script(conn)
        except OSError:
            pass
        finally:
            self.done.wait(5)  # keep the socket open until the test is done with it
            conn.close()
            self.listener.close()

    def close(self) -> None:
        self.done.set()
        self.thread.join(5)


@pytest.fixture
def fake() -> Iterator[Callable[[Script], FakeServer]]:
    servers: list[FakeServer] = []

    def make(script: Script) -> FakeServer:
        servers.append(FakeServer(script))
        return servers[-1]

    yield make
    for s in servers:
        s.close()


def _reply_with(data: bytes, request_len: int = 1) -> Script:
    def script(conn: socket.socket) -> None:
        got = b""
        while len(got) < request_len:
            got += conn.recv(request_len - len(got))
        conn.sendall(data)

    return script


def _client(server: FakeServer, timeout: float = 2.0, **kw: object) -> AgentClient:
    return AgentClient(port=server.port, timeout=timeout, **kw).connect()


@pytest.mark.parametrize("call,request_len", [
    (lambda c: c.do_screenshot(), 1),
    (lambda c: c.get_game_state(), 1),
    (lambda c: c.get_my_score(), 1),
    (lambda c: c.configure(1), 5),
    (lambda c: c.shoot(1, 2, 3, 4), 25),
    (lambda c: c.get_ground_truth_without_screenshot(), 1),
    (lambda c: c.load_next_available_level(), 1),
])
def test_0xff_is_termination_wherever_a_reply_starts(fake, call, request_len) -> None:
    server = fake(_reply_with(b"\xff", request_len))
    c = _client(server)
    with pytest.raises(ServerTerminated, match="0xFF"):
        call(c)
    assert c.terminated and not c.connected
    with pytest.raises(ServerTerminated, match="ended the round"):
        c.get_game_state()


@pytest.mark.parametrize("call,request_len", [
    (lambda c: c.shoot(188, 273, -725, 83, 0, 787), 25),
    (lambda c: c.load_level(1), 2),
    (lambda c: c.fully_zoom_out(), 1),
    (lambda c: c.restart_level(), 1),
    (lambda c: c.shoot_sequence([(1, 2, 3, 4, 0, 0)] * 2), 52),
])
def test_0x02_in_place_of_ok_err_is_termination(fake, call, request_len) -> None:
    server = fake(_reply_with(b"\x02", request_len))
    c = _client(server)
    with pytest.raises(ServerTerminated, match="0x02") as info:
        call(c)
    assert info.value.byte == 2 and c.terminated


def test_each_request_goes_out_in_one_write(fake) -> None:
    # The 2014 server reads the body only if it is there right after the MID: the request
    # must arrive whole. A server that reads once sees all 25 bytes.
    seen: list[bytes] = []

    def script(conn: socket.socket) -> None:
        time.sleep(0.2)
        seen.append(conn.recv(4096))
        conn.sendall(b"\x01")

    server = fake(script)
    c = _client(server)
    assert c.shoot(188, 273, -725, 83, 0, 787) is True
    assert seen[0].hex() == "1f000000bc00000111fffffd2b000000530000000000000313"


def test_a_stalling_server_times_out_instead_of_hanging(fake) -> None:
    server = fake(lambda conn: conn.recv(1))  # reads the request, never answers
    c = _client(server, timeout=0.5)
    t0 = time.monotonic()
    with pytest.raises(RequestTimeout, match=r"no complete reply to doScreenShot \(11\) within"):
        c.do_screenshot()
    assert time.monotonic() - t0 < 3.0  # bounded (generous: not a speed assertion)
    assert not c.connected


def test_a_trickling_server_is_bounded_by_one_deadline(fake) -> None:
    def script(conn: socket.socket) -> None:
        conn.recv(1)
        conn.sendall(struct.pack("!ii", 840, 480))
        for _ in range(100):  # 1 byte every 50 ms: each recv is quick, the call is not
            conn.sendall(b"\x00")
            time.sleep(0.05)

    server = fake(script)
    c = _client(server, timeout=0.6)
    t0 = time.monotonic()
    with pytest.raises(RequestTimeout, match="expected .* more bytes after"):
        c.do_screenshot()
    assert time.monotonic() - t0 < 3.0


def test_a_server_closing_mid_screenshot_is_connection_lost(fake) -> None:
    def script(conn: socket.socket) -> None:
        conn.recv(1)
        conn.sendall(struct.pack("!ii", 840, 480) + b"\x10" * 500_000)
        conn.shutdown(socket.SHUT_WR)

    server = fake(script)
    c = _client(server)
    with pytest.raises(ConnectionLost, match=r"doScreenShot \(11\).*expected 709600 more bytes"):
        c.do_screenshot()
    assert not c.connected


def test_implausible_screenshot_size_is_a_protocol_error(fake) -> None:
    server = fake(_reply_with(struct.pack("!ii", 840, 100_000)))
    c = _client(server)
    with pytest.raises(ProtocolError, match="got 840×100000"):
        c.do_screenshot()


def test_bad_ok_byte_names_what_came(fake) -> None:
    server = fake(_reply_with(b"\x09", 1))
    c = _client(server)
    with pytest.raises(ProtocolError, match=r"fullyZoomIn \(35\) reply: expected 0 or 1, got 0x09"):
        c.fully_zoom_in()


def test_ground_truth_from_a_server_with_another_suffix(fake) -> None:
    body = b'[{"type": "FeatureCollection", "features": []}]\r\n\x00\x00\x00'
    server = fake(_reply_with(struct.pack("!i", len(body)) + body))
    c = _client(server)
    assert c.get_ground_truth_without_screenshot() == [
        {"type": "FeatureCollection", "features": []}
    ]


def test_three_byte_configure_reply_then_next_request_in_step(fake) -> None:
    def script(conn: socket.socket) -> None:
        conn.recv(5)
        conn.sendall(bytes.fromhex("010015"))
        conn.recv(1)
        conn.sendall(b"\x05")

    server = fake(script)
    c = _client(server)
    assert c.configure(28888) == (1, 0, 21) and c.n_levels == 21
    assert int(c.get_game_state()) == 5
