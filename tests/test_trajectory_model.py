"""The AIBirds launch model: the worked example of ../shared/trajectory.md, round trips,
calibration, and the bridge to the rebound planner's pixel physics."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from game import cli as trajectory_cli
from game.launch.aibirds2014 import (
    ANGLE_THRESHOLDS_RAD,
    TIME_UNIT_MS,
    TrajectoryError,
    TrajectoryModel,
    actual_angle_for_launch,
    actual_to_launch,
    is_flyable,
    launch_angle_for_actual,
    launch_speed,
    launch_to_actual,
    planner_physics,
    reference_point,
    release_angle,
    release_point,
    scene_scale,
)

SLING = (179, 262, 18, 73)
TARGET = (560, 330)


def test_worked_example_to_the_pixel_and_millisecond() -> None:
    model = TrajectoryModel()
    assert model.scale_factor == 1.005
    assert reference_point(SLING) == (188.0, 273.0)
    assert scene_scale(SLING) == 91.0
    releases = model.release_points(SLING, TARGET)
    assert len(releases) == 1  # the high solution is above 75°
    rel = releases[0]
    assert (rel[0] - 188, rel[1] - 273) == (-725, 83)
    angle = model.solve(SLING, TARGET)[0]
    assert angle == pytest.approx(6.53, abs=0.005)
    assert angle == pytest.approx(release_angle(SLING, rel), abs=1e-12)
    assert model.tap_time_ms(SLING, TARGET, angle, 60) == 787
    assert model.tap_time_ms(SLING, TARGET, angle, 0) == 0
    assert [release_point(SLING, a) for a in (10, 30, 45, 60)] == [
        (-530, 399), (-444, 638), (-328, 789), (-177, 905)
    ]
    assert TIME_UNIT_MS == 815


def test_both_solutions_hit_the_target_low_first() -> None:
    model = TrajectoryModel()
    target = (700, 300)
    angles = model.solve(SLING, target)
    assert len(angles) == 2 and angles[0] < angles[1] < 75.0
    for angle in angles:
        y = model.flight(SLING, angle).y_at(target[0])
        assert abs(y - target[1]) < 2.0, (angle, y)


def test_out_of_reach_and_behind_the_sling_have_no_solution() -> None:
    model = TrajectoryModel()
    assert model.solve(SLING, (5000, 300)) == []
    assert model.solve(SLING, (100, 300)) == []


def test_speed_table_lookup() -> None:
    # below the first threshold V[0]; [T0, T1) V[0]; [T5, T6) V[5]; above the last V[12]
    assert launch_speed(0.0, 1.0) == 2.9
    assert launch_speed(0.14, 1.0) == 2.9
    assert launch_speed(0.6, 1.0) == 2.8
    assert launch_speed(1.3, 1.0) == 2.73
    assert launch_to_actual(0.05) == pytest.approx(0.025)
    assert launch_to_actual(0.6) == pytest.approx(0.6 - 0.054)
    assert launch_to_actual(1.3) == pytest.approx(1.3 - 0.025)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-1.0, max_value=1.4))
def test_actual_to_launch_inverts_launch_to_actual(launch: float) -> None:
    actual = launch_to_actual(launch)
    assert launch_to_actual(actual_to_launch(actual)) == pytest.approx(actual, abs=1e-12)


def test_gaps_of_the_correction_table_are_reported() -> None:
    # C drops by 0.010 at the 0.476 rad threshold: actual directions 0.410–0.420 rad can't be flown
    assert not is_flyable(math.degrees(0.415))
    assert is_flyable(math.degrees(0.405)) and is_flyable(math.degrees(0.425))
    # the nearest flyable direction is returned for a gap
    back = launch_to_actual(actual_to_launch(0.4195))
    assert back == pytest.approx(0.420, abs=1e-6)


def _planner_y(xs: np.ndarray, origin, actual_deg: float, v: float, g: float) -> np.ndarray:
    """The rebound planner's parabola (planner.ballistics), screen y (y down) over screen x."""
    from planner.ballistics import parabola_y

    return origin[1] - parabola_y(xs - origin[0], actual_deg, v, g)


@pytest.mark.parametrize("sling", [SLING, (120, 300, 14, 60), (250, 250, 20, 80)])
def test_planned_angle_to_release_and_back_flies_the_same_parabola(sling) -> None:
    """Planner (actual angle, v, g) → launch angle → integer release point → simulator flight:
    the two parabolas agree within a pixel wherever they are on or above the screen."""
    model = TrajectoryModel()
    origin = reference_point(sling)
    xs = np.arange(origin[0] + 1, 840.0)
    checked = 0
    for actual in np.arange(-40.0, 70.0, 0.25):
        if not is_flyable(actual):
            continue
        v, g = planner_physics(sling, actual)
        assert g == scene_scale(sling)
        launch = launch_angle_for_actual(actual)
        release = release_point(sling, launch, nearest=True)
        flight = model.flight_from_release(sling, release)
        assert flight.actual_angle_deg == pytest.approx(actual, abs=0.1)
        y_plan = _planner_y(xs, origin, actual, v, g)
        y_fly = flight.y_at(xs)
        on_screen = (y_plan > -480) & (y_plan < 480)
        err = np.max(np.abs(y_plan - y_fly)[on_screen])
        assert err <= 1.0, (actual, release, err)
        checked += 1
    assert checked > 350


def test_truncated_release_can_cross_a_threshold_but_nearest_does_not() -> None:
    # Just above a threshold, the truncated point may land below it (another speed band).
    for k, threshold in enumerate(ANGLE_THRESHOLDS_RAD):
        launch = math.degrees(threshold) + 0.01
        rel = release_point(SLING, launch, nearest=True)
        got = math.radians(release_angle(SLING, rel))
        assert got >= threshold, k
        assert abs(math.degrees(got) - launch) < 0.12


def test_planner_physics_default_is_the_mid_speed() -> None:
    v, g = planner_physics(SLING)
    assert g == 91.0
    assert v == pytest.approx(1.005 * 2.79 * 91)
    v30, _ = planner_physics(SLING, 30.0)   # the table speed at the ACTUAL angle (official)
    assert v30 == pytest.approx(launch_speed(math.radians(30)) * 91)


def test_flight_parametric_matches_explicit() -> None:
    flight = TrajectoryModel().flight(SLING, 40.0)
    x, y = flight.position(np.array([100.0, 500.0, 900.0]))
    assert np.allclose(flight.y_at(x), y)
    vx, vy = flight.velocity_px_s
    assert math.degrees(math.atan2(vy, vx)) == pytest.approx(actual_angle_for_launch(40.0))
    assert flight.gravity_px_s2 == pytest.approx(91.0 / 0.815**2)


def _trajectory_points(true_factor: float, launch_deg: float, step: float = 25.0):
    flight = TrajectoryModel(true_factor).flight(SLING, launch_deg)
    xs = np.arange(200.0, 700.0, step)
    ys = flight.y_at(xs)
    keep = ys < 480
    return list(zip(xs[keep], ys[keep]))


@pytest.mark.parametrize("true_factor", [0.97, 1.0, 1.03])
def test_calibration_recovers_a_known_scale_factor(true_factor: float) -> None:
    # 58° and 37° launch angles fly actual angles in the same speed band (the official
    # calibration looks the table speed up at the launch angle, the flight at the actual one)
    start = TrajectoryModel()
    steep = start.calibrated(_trajectory_points(true_factor, 58.0), SLING, 58.0)
    assert steep.scale_factor == pytest.approx(true_factor, abs=1e-9)
    mid = start.calibrated(_trajectory_points(true_factor, 37.0), SLING, 37.0)
    assert mid.scale_factor == pytest.approx(0.6 * true_factor + 0.4 * 1.005, abs=1e-9)
    flat = start.calibrated(_trajectory_points(true_factor, 15.0), SLING, 15.0)
    assert flat.scale_factor == 1.005
    # the launch angle is inferred from the fitted direction when not given
    inferred = start.calibrated(_trajectory_points(true_factor, 58.0), SLING)
    assert inferred.scale_factor == pytest.approx(true_factor, abs=1e-6)
    # where the bands differ, the official rule is biased by V(actual) / V(launch)
    biased = start.calibrated(_trajectory_points(true_factor, 55.0), SLING, 55.0)
    assert biased.scale_factor == pytest.approx(true_factor * 2.763 / 2.745, abs=1e-9)


def test_calibration_from_pixel_rounded_points_is_close() -> None:
    pts = [(round(x), round(y)) for x, y in _trajectory_points(1.03, 58.0, step=5.0)]
    got = TrajectoryModel().calibrated(pts, SLING, 58.0).scale_factor
    assert got == pytest.approx(1.03, abs=0.003)


def test_calibration_rejects_implausible_fits() -> None:
    model = TrajectoryModel()
    # a speed 20 % off is outside [0.9, 1.1]: kept
    assert model.calibrated(_trajectory_points(1.25, 58.0), SLING, 58.0) is model
    # a straight line is not a parabola: kept
    assert model.calibrated([(300, 200), (400, 100), (500, 0)], SLING) is model
    with pytest.raises(TrajectoryError, match="at least 2"):
        model.calibrated([(300, 200)], SLING)


def test_bad_sling_boxes_raise_clear_errors() -> None:
    with pytest.raises(TrajectoryError, match="w, h > 0"):
        reference_point((10, 10, 0, 50))
    with pytest.raises(TrajectoryError, match="sling box"):
        scene_scale((1, 2, 3))  # type: ignore[arg-type]
    with pytest.raises(TrajectoryError, match="scale factor"):
        TrajectoryModel(0.0)


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    trajectory_cli.register(parser.add_subparsers())
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_json_reproduces_the_worked_example(capsys) -> None:
    rc = _cli(["trajectory", "--sling", "179,262,18,73", "--target", "560,330",
               "--tap-percent", "60", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reference_point"] == [188, 273] and out["scale"] == 91
    shot = out["shots"][0]
    assert (shot["dx"], shot["dy"], shot["tap_ms"], shot["release"]) == (-725, 83, 787, [-537, 356])
    assert shot["launch_angle_deg"] == pytest.approx(6.53, abs=0.005)


def test_cli_low_first_and_bad_input(capsys) -> None:
    assert _cli(["trajectory", "--sling", "179,262,18,73", "--target", "700,300", "--json"]) == 0
    shots = json.loads(capsys.readouterr().out)["shots"]
    assert len(shots) == 2 and shots[0]["launch_angle_deg"] < shots[1]["launch_angle_deg"]
    with pytest.raises(SystemExit):
        _cli(["trajectory", "--sling", "179,262,18", "--target", "420,300"])
    assert "X,Y,W,H" in capsys.readouterr().err


def test_cornershot_dispatches_the_trajectory_command(capsys) -> None:
    from cornershot.cli import main

    assert main(["trajectory", "--sling", "179,262,18,73", "--target", "560,330", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["shots"][0]["dx"] == -725
