"""Trail vision (:mod:`vision.trail`): the last shot's dots, in flight order, where the
simulator drew them, none where no shot was made, and on the real Chrome screenshots."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from game.scene import Scene, SceneError
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths
from vision.image_io import read_rgb
from vision.pipeline import analyse
from vision.trail import MIN_DOTS, chain, find_dots, find_trail

SKY = (148, 206, 222)


def _free_flight_dots(backend: SimulatorBackend, image: np.ndarray) -> tuple[np.ndarray, ...]:
    """(every dot the simulator drew, the visible ones of the free flight), screen px: the
    dots up to the first that leaves the launch's parabola by more than 0.5 px."""
    view = backend.view()
    world = np.asarray(view.trajectory, dtype=np.float64)
    dots = view.camera.to_screen(world)
    launch = backend.last_launch
    assert launch is not None
    t = (world[:, 0] - launch.origin[0]) / launch.velocity[0]
    y = launch.origin[1] + launch.velocity[1] * t - 0.5 * launch.gravity * t * t
    off = np.flatnonzero(np.abs(world[:, 1] - y) * view.camera.ppu > 0.5)
    free = dots[: int(off[0]) if off.size else len(dots)]
    h, w = image.shape[:2]
    return dots, free[(free[:, 0] >= 0) & (free[:, 0] < w) & (free[:, 1] >= 0) & (free[:, 1] < h)]


def _nearest(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1)).min(axis=1)


SHOTS = [(level, model, angle) for level in ("btc_01", "btc_05", "btc_09", "std_03")
         for model in ("sciencebirds", "aibirds2014") for angle in (30.0, 60.0)]


@pytest.fixture(scope="module")
def levels():
    return {p.stem[:6]: p for p in bundled_level_paths()}


@pytest.mark.parametrize("size", [(840, 480), (640, 480)])
def test_the_trail_is_where_the_simulator_drew_its_dots(levels, size):
    """Each shot that leaves the level playing: ≥ 90 % of the free flight's visible dots found
    within 2 px, in all; ≥ 80 % in every shot; every found point on a drawn dot; in flight
    order; within half a pixel on the whole."""
    true_n = hit_n = 0
    errors: list[float] = []
    for level, model, angle in SHOTS:
        b = SimulatorBackend([levels[level]], width=size[0], height=size[1], launch_model=model)
        if b.play_angle(angle)["state"] != "PLAYING":
            continue
        image = b.screenshot()
        dots, free = _free_flight_dots(b, image)
        trail = np.asarray(analyse(image).trail).reshape(-1, 2)
        assert len(trail) >= MIN_DOTS, (level, model, angle)
        hit = _nearest(free, trail) <= 2.0
        assert hit.mean() >= 0.8, (level, model, angle, int(hit.sum()), len(free))
        true_n, hit_n = true_n + len(free), hit_n + int(hit.sum())
        near = _nearest(trail, dots)
        assert near.max() <= 2.0, (level, model, angle)        # no false dot
        errors.extend(near.tolist())
        order = np.argmin(np.hypot(*(trail[:, None, :] - dots[None, :, :]).transpose(2, 0, 1)),
                          axis=1)
        assert (np.diff(order) > 0).all(), (level, model, angle)  # flight order
    assert true_n > 500 and hit_n / true_n >= 0.9
    assert float(np.mean(errors)) <= 0.5


@pytest.mark.parametrize("size", [(840, 480), (640, 480)])
def test_no_trail_before_a_shot(size):
    for path in bundled_level_paths():
        image = SimulatorBackend([path], width=size[0], height=size[1]).screenshot()
        assert analyse(image).trail == (), path.stem


def test_clutter_is_no_trail_and_a_dotted_flight_is():
    """Ice glints, white squares and a row of white dots without gravity's bend are not a
    trail; the same dots along a falling arc are, from the sling on, in flight order."""
    rng = np.random.default_rng(7)
    img = np.zeros((480, 840, 3), np.uint8)
    img[:] = SKY
    sling = (180, 262, 18, 64)
    for _ in range(150):   # scattered specks and glints
        x, y = int(rng.integers(0, 840)), int(rng.integers(0, 380))
        cv2.circle(img, (x, y), 1, (255, 255, 255), -1)
    row = img.copy()
    for x in range(205, 600, 10):  # a straight row of dots from the sling: no gravity
        cv2.circle(row, (x, 250), 1, (255, 255, 255), -1)
    assert find_trail(img, sling, ground_y=400) == ()
    assert find_trail(row, sling, ground_y=400) == ()
    arc = img.copy()
    xs = np.arange(205, 700, 10)
    ys = 255 - 1.0 * (xs - 195) + 0.0025 * (xs - 195) ** 2
    for x, y in zip(xs, ys):
        cv2.circle(arc, (int(x), int(round(y))), 1, (235, 235, 235), -1)
    trail = find_trail(arc, sling, ground_y=400)
    assert len(trail) >= 0.9 * len(xs)
    assert [p[0] for p in trail] == sorted(p[0] for p in trail)
    assert abs(trail[0][0] - 205.5) <= 1.0


def test_bad_input_gives_no_trail():
    black = np.zeros((480, 840, 3), np.uint8)
    assert find_trail(black, (180, 262, 18, 64)) == ()
    assert find_trail(black, None) == ()
    assert find_dots(black[:5]).shape == (0, 3)
    assert chain(np.empty((0, 3)), (180, 262, 18, 64)) == ()


def test_the_scene_keeps_its_trail_frozen_and_validated():
    scene = Scene(840, 480, None, "no slingshot found", trail=[(1, 2.5), (3, 4)])
    assert scene.trail == ((1.0, 2.5), (3.0, 4.0))
    assert scene.to_json()["trail"] == [[1.0, 2.5], [3.0, 4.0]]
    with pytest.raises(SceneError, match="trail"):
        Scene(840, 480, None, "x", trail=[(1, 2, 3)])
    with pytest.raises(SceneError, match="finite"):
        Scene(840, 480, None, "x", trail=[(float("nan"), 2)])


#: Crops of real screenshots whose dots were counted by eye in 4× enlargements:
#: (file, (x0, y0, x1, y1) px, dots visible, of them found at least). v-scene1-4's crop has
#: one dot the trail leaves out: the first, behind the sling (the bird hides its neighbours).
HAND_CHECKED = [("o1-scene3-2.png", (330, 90, 500, 200), 22, 22),
                ("o1-scene14-4.png", (150, 60, 330, 230), 25, 24),
                ("v-scene1-4.png", (190, 250, 370, 320), 19, 17)]


def test_real_screenshots_show_their_trails(shared_dir):
    """Every real screenshot taken after a shot shows its trail; none taken before the
    level's first shot (the ``-1`` of each level, and the Science Birds one) shows one."""
    folder = shared_dir / "screenshots"
    records = json.loads((folder / "truth.json").read_text())["images"]
    before = after = 0
    for rec in records:
        name = rec["file"]
        image, error = read_rgb(folder / name)
        assert error is None
        trail = analyse(image).trail
        first = name.startswith(("o1-", "v-", "planner-")) and name.endswith("-1.png")
        if first or name.startswith("i-sb-"):
            before += 1
            assert trail == (), name
        else:
            after += 1
            assert len(trail) >= MIN_DOTS, name
    assert (before, after) == (29, 61)


@pytest.mark.parametrize("name, box, visible, least", HAND_CHECKED)
def test_real_trails_match_the_dots_counted_by_eye(shared_dir, name, box, visible, least):
    image, _ = read_rgb(shared_dir / "screenshots" / name)
    x0, y0, x1, y1 = box
    inside = [p for p in analyse(image).trail if x0 <= p[0] < x1 and y0 <= p[1] < y1]
    assert least <= len(inside) <= visible


def test_a_defect_in_the_trail_costs_only_the_trail(monkeypatch, caplog):
    import vision.pipeline as pipeline

    image = SimulatorBackend([bundled_level_paths()[0]]).screenshot()

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(pipeline, "find_trail", broken)
    scene = pipeline.analyse(image)
    assert scene.sling is not None and scene.pigs and scene.trail == ()
    assert "trail could not be traced" in caplog.text
