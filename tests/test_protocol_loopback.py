"""Client ↔ server over loopback, every message, both dialects, against an in-memory game."""

from __future__ import annotations

import socket
import struct
from collections.abc import Iterator

import numpy as np
import pytest

from protocol.backend import Shot
from protocol.client import AgentClient
from protocol.errors import ConnectionLost, ProtocolError
from protocol.gamestate import GameState
from protocol.server import GameServer
from protocol.static import StaticBackend

IMAGE = np.random.default_rng(7).integers(0, 256, (48, 84, 3), dtype=np.uint8)


class Game:
    """A server whose per-connection backends stay visible to the test."""

    def __init__(self, dialect: str = "aibirds", n_levels: int = 5, **kw: object) -> None:
        self.backends: list[StaticBackend] = []
        self.n_levels = n_levels
        self.server = GameServer(self._factory, port=0, dialect=dialect, **kw).start()
        self.port = self.server.address[1]

    def _factory(self) -> StaticBackend:
        b = StaticBackend(IMAGE, n_levels=self.n_levels)
        self.backends.append(b)
        return b

    def client(self, **kw: object) -> AgentClient:
        kw.setdefault("dialect", self.server.dialect.value)
        return AgentClient(port=self.port, timeout=5.0, **kw).connect()


@pytest.fixture
def game() -> Iterator[Game]:
    g = Game()
    yield g
    g.server.stop()


@pytest.fixture
def sb_game() -> Iterator[Game]:
    g = Game("sciencebirds", n_levels=300)
    yield g
    g.server.stop()


def test_binds_loopback_and_reports_its_port(game: Game) -> None:
    host, port = game.server.address
    assert host == "127.0.0.1" and port > 0
    assert game.server._listener.getsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR)


def test_every_aibirds_message(game: Game) -> None:
    with game.client() as c:
        assert c.configure(28888) == (1, 0, 5)
        backend = game.backends[0]
        assert backend.team_id == 28888 and backend.mode is None
        image = c.do_screenshot()
        assert image.dtype == np.uint8 and np.array_equal(image, IMAGE)
        assert c.get_game_state() is GameState.PLAYING
        assert c.load_level(3) is True and c.get_current_level() == 3
        assert c.load_level(9) is False and c.get_current_level() == 3
        assert c.load_level(0) is True and c.get_current_level() == 3
        assert c.restart_level() is True
        assert c.shoot(188, 273, -725, 83, 0, 787) is True
        assert backend.shots[-1] == (Shot(188, 273, -725, 83, 0, 787), False)
        assert c.shoot(188, 273, -725, 83, 0, 787, fast=True) is True
        assert backend.shots[-1] == (Shot(188, 273, -725, 83, 0, 787), True)
        # polar: r = 100, θ = 30° → dx = −r cos θ, dy = r sin θ
        assert c.shoot(200, 300, 100, 3000, 0, 0, polar=True) is True
        assert backend.shots[-1] == (Shot(200, 300, -87, 50, 0, 0), False)
        assert c.shoot(200, 300, 100, 9000, 5, 6, fast=True, polar=True) is True
        assert backend.shots[-1] == (Shot(200, 300, 0, 100, 5, 6), True)
        seq = [Shot(1, 2, 3, 4, 0, 5), (10, 20, -30, 40, 0, 0)]
        assert c.shoot_sequence(seq) == [True, True]
        assert backend.shots[-2:] == [(Shot(1, 2, 3, 4, 0, 5), False),
                                      (Shot(10, 20, -30, 40, 0, 0), False)]
        assert c.shoot_sequence([(200, 300, 100, 0, 0, 0)], fast=True, polar=True) == [True]
        assert backend.shots[-1] == (Shot(200, 300, -100, 0, 0, 0), True)
        assert c.fully_zoom_in() and backend.zoom == 1
        assert c.fully_zoom_out() and backend.zoom == -1
        assert c.click_in_centre() is True
        scores = c.get_my_score()
        assert len(scores) == 5 and scores[2] == 7 * backend.score_per_shot
        assert c.get_best_scores() == scores
        assert c.get_current_level_score() == 7 * backend.score_per_shot
        # the Science Birds additions also work in the aibirds dialect
        assert c.set_game_simulation_speed(20) is True and backend.speed == 20
        assert c.set_game_simulation_speed(100) is True and backend.speed == 100  # Phy-Q's
        assert c.set_game_simulation_speed(101) is False
        assert c.get_number_of_levels() == 5
        assert c.load_next_available_level() == 4 and c.get_current_level() == 4
        gt = c.get_ground_truth_without_screenshot()
        assert gt[0]["type"] == "FeatureCollection"
        image, gt2 = c.get_ground_truth_with_screenshot(noisy=True)
        assert gt2 == gt and np.array_equal(image, IMAGE)
        assert c.get_noisy_ground_truth_without_screenshot() == gt


def test_every_sciencebirds_difference(sb_game: Game) -> None:
    with sb_game.client() as c:
        assert c.configure(28888, mode=0) == (1, 0, 255)  # the reply byte saturates
        backend = sb_game.backends[0]
        assert backend.mode == 0
        assert c.load_level(300) is True and c.get_current_level() == 300
        assert len(c.get_my_score()) == 300  # [i32 n][n × i32]
        assert c.shoot_absolute(-537, 356, 0, 787) is True
        assert backend.shots[-1] == (Shot(None, None, -537, 356, 0, 787), False)
        assert c.shoot(188, 273, -725, 83, 0, 787, fast=True) is True
        assert backend.shots[-1] == (Shot(188, 273, -725, 83, 0, 787), True)
        assert c.shoot_absolute(1, 2, fast=True) is True
        assert backend.shots[-1] == (Shot(None, None, 1, 2, 0, 0), True)


def test_raw_bytes_known_vectors_against_the_server() -> None:
    g = Game(n_levels=21)
    try:
        with socket.create_connection(g.server.address, timeout=5) as s:
            s.sendall(bytes.fromhex("01000070d8"))
            assert _recv(s, 3).hex() == "010015"
            s.sendall(b"\x0b")
            w, h = struct.unpack("!ii", _recv(s, 8))
            assert (w, h) == (84, 48)
            assert _recv(s, w * h * 3) == IMAGE.tobytes()
            s.sendall(bytes.fromhex("1f000000bc00000111fffffd2b000000530000000000000313"))
            assert _recv(s, 1) == b"\x01"
            assert g.backends[0].shots[-1][0] == Shot(188, 273, -725, 83, 0, 787)
            s.sendall(b"\x17")  # getMyScore: 21 × i32 in the aibirds dialect
            assert len(_recv(s, 84)) == 84
            s.sendall(b"\x63")  # an unknown MID: 1-byte ERR, and the connection goes on
            assert _recv(s, 1) == b"\x00"
            s.sendall(b"\x0c")
            assert _recv(s, 1) == b"\x05"
    finally:
        g.server.stop()


def _recv(s: socket.socket, n: int) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        chunk = s.recv(n - len(buf))
        assert chunk, f"EOF after {len(buf)} of {n} bytes"
        buf += chunk
    return bytes(buf)


class Broken(StaticBackend):
    def screenshot(self) -> np.ndarray:
        raise RuntimeError("the renderer crashed")

    def ground_truth(self, noisy: bool = False) -> str:
        raise NotImplementedError("no ground truth here")

    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        raise RuntimeError("physics exploded")


def test_backend_failures_become_refusals_and_the_connection_survives() -> None:
    server = GameServer(Broken, port=0).start()
    try:
        with AgentClient(port=server.address[1], timeout=5) as c:
            with pytest.raises(ProtocolError, match="empty 0×0 image"):
                c.do_screenshot()
            assert c.connected  # a well-formed refusal leaves the stream in step
            with pytest.raises(ProtocolError, match="expected JSON, got empty"):
                c.get_ground_truth_without_screenshot()
            assert c.shoot(1, 2, 3, 4) is False
            assert c.shoot_sequence([(1, 2, 3, 4, 0, 0)] * 3) == [False] * 3
            assert c.get_game_state() is GameState.PLAYING
    finally:
        server.stop()


def test_a_broken_factory_closes_only_that_connection() -> None:
    calls = []

    def factory() -> StaticBackend:
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("no game today")
        return StaticBackend(IMAGE)

    server = GameServer(factory, port=0).start()
    try:
        with AgentClient(port=server.address[1], timeout=5) as c:
            with pytest.raises(ConnectionLost):
                c.get_game_state()
        with AgentClient(port=server.address[1], timeout=5) as c:
            assert c.get_game_state() is GameState.PLAYING
    finally:
        server.stop()


def test_each_connection_gets_its_own_backend_and_close_is_called(game: Game) -> None:
    with game.client() as a, game.client() as b:
        a.load_level(2)
        b.load_level(4)
        assert (a.get_current_level(), b.get_current_level()) == (2, 4)
    game.server.stop()
    assert len(game.backends) == 2 and all(bk.closed for bk in game.backends)


def test_stop_waits_for_a_slow_backend_close_after_the_client_hung_up() -> None:
    # The connection thread sees EOF and closes its backend; stop() must wait for that, even
    # when the client left first (the race that once made the test above flaky).
    import threading
    import time

    closed = threading.Event()

    class SlowClose(StaticBackend):
        def close(self) -> None:
            time.sleep(0.3)
            super().close()
            closed.set()

    server = GameServer(lambda: SlowClose(IMAGE), port=0).start()
    try:
        with AgentClient(port=server.address[1], timeout=5) as c:
            assert c.get_game_state() is GameState.PLAYING
        time.sleep(0.05)  # the server thread is now inside backend.close()
    finally:
        server.stop()
    assert closed.is_set()


def test_client_without_server_is_a_clear_connection_error() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ConnectionLost, match=f"could not connect to 127.0.0.1:{port}"):
        AgentClient(port=port, timeout=2).connect()
    with pytest.raises(ConnectionLost, match="not connected"):
        AgentClient(port=port).get_game_state()
