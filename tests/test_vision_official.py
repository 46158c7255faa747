"""What the official 2014 AIBirds vision finds, by an independent re-implementation of its
classification facts (``benchmarks/official_vision.py``): first that the re-implementation
is faithful (the peers' recorded official results on the real screenshots), then that the
simulator's screenshots show it the sling, every pig and the bird on the sling, and that the
official naive agent's decisions, made on them, launch birds that kill pigs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.official_vision import (
    box_centre,
    naive_shot,
    official_bird_on_sling,
    official_birds,
    official_pigs,
    official_sling,
)
from protocol.backend import Shot
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level
from simulator.view import queue_px
from vision.image_io import read_rgb

SIZES = [(840, 480), (640, 480)]


@pytest.fixture(scope="module")
def records(shared_dir: Path) -> list[dict]:
    path = shared_dir / "screenshots" / "truth.json"
    if not path.is_file():
        pytest.skip(f"no {path}")
    return json.loads(path.read_text())["images"]


def test_checker_finds_the_official_sling_boxes_of_every_real_screenshot(
        shared_dir: Path, records: list[dict]) -> None:
    for r in records:
        image, error = read_rgb(shared_dir / "screenshots" / r["file"])
        assert error is None
        peer = r["peers"]["aibirds_official"]["sling_mbr"]
        want = None if peer is None else (peer["x"], peer["y"], peer["w"], peer["h"])
        assert official_sling(image) == want, r["file"]


#: official MBR pig counts stated in the hand audits of ../shared/screenshots/truth.json
AUDITED_MBR_PIGS = {"o1-scene10-1.png": 0, "v-scene2-1.png": 1, "v-scene2-3.png": 1,
                    "v-scene3-1.png": 3, "v-scene5-1.png": 0, "v-scene1-1.png": 4,
                    "o1-scene6-4.png": 5, "v-scene17-1.png": 3}


@pytest.mark.parametrize(("name", "count"), sorted(AUDITED_MBR_PIGS.items()))
def test_checker_reproduces_the_audited_official_pig_counts(shared_dir: Path, name: str,
                                                            count: int) -> None:
    image, _ = read_rgb(shared_dir / "screenshots" / name)
    assert len(official_pigs(image)) == count


def _levels(shared_dir: Path, size: tuple[int, int]) -> list[Path]:
    """Every bundled and shared level at 840×480; the ordinary bundled ones and the shared
    ones at 640×480 (the behind-the-corner levels differ only in their terrain there)."""
    bundled = bundled_level_paths()
    if size != (840, 480):
        bundled = [p for p in bundled if p.stem.startswith("std_")]
    return bundled + sorted((shared_dir / "levels").glob("*.xml"))


def _world_pigs(b: SimulatorBackend) -> list[tuple[float, float]]:
    view = b.view()
    return [tuple(view.camera.to_screen([s.circle[:2]])[0]) for s in view.sprites
            if s.kind == "pig"]


def _inside(box: tuple[int, int, int, int], xy: tuple[float, float]) -> bool:
    x, y, w, h = box
    return x <= xy[0] <= x + w and y <= xy[1] <= y + h


@pytest.mark.slow
@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_official_vision_sees_sling_pigs_and_birds_in_renders(shared_dir: Path, size) -> None:
    pigs_seen = pigs_total = 0
    for path in _levels(shared_dir, size):
        b = SimulatorBackend([load_level(path)], width=size[0], height=size[1])
        image = b.screenshot()
        want = b.sling_box()
        got = official_sling(image)
        assert got is not None, path.name
        # exact where the MBR rule can produce the box, else the nearest box it can
        assert all(abs(g - w) <= 2 for g, w in zip(got, want)), (path.name, got, want)
        boxes = official_pigs(image)
        pigs = _world_pigs(b)
        assert boxes, path.name  # the naive agent has a pig to shoot at
        for box in boxes:  # no phantom pig: every box holds a pig
            assert any(_inside(box, p) for p in pigs), (path.name, box)
        pigs_seen += sum(any(_inside(box, p) for box in boxes) for p in pigs)
        pigs_total += len(pigs)
        loaded = b.view().bird_on_sling
        assert official_bird_on_sling(image) == loaded[0], path.name
        kinds = {k for k, _ in official_birds(image)}
        # waiting birds big enough for its rules (a black bird needs 33 black pixels)
        big = {k for k, _x, _y, r, on in queue_px(b.view()) if not on and r >= 5}
        assert big <= kinds, path.name
    # it merges stacked pigs into one box, as it does in the game (lucasnfe_level-3)
    assert pigs_seen >= 0.9 * pigs_total, (pigs_seen, pigs_total)


def test_the_official_naive_agent_shoots_and_kills_pigs_on_the_ordinary_levels() -> None:
    rng = np.random.default_rng(2014)
    kills = 0
    for path in [p for p in bundled_level_paths() if p.stem.startswith("std_")]:
        b = SimulatorBackend([load_level(path)])
        before = b.world.pigs_left
        first = True
        for _ in range(3):
            if b.world.outcome != "playing":
                break
            decision = naive_shot(b.screenshot(), rng, first)
            assert decision is not None, path.name  # it sees the sling and a pig
            assert b.shoot(Shot(*decision, 0, 0)) and b.last_launch is not None, path.name
            first = False
        kills += before - b.world.pigs_left
    assert kills >= 1


def test_pig_centre_for_the_naive_agent_is_the_pig(shared_dir: Path) -> None:
    b = SimulatorBackend([load_level(bundled_level_paths()[0])])
    (px, py), = _world_pigs(b)
    (box,) = official_pigs(b.screenshot())
    cx, cy = box_centre(box)
    assert abs(cx - px) <= 2 and abs(cy - py) <= 3
