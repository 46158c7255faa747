"""Vision on synthetic screenshots drawn with numpy/OpenCV in the game's colours, and on bad
input. Runs without ../shared."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from game.scene import Scene
from vision.pipeline import analyse

SKY = (224, 240, 248)
EARTH = (16, 32, 80)
SLING_BROWN = (160, 112, 48)
PLATFORM = (184, 112, 56)
PIG = (104, 224, 72)
SNOUT = (165, 233, 0)  # every pig of the game shows its lime snout
RED_BIRD = (208, 0, 40)
WOOD = (224, 144, 32)
ICE = (112, 200, 240)
STONE = (160, 160, 160)


def draw_sling(img: np.ndarray, x: int, bottom: int, w: int = 16) -> tuple[int, int, int, int]:
    """A brown Y of width w standing on row ``bottom``; returns its box (x, y, w, h)."""
    h = int(round(3.1 * w))
    top = bottom - h
    stem_w = max(3, w // 4)
    cx = x + w // 2
    fork = top + int(0.45 * h)
    cv2.rectangle(img, (cx - stem_w // 2, fork), (cx + stem_w // 2, bottom - 1), SLING_BROWN, -1)
    cv2.line(img, (cx, fork), (x + 1, top + 1), SLING_BROWN, stem_w)
    cv2.line(img, (cx, fork), (x + w - 2, top + 1), SLING_BROWN, stem_w)
    return (x, top, w, h)


def draw_pig(img: np.ndarray, x: int, y: int, r: int) -> None:
    """A green disc with the lime snout in its middle."""
    cv2.circle(img, (x, y), r, PIG, -1)
    cv2.ellipse(img, (x, y), (max(1, int(0.4 * r)), max(1, int(0.3 * r))), 0, 0, 360, SNOUT, -1)


def make_scene(width: int = 840, height: int = 480, sling_x: int = 180,
               platform: bool = False, pigs: tuple[tuple[int, int, int], ...] = ((560, 370, 8),),
               bird: bool = True) -> tuple[np.ndarray, dict]:
    img = np.zeros((height, width, 3), np.uint8)
    img[:] = SKY
    ground = int(0.8 * height)
    img[ground:] = EARTH
    base = ground
    if platform:
        cv2.rectangle(img, (sling_x - 8, ground - 40), (sling_x + 24, ground - 1), PLATFORM, -1)
        base = ground - 40
    box = draw_sling(img, sling_x, base)
    if bird:
        cv2.circle(img, (sling_x + 8, box[1] + 8), 6, RED_BIRD, -1)
    for px, py, r in pigs:
        draw_pig(img, px, py, r)
    cv2.rectangle(img, (600, ground - 60), (609, ground - 1), WOOD, -1)
    cv2.rectangle(img, (640, ground - 60), (649, ground - 1), ICE, -1)
    cv2.rectangle(img, (590, ground - 70), (660, ground - 61), STONE, -1)
    return img, {"sling": box, "ground": ground, "pigs": pigs}


def iou(a, b) -> float:
    ix = max(0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / (a[2] * a[3] + b[2] * b[3] - inter)


@pytest.mark.parametrize(("width", "sling_x", "platform"),
                         [(840, 180, False), (640, 150, False), (840, 520, False),
                          (840, 180, True)])
def test_sling_found_anywhere_and_on_a_platform(width: int, sling_x: int, platform: bool):
    img, truth = make_scene(width=width, sling_x=sling_x, platform=platform,
                            pigs=((width - 150, 370, 8),))
    scene = analyse(img)
    assert scene.sling is not None, scene.reason
    assert scene.reason == ""
    # the box is the AIBirds one: 2 px of (here undrawn) dark outline at the left
    found, drawn = scene.sling.box, truth["sling"]
    assert all(abs(a - b) <= 3 for a, b in zip(found, drawn)), (found, drawn)
    # the platform is not part of the sling
    assert scene.sling.y + scene.sling.h <= truth["sling"][1] + truth["sling"][3] + 2
    assert scene.width == width and scene.height == 480
    assert scene.representation.shape == (480, width, 3)


def test_pigs_blocks_and_bird_on_sling():
    img, truth = make_scene(pigs=((500, 370, 8), (530, 375, 5)))
    scene = analyse(img)
    assert len(scene.pigs) == 2
    for (px, py, r), pig in zip(sorted(truth["pigs"]), sorted((p.x, p.y, p.r)
                                                              for p in scene.pigs)):
        assert abs(pig[0] - px) <= 1.5 and abs(pig[1] - py) <= 1.5
        assert abs(pig[2] - r) <= 2
    assert scene.bird_on_sling == "red"
    materials = sorted(b.material for b in scene.blocks)
    assert materials == ["ice", "stone", "wood"]
    wood = next(b for b in scene.blocks if b.material == "wood")
    assert wood.bbox == (600, truth["ground"] - 60, 10, 60)
    assert abs(scene.ground_y - truth["ground"]) <= 1


def test_touching_pigs_are_split():
    img, _ = make_scene(pigs=((500, 370, 8), (515, 372, 7), (529, 374, 6)))
    scene = analyse(img)
    xs = sorted(round(p.x) for p in scene.pigs)
    assert len(xs) == 3
    assert all(abs(a - b) <= 2 for a, b in zip(xs, (500, 515, 529)))


def draw_hud(img: np.ndarray) -> None:
    """The Chrome game's HUD as drawn shapes: three yellow buttons with white symbols at the
    top left, the two blue score panels with white digits at the top right, the zoom buttons
    at the lower left."""
    for cx in (30, 98, 166):
        cv2.circle(img, (cx, 30), 21, (255, 189, 49), -1)
        cv2.rectangle(img, (cx - 8, 20), (cx - 3, 40), (255, 255, 255), -1)
    for y, h in ((24, 30), (60, 26)):
        cv2.rectangle(img, (632, y), (832, y + h), (14, 94, 176), -1)
        cv2.putText(img, "40950", (700, y + h - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.7,
                    (255, 255, 255), 2)
    for y in (376, 438):
        cv2.rectangle(img, (17, y), (37, y + 20), (255, 193, 61), -1)
        cv2.line(img, (21, y + 10), (33, y + 10), (255, 255, 255), 2)


def test_hud_found_by_its_look_and_a_pig_beside_it_is_seen():
    img, _ = make_scene()
    draw_hud(img)
    draw_pig(img, 400, 47, 9)  # a pig on a tall tower, in the HUD's rows
    cv2.rectangle(img, (388, 57), (412, 66), WOOD, -1)  # the block it stands on
    scene = analyse(img)
    assert sorted((round(p.x), round(p.y)) for p in scene.pigs) == [(400, 47), (560, 370)]
    assert any(b.bbox[1] <= 57 <= b.bbox[1] + b.bbox[3] for b in scene.blocks)
    # no block, pig or TNT comes from the buttons or the score panels
    for b in scene.blocks:
        x, y, w, h = b.bbox
        assert not (y < 90 and (x < 200 or x > 620)), b
        assert not (x < 45 and y > 370), b


def test_representation_types_and_outward_normals():
    img, truth = make_scene()
    rep = analyse(img).representation
    ground = truth["ground"]
    assert rep[ground + 5, 400, 0] == 1  # ground type
    assert rep[ground, 400].tolist() == [1, 127, 0]  # ground surface faces up
    top = ground - 60
    assert rep[top, 604, 0] == 11 or rep[top, 604, 0] == 12  # wood under the stone lid
    # the stone lid's top edge: normal (0, -1) stored as (127, 0)
    assert rep[ground - 70, 625].tolist() == [12, 127, 0]
    # the ice block's right side faces +x
    assert rep[ground - 30, 649].tolist() == [10, 254, 127]
    # the wood block's left side faces -x
    assert rep[ground - 30, 600].tolist() == [11, 0, 127]
    # inside a block: no edge
    assert rep[ground - 30, 604, 1:].tolist() == [0, 0]
    assert rep[370, 560, 0] == 9  # the pig
    # the sling is flown through (planner.zones): typed 3, no surface normals on it
    sx, sy, sw, sh = truth["sling"]
    stem = rep[sy + sh - 10, sx + sw // 2 - 3: sx + sw // 2 + 4]
    assert 3 in stem[:, 0].tolist()
    assert not stem[stem[:, 0] == 3, 1:].any()


@pytest.mark.parametrize(
    ("image", "needle"),
    [
        (np.zeros((480, 840, 3), np.uint8), "black"),
        (np.full((480, 840, 3), 200, np.uint8), "blank"),
        (np.zeros((10, 10, 3), np.uint8), "wrong size"),
        (np.zeros((480, 840), np.uint8), "shape"),
        (np.zeros((480, 840, 3), np.float32), "dtype"),
        (None, "NoneType"),
        ([[1, 2, 3]], "list"),
    ],
)
def test_bad_input_gives_a_scene_with_a_reason(image, needle: str):
    scene = analyse(image)
    assert isinstance(scene, Scene)
    assert scene.sling is None
    assert needle in scene.reason
    assert scene.to_json()["sling"] is None


def test_menu_like_screen_has_no_sling():
    rng = np.random.default_rng(0)
    img = np.zeros((480, 840, 3), np.uint8)
    img[:] = (240, 180, 40)  # an orange menu backdrop with a few buttons
    for _ in range(12):
        x, y = int(rng.integers(50, 780)), int(rng.integers(50, 420))
        cv2.rectangle(img, (x, y), (x + 40, y + 40), (250, 250, 250), -1)
    scene = analyse(img)
    assert scene.sling is None and "slingshot" in scene.reason


def test_json_record_has_the_cli_keys():
    img, _ = make_scene()
    record = analyse(img).to_json()
    for key in ("width", "height", "sling", "reference_point", "scale", "pigs", "birds",
                "blocks", "tnt", "hills", "ground_y"):
        assert key in record
    s = record["sling"]
    assert record["reference_point"] == [int(s["x"] + 0.5 * s["w"]), int(s["y"] + 0.65 * s["w"])]
    assert record["scale"] == s["w"] + s["h"]


def test_hill_slopes_have_outward_normals():
    img, truth = make_scene()
    ground = truth["ground"]
    hill = np.array([[300, ground], [360, ground - 60], [420, ground]], np.int32)
    cv2.fillPoly(img, [hill], (60, 40, 22))
    scene = analyse(img)
    assert len(scene.hills) == 1
    rep = scene.representation
    for x, sign in ((330, -1), (390, +1)):  # left slope faces up-left, right slope up-right
        col = rep[:, x]
        y = int(np.argmax(col[:, 0] == 2))  # first hill pixel from the top
        nx, ny = (int(col[y, 1]) - 127) / 127, (int(col[y, 2]) - 127) / 127
        assert ny < -0.5 and nx * sign > 0.5, (x, nx, ny)
        assert abs(np.hypot(nx, ny) - 1) < 0.05
