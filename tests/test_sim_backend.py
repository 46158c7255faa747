"""The simulator backend: levels, shots, states and scores, over the real protocol server."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from game.launch.aibirds2014 import TrajectoryModel, reference_point, release_point
from protocol.backend import Shot
from protocol.gamestate import GameState
from simulator.backend import SimulatorBackend
from simulator.launch import FOCUS_TOLERANCE_PX, plan_launch
from simulator.levels import bundled_level_paths, load_level, parse_level

OPEN_PIG = """<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
<Birds><Bird type="BirdRed"/><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5">
<GameObjects><Pig type="BasicSmall" x="4" y="-3.265" /></GameObjects></Level>"""

#: A pig behind a static wall 2.5 units tall, 3 units before it.
WALLED_PIG = """<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
<Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
<Platform type="Platform" x="1.0" y="-2.25" scaleX="0.6" scaleY="3.9" />
<Pig type="BasicSmall" x="4" y="-3.265" /></GameObjects></Level>"""


def _pig_px(b: SimulatorBackend) -> tuple[float, float]:
    view = b.view()
    pig = next(s for s in view.sprites if s.kind == "pig")
    x, y = view.camera.to_screen([pig.circle[:2]])[0]
    return float(x), float(y)


def _aim(b: SimulatorBackend, target: tuple[float, float], high: bool = False) -> Shot:
    """The AIBirds model's shot at ``target`` (screen px), as an agent would make it."""
    box = b.sling_box()
    angles = TrajectoryModel().solve(box, target)
    angle = angles[-1] if high else angles[0]
    fx, fy = (int(v) for v in reference_point(box))
    rx, ry = release_point(box, angle)
    return Shot(fx, fy, rx - fx, ry - fy, 0, 0)


@pytest.fixture()
def open_pig() -> SimulatorBackend:
    return SimulatorBackend([parse_level(OPEN_PIG), parse_level(WALLED_PIG)])


def test_over_the_protocol_server_a_direct_shot_wins() -> None:
    from protocol.client import AgentClient
    from protocol.server import GameServer

    levels = [parse_level(OPEN_PIG), parse_level(WALLED_PIG)]
    with GameServer(lambda: SimulatorBackend(levels), port=0) as server:
        server.start()
        host, port = server.address
        with AgentClient(host, port, timeout=30) as client:
            assert client.configure(424242)[2] == 2
            assert client.load_level(1)
            image = client.do_screenshot()
            assert image.shape == (480, 840, 3)
            assert client.get_game_state() == GameState.PLAYING
            truth = client.get_ground_truth_without_screenshot()
            features = truth[0]["features"]
            sling = next(f for f in features if f["properties"]["label"] == "Slingshot")
            xs = [p[0] for p in sling["geometry"]["coordinates"][0]]
            ys = [p[1] for p in sling["geometry"]["coordinates"][0]]
            box = (min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys))
            pig = next(f for f in features if f["properties"].get("type") == "pig")
            px, py = np.asarray(pig["geometry"]["coordinates"][0][:-1], float).mean(axis=0)
            angle = TrajectoryModel().solve(box, (px, py))[0]
            fx, fy = (int(v) for v in reference_point(box))
            rx, ry = release_point(box, angle)
            assert client.shoot(fx, fy, rx - fx, ry - fy, 0, 0)
            assert client.get_game_state() == GameState.WON
            assert client.get_current_level_score() >= 5000
            assert client.get_my_score()[0] >= 5000


def test_the_4_int_form_uses_the_slings_own_focus_point(open_pig: SimulatorBackend) -> None:
    shot = _aim(open_pig, _pig_px(open_pig))
    absolute = Shot(None, None, shot.fx + shot.dx, shot.fy + shot.dy)
    assert open_pig.shoot(absolute)
    assert open_pig.state() == GameState.WON
    assert open_pig.current_level_score() == 5000 + 10000  # one pig, one unused bird


def test_focus_point_too_far_launches_nothing(open_pig: SimulatorBackend) -> None:
    shot = _aim(open_pig, _pig_px(open_pig))
    far = Shot(shot.fx + int(FOCUS_TOLERANCE_PX) + 5, shot.fy, shot.dx, shot.dy)
    assert open_pig.shoot(far)  # answers 1 all the same, as the game
    assert open_pig.state() == GameState.PLAYING
    assert len(open_pig.world.birds_waiting) == 2 and open_pig.world.pigs_left == 1
    near = Shot(shot.fx + 20, shot.fy - 20, shot.dx - 20, shot.dy + 20)  # same release point
    assert open_pig.shoot(near)
    assert open_pig.state() == GameState.WON


def test_a_shot_into_a_wall_does_not_reach_the_pig_behind_it(open_pig: SimulatorBackend) -> None:
    assert open_pig.load_level(2)
    shot = _aim(open_pig, _pig_px(open_pig))  # the low, direct parabola: it meets the wall
    assert open_pig.shoot(shot)
    assert open_pig.world.pigs_left == 1
    assert open_pig.state() == GameState.LOST  # its only bird is spent
    assert open_pig.current_level_score() == 0


def test_a_bundled_behind_the_corner_level_resists_the_direct_shot() -> None:
    path = next(p for p in bundled_level_paths() if p.stem.startswith("btc_02"))
    b = SimulatorBackend([load_level(path)])
    for high in (False, True):
        b.restart_level()
        shot = _aim(b, _pig_px(b), high=high)
        assert b.shoot(shot)
        assert b.world.pigs_left == 1


def test_fast_shot_answers_at_once_and_settles_lazily(open_pig: SimulatorBackend) -> None:
    shot = _aim(open_pig, _pig_px(open_pig))
    t0 = open_pig.world.time
    assert open_pig.shoot(shot, fast=True)
    assert open_pig._world.time - t0 < 0.05  # nothing simulated yet
    assert open_pig.state() == GameState.WON  # the next request runs the world to rest
    assert open_pig.my_scores()[0] == 15000


def test_lost_scores_and_levels(open_pig: SimulatorBackend) -> None:
    box = open_pig.sling_box()
    fx, fy = (int(v) for v in reference_point(box))
    backwards = Shot(fx, fy, 200, 0)  # pulled to the right: the bird flies off to the left
    assert open_pig.shoot(backwards) and open_pig.state() == GameState.PLAYING
    assert open_pig.shoot(backwards) and open_pig.state() == GameState.LOST
    assert not open_pig.shoot(backwards)  # nothing to shoot once lost
    assert open_pig.my_scores() == [0, 0]
    dimmed = open_pig.screenshot()
    assert dimmed.max() < 110  # the end panel dims the level
    assert open_pig.restart_level() and open_pig.state() == GameState.PLAYING
    assert not open_pig.load_level(3) and not open_pig.load_level(-1)
    assert open_pig.load_level(0) and open_pig.current_level() == 1
    assert open_pig.number_of_levels() == 2
    assert open_pig.load_next_available_level() == 2
    assert open_pig.set_simulation_speed(100) and not open_pig.set_simulation_speed(101)


def test_same_shot_same_outcome_bit_for_bit(open_pig: SimulatorBackend) -> None:
    shot = _aim(open_pig, (_pig_px(open_pig)[0] - 30, _pig_px(open_pig)[1]))
    results = []
    for _ in range(2):
        open_pig.restart_level()
        open_pig.shoot(shot)
        results.append((open_pig.world.score, json.dumps(open_pig.ground_truth()),
                        open_pig.screenshot().tobytes()))
    assert results[0] == results[1]


def test_launch_follows_the_aibirds_model() -> None:
    open_pig = SimulatorBackend([parse_level(OPEN_PIG)], launch_model="aibirds2014")
    box = open_pig.sling_box()
    model = TrajectoryModel()
    for angle in (10.0, 35.0, 60.0):
        open_pig.restart_level()
        fx, fy = (int(v) for v in reference_point(box))
        rx, ry = release_point(box, angle)
        launch = plan_launch(Shot(fx, fy, rx - fx, ry - fy), box, open_pig.camera(),
                             "aibirds2014")
        assert launch.pull == 1.0
        flight = model.flight_from_release(box, (rx, ry))  # the integer release point
        assert math.isclose(launch.actual_angle_deg, flight.actual_angle_deg, abs_tol=1e-9)
        open_pig.shoot(Shot(fx, fy, rx - fx, ry - fy), fast=True)
        world = open_pig._world
        world.step(40)  # 0.8 s of flight, before anything is hit
        pts = open_pig.camera().to_screen(np.asarray(world.trajectory[:40]))
        ys = flight.y_at(pts[:, 0])
        assert np.max(np.abs(ys - pts[:, 1])) < 0.5  # px: the parabola the agent expects


def test_sim_and_render_commands_write_frames_outcome_and_truth(tmp_path) -> None:
    from cornershot.cli import main

    level = next(p for p in bundled_level_paths() if p.stem.startswith("std_01"))
    png = tmp_path / "level.png"
    assert main(["render", str(level), "-o", str(png), "--truth", str(tmp_path / "t.json")]) == 0
    from PIL import Image

    assert Image.open(png).size == (840, 480)
    truth = json.loads((tmp_path / "t.json").read_text())["truth"]
    assert truth["sling_box"] == {"x": 183, "y": 332, "w": 18, "h": 64}
    assert truth["pig_count"] == 1 and truth["bird_on_sling"] == "RedBird"
    out = tmp_path / "run"
    assert main(["sim", str(level), "--shot", "6.1", "--out", str(out), "--every", "2"]) == 0
    outcome = json.loads((out / "outcome.json").read_text())
    assert outcome["state"] == "WON" and outcome["pigs_left"] == 0 and outcome["score"] >= 5000
    assert outcome["frames"] == len(list(out.glob("frame_*.png"))) >= 2
    assert main(["sim", str(level), "--shot", "6.1"]) == 2  # --shot needs --out


def test_a_safe_shot_replies_once_the_world_rests_on_simulated_time(
        open_pig: SimulatorBackend, monkeypatch: pytest.MonkeyPatch) -> None:
    import time

    def no_wall_clock() -> float:
        raise AssertionError("the simulator read the wall clock")

    shot = _aim(open_pig, (_pig_px(open_pig)[0] - 30, _pig_px(open_pig)[1]))  # short: a miss
    results = []
    for speed in (1, 50):
        open_pig.restart_level()
        assert open_pig.set_simulation_speed(speed)
        t0 = open_pig._world.time
        with monkeypatch.context() as m:
            for name in ("time", "monotonic", "perf_counter"):
                m.setattr(time, name, no_wall_clock)
            assert open_pig.shoot(shot)  # safe: returns only when everything rests
        world = open_pig._world
        assert world.is_stable() and not open_pig._pending
        assert world.time - t0 > 1.0  # the flight and the settling were simulated
        results.append((world.time - t0, world.score, open_pig.screenshot().tobytes()))
    assert results[0] == results[1]  # the speed setting changes nothing


@pytest.mark.parametrize("dialect", ["aibirds", "sciencebirds"])
def test_ground_truth_61_to_64_over_the_server(dialect: str) -> None:
    from protocol.client import AgentClient
    from protocol.server import GameServer

    path = next(p for p in bundled_level_paths() if p.stem.startswith("std_02"))
    level = load_level(path)
    with GameServer(lambda: SimulatorBackend([level]), port=0, dialect=dialect) as server:
        with AgentClient(*server.address, timeout=30, dialect=dialect) as client:
            image = client.do_screenshot()
            exact = client.get_ground_truth_without_screenshot()  # 62
            shown, with_image = client.get_ground_truth_with_screenshot()  # 61
            noisy = client.get_ground_truth_without_screenshot(noisy=True)  # 64
            noisy_shown, noisy_with = client.get_ground_truth_with_screenshot(noisy=True)  # 63
    assert np.array_equal(shown, image) and np.array_equal(noisy_shown, image)
    assert with_image == exact
    assert exact == json.loads(SimulatorBackend([level]).ground_truth())
    features = exact[0]["features"]
    assert exact[0]["type"] == "FeatureCollection"
    assert features[0]["properties"]["label"] == "Ground"
    assert all(f["type"] == "Feature" for f in features)
    kinds = [f["properties"].get("type") for f in features]
    assert kinds.count("pig") == len(level.pigs)
    for truth in (noisy, noisy_with):
        moved = truth[0]["features"]
        assert [f["properties"]["label"] for f in moved] == [
            f["properties"]["label"] for f in features]
        assert moved != features  # blocks jittered …
        for a, b in zip(moved, features):
            if a["geometry"]:
                d = np.abs(np.asarray(a["geometry"]["coordinates"][0], float)
                           - np.asarray(b["geometry"]["coordinates"][0], float))
                assert d.max() <= 2  # … by at most 2 px


def test_sim_and_render_name_the_broken_line_and_exit_non_zero(tmp_path, capsys) -> None:
    from cornershot.cli import main

    bad = tmp_path / "typo.xml"
    bad.write_text(OPEN_PIG.replace("<Pig ", "<Pgi "))
    for argv in (["render", str(bad), "-o", str(tmp_path / "x.png")],
                 ["sim", str(bad), "--shot", "30", "--out", str(tmp_path / "run")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert f"{bad}:3: <Pgi> unknown game object" in err and err.count("\n") == 1
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "run").exists()
