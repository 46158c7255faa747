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

#: display colour (RGB) per object type id
PALETTE = {
    0: (250, 250, 250), 1: (110, 80, 50), 2: (150, 150, 150), 3: (160, 110, 60),
    4: (220, 30, 30), 5: (240, 210, 40), 6: (80, 140, 240), 7: (30, 30, 30), 8: (240, 240, 240),
    9: (60, 190, 60), 10: (150, 210, 250), 11: (205, 150, 70), 12: (110, 110, 120),
    18: (230, 60, 20),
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
    result,
    origin: tuple[float, float],
    target: tuple[float, float],
    *,
    velocity: float | None = None,
    gravity: float = 9.81,
    restitution: float = 0.4,
    friction: float = 0.4,
    truth: list[tuple[float, float]] | None = None,
) -> np.ndarray:
    """The scene with visited zones (grey dots), one numerically flown path per returned
    interval (its mid angle, red; needs ``velocity``), the solutions' turn points (blue),
    the launch intervals as a wedge at the origin (orange; ``truth`` intervals green)."""
    img = scene_image(representation).copy()
    vis = np.asarray(result.visited)
    if vis.size:
        h, w = img.shape[:2]
        ok = (vis[:, 0] >= 0) & (vis[:, 0] < w) & (vis[:, 1] >= 0) & (vis[:, 1] < h)
        v = vis[ok]
        img[v[:, 1], v[:, 0]] = (40, 40, 40)
    ox, oy = origin
    if velocity is not None and result.intervals:
        from planner.flight import PixelScene
        from planner.refine import target_mask

        scene = PixelScene.from_representation(representation)
        mask = target_mask(scene, target, 9)
        for lo, hi in result.intervals:
            pts = trajectory_points(scene, origin, 0.5 * (lo + hi), velocity, gravity,
                                    restitution, friction, mask)
            cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, (220, 40, 40), 1, cv2.LINE_AA)
    for s in result.solutions:
        for x, y in s.turn_points:
            cv2.circle(img, (int(x), int(y)), 3, (40, 80, 230), -1)
    cv2.circle(img, (int(target[0]), int(target[1])), 9, (200, 0, 200), 1)

    def wedge(intervals, colour, radius):
        for lo, hi in intervals:
            a = np.radians(np.linspace(lo, hi, max(2, int(hi - lo) + 2)))
            pts = [(ox, oy)] + [(ox + radius * math.cos(t), oy - radius * math.sin(t)) for t in a]
            cv2.fillPoly(img, [np.array(pts, np.int32).reshape(-1, 1, 2)], colour)

    wedge(result.intervals, (250, 150, 30), 60)
    if truth:
        wedge(truth, (40, 180, 40), 40)
    return img


def trajectory_points(scene, origin, angle_deg, velocity, gravity, restitution, friction, mask,
                      max_points: int = 4000) -> np.ndarray:
    """(N, 2) int32 image px of one numerically flown path (same model as the refinement)."""
    from planner.flight import step_path

    return step_path(scene, origin, angle_deg, velocity, gravity, restitution, friction, mask,
                     max_points=max_points)
