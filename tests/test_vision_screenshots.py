"""Vision on the real screenshots in ../shared/screenshots (skipped where it is absent)."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import pytest

from benchmarks.vision import iou, match_pigs
from game.scene import Scene
from vision.image_io import read_rgb
from vision.pipeline import analyse


@pytest.fixture(scope="module")
def shots(shared_dir: Path) -> Path:
    folder = shared_dir / "screenshots"
    if not (folder / "truth.json").is_file():
        pytest.skip(f"no truth.json in {folder}")
    return folder


@pytest.fixture(scope="module")
def truth(shots: Path) -> dict[str, dict]:
    return {r["file"]: r for r in json.loads((shots / "truth.json").read_text())["images"]}


@cache
def _scene(path: str) -> Scene:
    image, error = read_rgb(path)
    assert error is None, error
    return analyse(image)


def scene_of(shots: Path, name: str) -> Scene:
    return _scene(str(shots / name))


def test_sling_iou_on_every_screenshot(shots: Path, truth: dict[str, dict]):
    bad = []
    for name, record in truth.items():
        t = record["truth"]["sling_box"]
        scene = scene_of(shots, name)
        # no TNT anywhere: every record says tnt_count 0 (official MBR and BamBirds agree)
        assert not scene.tnt, (name, scene.tnt)
        v = iou(scene.sling.box, (t["x"], t["y"], t["w"], t["h"])) if scene.sling else 0.0
        if v < 0.8:
            bad.append((name, round(v, 2)))
    assert len(bad) <= 0.05 * len(truth), bad


@pytest.mark.parametrize(("name", "why"), [
    ("o1-scene14-1.png", "on a wooden platform"),
    ("v-scene3-1.png", "on a wooden platform"),
    ("v-scene12-1.png", "at x ~ 308"),
])
def test_sling_where_the_official_vision_fails(shots: Path, truth: dict[str, dict], name: str,
                                               why: str):
    t = truth[name]["truth"]["sling_box"]
    scene = scene_of(shots, name)
    assert scene.sling is not None, why
    assert iou(scene.sling.box, (t["x"], t["y"], t["w"], t["h"])) >= 0.8, why
    # the platform (about as tall as the sling) is not in the box
    assert scene.sling.y + scene.sling.h <= t["y"] + t["h"] + 6


AUDITED_PIGS = ["o1-scene10-1.png", "o1-scene16-1.png", "o1-scene21-1.png", "o1-scene6-4.png",
                "o1-scene9-1.png", "v-scene1-1.png", "v-scene12-1.png", "v-scene17-1.png",
                "v-scene2-1.png", "v-scene2-3.png", "v-scene3-1.png", "v-scene5-1.png",
                "i-sb-level0.png"]


@pytest.mark.parametrize("name", AUDITED_PIGS)
def test_pig_count_on_hand_audited_screenshots(shots: Path, truth: dict[str, dict], name: str):
    record = truth[name]
    scene = scene_of(shots, name)
    assert len(scene.pigs) == record["audit"]["pig_count"]
    true_xy = [tuple(p) for p in record["truth"]["pigs_xy"]]
    assert match_pigs([(p.x, p.y) for p in scene.pigs], true_xy) == len(true_xy)


@pytest.mark.parametrize(("name", "bird"), [
    ("v-scene1-5.png", "black"),  # audited: a peer's label says white, wrongly
    ("v-scene12-1.png", "white"),
    ("o1-scene14-1.png", "red"),
    ("o1-scene16-1.png", "yellow"),
    ("o1-scene10-1.png", "blue"),
])
def test_bird_on_the_sling(shots: Path, name: str, bird: str):
    assert scene_of(shots, name).bird_on_sling == bird


def test_ice_debris_is_not_birds(shots: Path):
    # o1-scene21-4: ice debris on the ground at x 300-400 that peers read as blue birds
    birds = scene_of(shots, "o1-scene21-4.png").birds
    assert not [b for b in birds if 290 <= b.x <= 410]


def test_ground_line(shots: Path):
    assert abs(scene_of(shots, "o1-scene4-1.png").ground_y - 384) <= 4
    assert abs(scene_of(shots, "i-sb-level0.png").ground_y - 395) <= 4  # Science Birds


def test_representation_of_a_real_screenshot(shots: Path, truth: dict[str, dict]):
    name = "v-scene2-1.png"
    scene = scene_of(shots, name)
    rep = scene.representation
    assert rep.shape == (scene.height, scene.width, 3)
    for x, y in truth[name]["truth"]["pigs_xy"]:
        assert rep[int(round(y)), int(round(x)), 0] == 9
    assert rep[scene.ground_y + 20, 420, 0] == 1
    s = scene.sling
    rx, ry = s.reference_point
    assert rep[s.y + s.h - 5, int(rx), 0] == 3  # the stem
    # the hill under the structure: somewhere its surface faces up
    hill = (rep[..., 0] == 2) & (rep[..., 1] == 127) & (rep[..., 2] == 0)
    assert hill.any()
