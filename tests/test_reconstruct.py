"""Scene → world (simulator.reconstruct): render a level, see it, rebuild it, compare.

A rebuilt body matches a seen one when it is of the same kind (and block material) and its
centre lies within 3 px (screen px through the original camera). The bundled levels must be
rebuilt exactly (every body, the camera, the sling), must stand still when their world settles
and must play like the original: the rebound shots that win there win in the rebuilt world.
On the shared levels the honest per-level figures are pinned below with the reason for each
shortfall (see docs/reconstruct.md); the ground truth must be exact on all of them.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from benchmarks.reconstruct import Seen, rebuild, see, stable_share
from game.scene import Pig, Scene, Sling
from simulator.backend import SimulatorBackend
from simulator.levels import Level, bundled_level_paths, load_level, parse_level
from simulator.reconstruct import (
    ReconstructError,
    infer_view,
    level_from_ground_truth,
    level_from_scene,
    reconstruct_ground_truth,
    reconstruct_scene,
)
from simulator.reconstruct_check import compare
from simulator.reconstruct_fit import fit_region, fit_single, templates
from simulator.reconstruct_gt import classify_colormap, fit_block, parse_ground_truth
from simulator.reconstruct_level import level_of
from simulator.reconstruct_support import Body, Support, rest_on_supports
from simulator.reconstruct_terrain import slabs_from_mask
from vision.pipeline import analyse

BUNDLED = bundled_level_paths()
SIZES = ((840, 480), (640, 480))


@lru_cache(maxsize=256)
def _seen(path: str, width: int, height: int) -> Seen:
    return see(load_level(path), width, height)


def _match(seen: Seen, source: str):
    rec = rebuild(seen, source)
    return rec, compare(seen.backend.world.objects(), rec.level, seen.backend.camera())


# ------------------------------------------------------------------------ bundled levels
@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_level_rebuilt_exactly(path: Path, size: tuple[int, int]) -> None:
    seen = _seen(str(path), *size)
    level = seen.level
    for source in ("scene+image", "scene", "gt", "gt-dev"):
        rec, m = _match(seen, source)
        assert (rec.camera.max_width, rec.camera.y) == (level.camera.max_width, level.camera.y)
        assert rec.level.slingshot == level.slingshot and rec.snapped
        assert m.matched == m.seen == m.rebuilt, (source, m)
        assert m.same_type == m.matched, (source, m)
        assert rec.level.birds == level.birds
        assert m.terrain_iou >= 0.9, (source, m.terrain_iou)


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_rebuilt_world_stands_still(path: Path) -> None:
    seen = _seen(str(path), 840, 480)
    rec = rebuild(seen, "scene+image")
    still, bodies = stable_share(seen, rec.level)
    assert still == bodies


#: Launch angles (degrees) inside the winning ranges of each behind-the-corner level (the
#: comments of the level files: every one is a rebound, no direct shot kills the pig).
REBOUNDS: dict[str, tuple[float, ...]] = {
    "btc_01": (0.5, -2.7), "btc_02": (28.3, 69.8), "btc_03": (41.5,), "btc_04": (24.5, 42.8),
    "btc_05": (71.0, 73.1), "btc_06": (-40.0,), "btc_07": (27.3, 65.4),
    "btc_08": (45.3, 63.3), "btc_09": (7.8,)}


@pytest.mark.parametrize("path", [p for p in BUNDLED if p.stem[:6] in REBOUNDS],
                         ids=lambda p: p.stem)
def test_rebuilt_world_plays_like_the_original(path: Path) -> None:
    """The rebound shots win in the world rebuilt from the screenshot as in the original;
    the naive shot (the 2014 model's low arc at the pig) leaves the same pigs in both. The
    angles are the 2014 model's ranges: birds fly with it here (not the simulator's default)."""
    from game.launch.aibirds2014 import AIBirds2014

    seen = _seen(str(path), 840, 480)
    rebuilt = rebuild(seen, "scene+image").level
    for angle in REBOUNDS[path.stem[:6]]:
        for level in (seen.level, rebuilt):
            assert SimulatorBackend([level], launch_model="aibirds2014").play_angle(angle)[
                "pigs_left"] == 0, (level, angle)
    pig, sling = seen.scene.pigs[0], seen.scene.sling
    assert sling is not None
    naive = AIBirds2014().solve(sling.box, (pig.x, pig.y))[0]
    left = [SimulatorBackend([lv], launch_model="aibirds2014").play_angle(naive)["pigs_left"]
            for lv in (seen.level, rebuilt)]
    assert left[0] == left[1] == 1  # the naive low arc fails on a behind-the-corner level


def test_rebuilt_world_plays_like_the_original_with_blocks() -> None:
    """std_03: two pigs on a stone tower and a wooden block; shots across the range leave the
    same number of pigs in the rebuilt and the original world (one miss of 8 is the chaos of
    a toppling tower, pinned)."""
    path = next(p for p in BUNDLED if p.stem.startswith("std_03"))
    seen = _seen(str(path), 840, 480)
    rebuilt = rebuild(seen, "scene+image").level
    same = 0
    angles = (10.0, 17.5, 18.5, 25.0, 40.0, 60.0, 75.5, 80.0)
    for angle in angles:
        left = [SimulatorBackend([lv]).play_angle(angle)["pigs_left"] for lv in (seen.level,
                                                                                 rebuilt)]
        same += left[0] == left[1]
    assert same >= len(angles) - 1


# ------------------------------------------------------------------------- shared levels
#: (level, width) → bodies matched within 3 px on the scene+image path where not all are.
#: Why: lucasnfe_level-3 — a pyramid of 12 touching pigs, vision separates 10; 3_6_1_1,
#: 3_7_1_1, 3_8_1_1 — the structure collapses into a pile of crossing, tilted planks while
#: the level settles, and the pieces of a plank crossed by another fit no block; 3_1_1_1,
#: 3_4_1_1 — triangles at the top of the view, cut by vision's HUD band; the sb038 levels and
#: 3_5_1_1, 3_6_6_1, lucasnfe_level-4 — one to three small blocks per dense structure
#: (a SquareTiny between same-material neighbours, a circle resting in a notch) fitted
#: off by more than 3 px or as another type.
PINNED = {
    ("3_1_1_1", 640): 5, ("3_1_1_1", 840): 5, ("3_4_1_1", 640): 5, ("3_5_1_1", 640): 12,
    ("3_6_1_1", 640): 8, ("3_6_1_1", 840): 7, ("3_6_6_1", 640): 31, ("3_6_6_1", 840): 31,
    ("3_7_1_1", 640): 11, ("3_7_1_1", 840): 11, ("3_8_1_1", 640): 9, ("3_8_1_1", 840): 12,
    ("lucasnfe_level-3", 640): 22, ("lucasnfe_level-3", 840): 22,
    ("lucasnfe_level-4", 840): 16,
    ("sb038_given_level-00", 640): 75, ("sb038_given_level-00", 840): 75,
    ("sb038_given_level-01", 640): 95, ("sb038_given_level-01", 840): 95,
    ("sb038_given_level-02", 640): 149, ("sb038_given_level-02", 840): 149,
    ("sb038_given_level-03", 640): 61, ("sb038_given_level-03", 840): 61,
    ("sb038_given_level-04", 640): 36, ("sb038_given_level-05", 640): 51,
    ("sb038_given_level-05", 840): 51, ("sb038_given_level-06", 640): 139,
    ("sb038_given_level-08", 640): 95,
    ("sb038_type16_platforms_level-00", 640): 51, ("sb038_type16_platforms_level-00", 840): 51,
}


def _shared_levels(shared_dir: Path) -> list[Path]:
    root = shared_dir / "levels"
    return sorted(root.glob("*.xml")) + sorted((root / "phyq").glob("*.xml"))


@pytest.mark.slow
@pytest.mark.parametrize("width", (840, 640))
def test_shared_levels_rebuilt(shared_dir: Path, width: int) -> None:
    """Every shared level: camera and sling exact; the ground truth exact; the scene+image
    path at least as good as pinned per level, and ≥ 94 % (Phy-Q) / 98 % (others) overall."""
    totals = {"phyq": [0, 0], "shared": [0, 0]}
    for path in _shared_levels(shared_dir):
        seen = _seen(str(path), width, 480)
        rec, m = _match(seen, "scene+image")
        assert (rec.camera.max_width, rec.camera.y) == (seen.level.camera.max_width,
                                                        seen.level.camera.y), path.name
        assert rec.level.slingshot == seen.level.slingshot, path.name
        assert m.matched >= PINNED.get((path.stem, width), m.seen), (path.name, m)
        key = "phyq" if path.parent.name == "phyq" else "shared"
        totals[key][0] += m.seen
        totals[key][1] += m.matched
        _, exact = _match(seen, "gt")
        assert exact.matched == exact.seen == exact.rebuilt, (path.name, exact)
        assert exact.same_type == exact.matched and max(exact.errors_px, default=0) < 2.7
    assert totals["phyq"][1] >= 0.94 * totals["phyq"][0]
    assert totals["shared"][1] >= 0.98 * totals["shared"][0]


@pytest.mark.slow
def test_shared_noisy_ground_truth_within_noise(shared_dir: Path) -> None:
    """Noisy ground truth moves each object up to 2 px: ≥ 98 % of the bodies stay within 3 px
    and every rebuilt body is of the right type."""
    seen_n = matched = 0
    for path in _shared_levels(shared_dir):
        seen = _seen(str(path), 840, 480)
        _, m = _match(seen, "gt-noisy")
        seen_n += m.seen
        matched += m.matched
        assert m.same_type == m.matched
    assert matched >= 0.98 * seen_n


# ---------------------------------------------------------------------- camera and input
def test_camera_at_both_sizes_from_the_sling_and_ground() -> None:
    fit = infer_view(Scene(840, 480, Sling(183, 332, 18, 64), ground_y=394))
    assert (fit.camera.max_width, fit.camera.y, fit.slingshot) == (30.0, 2.0, (-8.0, -2.5))
    # vision's box may trade a pixel of width for height: the same camera
    assert infer_view(Scene(840, 480, Sling(182, 332, 20, 62), ground_y=394)).camera.ppu == 28
    fit = infer_view(Scene(640, 480, Sling(139, 310, 14, 49), ground_y=357))
    assert (fit.camera.max_width, fit.camera.y, fit.slingshot) == (30.0, 2.0, (-8.0, -2.5))


def test_camera_off_grid_is_continuous_and_said() -> None:
    scene = Scene(840, 480, Sling(203, 330, 17, 63), ground_y=400)
    rec = reconstruct_scene(scene)
    assert not rec.snapped and any("off the 0.5-unit grid" in n for n in rec.notes)
    assert rec.camera.ground_row == 400


def test_scene_without_sling_is_one_clear_error() -> None:
    with pytest.raises(ReconstructError, match="no sling in the scene.*black screenshot"):
        level_from_scene(Scene(840, 480, None, "black screenshot"))
    with pytest.raises(ReconstructError, match="no sling"):
        level_from_scene(analyse(np.zeros((480, 840, 3), np.uint8)))


def test_wrong_image_and_bad_birds_are_refused() -> None:
    scene = Scene(840, 480, Sling(183, 332, 18, 64), ground_y=394)
    with pytest.raises(ReconstructError, match="840×480 RGB screenshot"):
        reconstruct_scene(scene, np.zeros((480, 640, 3), np.uint8))
    with pytest.raises(ReconstructError, match="birds="):
        reconstruct_scene(scene, birds=["BirdPurple"])
    assert reconstruct_scene(scene, birds=["BirdBlue", "BirdRed"]).level.birds == (
        "BirdBlue", "BirdRed")


def test_pig_sizes_and_queue_from_the_scene() -> None:
    from game.scene import Bird

    scene = Scene(840, 480, Sling(183, 332, 18, 64), ground_y=394,
                  pigs=(Pig(500.0, 386.5, 7.5), Pig(560.0, 372.0, 11.5), Pig(620, 366, 14.5)),
                  birds=(Bird("yellow", 150, 385), Bird("red", 191, 341, True),
                         Bird("blue", 168, 387)))
    level = level_from_scene(scene)
    assert [p.type for p in level.pigs] == ["BasicSmall", "BasicMedium", "BasicBig"]
    assert level.birds == ("BirdRed", "BirdBlue", "BirdYellow")
    # each pig rests on the ground exactly
    assert all(abs(p.y - 0.5 * 0.45 + 3.5) < 1e-6 for p in level.pigs[:1])


def test_ground_truth_bad_input_is_one_clear_error() -> None:
    with pytest.raises(ReconstructError, match="not JSON"):
        level_from_ground_truth("{truncated", 840, 480)
    with pytest.raises(ReconstructError, match="FeatureCollection"):
        level_from_ground_truth(json.dumps([{"id": "Object 1", "type": "Ground"}]), 840, 480)
    with pytest.raises(ReconstructError, match="no Slingshot"):
        level_from_ground_truth(json.dumps([{"type": "FeatureCollection", "features": []}]),
                                840, 480)


def test_ground_truth_unknown_objects_are_left_out_and_padding_read() -> None:
    b = SimulatorBackend([BUNDLED[-1]], labels="dev")
    gt = json.loads(b.ground_truth())
    gt[0]["features"].append({"type": "Feature", "geometry": {"type": "Polygon",
                              "coordinates": [[[1, 1], [2, 1], [2, 2]]]},
                              "properties": {"label": "unknown", "colormap": []}})
    rec = reconstruct_ground_truth(json.dumps(gt) + "     ", 840, 480)
    assert len(rec.level.blocks) == len(b.level.blocks)
    ground, sling, objects = parse_ground_truth(b.ground_truth().encode())
    assert ground == 394 and sling == (183, 332, 18, 64)
    assert {o.kind for o in objects} >= {"wood", "stone", "pig"}


def test_colormap_and_shape_classify_plain_objects() -> None:
    assert classify_colormap([{"color": 240, "percent": 0.9}]) == "wood"
    assert classify_colormap([{"color": 146, "percent": 1.0}]) == "stone"
    assert classify_colormap([{"color": 159, "percent": 1.0}]) == "ice"
    assert classify_colormap([]) is None
    ppu = 28.0
    # a TriangleHole turned a quarter, its polygon as the ground truth gives it (px, y down)
    from simulator.reconstruct_gt import _nominal

    outline, _ = _nominal("TriangleHole", 90.0, ppu)
    kind, rot, pos, iou = fit_block(np.round(outline + [400.0, 300.0]), ppu)
    assert kind == "TriangleHole" and rot == 90.0 and iou > 0.9
    rect = np.array([[0, 0], [24, 0], [24, 6], [0, 6]], float) + [300, 200]
    assert fit_block(rect, ppu)[0] == "RectSmall"


# ----------------------------------------------------------------------------- fitting
def _rect(mask: np.ndarray, x: int, y: int, w: int, h: int) -> None:
    mask[y:y + h, x:x + w] = True


def test_touching_blocks_decomposed_by_shape() -> None:
    """Two SquareHoles stacked (one region, no seam) are two SquareHoles; a Circle on a
    SquareHole is a circle and a square; a lone turned plank is one RectBig, turned."""
    ppu = 28.0
    region = np.zeros((60, 40), bool)
    _rect(region, 5, 5, 24, 24)
    _rect(region, 5, 29, 24, 24)
    fits, left = fit_region(region, ppu, "stone")
    assert sorted(f.type for f in fits) == ["SquareHole", "SquareHole"] and left == 0
    assert sorted(round(f.cy) for f in fits) == [17, 41]
    region = np.zeros((60, 40), bool)
    yy, xx = np.mgrid[:60, :40]
    region |= (xx + 0.5 - 17) ** 2 + (yy + 0.5 - 14.2) ** 2 <= 11.2 ** 2
    _rect(region, 5, 25, 24, 24)
    assert sorted(f.type for f in fit_region(region, ppu, "wood")[0]) == ["Circle",
                                                                          "SquareHole"]
    import cv2

    plank = np.zeros((60, 80), np.uint8)
    box = cv2.boxPoints(((40.0, 30.0), (2.06 * ppu, 0.22 * ppu), -30.0))
    cv2.fillConvexPoly(plank, np.round(box).astype(np.int32), 1)
    single = fit_single(plank.astype(bool), ppu, "ice")
    assert single is not None and single.type == "RectBig"
    assert abs(abs(single.rotation) - 30.0) < 2.0


def test_shape_alone_is_ambiguous_the_larger_block_is_chosen() -> None:
    """Two RectSmall stacked (0.85 × 0.44) and one RectFat (0.85 × 0.43) look alike without
    the outline between them: the decomposition says RectFat (docs/reconstruct.md)."""
    region = np.zeros((30, 40), bool)
    _rect(region, 5, 5, 24, 12)
    assert [f.type for f in fit_region(region, 28.0, "wood")[0]] == ["RectFat"]


def test_templates_cover_every_type_and_turn() -> None:
    kinds = {(t.type, t.rotation) for t in templates(28.0)}
    assert ("Triangle", 270.0) in kinds and ("RectBig", 90.0) in kinds
    assert ("Circle", 0.0) in kinds and ("SquareHole", 90.0) not in kinds


# ------------------------------------------------------------------ terrain and support
def test_hill_becomes_slabs_along_its_outline() -> None:
    """A 40 × 20 px block of terrain standing on the ground: slabs along its top and sides,
    none along the ground; a slope keeps its angle."""
    mask = np.zeros((60, 80), bool)
    mask[30:50, 20:60] = True
    slabs = slabs_from_mask(mask, 28.0, ground_row=50.0)
    flat = [s for s in slabs if abs(s.rotation) < 1e-6]
    assert len(flat) == 1 and len(slabs) == 3  # the top; the two sides; nothing on the ground
    assert flat[0].cy - flat[0].thickness / 2 == pytest.approx(30.0)
    assert flat[0].length == pytest.approx(40.0) and flat[0].thickness == pytest.approx(11.2)
    assert all(abs(s.rotation) == 90.0 and s.cy + s.length / 2 <= 50.0 for s in slabs[:2])
    ramp = np.zeros((60, 80), np.uint8)
    import cv2

    cv2.fillConvexPoly(ramp, np.array([[10, 50], [70, 50], [70, 15]], np.int32), 1)
    angles = sorted(round(s.rotation) for s in slabs_from_mask(ramp.astype(bool), 28.0, 50.0))
    assert 30 in angles or 31 in angles


def test_bodies_rest_on_their_supports() -> None:
    ground = Support(-10, 10, -3.5)
    low = Body(0.0, 1.0, -3.2, 0.22, 0.22)          # 0.08 above the ground: let down
    above = Body(0.2, 0.8, -2.7, 0.3, 0.3)           # 0.06 into ``low``: lifted onto it
    far = Body(3.0, 4.0, -2.0, 0.2, 0.2)             # 1.3 above anything: left in the air
    moves = rest_on_supports([above, low, far], [ground], tol=0.1, min_overlap=0.03)
    assert low.bottom == pytest.approx(-3.5) and above.bottom == pytest.approx(low.top)
    assert moves[2] == (0.0, 0.0)


def test_level_of_makes_a_world_that_holds_the_view() -> None:
    from game.camera import Camera
    from simulator import levels as lv

    level = level_of(Camera(max_width=35.0), (-12.0, -2.5), ["BirdRed"],
                     [lv.Block("RectFat", "wood", 16.0, -3.25)], [], [], [], "<t>")
    assert level.world_width / 2 >= 17.5 and level.blocks[0].y == pytest.approx(-3.285)


def test_parse_of_rebuilt_levels_round_trips() -> None:
    """A rebuilt level is a normal level: the simulator loads, plays and scores it."""
    seen = _seen(str(BUNDLED[0]), 840, 480)
    level: Level = rebuild(seen, "scene+image").level
    assert isinstance(level, Level) and level.source == "<scene>"
    assert parse_level(Path(BUNDLED[0]).read_text()).slingshot == level.slingshot
