"""Which game drew a screenshot, and the HUD found by what it looks like."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from simulator import render_sprites as sprites
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level
from simulator.render import render
from vision.colours import RENDER_COLOURS
from vision.hud import find_hud
from vision.image_io import read_rgb
from vision.look import Look, detect_look


def test_vision_knows_every_colour_of_the_game_look() -> None:
    assert sorted(set(sprites.GAME.values())) == sorted(set(RENDER_COLOURS))


def test_renders_are_recognised_in_both_looks() -> None:
    b = SimulatorBackend([load_level(bundled_level_paths()[-1])])
    assert detect_look(b.screenshot()) is Look.RENDER
    assert detect_look(render(b.world, style="flat")) is Look.FLAT
    dimmed = (b.screenshot().astype(np.uint16) * 2 // 5).astype(np.uint8)  # won/lost screen
    assert detect_look(dimmed) is Look.CHROME


@pytest.fixture(scope="module")
def shots(shared_dir: Path) -> list[tuple[str, np.ndarray]]:
    folder = shared_dir / "screenshots"
    if not (folder / "truth.json").is_file():
        pytest.skip(f"no truth.json in {folder}")
    names = [r["file"] for r in json.loads((folder / "truth.json").read_text())["images"]]
    return [(n, read_rgb(folder / n)[0]) for n in names]


def test_real_screenshots_are_chrome_or_science_birds(shots) -> None:
    looks = {name: detect_look(image) for name, image in shots}
    assert looks.pop("i-sb-level0.png") is Look.SCIENCE_BIRDS
    assert set(looks.values()) == {Look.CHROME}


def test_hud_elements_are_found_wherever_they_are(shots) -> None:
    for name, image in shots:
        boxes = find_hud(image).boxes
        if name == "i-sb-level0.png":  # MENU, restart and the two zoom buttons
            assert len(boxes) == 4
            continue
        # pause, restart, eagle, the two zoom buttons, the score and high-score panels
        assert len(boxes) >= 7, (name, boxes)
        panels = [b for b in boxes if b[2] >= 3 * b[3]]
        assert len(panels) == 2 and all(b[0] > 600 and b[1] < 100 for b in panels), name


def test_hud_elements_move_with_the_screenshot(shots) -> None:
    name, image = next((n, i) for n, i in shots if n.startswith("o1-scene4"))
    before = find_hud(image).boxes
    moved = find_hud(np.roll(image, 150, axis=0)).boxes  # everything 150 rows lower
    assert len(moved) == len(before)
    for x, y, _w, _h in before:
        assert any(abs(mx - x) <= 2 and abs(my - (y + 150) % 480) <= 2 for mx, my, _, _ in moved)


def test_hud_never_covers_a_true_pig(shots, shared_dir: Path) -> None:
    truth = {r["file"]: r for r in json.loads(
        (shared_dir / "screenshots" / "truth.json").read_text())["images"]}
    for name, image in shots:
        mask = find_hud(image).mask
        for x, y in truth[name]["truth"]["pigs_xy"]:
            assert not mask[int(round(y)), int(round(x))], (name, x, y)
