"""The Science Birds launch model: the game's launch code, its inverse, calibration, the
organisers' planner, model picking; and the simulator flying it to the pixel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from game.camera import BIRD_REST_OFFSET, Camera, sling_box
from game.launch import best_fit, pick_model
from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import LaunchError
from game.launch.sciencebirds import (
    BIRD_GRAVITY,
    ScienceBirds,
    launch_state,
    organisers_release_points,
    organisers_tap_ms,
)
from simulator.backend import SimulatorBackend
from simulator.levels import parse_level

OPEN = """<Level width="2"><Camera x="0" y="{cy}" minWidth="20" maxWidth="{mw}">
<Birds><Bird type="BirdRed"/><Bird type="BirdRed"/></Birds><Slingshot x="{sx}" y="-2.5">
<GameObjects><Pig type="BasicSmall" x="16" y="-3.265" /></GameObjects></Level>"""


def test_the_games_launch_speed_does_not_depend_on_the_angle() -> None:
    rest = (0.0, 0.0)
    for angle in (-30.0, 0.0, 20.0, 45.0, 70.0):
        t = math.radians(angle)
        start, v = launch_state(rest, (-5 * math.cos(t), -5 * math.sin(t)), dt=0.0)
        assert math.hypot(*v) == pytest.approx(10.0)                  # full drag: 10 u/s
        assert math.degrees(math.atan2(v[1], v[0])) == pytest.approx(angle)  # opposite the drag
        assert math.hypot(*start) == pytest.approx(1.0)               # clamped to 1 unit
    start, v = launch_state(rest, (-0.5, 0.0), dt=0.0)                 # half a drag
    assert start == (-0.5, 0.0) and v == (5.0, 0.0)
    # the semi-implicit step: vy lowered by g·dt/2
    _, v = launch_state(rest, (-3.0, 0.0))
    assert v[1] == pytest.approx(-0.5 * BIRD_GRAVITY * 0.02)
    with pytest.raises(LaunchError, match="away from the bird"):
        launch_state(rest, rest)


@pytest.mark.parametrize("size", [(840, 480), (640, 480)])
def test_aim_then_fly_hits_the_target(size: tuple[int, int]) -> None:
    cam = Camera(y=-1.0, max_width=35.0, width=size[0], height=size[1])
    box = sling_box(cam, (-12.0, -2.5))
    model = ScienceBirds(px_per_unit=cam.ppu)
    hits = 0
    for tx in np.linspace(cam.to_screen([[-8.0, 0]])[0][0], size[0] - 10, 9):
        for ty in (0.3 * size[1], 0.6 * size[1], 0.8 * size[1]):
            for aim in model.aim(box, (tx, ty)):
                if aim.launch_angle_deg > 80:   # near-vertical: whole pixels are too coarse
                    continue
                flight = model.fly(box, aim.release)
                assert abs(flight.y_at(tx) - ty) < 1.0, (tx, ty, aim)
                hits += 1
    assert hits >= 30


def test_out_of_reach_has_no_aim_and_both_arcs_are_labelled() -> None:
    box = (183, 332, 18, 64)
    model = ScienceBirds(px_per_unit=28.0)
    assert model.aim(box, (5000, 100)) == []
    assert model.aim(box, (700, 300)) == []   # just out of reach (0.15 units short)
    low, high = model.aim(box, (650, 300))
    assert (low.label, high.label) == ("low", "high") and low.launch_angle_deg < 45 < \
        high.launch_angle_deg
    with pytest.raises(LaunchError, match="0-100"):
        model.tap_ms(box, low.release, (650, 300), -5)
    assert model.tap_ms(box, low.release, (650, 300), 0) == 0


def _free_flight(backend: SimulatorBackend) -> list[tuple[float, float]]:
    """The recorded flight up to its first touch of the ground (the level has nothing else
    in the way)."""
    ground = backend.camera().ground_row
    out = []
    for x, y in backend.trail_px():
        if y > ground - 12:
            break
        out.append((x, y))
    return out


def _backend(size=(840, 480), level: str | None = None) -> SimulatorBackend:
    text = OPEN.format(cy=2, mw=30, sx=-8) if level is None else level
    return SimulatorBackend([parse_level(text)], width=size[0], height=size[1],
                            launch_model="sciencebirds")


@pytest.mark.parametrize("size,level", [
    ((840, 480), OPEN.format(cy=2, mw=30, sx=-8)),
    ((640, 480), OPEN.format(cy=-1, mw=35, sx=-12)),
])
def test_a_flight_in_the_simulator_matches_the_model_within_a_pixel(size, level) -> None:
    backend = _backend(size, level)
    cam, box = backend.camera(), backend.sling_box()
    sx, sy = backend.level.slingshot
    rest = cam.to_screen([[sx + BIRD_REST_OFFSET[0], sy + BIRD_REST_OFFSET[1]]])[0]
    model = ScienceBirds()
    for angle in (5.0, 30.0, 50.0, 70.0):
        backend.restart_level()
        release = model.release_point(box, angle)
        backend.play_release(release)
        trail = np.asarray(backend.trail_px())
        flight = model.fly_from(rest, cam.ppu, release)
        apex_x = flight.apex()[0]
        t_ms = np.arange(len(trail)) * 20.0
        x, y = flight.position(t_ms)
        before_apex = trail[:, 0] <= apex_x
        assert before_apex.sum() > 5
        err = np.hypot(x - trail[:, 0], y - trail[:, 1])[before_apex]
        assert err.max() < 1.0, (angle, err.max())
        # the agent's view (rest point and ppu from the sling box) is within a few px
        inferred = model.fly(box, release)
        assert abs(inferred.y_at(apex_x) - flight.y_at(apex_x)) < 6.0


def test_the_tap_fires_on_the_simulation_clock() -> None:
    backend = _backend()
    box = backend.sling_box()
    model = ScienceBirds(px_per_unit=backend.camera().ppu)
    release = model.release_point(box, 40.0)
    level = parse_level(OPEN.format(cy=2, mw=30, sx=-8).replace("BirdRed", "BirdYellow"))
    backend = SimulatorBackend([level], launch_model="sciencebirds")
    tap = model.tap_ms(box, release, (700, 300), 50)
    backend.play_release(release, tap_ms=tap)
    taps = [e for e in backend.world.events if e.what == "tap"]
    launch = next(e for e in backend.world.events if e.what == "launch")
    assert len(taps) == 1 and taps[0].time - launch.time == pytest.approx(tap / 1000, abs=0.011)


def test_calibration_fits_the_px_scale_from_a_simulated_flight() -> None:
    backend = _backend()
    box = backend.sling_box()
    guess = ScienceBirds(scale_units=3.2)               # 9 % off the simulator's sling box
    release = guess.release_point(box, 45.0)
    backend.play_release(release)
    trail = _free_flight(backend)
    tuned = guess.calibrate(trail, box, release)
    assert tuned.ppu(box) == pytest.approx(backend.camera().ppu, rel=0.01)
    assert tuned.trail_error(trail, box, release) < 1.5 < guess.trail_error(trail, box, release)
    # a synthetic trail of a known scale, and refusals
    truth = ScienceBirds(scale_units=2.7)
    flight = truth.fly(box, release)
    synthetic = [(x, flight.y_at(x)) for x in range(200, 700, 20)]
    assert ScienceBirds().calibrate(synthetic, box, release).scale_units == pytest.approx(
        2.7, rel=1e-6)
    assert ScienceBirds().calibrate([(300, 200), (400, 100), (500, 0)], box, release) == \
        ScienceBirds()   # a straight line: kept
    with pytest.raises(LaunchError, match="at least 3"):
        ScienceBirds().calibrate([(300, 200)], box, release)


def test_the_organisers_planner_rules() -> None:
    box = (183, 332, 18, 64)
    low, high = organisers_release_points(box, (700, 300))
    # reference point (int)(x + 0.45 w), (int)(y + 0.35 w); release 5 sling heights away
    ref = (int(183 + 0.45 * 18), int(332 + 0.35 * 18))
    for rel in (low, high):
        assert math.hypot(rel[0] - ref[0], rel[1] - ref[1]) == pytest.approx(320, abs=1.5)
    angle = [math.atan2(r[1] - ref[1], ref[0] - r[0]) for r in (low, high)]
    assert angle[0] < angle[1]
    # its parabola (9.5/2.7 scales per s, g = 0.48·9.81/2.7 scales per s²) meets the target,
    # apart from its ad-hoc patch of d·1e-4 rad (low)
    s = 82.0
    v, g = 9.5 / 2.7 * s, 0.48 * 9.81 / 2.7 * s
    x, y = 700 - ref[0], -(300 - ref[1])
    th = angle[0] - math.hypot(x, y) * 1e-4
    assert x * math.tan(th) - g * x * x / (2 * v * v * math.cos(th) ** 2) == pytest.approx(
        y, abs=3.0)
    assert organisers_release_points(box, (5000, 300)) == []
    assert organisers_tap_ms(box, low, (700, 300), 0) == 0
    assert 0 < organisers_tap_ms(box, low, (700, 300), 80) < 3000


def test_pick_model_from_dialect_size_and_a_flight() -> None:
    assert pick_model()[0].name == "aibirds2014"
    assert pick_model(dialect="sciencebirds")[0].name == "sciencebirds"
    assert pick_model(dialect="aibirds", screenshot_size=(640, 480))[0].name == "sciencebirds"
    with pytest.raises(LaunchError, match="dialect"):
        pick_model(dialect="chrome")
    for name in ("sciencebirds", "aibirds2014"):
        backend = SimulatorBackend([parse_level(OPEN.format(cy=2, mw=30, sx=-8))],
                                   launch_model=name)
        box = backend.sling_box()
        release = AIBirds2014().release_point(box, 62.0)
        backend.play_release(release)
        trail = _free_flight(backend)[1:]
        model, why = pick_model(trail=trail, sling=box, release=release)
        assert model.name == name, why
        _, errors = best_fit(trail, box, release)
        assert errors[name] < 1.0 < max(errors.values())


def test_the_trajectory_command_takes_a_model_and_refuses_bad_percentages(capsys) -> None:
    import json

    from cornershot.cli import main

    assert main(["trajectory", "--sling", "183,332,18,64", "--target", "600,300",
                 "--model", "sciencebirds", "--tap-percent", "80", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "sciencebirds" and out["reference_point"] == [192.0, 343.7]
    assert [s["label"] for s in out["shots"]] == ["low", "high"]
    assert all(s["tap_ms"] > 0 for s in out["shots"])
    assert main(["trajectory", "--sling", "179,262,18,73", "--target", "800,200",
                 "--json"]) == 0
    shots = json.loads(capsys.readouterr().out)["shots"]
    assert [s["label"] for s in shots] == ["low", "high"] and shots[0]["release"] == [-337, 779]
    assert main(["trajectory", "--sling", "179,262,18,73", "--target", "560,330",
                 "--tap-percent", "150"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["cornershot trajectory: expected a tap percentage in 0-100, got 150.0"]
