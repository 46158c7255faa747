"""Whether the server answers ground truth decides where the full policy's world comes from.

The Science Birds servers (and ours) answer MID 62; the 2014 Chrome server does not. The agent
asks once, briefly, and rebuilds each scene from the ground truth where it is answered, else from
vision (``PlayConfig.ground_truth``: auto / on / off).
"""

from __future__ import annotations

import socket
import threading
import time

import pytest

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.session import play_round, simulator_model, simulator_server
from protocol.client import AgentClient
from protocol.local import LocalClient
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_levels

FAST = Backoff(initial_s=0.01, max_delay_s=0.02, max_tries=3)


class _ConfigureOnly:
    """A TCP server that answers configure (3 bytes) and nothing else: the 2014 server's way
    with a message it does not know."""

    def __init__(self) -> None:
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(4)
        self.address = self.listener.getsockname()
        self.requests: list[int] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            threading.Thread(target=self._talk, args=(conn,), daemon=True).start()

    def _talk(self, conn: socket.socket) -> None:
        with conn:
            while True:
                try:
                    data = conn.recv(64)
                except OSError:
                    return
                if not data:
                    return
                self.requests.append(data[0])
                if data[0] == 1:
                    conn.sendall(bytes([1, 0, 1]))

    def close(self) -> None:
        self.listener.close()


def test_a_server_that_never_answers_ground_truth_is_found_out_quickly() -> None:
    server = _ConfigureOnly()
    client = AgentClient(*server.address, timeout=30.0)
    try:
        client.connect()
        client.configure(1)
        t0 = time.monotonic()
        assert client.probe_ground_truth(0.5) is False
        assert time.monotonic() - t0 < 2.0  # the probe's wait, not the client's 30 s
        assert not client.connected  # the stream is out of step: closed for a fresh connect
        assert client.timeout == 30.0  # the short wait was for the probe only
    finally:
        client.close()
        server.close()
    assert 62 in server.requests


def test_our_server_and_the_in_process_game_answer_ground_truth() -> None:
    levels = load_levels(bundled_level_paths()[:1])
    local = LocalClient(lambda: SimulatorBackend(levels))
    local.configure(1)
    assert local.probe_ground_truth(0.5) is True
    with simulator_server(bundled_level_paths()[:1]) as server:
        with AgentClient(*server.address, timeout=10.0) as client:
            client.configure(1)
            assert client.probe_ground_truth(2.0) is True
            assert client.connected


@pytest.mark.parametrize("mode, source", [("auto", "truth"), ("off", "vision")])
def test_the_full_policy_rebuilds_scenes_from_where_the_server_allows(tmp_path, mode, source):
    paths = [p for p in bundled_level_paths() if p.name.startswith("btc_01")]
    config = PlayConfig(max_attempts=1, backoff=FAST, settle_poll_s=0.05, strict=True,
                        launch_model=simulator_model().name, think_seconds=1.0,
                        ground_truth=mode)
    with simulator_server(paths) as server:
        result = play_round(AgentClient(*server.address, timeout=60.0), config=config,
                            out=tmp_path, save_images=False)
    assert result.exit_code == 0
    shot = result.records[0]
    assert shot.choice == "simulated"
    assert shot.plan_detail["predicted"]["world"] == source
