"""Screenshots of the simulated game: a world → an (H, W, 3) uint8 RGB image.

The picture is what the fully zoomed-out Science Birds camera shows (../shared/science-birds.md
§1.4; :mod:`game.camera`), flat-shaded in colours sampled from real AIBirds screenshots
(../shared/screenshots/), so one vision pipeline serves both: pale-blue sky over a dark-blue
ground with a green grass line, brown hills (static platforms are drawn as hills: immovable
terrain), tan wood, light-blue ice, grey stone, green pigs, the five birds (red, yellow, blue,
black, white), and the brown Y-shaped sling with the next bird in its pouch and the waiting birds
on the ground to its left. Optional white trajectory dots.

Frames: shapes arrive in world units (y up) inside a :class:`simulator.view.SceneView` and are
drawn in screen pixels (y down). Drawing uses OpenCV with 4 fractional bits (sub-pixel
vertices), batched per colour; the sky and ground are cached per size and camera.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from game.camera import Camera
from simulator.view import SceneView, queue_px, view_of

#: Colours (R, G, B) sampled from the real game's screenshots (medians of labelled regions).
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

_SHIFT = 4  # fractional bits for cv2 drawing coordinates
_ONE = 1 << _SHIFT

#: Kinds drawn as filled polygons with a darker outline, in drawing order.
_POLY_KINDS = ("platform", "wood", "ice", "stone", "tnt")
_EDGE = {"platform": "hill_edge", "wood": "wood_edge", "ice": "ice_edge", "stone": "stone_edge",
         "tnt": "tnt_edge"}
_FILL = {"platform": "hill"}


class RenderError(ValueError):
    """A render request with an impossible size or a world that cannot be drawn."""


@functools.lru_cache(maxsize=8)
def _background(width: int, height: int, ground_row: int) -> np.ndarray:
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


def _fixed(points_px: np.ndarray) -> np.ndarray:
    """Screen points (N, 2) float px → int32 fixed point for cv2 with ``_SHIFT`` bits.

    cv2 puts pixel centres at integer coordinates; a world edge at px = 10.0 is the boundary
    between pixels 9 and 10, so shift by −0.5 px to cover exactly the pixels whose centres lie
    inside the shape.
    """
    return np.round((points_px - 0.5) * _ONE).astype(np.int32)


def draw_sling(img: np.ndarray, box: tuple[int, int, int, int]) -> None:
    """Draw the Y-shaped sling filling exactly the pixels of ``box`` = (x, y, w, h) (columns
    x … x+w−1, rows y … y+h−1, screen px), in place."""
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


def _circle(img: np.ndarray, centre: np.ndarray, r_px: float, colour: tuple[int, int, int],
            edge: tuple[int, int, int] | None) -> None:
    c = (int(round(centre[0] * _ONE)), int(round(centre[1] * _ONE)))
    r = max(_ONE, int(round(r_px * _ONE)))
    cv2.circle(img, c, r, colour, thickness=-1, lineType=cv2.LINE_8, shift=_SHIFT)
    if edge is not None and r_px >= 3:
        cv2.circle(img, c, r, edge, thickness=1, lineType=cv2.LINE_8, shift=_SHIFT)


def draw_view(view: SceneView, trajectory: bool = True) -> np.ndarray:
    """Draw a :class:`SceneView`; returns a new (H, W, 3) uint8 RGB array.

    ``trajectory`` draws the view's trajectory points (if it has any) as white dots.
    """
    cam = view.camera
    img = _background(cam.width, cam.height, cam.ground_row).copy()
    ppu = cam.ppu
    # polygons: every vertex to screen fixed point in one vectorised pass, then per kind
    shaped = [s for s in view.sprites if s.polygon is not None]
    fixed: list[np.ndarray] = []
    if shaped:
        sizes = np.cumsum([len(s.polygon) for s in shaped])[:-1]
        allpts = _fixed(cam.to_screen(np.concatenate([s.polygon for s in shaped])))
        fixed = np.split(allpts, sizes)
    for kind in _POLY_KINDS:
        polys = [f for s, f in zip(shaped, fixed) if s.kind == kind]
        if not polys:
            continue
        fill = PALETTE[_FILL.get(kind, kind)]
        for poly in polys:  # one call per shape: fillPoly would leave overlaps even-odd empty
            cv2.fillConvexPoly(img, poly, fill, lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.polylines(img, polys, True, PALETTE[_EDGE[kind]], thickness=1, lineType=cv2.LINE_8,
                      shift=_SHIFT)
    # circles given as circles (round blocks, pigs, birds)
    for s in view.sprites:
        if s.circle is None:
            continue
        centre = cam.to_screen([s.circle[:2]])[0] - 0.5
        if s.kind == "pig":
            _circle(img, centre, s.circle[2] * ppu, PALETTE["pig"], PALETTE["pig_edge"])
        elif s.kind in _EDGE:
            _circle(img, centre, s.circle[2] * ppu, PALETTE[_FILL.get(s.kind, s.kind)],
                    PALETTE[_EDGE[s.kind]])
        else:
            _circle(img, centre, s.circle[2] * ppu, PALETTE.get(s.kind, PALETTE["red"]),
                    PALETTE["bird_edge"] if s.kind != "black" else None)
    # polygons of pigs/birds (when the world gives polygons for them)
    for s, f in zip(shaped, fixed):
        if s.kind not in _EDGE:
            cv2.fillConvexPoly(img, f, PALETTE.get(s.kind, PALETTE["pig"]), lineType=cv2.LINE_8,
                               shift=_SHIFT)
    # the landscape hides whatever lies below the ground surface, as in the game
    g0 = max(0, min(cam.ground_row, cam.height))
    img[g0:] = _background(cam.width, cam.height, cam.ground_row)[g0:]
    # the sling, its bird and the queue
    if view.sling_box is not None:
        draw_sling(img, view.sling_box)
    for kind, bx, by, r, _ in queue_px(view):
        _circle(img, np.array([bx - 0.5, by - 0.5]), r, PALETTE[kind],
                PALETTE["bird_edge"] if kind != "black" else None)
    if trajectory and view.trajectory is not None and len(view.trajectory):
        pts = cam.to_screen(view.trajectory) - 0.5
        dot = max(_ONE, int(round(0.06 * ppu * _ONE)))
        for p in np.round(pts * _ONE).astype(np.int64):
            cv2.circle(img, (int(p[0]), int(p[1])), dot, PALETTE["trajectory"], thickness=-1,
                       lineType=cv2.LINE_8, shift=_SHIFT)
    return img


def render(world: object, width: int = 840, height: int = 480, trajectory: bool = True,
           camera: Camera | None = None) -> np.ndarray:
    """Screenshot of ``world`` (a :class:`simulator.world.World`): (height, width, 3) uint8 RGB.

    The camera is the level's, fully zoomed out (``camera`` overrides it); ``trajectory``
    draws the dots of the last shot's flight when the world records them.
    """
    if width < 16 or height < 16:
        raise RenderError(f"screenshot size must be at least 16×16 px, got {width}×{height}")
    return draw_view(view_of(world, width, height, camera=camera), trajectory=trajectory)


def rendered_sling_box(world: object, width: int = 840,
                       height: int = 480) -> tuple[int, int, int, int]:
    """The sling box ``(x, y, w, h)`` (screen px, y down) that :func:`render` draws."""
    box = view_of(world, width, height).sling_box
    if box is None:
        raise RenderError("the world has no slingshot")
    return box
