"""Drawing a plan on its scene, like the paper's Figures 2–3: the zones the search visited,
the heuristic's distance field (optional), the solution paths and the launch interval.

Pure drawing at the edge of the planner: takes a representation (H, W, 3) uint8 and a
:class:`planner.rebound.PlanResult`, returns an (H, W, 3) uint8 RGB image. Image px, y down;
angles deg CCW from +x, y up.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from game.cells import Cell
from planner.flight import PixelScene, step_path
from planner.params import SearchParams
from planner.rebound import PlanResult
from planner.refine import speed_factors, target_mask

#: display colour (RGB) per cell type
PALETTE: dict[Cell, tuple[int, int, int]] = {
    Cell.BACKGROUND: (250, 250, 250), Cell.GROUND: (110, 80, 50), Cell.HILL: (150, 150, 150),
    Cell.SLING: (160, 110, 60), Cell.RED: (220, 30, 30), Cell.YELLOW: (240, 210, 40),
    Cell.BLUE: (80, 140, 240), Cell.BLACK: (30, 30, 30), Cell.WHITE: (240, 240, 240),
    Cell.PIG: (60, 190, 60), Cell.ICE: (150, 210, 250), Cell.WOOD: (205, 150, 70),
    Cell.STONE: (110, 110, 120), Cell.TNT: (230, 60, 20),
}


def scene_image(representation: np.ndarray) -> np.ndarray:
    """Colour a type/normal representation for display: (H, W, 3) uint8 RGB."""
    types = representation[..., 0]
    out = np.full((*types.shape, 3), 200, np.uint8)
    for t, col in PALETTE.items():
        out[types == t] = col
    return out


def draw_plan(
    representation: np.ndarray,
    result: PlanResult,
    origin: tuple[float, float],
    target: tuple[float, float],
    *,
    velocity: float | None = None,
    gravity: float = 9.81,
    restitution: float = 0.4,
    friction: float = 0.4,
    truth: list[tuple[float, float]] | None = None,
    params: SearchParams | None = None,
    target_type: int = Cell.PIG,
) -> np.ndarray:
    """The scene with visited zones (grey dots), one numerically flown path per returned
    interval (its mid angle, red; needs ``velocity``; flown with the refinement's model of
    ``params`` — bird disc, speed profile), the solutions' turn points (blue), the launch
    intervals as a wedge at the origin (orange; ``truth`` intervals green)."""
    img = scene_image(representation).copy()
    vis = np.asarray(result.visited)
    if vis.size:
        h, w = img.shape[:2]
        ok = (vis[:, 0] >= 0) & (vis[:, 0] < w) & (vis[:, 1] >= 0) & (vis[:, 1] < h)
        v = vis[ok]
        img[v[:, 1], v[:, 0]] = (40, 40, 40)
    ox, oy = origin
    if velocity is not None and result.intervals:
        params = params or SearchParams()
        scene = PixelScene.from_representation(representation, bird_radius=params.bird_radius)
        mask = target_mask(scene, target, target_type)
        for lo, hi in result.intervals:
            mid = 0.5 * (lo + hi)
            v = velocity * float(speed_factors(np.array([mid]), params.speed_ref)[0])
            pts = step_path(scene, origin, mid, v, gravity, restitution, friction, mask)
            cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, (220, 40, 40), 1, cv2.LINE_AA)
    for s in result.solutions:
        for x, y in s.turn_points:
            cv2.circle(img, (int(x), int(y)), 3, (40, 80, 230), -1)
    cv2.circle(img, (int(target[0]), int(target[1])), 9, (200, 0, 200), 1)

    def wedge(intervals: tuple[tuple[float, float], ...] | list[tuple[float, float]],
              colour: tuple[int, int, int], radius: float) -> None:
        for lo, hi in intervals:
            a = np.radians(np.linspace(lo, hi, max(2, int(hi - lo) + 2)))
            pts = [(ox, oy)] + [(ox + radius * math.cos(t), oy - radius * math.sin(t)) for t in a]
            cv2.fillPoly(img, [np.array(pts, np.int32).reshape(-1, 1, 2)], colour)

    wedge(result.intervals, (250, 150, 30), 60)
    if truth:
        wedge(truth, (40, 180, 40), 40)
    return img
