"""The numeric flight's bird disc, the disc-touches-the-pig goal, the ground contact plane and
the robust core of the refinement (planner.flight, planner.refine).

Frames: scenes are drawn in image px (y down); angles deg CCW from +x, y up.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from game.cells import Cell
from planner.defaults import CORE_DEG, SPEED_REF
from planner.flight import BIRD_RADIUS_PX, PixelScene, dilate_disc, fly_fan
from planner.rebound import SearchParams, plan_rebounds
from planner.refine import refine_intervals, robust_core, target_mask
from planner.zones import load_representation

GROUND, HILL, PIG = Cell.GROUND, Cell.HILL, Cell.PIG

W, H = 200, 120
#: a nearly weightless fan: straight rays, so the geometry is exact
V, G_TINY = 50.0, 1e-6


def slot_scene(gap: int, pig_x: int = 170) -> tuple[np.ndarray, tuple[int, int]]:
    """A vertical wall at x 90..99 with a horizontal slot of ``gap`` px centred on row 60 and a
    pig (radius 6) behind it on row 60; ground below row 112."""
    rep = np.zeros((H, W, 3), np.uint8)
    rep[112:, :, 0] = GROUND
    rep[:, 90:100, 0] = HILL
    lo = 60 - gap // 2
    rep[lo:lo + gap, 90:100, 0] = 0
    yy, xx = np.ogrid[:H, :W]
    rep[(xx - pig_x) ** 2 + (yy - 60) ** 2 <= 36, 0] = PIG
    return rep, (pig_x, 60)


def fly_horizontal(rep, pig, radius: float, y0: float = 60.0) -> bool:
    scene = PixelScene.from_representation(rep, bird_radius=radius)
    mask = target_mask(scene, pig, PIG)
    res = fly_fan(scene, (20.0, y0), np.array([0.0]), V, G_TINY, 0.4, 0.4, mask)
    return bool(res.hit[0])


@pytest.mark.parametrize("gap", [6, 8])
def test_a_disc_does_not_pass_a_gap_narrower_than_its_diameter(gap):
    rep, pig = slot_scene(gap)
    assert fly_horizontal(rep, pig, 0.0), "a point bird flies through the slot"
    assert not fly_horizontal(rep, pig, 5.0), f"a disc of diameter 10 passed a {gap} px slot"


def test_a_disc_passes_a_gap_wider_than_its_diameter():
    rep, pig = slot_scene(14)
    assert fly_horizontal(rep, pig, 5.0)


def test_a_hit_needs_the_disc_to_touch_the_pig():
    # no wall: the ray passes the pig (radius 6, centre row 60) at a chosen distance
    rep, pig = slot_scene(0)
    rep[:, 90:100, 0] = 0
    # centre line 10 px from the pig's centre: 4 px from its edge
    assert fly_horizontal(rep, pig, 5.0, y0=50.0), "a disc of radius 5 touches at 4 px"
    assert not fly_horizontal(rep, pig, 0.0, y0=50.0), "a point bird does not (2 px slack)"
    # 12 px from the centre: 6 px from the edge, beyond the disc
    assert not fly_horizontal(rep, pig, 5.0, y0=48.0)


def test_the_ground_line_is_the_centre_plane_and_hills_are_dilated():
    rep = np.zeros((H, W, 3), np.uint8)
    rep[100:, :, 0] = GROUND
    rep[40:60, 150:170, 0] = HILL
    s0 = PixelScene.from_representation(rep, bird_radius=5.0)
    assert not s0.solid[99, 50] and s0.solid[100, 50], "ground not dilated by default"
    assert s0.solid[50, 145] and not s0.solid[50, 144], "hill dilated by the 5 px radius"
    assert s0.solid[35, 160] and not s0.solid[34, 160]
    s1 = PixelScene.from_representation(rep, bird_radius=5.0, ground_radius=5.0)
    assert s1.solid[95, 50] and not s1.solid[94, 50]
    with pytest.raises(ValueError, match="bird_radius"):
        PixelScene.from_representation(rep, bird_radius=-1.0)


def test_dilation_is_translation_invariant():
    m = np.zeros((40, 40), bool)
    m[10:14, 12:15] = True
    a = dilate_disc(m, 5.0)
    b = dilate_disc(np.roll(np.roll(m, 3, 0), 7, 1), 5.0)
    assert np.array_equal(np.roll(np.roll(a, 3, 0), 7, 1), b)


def test_robust_core_drops_isolated_hits_and_trims_runs():
    hit = np.array([1, 0, 1, 1, 1, 1, 1, 0, 1, 1, 0], bool)
    assert robust_core(hit, 0).tolist() == hit.tolist()
    assert robust_core(hit, 1).astype(int).tolist() == [0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0]
    assert not robust_core(hit, 3).any()


def test_refined_intervals_are_the_core_of_the_hits():
    """A wide open shot at a pig on the ground: the core is the raw run, shrunk by
    ``core_deg`` at each end (on the 0.05° lattice)."""
    rep = np.zeros((H, W, 3), np.uint8)
    rep[112:, :, 0] = GROUND
    yy, xx = np.ogrid[:H, :W]
    rep[(xx - 150) ** 2 + (yy - 105) ** 2 <= 36, 0] = PIG
    kw = dict(candidates=[(-30.0, 20.0)], margin_deg=1.0)
    raw = refine_intervals(rep, (20.0, 60.0), (150, 105), V, 9.81, 0.4, 0.4, PIG,
                           core_deg=0.0, **kw).intervals
    core = refine_intervals(rep, (20.0, 60.0), (150, 105), V, 9.81, 0.4, 0.4, PIG,
                            core_deg=0.2, **kw).intervals
    assert raw and core
    big_raw = max(raw, key=lambda iv: iv[1] - iv[0])
    big = max(core, key=lambda iv: iv[1] - iv[0])
    assert big_raw[0] + 0.2 - 1e-6 <= big[0] <= big_raw[0] + 0.2 + 1e-6
    assert big_raw[1] - 0.2 - 1e-6 <= big[1] <= big_raw[1] - 0.2 + 1e-6
    for lo, hi in core:
        assert any(a <= lo and hi <= b for a, b in raw)


def test_defaults_are_the_benchmarked_model():
    """One default (issue 16): the bench's game model is the planner's, everywhere."""
    assert BIRD_RADIUS_PX == 5.0
    assert CORE_DEG == 0.5
    p = SearchParams()
    assert (p.bird_radius, p.core_deg, p.speed_ref) == (BIRD_RADIUS_PX, CORE_DEG, SPEED_REF)
    assert SPEED_REF == 2.763


def _btc(shared_dir, name):
    btc = shared_dir / "btc"
    if not (btc / "scenes.json").is_file():
        pytest.skip(f"no BTC scenes in {btc}")
    s = next(s for s in json.loads((btc / "scenes.json").read_text())["scenes"]
             if s["name"] == name)
    return load_representation(btc / s["image"]), s


@pytest.mark.parametrize("name,min_p,old_p", [("BTC-1", 0.7, 0.51), ("BTC-4", 0.85, 0.46)])
def test_btc_disc_model_removes_the_grazing_false_positives(shared_dir, name, min_p, old_p):
    """BTC-4's point bird grazed the pillar's lower corner (−48…−43°), BTC-1's passed over the
    shaft's lip: the disc removes both (precision was ``old_p`` with the point bird)."""
    rep, s = _btc(shared_dir, name)
    res = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], s["gravity"],
                        s["restitution"], s["friction"], edge=8, max_expansions=20000)
    truth = s["possible_intervals_deg"]
    ov = sum(max(0.0, min(b, d) - max(a, c)) for a, b in res.intervals for c, d in truth)
    found = sum(b - a for a, b in res.intervals)
    assert ov > 0
    assert ov / found >= min_p > old_p
    # the point bird keeping every hit (the previous model) is still available
    point = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], s["gravity"],
                          s["restitution"], s["friction"], edge=8, max_expansions=20000,
                          params=SearchParams(bird_radius=0.0, core_deg=0.0))
    ov_p = sum(max(0.0, min(b, d) - max(a, c)) for a, b in point.intervals for c, d in truth)
    assert ov_p / sum(b - a for a, b in point.intervals) < min_p


def test_search_params_reject_a_negative_radius():
    with pytest.raises(ValueError, match="bird_radius"):
        SearchParams(bird_radius=-1.0)
