"""The direct-path test: which materials a bird flies through, which always block."""

from __future__ import annotations

import numpy as np
import pytest

from game.cells import Cell
from game.launch.aibirds2014 import TrajectoryModel, scene_scale
from strategy.candidates.naive import naive_shot, official_naive_choice, tap_percent
from strategy.reachability import (
    Penetration,
    check_direct_path,
    penetration_for,
)

SLING = (179, 262, 18, 73)  # reference (188, 273), scale 91
TARGET = (600.0, 410.0)
MODEL = TrajectoryModel()


def _open() -> np.ndarray:
    rep = np.zeros((480, 840, 3), np.uint8)
    rep[420:, :, 0] = Cell.GROUND
    rep[402:419, 592:609, 0] = 9  # the pig
    return rep


def _low_flight():
    angle = MODEL.solve(SLING, TARGET)[0]
    return MODEL.flight(SLING, angle)


def _wall_on_path(rep: np.ndarray, type_id: int, thickness: int, x0: int = 450) -> np.ndarray:
    """A vertical wall of ``thickness`` px where the low arc crosses x = x0."""
    y = int(_low_flight().y_at(x0 + thickness / 2))
    rep = rep.copy()
    rep[y - 40 : y + 40, x0 : x0 + thickness, 0] = type_id
    return rep


def _check(rep: np.ndarray, bird: str | None = "red"):
    return check_direct_path(rep, _low_flight(), TARGET, scale=scene_scale(SLING),
                             penetration=penetration_for(bird))


def test_open_scene_is_free_and_arrives_at_the_pig() -> None:
    result = _check(_open())
    assert result.free and result.blocker is None and result.energy == 0.0
    assert result.describe() == "free"


@pytest.mark.parametrize(
    ("type_id", "thickness", "free"),
    [
        (Cell.ICE, 10, True),     # an ice block: passable
        (Cell.ICE, 28, True),     # two ice blocks: 28 px < 0.35·91
        (Cell.ICE, 45, False),    # a wall of ice: too much
        (Cell.WOOD, 6, True),     # a thin plank
        (Cell.WOOD, 20, False),   # a wooden block
        (Cell.STONE, 3, False),   # stone never
        (Cell.HILL, 3, False),    # hills never
        (Cell.TNT, 6, False),     # TNT stops the bird
    ],
)
def test_materials_for_the_red_bird(type_id: int, thickness: int, free: bool) -> None:
    result = _check(_wall_on_path(_open(), type_id, thickness))
    assert result.free is free, result
    if not free:
        assert result.blocked_at is not None and 440 <= result.blocked_at[0] <= 460 + thickness


def test_bird_types_differ_in_what_they_break() -> None:
    ice = _wall_on_path(_open(), Cell.ICE, 45)
    assert not _check(ice, "red").free and _check(ice, "blue").free
    wood = _wall_on_path(_open(), Cell.WOOD, 20)
    assert not _check(wood, "red").free and _check(wood, "yellow").free
    stone = _wall_on_path(_open(), Cell.STONE, 8)
    assert not _check(stone, "yellow").free and _check(stone, "black").free


def test_mixed_materials_share_one_energy_budget() -> None:
    rep = _wall_on_path(_wall_on_path(_open(), Cell.ICE, 20, x0=400), Cell.WOOD, 5, x0=500)
    # 20/31.85 + 5/9.1 > 1: the two would each pass alone, not together
    assert not _check(rep).free
    assert _check(_wall_on_path(_open(), Cell.ICE, 20, x0=400)).free
    assert _check(_wall_on_path(_open(), Cell.WOOD, 5, x0=500)).free


def test_below_the_image_is_ground_and_above_is_air() -> None:
    rep = _open()[:300]  # the pig is now below the image: the path enters "ground"
    result = check_direct_path(rep, _low_flight(), TARGET, scale=91.0)
    assert not result.free and result.blocker == "ground"
    # a high arc leaves the top of the image and comes back: nothing there blocks it
    high = MODEL.flight(SLING, MODEL.solve(SLING, (700, 300))[1])
    rep = np.zeros((480, 840, 3), np.uint8)
    assert check_direct_path(rep, high, (700, 300), scale=91.0).free


def test_grazing_stone_with_the_bird_radius_blocks() -> None:
    flight = _low_flight()
    rep = _open()
    for x in range(450, 460):  # a stone block whose bottom is 2 px above the centre line
        y = int(np.floor(flight.y_at(x + 1.0)))
        rep[y - 40 : y - 2, x, 0] = Cell.STONE
    assert not _check(rep).free
    assert check_direct_path(rep, flight, TARGET, scale=91.0, clearance_px=0).free


def test_exposure_ranks_obstructions() -> None:
    assert _check(_wall_on_path(_open(), Cell.ICE, 10)).exposure < _check(
        _wall_on_path(_open(), Cell.STONE, 10)).exposure < _check(
        _wall_on_path(_open(), Cell.HILL, 10)).exposure


def test_penetration_validates() -> None:
    with pytest.raises(ValueError, match="allowance"):
        Penetration(ice=-1)
    assert penetration_for("nonsense") == penetration_for("red")


def test_naive_shot_is_the_official_one() -> None:
    shot = naive_shot(SLING, (560, 330), bird="yellow", tap=60)
    assert shot.release == (-537, 356) and shot.tap_ms == 787 and not shot.high
    high = naive_shot(SLING, (700, 300), high=True, bird="red")
    assert high.high and high.launch_angle_deg > 60 and high.tap_ms == 0
    out = naive_shot(SLING, (5000, 300))
    assert not out.reachable and round(out.launch_angle_deg) == 45
    assert tap_percent("white") == 79 and tap_percent("black") == 79


def test_official_naive_choice_frequencies() -> None:
    import random

    rng = random.Random(7)
    picks = [official_naive_choice(3, rng) for _ in range(3000)]
    assert {i for i, _ in picks} == {0, 1, 2}
    high = sum(h for _, h in picks) / len(picks)
    assert 0.13 < high < 0.2
    taps = [tap_percent("blue", rng) for _ in range(500)]
    assert min(taps) == 65 and max(taps) == 84


def test_the_sling_box_is_ignored_and_terrain_is_counted() -> None:
    rep = _open()
    rep[262:335, 179:197, 0] = Cell.HILL  # the sling misread as terrain around the launch point
    assert not _check(rep).free
    freed = check_direct_path(rep, _low_flight(), TARGET, scale=91.0, ignore_box=SLING)
    assert freed.free and freed.terrain_px == 0
    hill = _wall_on_path(_open(), Cell.HILL, 10)
    assert _check(hill).terrain_px >= 10


def test_the_targets_own_support_and_the_sling_platform_do_not_block() -> None:
    # the pig stands on a hill platform and the sling on a tower (both terrain): the low and the
    # high arc arrive at the pig's side before the support, and leave above the tower
    rep = _open()
    rep[419:480, 560:640, 0] = Cell.HILL  # the pig's platform, flush with its bottom
    rep[335:480, 150:230, 0] = Cell.HILL  # the sling's tower, under the sling box
    for angle in MODEL.solve(SLING, TARGET):
        check = check_direct_path(rep, MODEL.flight(SLING, angle), TARGET, scale=91.0,
                                  ignore_box=SLING)
        assert check.free and check.terrain_px == 0, (angle, check)


def test_a_high_arc_through_a_roof_over_the_pig_is_blocked() -> None:
    # btc_05's 70° arc: it comes down through the box roofing the pig (the game's win at that
    # angle is a rebound off the box's side onto the ramp, not a direct hit)
    rep = _open()
    high = MODEL.solve(SLING, TARGET)[1]
    flight = MODEL.flight(SLING, high)
    x = 585
    y = int(flight.y_at(x))
    rep[y - 5 : 395, x - 5 : 660, 0] = Cell.HILL  # the roof box, open below (395–419)
    check = check_direct_path(rep, flight, TARGET, scale=91.0, ignore_box=SLING)
    assert not check.free and check.blocker == "hill" and check.terrain_px > 10
