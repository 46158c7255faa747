"""Phy-Q / SAIL-ON clients run unmodified against ``cornershot serve --dialect sciencebirds``.

:class:`PhyQWire` re-implements, independently, how the organisers' Python client
(phy-q/benchmark ``sciencebirdsagents/Client/agent_client.py``) writes requests and reads
replies: ``struct.pack("!B" + fmt)`` in one ``sendall``; exact ``struct`` reads; the image
as ``[II]`` then ``recv(2048)`` pieces; the ground truth as ``[I len]`` then ``len`` bytes
whose last 5 characters it drops before ``json.loads``. A reply shorter than it reads hangs
that client (it waits 300 s); a longer one desynchronises it — so every reply must have
exactly the length its read consumes.

The recorded session ``fixtures/protocol/phyq_session.json`` was made by this module
(``CORNERSHOT_REGEN_FIXTURES=1 pytest tests/test_protocol_phyq.py``) from those byte
layouts, against :class:`PhyQGame` (a fixed image and a fixed dev-labelled ground truth, so
that the bytes depend on the protocol code only); the test replays it and compares every
reply byte for byte (short replies as hex, long ones by length and SHA-256).
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import struct
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from protocol.server import GameServer
from protocol.sockets import has_data
from protocol.static import StaticBackend
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_levels

FIXTURE = Path(__file__).resolve().parent.parent / "fixtures" / "protocol" / "phyq_session.json"

#: The types Phy-Q's SymbolicStateDevReader knows (its ``type_transformer`` keys): any other
#: label word raises KeyError in it.
PHYQ_TYPES = frozenset({
    "bird_blue", "bird_yellow", "bird_black", "bird_red", "bird_white", "platform",
    "pig_basic_big", "pig_basic_small", "pig_basic_medium", "TNT", "Slingshot", "ice",
    "stone", "wood", "unknown",
})


def phyq_type(label: str) -> str:
    """The type word Phy-Q's dev reader takes from a label: the label itself when it has one
    word; ``bird_<colour>``; ``pig_<a>_<b>``; else the first word (the material)."""
    words = label.split("_")
    if len(words) == 1:
        return label
    if words[0] == "bird":
        return "_".join(words[:2])
    if words[0] == "pig":
        return "_".join(words[:3])
    return words[0]


def read_dev_objects(ground_truth: list) -> dict[str, list[dict]]:
    """Objects by type, as the dev reader sorts them (Platform, Ground, Trajectory left out);
    an unknown type word fails the test as it would raise KeyError in Phy-Q."""
    out: dict[str, list[dict]] = {}
    for feature in ground_truth[0]["features"]:
        label = feature["properties"]["label"]
        if label in ("Platform", "Ground", "Trajectory"):
            continue
        kind = phyq_type(label)
        assert kind in PHYQ_TYPES, f"Phy-Q's dev reader would raise KeyError on {label!r}"
        assert feature["geometry"]["coordinates"][0], label  # it reads the vertices too
        out.setdefault(kind, []).append(feature)
    return out


class PhyQWire:
    """The organisers' client's byte handling (module docstring), recording what came."""

    def __init__(self, address: tuple[str, int], timeout: float = 10.0) -> None:
        self.sock = socket.create_connection(address, timeout=timeout)
        self.received = bytearray()

    def close(self) -> None:
        self.sock.close()

    def send(self, code: int, fmt: str = "", *args: object) -> bytes:
        message = struct.pack("!B" + fmt, code, *args)
        self.sock.sendall(message)
        return message

    def _recv(self, n: int) -> bytes:
        data = self.sock.recv(n)
        assert data, "server closed the connection"
        self.received += data
        return data

    def read(self, fmt: str) -> tuple:
        size = struct.calcsize("!" + fmt)
        data = b""
        while len(data) < size:
            data += self._recv(size - len(data))
        return struct.unpack("!" + fmt, data)

    def read_image(self) -> np.ndarray:
        width, height = self.read("II")
        total = width * height * 3
        data = self._recv(2048)  # as the organisers' client: one recv before looking at size
        while len(data) < total:
            data += self._recv(2048)
        return np.frombuffer(data, np.uint8).reshape(height, width, 3)

    def read_ground_truth(self) -> list:
        (length,) = self.read("I")
        data = b""
        while len(data) < length:
            data += self._recv(length - len(data))
        return json.loads(data.decode("UTF-8")[:-5])

    def read_batch(self) -> list:
        (count,) = self.read("I")
        return [self.read_ground_truth() for _ in range(count)]

    def read_scores(self) -> tuple:
        (n,) = self.read("I")
        return self.read("I" * n)


# --------------------------------------------------------------------------- the recording
IMAGE = np.random.default_rng(11).integers(0, 256, (480, 640, 3), dtype=np.uint8)


def _poly(x: int, y: int, w: int, h: int) -> list:
    return [[[x, y], [x + w, y], [x + w, y + h], [x, y + h], [x, y]]]


def _object(ident: int, label: str, box: tuple[int, int, int, int]) -> dict:
    return {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": _poly(*box)},
            "properties": {"id": str(ident), "label": label,
                           "colormap": [{"color": 100, "percent": 1.0}]}}


#: A dev-labelled ground truth as Science Birds' --dev mode writes it.
DEV_TRUTH = json.dumps([{"type": "FeatureCollection", "features": [
    {"type": "Feature", "geometry": {},
     "properties": {"id": "0", "label": "Ground", "yindex": 420, "colormap": []}},
    _object(1, "Slingshot", (140, 310, 14, 50)),
    _object(2, "bird_red_1", (144, 312, 8, 8)),
    _object(3, "bird_blue_1", (120, 410, 6, 6)),
    _object(4, "pig_basic_small_1", (500, 390, 12, 12)),
    _object(5, "wood_rect_fat_1", (480, 402, 40, 18)),
    _object(6, "TNT", (540, 400, 16, 16)),
    _object(7, "Platform", (560, 300, 60, 10)),
]}])


class PhyQGame(StaticBackend):
    """A fixed game for the recording: :data:`IMAGE`, :data:`DEV_TRUTH`, focus (147, 320)."""

    def __init__(self) -> None:
        super().__init__(IMAGE, n_levels=3, focus=(147, 320))

    def ground_truth(self, noisy: bool = False) -> str:
        return DEV_TRUTH


Step = tuple[str, Callable[[PhyQWire], bytes], Callable[[PhyQWire], object]]

#: The session: the SBEnvironmentWrapper's make / reset / step calls, then every other
#: request of the client. (name, send, read as the client reads it).
SESSION: list[Step] = [
    ("configure", lambda w: w.send(1, "IB", 2888, 1), lambda w: w.read("BBB")),
    ("set_game_simulation_speed 100", lambda w: w.send(2, "I", 100), lambda w: w.read("B")),
    ("get_game_state", lambda w: w.send(12), lambda w: w.read("B")),
    ("ready_for_new_set", lambda w: w.send(68), lambda w: w.read("IIIIBBB")),
    ("get_novelty_info", lambda w: w.send(69), lambda w: w.read("i")),
    ("load_level 1", lambda w: w.send(51, "I", 1), lambda w: w.read("B")),
    ("fully_zoom_out", lambda w: w.send(34), lambda w: w.read("B")),
    ("get_game_state", lambda w: w.send(12), lambda w: w.read("B")),
    ("get_symbolic_state_without_screenshot", lambda w: w.send(62),
     lambda w: w.read_ground_truth()),
    ("get_symbolic_state_with_screenshot", lambda w: w.send(61),
     lambda w: (w.read_ground_truth(), w.read_image())),
    ("get_noisy_ground_truth_with_screenshot", lambda w: w.send(63),
     lambda w: (w.read_ground_truth(), w.read_image())),
    ("get_noisy_ground_truth_without_screenshot", lambda w: w.send(64),
     lambda w: w.read_ground_truth()),
    ("shoot (4-int cshoot)", lambda w: w.send(31, "iiii", 87, 352, 0, 1500),
     lambda w: w.read("B")),
    ("fast_shoot (4-int cshoot)", lambda w: w.send(41, "iiii", 90, 350, 0, 0),
     lambda w: w.read("B")),
    ("shoot isPolar (4-int pshoot)", lambda w: w.send(32, "iiii", 80, 3000, 0, 0),
     lambda w: w.read("B")),
    ("fast_shoot isPolar (4-int pshoot)", lambda w: w.send(42, "iiii", 80, 4500, 0, 0),
     lambda w: w.read("B")),
    ("shoot_and_record_ground_truth", lambda w: w.send(38, "iiiii", 87, 352, 0, 0, 1),
     lambda w: w.read_batch()),
    ("get_current_score", lambda w: w.send(65), lambda w: w.read("I")),
    ("get_all_level_scores", lambda w: w.send(23), lambda w: w.read_scores()),
    ("get_number_of_levels", lambda w: w.send(15), lambda w: w.read("I")),
    ("get_current_level", lambda w: w.send(14), lambda w: w.read("I")),
    ("load_next_available_level", lambda w: w.send(53), lambda w: w.read("I")),
    ("restart_level", lambda w: w.send(52), lambda w: w.read("B")),
    ("report_novelty_likelihood",
     lambda w: w.send(66, "ffi3iii5s", 0.9, 0.1, 3, 1, -2, -398879789, 0, 5, b"novel"),
     lambda w: w.read("B")),
    ("report_novelty_description", lambda w: w.send(67, "I11s", 11, b"a new thing"),
     lambda w: w.read("B")),
    ("do_screenshot", lambda w: w.send(11), lambda w: w.read_image()),
    ("fully_zoom_in", lambda w: w.send(35), lambda w: w.read("B")),
    ("get_game_state", lambda w: w.send(12), lambda w: w.read("B")),
]


def _play(address: tuple[str, int]) -> list[dict]:
    wire = PhyQWire(address)
    steps = []
    try:
        for name, send, read in SESSION:
            start = len(wire.received)
            request = send(wire)
            read(wire)
            reply = bytes(wire.received[start:])
            # nothing beyond what the client read: a longer reply would shift its next read
            assert not has_data(wire.sock, 0.02), f"{name}: bytes beyond the client's read"
            step = {"name": name, "request": request.hex(), "reply_length": len(reply),
                    "reply_sha256": hashlib.sha256(reply).hexdigest()}
            if len(reply) <= 64:
                step["reply"] = reply.hex()
            steps.append(step)
    finally:
        wire.close()
    return steps


@pytest.fixture
def phyq_server() -> Iterator[GameServer]:
    server = GameServer(PhyQGame, port=0, dialect="sciencebirds").start()
    yield server
    server.stop()


def test_recorded_phyq_session_replays_byte_for_byte(phyq_server: GameServer) -> None:
    steps = _play(phyq_server.address)
    if os.environ.get("CORNERSHOT_REGEN_FIXTURES"):
        FIXTURE.parent.mkdir(parents=True, exist_ok=True)
        FIXTURE.write_text(json.dumps({
            "made_by": "tests/test_protocol_phyq.py with CORNERSHOT_REGEN_FIXTURES=1: the "
                       "organisers' client byte layouts against PhyQGame",
            "steps": steps}, indent=1) + "\n")
    recorded = json.loads(FIXTURE.read_text())["steps"]
    assert [s["name"] for s in steps] == [s["name"] for s in recorded]
    for got, want in zip(steps, recorded, strict=True):
        assert got == want, got["name"]


def test_the_recording_has_the_lengths_of_the_clients_layouts() -> None:
    by_name = {s["name"]: s for s in json.loads(FIXTURE.read_text())["steps"]}
    image = 8 + 640 * 480 * 3
    truth = 4 + len(DEV_TRUTH) + 5  # the 5-space pad the client drops
    assert by_name["configure"]["reply_length"] == struct.calcsize("!BBB") == 3
    assert by_name["ready_for_new_set"]["reply_length"] == struct.calcsize("!IIIIBBB") == 19
    assert by_name["get_novelty_info"]["reply_length"] == 4
    assert by_name["get_symbolic_state_without_screenshot"]["reply_length"] == truth
    assert by_name["get_symbolic_state_with_screenshot"]["reply_length"] == truth + image
    assert by_name["shoot_and_record_ground_truth"]["reply_length"] == 4 + truth
    assert by_name["get_all_level_scores"]["reply_length"] == 4 + 3 * 4
    for name in ("shoot (4-int cshoot)", "shoot isPolar (4-int pshoot)",
                 "report_novelty_likelihood", "report_novelty_description"):
        assert by_name[name]["reply"] == "01", name  # accepted, one byte


def test_phyq_shots_reach_the_game_as_the_client_means_them() -> None:
    games: list[PhyQGame] = []

    def factory() -> PhyQGame:
        games.append(PhyQGame())
        return games[-1]

    server = GameServer(factory, port=0, dialect="sciencebirds").start()
    try:
        _play(server.address)
    finally:
        server.stop()
    (game,) = games
    shots = [(s.fx, s.fy, s.dx, s.dy, s.t1, s.t2, fast) for s, fast in game.shots]
    assert shots[0] == (None, None, 87, 352, 0, 1500, False)  # absolute release point
    assert shots[1] == (None, None, 90, 350, 0, 0, True)
    assert shots[2] == (147, 320, -69, 40, 0, 0, False)  # r 80, θ 30° from the game's focus
    assert shots[3] == (147, 320, -57, 57, 0, 0, True)
    assert shots[4] == (None, None, 87, 352, 0, 0, False)  # 38: a safe shot
    assert game.novelty_reports == [(pytest.approx(0.9), pytest.approx(0.1),
                                     (1, -2, -398879789), 0, "novel"), "a new thing"]
    assert game.speed == 100


# --------------------------------------------------------------------------- the simulator
@pytest.fixture(scope="module")
def levels() -> list:
    return load_levels(bundled_level_paths())


def test_phyq_environment_wrapper_flow_against_the_simulator(levels: list) -> None:
    """make() → reset() → step() of Phy-Q's SBEnvironmentWrapper, as its bytes go, against
    ``serve --dialect sciencebirds --size 640x480`` (dev labels)."""
    server = GameServer(lambda: SimulatorBackend(levels[:1], width=640, height=480,
                                                 labels="dev"),
                        port=0, dialect="sciencebirds").start()
    wire = PhyQWire(server.address)
    try:
        wire.send(1, "IB", 2888, 1)
        wire.read("BBB")
        wire.send(2, "I", 100)
        assert wire.read("B") == (1,)  # speed 100 accepted
        wire.send(12)
        (state,) = wire.read("B")
        assert state == 5  # PLAYING: the wrapper sends readyForNewSet and is ready
        wire.send(68)
        assert len(wire.read("IIIIBBB")) == 7
        wire.send(51, "I", 1)
        assert wire.read("B") == (1,)
        wire.send(34)
        wire.read("B")
        wire.send(62)
        objects = read_dev_objects(wire.read_ground_truth())
        birds = sum(len(v) for k, v in objects.items() if k.startswith("bird_"))
        pigs = sum(len(v) for k, v in objects.items() if k.startswith("pig_"))
        assert birds == len(levels[0].birds) and pigs >= 1
        (sling,) = objects["Slingshot"]
        xs = [p[0] for p in sling["geometry"]["coordinates"][0]]
        ys = [p[1] for p in sling["geometry"]["coordinates"][0]]
        release = (min(xs) - 40, (min(ys) + max(ys)) // 2 + 30)  # pulled back, down-left
        wire.send(31, "iiii", *release, 0, 0)
        assert wire.read("B") == (1,)
        wire.send(62)
        after = read_dev_objects(wire.read_ground_truth())
        assert sum(len(v) for k, v in after.items() if k.startswith("bird_")) == birds - 1
        wire.send(12)
        assert wire.read("B")[0] in (5, 6, 7)
        wire.send(65)
        wire.read("I")
        wire.send(61)
        wire.read_ground_truth()
        assert wire.read_image().shape == (480, 640, 3)
    finally:
        wire.close()
        server.stop()


def test_dev_labels_of_every_bundled_level_read_as_phyq_reads_them(levels: list) -> None:
    for level in levels:
        backend = SimulatorBackend([level], width=640, height=480, labels="dev")
        objects = read_dev_objects(json.loads(backend.ground_truth()))
        pigs = sum(len(v) for k, v in objects.items() if k.startswith("pig_"))
        birds = sum(len(v) for k, v in objects.items() if k.startswith("bird_"))
        assert 1 <= pigs <= len(level.pigs), level.source
        assert birds == len(level.birds), level.source
        assert len(objects["Slingshot"]) == 1
        blocks = sum(len(objects.get(m, [])) for m in ("wood", "ice", "stone"))
        assert blocks <= len(level.blocks), level.source
