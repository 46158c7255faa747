"""Simulator screenshots: the sling, pigs and birds are drawn where the world says they are.

Everything is checked against positions computed from the world (screen px, y down; pixel i
covers [i, i+1), so a mask's centroid in pixel indices is the continuous centre minus 0.5), in
both looks: ``game`` (the default, the real game's look) and ``flat`` (debugging), and through
the vision pipeline. What the official 2014 vision finds in them is tests/test_vision_official.py.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from game.camera import Camera, sling_box
from game.launch.aibirds2014 import reference_point
from simulator import render_sprites as sprites
from simulator.backend import SimulatorBackend
from simulator.groundtruth import ground_truth_json, screenshot_truth
from simulator.levels import bundled_level_paths, load_level, parse_level
from simulator.render import PALETTE, RenderError, render
from simulator.view import view_of
from vision.pipeline import analyse

G = sprites.GAME

TOWER = """<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
<Birds><Bird type="BirdRed"/><Bird type="BirdYellow"/><Bird type="BirdBlue"/></Birds>
<Slingshot x="-8" y="-2.5"><GameObjects>
<Block type="SquareHole" material="stone" x="6" y="-3.08" rotation="0" />
<Block type="RectFat" material="wood" x="2" y="-3.285" rotation="0" />
<Block type="RectFat" material="ice" x="3" y="-3.285" rotation="0" />
<Pig type="BasicSmall" x="6" y="-2.425" />
<Pig type="BasicMedium" x="-1" y="-3.11" />
<Platform type="Platform" x="9" y="1" scaleX="3" scaleY="0.5" />
<Pig type="BasicBig" x="9" y="1.655" />
</GameObjects></Level>"""


@pytest.fixture(scope="module")
def backend() -> SimulatorBackend:
    return SimulatorBackend([parse_level(TOWER)])


def _mask(image: np.ndarray, colours: list[tuple[int, int, int]]) -> np.ndarray:
    m = np.zeros(image.shape[:2], bool)
    for c in colours:
        m |= np.all(image == np.array(c, np.uint8), axis=2)
    return m


def _pig_centres_from_world(b: SimulatorBackend) -> list[tuple[float, float, float]]:
    view = b.view()
    out = []
    for s in view.sprites:
        if s.kind == "pig":
            c = view.camera.to_screen([s.circle[:2]])[0]
            out.append((float(c[0]), float(c[1]), s.circle[2] * view.camera.ppu))
    return out


PIG_COLOURS = [G[k] for k in ("pig", "pig_shade", "pig_edge", "pig_snout", "pig_snout_rim",
                                "pig_nostril", "eye", "pupil")]


def test_sling_is_drawn_in_its_box_with_the_bird_on_the_reference_point(
        backend: SimulatorBackend) -> None:
    image = backend.screenshot()
    assert image.shape == (480, 840, 3) and image.dtype == np.uint8
    x, y, w, h = backend.sling_box()
    assert (w, h) == (18, 64)
    g = sprites.sling_geometry((x, y, w, h))
    wood = _mask(image, [G["sling"], G["sling_light"], G["sling_shade"], G["sling_back"]])
    ys, xs = np.nonzero(wood[y - 5: y + h + 5, x - 5: x + w + 6])
    # the wood spans the extent the official vision grows into exactly the box (tested there)
    assert (xs.min() + x - 5, xs.max() + x - 5) == (g["x_lo"], g["x_hi"])
    assert ys.max() + y - 5 == g["bottom"]
    # the leather bands part the wood from the posts' caps, as in the game
    assert _mask(image, [G["sling_band"]])[y + 6, g["x_lo"] + 1]
    red = _mask(image, [G["red"]])
    ys, xs = np.nonzero(red[y - 10: y + 30, x - 10: x + w + 10])
    rx, ry = reference_point((x, y, w, h))
    assert abs(xs.mean() + x - 10 + 0.5 - rx) <= 1.0
    assert abs(ys.mean() + y - 10 + 0.5 - ry) <= 1.5


def test_flat_look_fills_exactly_the_sling_box(backend: SimulatorBackend) -> None:
    image = render(backend.world, style="flat")
    x, y, w, h = backend.sling_box()
    sling = _mask(image, [PALETTE["sling"], PALETTE["sling_dark"]])
    ys, xs = np.nonzero(sling[:, : x + w + 20])
    assert abs(xs.min() - x) <= 1 and abs(xs.max() - (x + w - 1)) <= 1
    assert abs(ys.min() - y) <= 1 and abs(ys.max() - (y + h - 1)) <= 1
    assert tuple(image[5, 400]) == PALETTE["sky_high"]
    with pytest.raises(RenderError, match="style"):
        render(backend.world, style="cartoon")


@pytest.mark.parametrize("style", ["game", "flat"])
def test_pigs_are_drawn_where_the_world_has_them(backend: SimulatorBackend, style: str) -> None:
    image = render(backend.world, style=style)
    colours = PIG_COLOURS if style == "game" else [PALETTE["pig"], PALETTE["pig_edge"]]
    pigs = _mask(image, colours).astype(np.uint8)
    pigs = cv2.morphologyEx(pigs, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    n, _, stats, centroids = cv2.connectedComponentsWithStats(pigs, connectivity=8)
    found = [(c[0] + 0.5, c[1] + 0.5, stats[i, cv2.CC_STAT_WIDTH] / 2)
             for i, c in enumerate(centroids) if i > 0 and stats[i, cv2.CC_STAT_AREA] > 20]
    expected = _pig_centres_from_world(backend)
    assert len(found) == len(expected) == 3
    for ex, ey, er in expected:
        best = min(found, key=lambda f: (f[0] - ex) ** 2 + (f[1] - ey) ** 2)
        # the ears lift the game look's centroid a little
        assert abs(best[0] - ex) <= 2 and abs(best[1] - ey) <= 2.5
        assert abs(best[2] - er) <= 2


def test_pigs_have_faces_and_birds_their_beaks(backend: SimulatorBackend) -> None:
    image = backend.screenshot()
    for ex, ey, er in _pig_centres_from_world(backend):
        face = image[int(ey - er): int(ey + er) + 1, int(ex - er): int(ex + er) + 1]
        assert _mask(face, [G["pig_snout"]]).sum() >= 4  # the lime snout
        assert _mask(face, [G["eye"]]).sum() >= 2  # two eyes
    x, y, w, h = backend.sling_box()
    queue = image[y: y + h + 2, x - 60: x]
    for beak in ("beak", "yellow_beak"):  # the yellow and the blue bird wait beside the sling
        assert _mask(queue, [G[beak]]).any(), beak


def test_materials_sky_and_ground_use_the_game_colours(backend: SimulatorBackend) -> None:
    image = backend.screenshot()
    cam = backend.camera()
    assert tuple(image[5, 400]) == G["sky_0"]
    assert tuple(image[cam.ground_row, 700]) in (G["grass"], G["grass_dark"])
    assert np.all(image[cam.ground_row + 10, 700] < 110)  # the dark earth
    for material, (wx, wy) in (("stone", (6.0, -3.08)), ("wood", (2.0, -3.285)),
                               ("ice", (3.0, -3.285)), ("platform", (9.0, 0.9))):
        px, py = cam.to_screen([[wx, wy]])[0]
        patch = image[int(py) - 2: int(py) + 3, int(px) - 2: int(px) + 3].reshape(-1, 3)
        allowed = {G[name] for name in sprites.MATERIAL[material]}
        assert all(tuple(c) in allowed for c in patch.tolist()), material


def test_size_is_configurable_and_scales_the_scene() -> None:
    b = SimulatorBackend([parse_level(TOWER)], width=640, height=480)
    image = b.screenshot()
    assert image.shape == (480, 640, 3)
    x, y, w, h = b.sling_box()
    assert (w, h) == (14, 49)
    cam = Camera(y=2.0, max_width=30.0, width=640, height=480)
    assert (x, y, w, h) == sling_box(cam, (-8.0, -2.5))
    for ex, ey, _ in _pig_centres_from_world(b):
        assert tuple(image[int(ey), int(ex)]) in PIG_COLOURS


def test_trajectory_dots_follow_the_shot() -> None:
    level = load_level(next(p for p in bundled_level_paths() if p.stem.startswith("std_01")))
    b = SimulatorBackend([level])
    before = b.screenshot()
    b.play_angle(20.0)
    after = render(b.world, trajectory=True)
    plain = render(b.world, trajectory=False)
    white = _mask(after, [PALETTE["trajectory"]]) & ~_mask(plain, [PALETTE["trajectory"]])
    assert white.sum() > 50
    # the dots lie on the recorded flight
    ys, xs = np.nonzero(white)
    pts = b.camera().to_screen(np.asarray(b.world.trajectory))
    d = np.min(np.hypot(pts[None, :, 0] - xs[:, None] - 0.5, pts[None, :, 1] - ys[:, None] - 0.5),
               axis=1)
    assert np.percentile(d, 95) < 3
    assert before.shape == after.shape


def test_ground_truth_matches_the_picture(backend: SimulatorBackend) -> None:
    text = ground_truth_json(backend.view())
    assert text.endswith(" " * 5)
    data = json.loads(text)
    features = data[0]["features"]
    labels = [f["properties"]["label"] for f in features]
    assert labels[0] == "Ground" and features[0]["properties"]["yindex"] == 394
    sling = next(f for f in features if f["properties"]["label"] == "Slingshot")
    x, y, w, h = backend.sling_box()
    ring = sling["geometry"]["coordinates"][0]
    assert min(p[0] for p in ring) == x and max(p[0] for p in ring) == x + w
    assert min(p[1] for p in ring) == y and max(p[1] for p in ring) == y + h
    pigs = [f for f in features if f["properties"].get("type") == "pig"]
    assert len(pigs) == 3
    expected = _pig_centres_from_world(backend)
    for f in pigs:
        ring = np.asarray(f["geometry"]["coordinates"][0][:-1], float)
        cx, cy = ring.mean(axis=0)
        assert min(np.hypot(cx - ex, cy - ey) for ex, ey, _ in expected) <= 2
    truth = screenshot_truth(backend.view())["truth"]
    assert truth["pig_count"] == 3 and truth["bird_on_sling"] == "RedBird"
    assert truth["birds"] == {"RedBird": 1, "YellowBird": 1, "BlueBird": 1}
    assert truth["sling_box"] == dict(zip("xywh", backend.sling_box()))


def test_ground_truth_noise_keeps_birds_exact(backend: SimulatorBackend) -> None:
    rng = np.random.default_rng(3)
    exact = json.loads(ground_truth_json(backend.view()))[0]["features"]
    noisy = json.loads(ground_truth_json(backend.view(), rng))[0]["features"]
    moved = 0
    for a, b in zip(exact, noisy):
        if a["properties"].get("type") in ("wood", "ice", "stone", "platform"):
            da = np.asarray(a["geometry"]["coordinates"][0], float)
            db = np.asarray(b["geometry"]["coordinates"][0], float)
            assert np.abs(da - db).max() <= 3
            moved += int(np.abs(da - db).max() > 0)
        elif a["properties"].get("type") in ("bird", "pig") or a["properties"]["label"] in (
                "Slingshot", "Ground"):
            assert a == b
    assert moved >= 1


def test_view_reads_a_fresh_world_without_a_backend() -> None:
    from simulator.world import World

    world = World(parse_level(TOWER))
    view = view_of(world)
    assert view.sling_box == (183, 332, 18, 64)
    assert [s.kind for s in view.sprites].count("pig") == 3
    assert view.bird_on_sling[0] == "red" and [k for k, _ in view.waiting_birds] == [
        "yellow", "blue"]


@pytest.mark.parametrize("style", ["game", "flat"])
def test_vision_finds_the_rendered_sling_pigs_and_bird(backend: SimulatorBackend,
                                                       style: str) -> None:
    scene = analyse(render(backend.world, style=style))
    assert scene.sling is not None, scene.reason
    for got, want in zip(scene.sling.box, backend.sling_box()):
        assert abs(got - want) <= (0 if style == "game" else 2)
    expected = _pig_centres_from_world(backend)
    assert len(scene.pigs) == len(expected)
    for ex, ey, _ in expected:
        assert min(np.hypot(p.x - ex, p.y - ey) for p in scene.pigs) <= 2
    assert scene.bird_on_sling == "red"


@pytest.mark.parametrize("path", bundled_level_paths(), ids=lambda p: p.stem)
def test_vision_finds_sling_and_pigs_of_every_bundled_level_within_2_px(path) -> None:
    b = SimulatorBackend([load_level(path)])
    scene = analyse(b.screenshot())
    assert scene.sling is not None, scene.reason
    assert scene.sling.box == b.sling_box()
    expected = _pig_centres_from_world(b)
    assert len(scene.pigs) == len(expected)
    for ex, ey, _ in expected:
        assert min(np.hypot(p.x - ex, p.y - ey) for p in scene.pigs) <= 2


def test_ground_truth_colour_maps_are_the_colours_the_screenshot_shows(
        backend: SimulatorBackend) -> None:
    """A client that classifies ground-truth objects by their colour map (the organisers'
    readers do) must find the object's dominant colour inside its polygon on the screenshot."""
    from simulator.groundtruth import colour_code

    image = backend.screenshot()
    codes = ((image[..., 0] >> 5) << 5) | ((image[..., 1] >> 5) << 2) | (image[..., 2] >> 6)
    features = json.loads(ground_truth_json(backend.view()))[0]["features"]
    checked = 0
    for f in features:
        props = f["properties"]
        if f["geometry"].get("type") != "Polygon" or "type" not in props:
            continue  # the sling's box is mostly sky: its colours are checked by vision
        ring = np.asarray(f["geometry"]["coordinates"][0], np.int32)
        inside = np.zeros(image.shape[:2], np.uint8)
        cv2.fillPoly(inside, [ring], 1)
        seen = codes[inside.astype(bool)]
        if seen.size < 20:  # a sliver on the screen edge
            continue
        top = props["colormap"][0]["color"]
        assert np.mean(seen == top) >= 0.25, (props.get("type"), top, np.bincount(seen).argmax())
        checked += 1
    assert checked >= 6
    assert colour_code((255, 255, 255)) == 255
