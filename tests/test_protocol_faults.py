"""The client against misbehaving servers: termination bytes, stalls, hang-ups mid-reply."""

from __future__ import annotations

import re
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator

import pytest

from protocol.client import AgentClient
from protocol.errors import (
    ConnectionLost,
    ProtocolError,
    ReplyMismatch,
    RequestTimeout,
    ServerTerminated,
)
from protocol.gamestate import GameState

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


# ----------------------------------------------------------------------------- issue 14
def _script(*steps: tuple[int, bytes]) -> Script:
    """Read each request (its length), answer with the bytes given; then stay open."""
    def script(conn: socket.socket) -> None:
        for request_len, reply in steps:
            got = b""
            while len(got) < request_len:
                chunk = conn.recv(request_len - len(got))
                if not chunk:
                    return
                got += chunk
            conn.sendall(reply)

    return script


def test_a_lone_0x02_after_configure_is_time_up_not_round_2(fake) -> None:
    # The 2014 master server after time-up: configure read 02 as round 2 and waited 13 min.
    c = _client(fake(_script((5, b"\x02"))), timeout=20.0)
    t0 = time.monotonic()
    with pytest.raises(ServerTerminated, match="0x02") as info:
        c.configure(28888)
    assert info.value.byte == 2 and c.terminated
    assert time.monotonic() - t0 < 5.0  # the grace for the rest of the reply, not the timeout


def test_configure_is_bounded_by_its_own_short_timeout(fake) -> None:
    c = AgentClient(port=fake(lambda conn: conn.recv(5)).port, timeout=30.0,
                    configure_timeout=0.4).connect()
    t0 = time.monotonic()
    with pytest.raises(RequestTimeout, match=r"configure \(1\) within 0.4 s"):
        c.configure(1)
    assert time.monotonic() - t0 < 5.0


def test_getstate_0x02_then_a_lone_0x02_probe_is_time_up(fake) -> None:
    # getState's 02 is EPISODE_MENU or the 2014 server's time-up: the getMyScore probe that
    # follows gets the lone byte again (84 bytes from a live server).
    c = _client(fake(_script((1, b"\x02"), (1, b"\x02"))), timeout=20.0)
    with pytest.raises(ServerTerminated, match="getState .* probe") as info:
        c.get_game_state()
    assert info.value.byte == 2 and c.terminated


def test_getstate_0x02_with_a_live_scores_probe_is_the_episode_menu(fake) -> None:
    c = _client(fake(_script((1, b"\x02"), (1, struct.pack("!21i", *range(21))))))
    assert c.get_game_state() is GameState.EPISODE_MENU
    assert c.connected


def test_a_negative_int_is_data_not_the_termination_byte(fake) -> None:
    # 0xFF starts −1 as it starts the termination byte: only a lone 0xFF ends the round.
    c = _client(fake(_script((1, b"\xff\xff\xff\xff"), (1, b"\xff\xff\xff\xfe"), (1, b"\xff"))))
    assert c.get_novelty_info() == -1
    assert c.get_novelty_info() == -2
    with pytest.raises(ServerTerminated, match="0xFF"):
        c.get_novelty_info()


def test_a_stray_byte_is_dropped_not_read_as_the_next_state(fake, caplog) -> None:
    # A server that sent one byte too many after a shot: the next getState read it as WON.
    def script(conn: socket.socket) -> None:
        conn.recv(25)
        conn.sendall(b"\x01")
        time.sleep(0.05)
        conn.sendall(b"\x06")  # stray
        conn.recv(1)
        conn.sendall(b"\x07")  # the real state: LOST

    c = _client(fake(script))
    assert c.shoot(188, 273, -725, 83, 0, 787) is True
    time.sleep(0.3)
    with caplog.at_level("WARNING", logger="protocol.client"):
        assert c.get_game_state() is GameState.LOST
    assert c.stray_bytes == 1
    assert "dropped 1 byte(s) the server sent unasked before getState" in caplog.text


def test_bytes_right_behind_a_reply_make_it_unusable(fake) -> None:
    c = _client(fake(_script((1, b"\x06\x07"))))
    with pytest.raises(ReplyMismatch, match=r"getState \(12\) reply: 1 more byte"):
        c.get_game_state()
    assert not c.connected  # nothing booked; the caller reconnects


def test_scores_a_byte_out_of_step_are_a_mismatch(fake) -> None:
    # A stray byte ahead of the reply: every score read is 256× off (a 1 996 488 848 total).
    real = struct.pack("!21i", *([12345, 0] * 10 + [7]))
    c = _client(fake(_script((1, b"\x07" + real[:-1]))))
    with pytest.raises(ReplyMismatch, match="expected a score 0..10000000, got"):
        c.get_my_score()


@pytest.mark.parametrize("dialect,byte,ok", [("aibirds", 8, False), ("aibirds", 13, False),
                                             ("sciencebirds", 9, True)])
def test_a_state_byte_the_dialect_does_not_have_is_a_mismatch(fake, dialect, byte, ok) -> None:
    c = _client(fake(_script((1, bytes((byte,))))), dialect=dialect)
    if ok:
        assert c.get_game_state() is GameState.NEWTRAININGSET
    else:
        with pytest.raises(ReplyMismatch, match=f"expected a game state 0-7 .*got {byte}"):
            c.get_game_state()


def test_screenshot_pixels_are_capped_before_anything_is_allocated(fake) -> None:
    c = _client(fake(_script((1, struct.pack("!ii", 8192, 8192)))), timeout=20.0)
    t0 = time.monotonic()
    with pytest.raises(ReplyMismatch, match=r"at most 4194304 pixels, got 8192×8192 = 67108864"):
        c.do_screenshot()
    assert time.monotonic() - t0 < 5.0  # refused at the header, not after a 200 MB wait


def test_a_bigger_cap_lets_a_big_screenshot_through(fake) -> None:
    w, h = 3000, 2000
    c = _client(fake(_script((1, struct.pack("!ii", w, h) + b"\x01" * (w * h * 3)))),
                max_pixels=w * h)
    assert c.do_screenshot().shape == (h, w, 3)


class TwoConnections:
    """Serves two connections in turn: the first answers, the second never does."""

    def __init__(self) -> None:
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.done = threading.Event()
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        first, _ = self.listener.accept()
        first.recv(1)
        first.sendall(b"\x05")
        second, _ = self.listener.accept()
        second.recv(2)  # loadLevel, never answered (the 2014 server after a reconnect)
        self.done.wait(10)
        first.close()
        second.close()
        self.listener.close()


def test_after_a_reconnect_a_request_waits_the_shorter_time() -> None:
    server = TwoConnections()
    try:
        c = AgentClient(port=server.port, timeout=30.0, reconnect_timeout=0.4).connect()
        assert c.get_game_state() is GameState.PLAYING and not c.reconnected
        c.close()
        c.connect()
        assert c.reconnected
        t0 = time.monotonic()
        with pytest.raises(RequestTimeout, match=r"loadLevel \(51\) within 0.4 s"):
            c.load_level(1)
        assert time.monotonic() - t0 < 5.0  # not the 30 s of an ordinary request
    finally:
        server.done.set()


@pytest.mark.parametrize("kw,message", [
    ({"timeout": 0}, "timeout must be a finite number of seconds > 0, got 0"),
    ({"timeout": float("inf")}, "timeout must be a finite number of seconds > 0, got inf"),
    ({"timeout": float("nan")}, "timeout must be a finite number of seconds > 0, got nan"),
    ({"timeout": "soon"}, "timeout must be a number of seconds > 0, got 'soon'"),
    ({"configure_timeout": -1}, "configure_timeout must be a finite number"),
])
def test_client_timeouts_are_validated_with_one_clear_error(kw, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        AgentClient(**kw)
