"""``LocalClient``: the in-process game gives exactly the replies of the socket path."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from protocol.client import AgentClient, GameClient
from protocol.errors import ConnectionLost, ServerTerminated
from protocol.gamestate import GameState
from protocol.local import LocalClient
from protocol.server import GameServer
from protocol.static import StaticBackend
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_levels


def _sling(ground_truth: list) -> tuple[int, int]:
    for f in ground_truth[0]["features"]:
        if f["properties"]["label"] == "Slingshot":
            xs = [p[0] for p in f["geometry"]["coordinates"][0]]
            ys = [p[1] for p in f["geometry"]["coordinates"][0]]
            return (min(xs) + max(xs)) // 2, min(ys) + (max(ys) - min(ys)) // 3
    raise AssertionError("no slingshot in the ground truth")


def session(c: GameClient) -> list[Any]:
    """A scripted game: every kind of request, two shots, a restart, the next level."""
    out: list[Any] = [c.configure(7), c.get_number_of_levels(), c.load_level(1)]
    out += [c.do_screenshot(), c.get_game_state()]
    truth = c.get_ground_truth_without_screenshot()
    fx, fy = _sling(truth)
    out += [truth, c.get_ground_truth_with_screenshot(noisy=True)]
    out += [c.shoot(fx, fy, -70, 35, 0, 0), c.get_game_state(), c.get_current_level_score()]
    out += [c.get_my_score(), c.get_ground_truth_without_screenshot(noisy=True)]
    if c.dialect.is_science_birds:
        out += [c.shoot_absolute(fx - 60, fy + 45, 0, 0, fast=True)]
    else:
        with pytest.raises(ValueError, match="exists only in the sciencebirds dialect"):
            c.shoot_absolute(fx - 60, fy + 45)
        out += [c.shoot(fx, fy, -60, 45, 0, 0, fast=True)]
    out += [c.do_screenshot()]
    out += [c.get_game_state(), c.get_best_scores(), c.restart_level(), c.do_screenshot()]
    out += [c.shoot_and_record_ground_truth(fx - 65, fy + 40, 0, 0, 1)]
    out += [c.load_next_available_level(), c.get_current_level(), c.do_screenshot()]
    out += [c.ready_for_new_set(), c.get_novelty_info(), c.set_game_simulation_speed(100)]
    out += [c.fully_zoom_in(), c.fully_zoom_out(), c.click_in_centre()]
    out += [c.report_novelty_likelihood(0.5, 0.5, [1, 2], 0, "x"),
            c.report_novelty_description("nothing new")]
    return out


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, tuple | list) and not hasattr(a, "_fields"):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def levels() -> list:
    return load_levels(bundled_level_paths()[:3])


@pytest.mark.parametrize("dialect", ["sciencebirds", "aibirds"])
def test_local_and_socket_sessions_give_identical_replies(levels: list, dialect: str) -> None:
    def factory() -> SimulatorBackend:
        return SimulatorBackend(levels, width=640, height=480, labels="dev")

    with LocalClient(factory, dialect=dialect) as local:
        in_process = session(local)
    with GameServer(factory, port=0, dialect=dialect) as server:
        with AgentClient(port=server.address[1], timeout=60, dialect=dialect) as remote:
            over_tcp = session(remote)
    assert len(in_process) == len(over_tcp)
    for i, (a, b) in enumerate(zip(in_process, over_tcp, strict=True)):
        assert _same(a, b), f"reply {i} differs: {a!r:.80} vs {b!r:.80}"
    assert in_process[3].shape == (480, 640, 3)  # a real screenshot went both ways
    assert isinstance(in_process[4], GameState)


def test_connect_starts_a_new_game_and_close_ends_it() -> None:
    games: list[StaticBackend] = []

    def factory() -> StaticBackend:
        games.append(StaticBackend(n_levels=4))
        return games[-1]

    client = LocalClient(factory)
    assert games == []  # built at the first request, as over the socket
    assert client.load_level(3) and client.get_current_level() == 3
    client.connect()  # a new connection is a new game
    assert client.get_current_level() == 1 and len(games) == 2 and games[0].closed
    client.close()
    assert games[1].closed and not client.connected
    with pytest.raises(ConnectionLost, match="closed"):
        client.get_game_state()


def test_a_single_backend_is_played_once() -> None:
    backend = StaticBackend()
    client = LocalClient(backend)
    assert client.get_game_state() is GameState.PLAYING and client.backend is backend
    client.close()
    assert backend.closed
    with pytest.raises(ConnectionLost, match="give it a factory"):
        client.connect()


def test_a_failing_factory_is_a_lost_connection() -> None:
    def broken() -> StaticBackend:
        raise RuntimeError("no game today")

    with pytest.raises(ConnectionLost, match="no game today"):
        LocalClient(broken).get_game_state()


def test_the_time_limit_ends_the_round_as_on_the_server() -> None:
    factory: Callable[[], StaticBackend] = StaticBackend
    client = LocalClient(factory, time_limit_min=0.2 / 60)
    assert client.configure(1) == (1, 1, 3)
    time.sleep(0.3)
    with pytest.raises(ServerTerminated, match="0xFF"):
        client.get_game_state()
    assert client.terminated
    with pytest.raises(ServerTerminated, match="ended the round"):
        client.get_game_state()
