"""TNT crates: the Chrome game's tan crate with its dark label, and the red crate.

The shared real screenshots hold no TNT, so the crates are made (``benchmarks/vision_crops.py``):
drawn after the facts that are public — the official 2014 vision's TNT colours (9-bit 410/418
crate, 457 red and 511 white lettering; fantastdd/AngryBirdsSoftware ``VisionMBR.findTNTs``)
and the description of the held-back Chrome crates (tan, about RGB 194, 123, 64, with a small
dark label) — and set on real screenshots from ../shared/screenshots resting on what is there
(a block, a hill, the ground), so that every crate stands among real wood, ice, stone, pigs and
terrain. Crops are made in memory: no shared data is copied.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.vision_crops import crate, place_crates
from simulator import render_sprites as sprites
from vision.colours import build_lut, classify
from vision.image_io import read_rgb
from vision.pipeline import analyse
from vision.tnt import chrome_crates, red_crates


@pytest.fixture(scope="module")
def shots(shared_dir: Path) -> list[tuple[str, np.ndarray]]:
    folder = shared_dir / "screenshots"
    if not (folder / "truth.json").is_file():
        pytest.skip(f"no truth.json in {folder}")
    names = [r["file"] for r in json.loads((folder / "truth.json").read_text())["images"]]
    out = []
    for name in names:
        image, error = read_rgb(folder / name)
        assert error is None, error
        out.append((name, image))
    return out


@pytest.mark.slow
def test_tnt_count_of_crates_set_on_real_screenshots(shots) -> None:
    rng = np.random.default_rng(15)
    exact = total = 0
    for name, original in shots[::2]:
        img = original.copy()
        ground = analyse(original).ground_y or 384
        placed = place_crates(img, 3, rng, ground)
        scene = analyse(img)
        total += 1
        exact += len(scene.tnt) == len(placed)
        for cx, cy, _side in placed:  # where a crate is found, it is found in place
            hits = [t for t in scene.tnt
                    if abs(t.bbox[0] + t.bbox[2] / 2 - cx) <= 3
                    and abs(t.bbox[1] + t.bbox[3] / 2 - cy) <= 3]
            assert len(hits) <= 1, (name, cx, cy)
    assert exact >= 0.95 * total, (exact, total)


@pytest.mark.parametrize("side", [9.0, 12.5, 16.0, 21.0, 27.0])
def test_chrome_crate_found_at_any_size_and_sub_pixel_offset(side: float) -> None:
    for off in (0.0, 0.3, 0.6):
        img = np.zeros((200, 240, 3), np.uint8)
        img[:] = sprites.GAME["sky_7"]
        crate(img, 120 + off, 100 + 0.7 * off, side)
        boxes = chrome_crates(classify(img, build_lut()), np.ones((200, 240), bool), 480)
        assert len(boxes) == 1, (side, off)
        x, y, w, h = boxes[0]
        assert abs(x + w / 2 - (120 + off)) <= 2 and abs(w - side) <= 3


def test_crates_among_wood_and_a_wooden_block_alone() -> None:
    img = np.zeros((200, 300, 3), np.uint8)
    img[:] = sprites.GAME["sky_7"]
    plank = sprites.fixed(np.array([[20.0, 120.0], [280.0, 120.0], [280.0, 131.0], [20.0, 131.0]]))
    sprites.block(img, plank, "wood")
    for x in (60.0, 150.0):  # two crates on a wooden plank, touching it
        crate(img, x, 112.0, 16.0)
    box = sprites.fixed(np.array([[220.0, 96.0], [236.0, 96.0], [236.0, 120.0], [220.0, 120.0]]))
    sprites.block(img, box, "wood")  # a wood block of a crate's size has no label
    scene = analyse(np.pad(img, ((200, 80), (300, 240), (0, 0)), mode="edge"))
    assert len(scene.tnt) == 2


def test_red_crate_of_the_flat_look_and_a_red_square_that_is_not_one() -> None:
    img = np.zeros((120, 120, 3), np.uint8)
    img[:] = (224, 240, 253)
    img[20:40, 20:40] = (190, 70, 40)  # the flat look's TNT: fill and outline
    img[20:40, 20] = img[20:40, 39] = img[20, 20:40] = img[39, 20:40] = (90, 30, 16)
    rng = np.random.default_rng(0)
    noisy = rng.integers(0, 40, (20, 20, 3)).astype(np.int16)
    # a textured, unlettered square of the TNT colour
    img[60:80, 60:80] = np.clip(np.array([190, 70, 40]) + noisy - 20, 0, 255)
    classes = classify(img, build_lut())
    found, _ = red_crates(classes, np.ones(classes.shape, bool), 480, img)
    assert [r.bbox for r in found] == [(20, 20, 20, 20)]


def test_a_wooden_crate_lettered_in_red_without_a_dark_label() -> None:
    # tan planks with "TNT" in red letters straight on the wood, white-edged
    img = np.zeros((160, 200, 3), np.uint8)
    img[:] = sprites.GAME["sky_7"]
    img[60:84, 80:104] = (214, 148, 84)
    img[62:82, 82:102] = (194, 123, 64)
    img[68:76, 84:100] = (248, 248, 248)
    for x in (85, 90, 95):  # three red letters, a pixel apart
        img[69:75, x: x + 4] = (232, 48, 40)
    boxes = chrome_crates(classify(img, build_lut()), np.ones((160, 200), bool), 480)
    assert len(boxes) == 1
    x, y, w, h = boxes[0]
    assert abs(x + w / 2 - 92) <= 2 and abs(y + h / 2 - 72) <= 2
