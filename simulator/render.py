"""Screenshots of the simulated game: a world → an (H, W, 3) uint8 RGB image.

The picture is what the fully zoomed-out Science Birds camera shows (../shared/science-birds.md
§1.4; :mod:`game.camera`). Two looks:

* ``style="game"`` (the default): the Chrome game's look (:mod:`simulator.render_sprites`) —
  banded sky over far hills, grass and speckled blue earth, textured and outlined blocks, the
  tan TNT crate with its label, pigs and birds with their faces, the two-post sling with its
  leather bands — drawn so that the official 2014 AIBirds vision finds the sling (its box is
  exactly the launch model's box), the pigs and the birds (``tests/test_vision_official.py``);
* ``style="flat"``: flat shading in :data:`PALETTE`, one colour (and an outline) per kind, for
  debugging.

Frames: shapes arrive in world units (y up) inside a :class:`simulator.view.SceneView` and are
drawn in screen pixels (y down), with 4 fractional bits (sub-pixel vertices); the background is
cached per size and camera.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from game.camera import Camera
from simulator import render_sprites as sprites
from simulator.view import SceneView, Sprite, queue_px, view_of
from simulator.world import World

#: The flat look's colours (R, G, B), sampled from the real game's screenshots (medians of
#: labelled regions). The ground truth's colour maps use them as each kind's representative.
PALETTE: dict[str, tuple[int, int, int]] = {
    "sky_high": (148, 206, 222),
    "sky_low": (224, 240, 253),
    "grass": (56, 104, 24),
    "ground": (21, 32, 83),
    "ground_deep": (10, 19, 57),
    "hill": (62, 40, 22),
    "hill_edge": (40, 26, 14),
    "wood": (224, 146, 40),
    "wood_edge": (168, 100, 30),
    "ice": (120, 205, 246),
    "ice_edge": (86, 168, 222),
    "stone": (156, 156, 156),
    "stone_edge": (104, 104, 104),
    "tnt": (190, 70, 40),
    "tnt_edge": (90, 30, 16),
    "pig": (111, 219, 59),
    "pig_edge": (56, 132, 20),
    "red": (206, 10, 42),
    "yellow": (248, 224, 36),
    "blue": (100, 172, 206),
    "black": (22, 22, 22),
    "white": (236, 233, 206),
    "egg": (250, 250, 236),
    "bird_edge": (40, 20, 16),
    "sling": (176, 126, 62),
    "sling_dark": (72, 38, 16),
    "trajectory": (255, 255, 255),
}

STYLES = ("game", "flat")

_SHIFT = sprites.SHIFT
_ONE = sprites.ONE

#: Kinds drawn as filled polygons with a darker outline, in drawing order.
_POLY_KINDS = ("platform", "wood", "ice", "stone", "tnt")
_EDGE = {"platform": "hill_edge", "wood": "wood_edge", "ice": "ice_edge", "stone": "stone_edge",
         "tnt": "tnt_edge"}
_FILL = {"platform": "hill"}
_BIRD_KINDS = ("red", "yellow", "blue", "black", "white", "egg")


class RenderError(ValueError):
    """A render request with an impossible size, style or a world that cannot be drawn."""


# ----------------------------------------------------------------------------- background
@functools.lru_cache(maxsize=8)
def _background_flat(width: int, height: int, ground_row: int) -> np.ndarray:
    """Sky (two bands blended over a few rows) and ground for one size and ground row."""
    img = np.empty((height, width, 3), np.uint8)
    rows = np.arange(height, dtype=np.float32)
    split = 0.45 * height
    t = np.clip((rows - split) / max(2.0, 0.03 * height), 0.0, 1.0)[:, None]
    sky = (1 - t) * np.array(PALETTE["sky_high"], np.float32) + t * np.array(
        PALETTE["sky_low"], np.float32)
    img[:] = np.round(sky).astype(np.uint8)[:, None, :]
    g0 = min(max(ground_row, 0), height)
    if g0 < height:
        depth = np.clip((rows[g0:] - g0) / max(1.0, height - g0), 0.0, 1.0)[:, None]
        ground = (1 - depth) * np.array(PALETTE["ground"], np.float32) + depth * np.array(
            PALETTE["ground_deep"], np.float32)
        img[g0:] = np.round(ground).astype(np.uint8)[:, None, :]
        grass = max(2, int(round(height / 160)))
        img[g0:g0 + grass] = PALETTE["grass"]
    img.setflags(write=False)
    return img


@functools.lru_cache(maxsize=8)
def _background_game(width: int, height: int, ground_row: int) -> np.ndarray:
    """The game look's background: sky bands, far hills, grass tufts, speckled earth."""
    g = sprites.GAME
    img = np.empty((height, width, 3), np.uint8)
    img[:] = g["sky_0"]
    band = max(1, int(round(0.035 * height)))
    y = int(0.40 * height)
    for k in range(1, 8):
        img[y: y + band] = g[f"sky_{k}"]
        y += band
    img[y:] = g["sky_7"]
    xs = np.arange(width)
    crest = (0.78 * height + 0.025 * height * np.sin(xs / (0.09 * width))
             + 0.012 * height * np.sin(xs / (0.031 * width) + 1.3)).astype(int)
    rows = np.arange(height)[:, None]
    img[rows >= crest[None, :]] = g["far_hills"]
    g0 = min(max(ground_row, 0), height)
    if g0 < height:
        _earth(img, g0)
    img.setflags(write=False)
    return img


def _earth(img: np.ndarray, g0: int) -> None:
    """Blue earth from row g0 down (darkening with depth, lighter specks), a grass band on its
    surface and short tufts just above it (in place)."""
    g = sprites.GAME
    height, width = img.shape[:2]
    rows = np.arange(height - g0, dtype=np.float32)
    depth = np.clip(rows / max(1.0, height - g0), 0.0, 1.0)[:, None]
    earth = (1 - depth) * np.array(g["ground"], np.float32) + depth * np.array(
        g["ground_deep"], np.float32)
    img[g0:] = np.round(earth).astype(np.uint8)[:, None, :]
    rng = np.random.default_rng(7)  # the same specks in every frame
    n = int(width * (height - g0) / 60)
    sy = rng.integers(g0 + 4, height, n)
    sx = rng.integers(0, width, n)
    img[sy, sx] = g["ground_speck"]
    grass = max(2, int(round(height / 160)))
    img[g0: g0 + grass] = g["grass_dark"]
    img[g0: g0 + 1] = g["grass"]
    tuft = max(1, int(round(height / 240)))
    for x in range(int(rng.integers(0, 5)), width, 5):
        hgt = int(rng.integers(1, tuft + 2))
        img[max(0, g0 - hgt): g0, x] = g["grass_light"] if x % 3 else g["grass_dark"]


# ---------------------------------------------------------------------------------- draw
def _fixed_polygons(view: SceneView) -> list[tuple[Sprite, np.ndarray]]:
    """Every polygon sprite with its outline in cv2 fixed point (one vectorised transform)."""
    shaped = [(s, s.polygon) for s in view.sprites if s.polygon is not None]
    if not shaped:
        return []
    sizes = np.cumsum([len(p) for _, p in shaped])[:-1]
    allpts = sprites.fixed(view.camera.to_screen(np.concatenate([p for _, p in shaped])))
    return list(zip([s for s, _ in shaped], np.split(allpts, sizes)))


def _circle_px(view: SceneView, s: Sprite) -> tuple[float, float, float]:
    """(cx, cy, r) continuous screen px of a circle sprite."""
    if s.circle is None:
        raise RenderError(f"{s.kind} sprite {s.ident} has no circle")
    centre = view.camera.to_screen([s.circle[:2]])[0]
    return float(centre[0]), float(centre[1]), float(s.circle[2] * view.camera.ppu)


def _polygon_circle(view: SceneView, s: Sprite) -> tuple[float, float, float]:
    """(cx, cy, r) px of the circle a polygon pig or bird is drawn as."""
    if s.polygon is None:
        raise RenderError(f"{s.kind} sprite {s.ident} has no polygon")
    pts = view.camera.to_screen(s.polygon)
    c = pts.mean(axis=0)
    return float(c[0]), float(c[1]), float(np.hypot(*(pts - c).T).mean())


def _draw_bodies_game(img: np.ndarray, view: SceneView) -> None:
    """Platforms, blocks, TNT, pigs and birds in flight in the game look (in place)."""
    polys = _fixed_polygons(view)
    for kind in ("platform", "wood", "ice", "stone"):
        for s, f in polys:
            if s.kind == kind:
                sprites.block(img, f, kind)
        for s in view.sprites:
            if s.kind == kind and s.circle is not None:
                sprites.round_block(img, *_circle_px(view, s), kind)
    for s, f in polys:
        if s.kind == "tnt":
            sprites.tnt(img, f)
    for s in view.sprites:
        if s.kind == "tnt" and s.circle is not None:
            cx, cy, r = _circle_px(view, s)
            square = np.array([[cx - r, cy - r], [cx + r, cy - r], [cx + r, cy + r],
                               [cx - r, cy + r]])
            sprites.tnt(img, sprites.fixed(square))
    for s in view.sprites:
        if s.kind == "pig" or s.kind in _BIRD_KINDS:
            cx, cy, r = (_circle_px(view, s) if s.circle is not None
                         else _polygon_circle(view, s))
            if s.kind == "pig":
                sprites.pig(img, cx, cy, r)
            else:
                sprites.bird(img, s.kind, cx, cy, r)


def _draw_sling_game(img: np.ndarray, view: SceneView) -> None:
    """The sling around the bird on it, then the queue of waiting birds (in place)."""
    queue = queue_px(view)
    if view.sling_box is not None:
        sprites.sling_back(img, view.sling_box)
    for kind, bx, by, r, on in queue:
        if on:
            sprites.bird(img, kind, bx, by, r)
    if view.sling_box is not None:
        sprites.sling_front(img, view.sling_box)
    for kind, bx, by, r, on in queue:
        if not on:
            sprites.bird(img, kind, bx, by, r)


def _trajectory(img: np.ndarray, view: SceneView, points: np.ndarray) -> None:
    cam = view.camera
    pts = cam.to_screen(points) - 0.5
    dot = max(_ONE, int(round(0.06 * cam.ppu * _ONE)))
    for p in np.round(pts * _ONE).astype(np.int64):
        cv2.circle(img, (int(p[0]), int(p[1])), dot, PALETTE["trajectory"], thickness=-1,
                   lineType=cv2.LINE_8, shift=_SHIFT)


def draw_view(view: SceneView, trajectory: bool = True, style: str = "game") -> np.ndarray:
    """Draw a :class:`SceneView` in ``style`` ("game" or "flat"); returns a new (H, W, 3) uint8
    RGB array. ``trajectory`` draws the view's trajectory points (if any) as white dots."""
    if style not in STYLES:
        raise RenderError(f"style must be one of {STYLES}, got {style!r}")
    cam = view.camera
    background = (_background_game if style == "game" else _background_flat)(
        cam.width, cam.height, cam.ground_row)
    img = background.copy()
    if style == "game":
        _draw_bodies_game(img, view)
    else:
        _draw_bodies_flat(img, view)
    # the landscape hides whatever lies below the ground surface, as in the game
    g0 = max(0, min(cam.ground_row, cam.height))
    img[g0:] = background[g0:]
    if style == "game":
        _draw_sling_game(img, view)
    else:
        _draw_sling_flat(img, view)
    if trajectory and view.trajectory is not None and len(view.trajectory):
        _trajectory(img, view, view.trajectory)
    return img


def render(world: World, width: int = 840, height: int = 480, trajectory: bool = True,
           camera: Camera | None = None, style: str = "game") -> np.ndarray:
    """Screenshot of ``world`` (a :class:`simulator.world.World`): (height, width, 3) uint8 RGB.

    The camera is the level's, fully zoomed out (``camera`` overrides it); ``trajectory``
    draws the dots of the last shot's flight when the world records them; ``style`` is "game"
    (the real game's look) or "flat" (one colour per kind, for debugging).
    """
    if width < 16 or height < 16:
        raise RenderError(f"screenshot size must be at least 16×16 px, got {width}×{height}")
    return draw_view(view_of(world, width, height, camera=camera), trajectory=trajectory,
                     style=style)


def rendered_sling_box(world: World, width: int = 840,
                       height: int = 480) -> tuple[int, int, int, int]:
    """The sling box ``(x, y, w, h)`` (screen px, y down) that :func:`render` draws."""
    box = view_of(world, width, height).sling_box
    if box is None:
        raise RenderError("the world has no slingshot")
    return box


# ------------------------------------------------------------------------------ flat look
def draw_sling(img: np.ndarray, box: tuple[int, int, int, int]) -> None:
    """Draw the flat look's Y-shaped sling filling exactly the pixels of ``box`` = (x, y, w, h)
    (columns x … x+w−1, rows y … y+h−1, screen px), in place."""
    x, y, w, h = box
    arm = max(2, int(round(0.3 * w)))
    stem = max(2, int(round(0.28 * w)))
    cx = x + (w - 1) / 2.0
    yj = y + 0.45 * h
    sling, dark = PALETTE["sling"], PALETTE["sling_dark"]
    left = np.array([[x, y], [x + arm - 1, y], [cx + stem / 2, yj], [cx - stem / 2, yj]])
    right = np.array([[x + w - 1, y], [x + w - arm, y], [cx - stem / 2, yj], [cx + stem / 2, yj]])
    for arm_poly in (left, right):  # separately: the arms overlap at the fork
        cv2.fillConvexPoly(img, np.round(arm_poly * _ONE).astype(np.int32), sling,
                           lineType=cv2.LINE_8, shift=_SHIFT)
    x0 = int(round(cx - stem / 2 + 0.5))
    # the stem overlaps the arms' ends so the sling is one connected shape
    cv2.rectangle(img, (x0, int(yj) - 2), (x0 + stem - 1, y + h - 1), sling, thickness=-1)
    # the dark leather bands at the top of both arms (as in the game)
    band = max(2, int(round(0.16 * h)))
    cv2.rectangle(img, (x, y), (x + arm - 1, y + band - 1), dark, thickness=-1)
    cv2.rectangle(img, (x + w - arm, y), (x + w - 1, y + band - 1), dark, thickness=-1)


def _flat_circle(img: np.ndarray, centre: np.ndarray, r_px: float, colour: tuple[int, int, int],
                 edge: tuple[int, int, int] | None) -> None:
    c = (int(round(centre[0] * _ONE)), int(round(centre[1] * _ONE)))
    r = max(_ONE, int(round(r_px * _ONE)))
    cv2.circle(img, c, r, colour, thickness=-1, lineType=cv2.LINE_8, shift=_SHIFT)
    if edge is not None and r_px >= 3:
        cv2.circle(img, c, r, edge, thickness=1, lineType=cv2.LINE_8, shift=_SHIFT)


def _draw_bodies_flat(img: np.ndarray, view: SceneView) -> None:
    """Every body in one flat colour per kind with a darker outline (in place)."""
    polys = _fixed_polygons(view)
    for kind in _POLY_KINDS:
        mine = [f for s, f in polys if s.kind == kind]
        if not mine:
            continue
        fill = PALETTE[_FILL.get(kind, kind)]
        for poly in mine:  # one call per shape: fillPoly would leave overlaps even-odd empty
            cv2.fillConvexPoly(img, poly, fill, lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.polylines(img, mine, True, PALETTE[_EDGE[kind]], thickness=1, lineType=cv2.LINE_8,
                      shift=_SHIFT)
    ppu = view.camera.ppu
    for s in view.sprites:  # circles given as circles (round blocks, pigs, birds)
        if s.circle is None:
            continue
        centre = view.camera.to_screen([s.circle[:2]])[0] - 0.5
        r = s.circle[2] * ppu
        if s.kind == "pig":
            _flat_circle(img, centre, r, PALETTE["pig"], PALETTE["pig_edge"])
        elif s.kind in _EDGE:
            _flat_circle(img, centre, r, PALETTE[_FILL.get(s.kind, s.kind)],
                         PALETTE[_EDGE[s.kind]])
        else:
            _flat_circle(img, centre, r, PALETTE.get(s.kind, PALETTE["red"]),
                         PALETTE["bird_edge"] if s.kind != "black" else None)
    for s, f in polys:  # polygons of pigs/birds (when the world gives polygons for them)
        if s.kind not in _EDGE:
            cv2.fillConvexPoly(img, f, PALETTE.get(s.kind, PALETTE["pig"]), lineType=cv2.LINE_8,
                               shift=_SHIFT)


def _draw_sling_flat(img: np.ndarray, view: SceneView) -> None:
    if view.sling_box is not None:
        draw_sling(img, view.sling_box)
    for kind, bx, by, r, _ in queue_px(view):
        _flat_circle(img, np.array([bx - 0.5, by - 0.5]), r, PALETTE[kind],
                     PALETTE["bird_edge"] if kind != "black" else None)
