"""Annotated copies of screenshots: boxes, labels, the sling's reference point, a zone grid.

Drawing only; every coordinate is screen pixels (y down) from a :class:`game.scene.Scene`.
"""

from __future__ import annotations

import cv2
import numpy as np

from game.scene import Scene

#: RGB colours of the annotations
COLOURS: dict[str, tuple[int, int, int]] = {
    "sling": (255, 0, 255), "pig": (0, 200, 0), "wood": (255, 140, 0), "ice": (0, 200, 255),
    "stone": (90, 90, 90), "tnt": (255, 0, 0), "hill": (120, 60, 0), "ground": (0, 0, 160),
    "bird": (255, 255, 0), "grid": (200, 200, 200),
}


def draw_overlay(image: np.ndarray, scene: Scene, grid: int | None = None) -> np.ndarray:
    """An annotated RGB copy of ``image`` (H, W, 3) uint8; ``grid`` draws e-px zone cells."""
    out = np.ascontiguousarray(image.copy())
    h, w = out.shape[:2]
    if grid:
        for x in range(0, w, grid):
            out[:, x] = (out[:, x] * 0.6 + np.array(COLOURS["grid"]) * 0.4).astype(np.uint8)
        for y in range(0, h, grid):
            out[y, :] = (out[y, :] * 0.6 + np.array(COLOURS["grid"]) * 0.4).astype(np.uint8)
    for hill in scene.hills:
        pts = np.array(hill.polygon, np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, COLOURS["hill"], 1)
    for block in scene.blocks:
        pts = np.array(block.polygon, np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, COLOURS[block.material], 1)
    for t in scene.tnt:
        x, y, bw, bh = t.bbox
        cv2.rectangle(out, (x, y), (x + bw - 1, y + bh - 1), COLOURS["tnt"], 2)
        cv2.putText(out, "TNT", (x, y - 2), cv2.FONT_HERSHEY_SIMPLEX, 0.35, COLOURS["tnt"], 1)
    for pig in scene.pigs:
        c = (int(round(pig.x)), int(round(pig.y)))
        cv2.circle(out, c, max(1, int(round(pig.r))), COLOURS["pig"], 1)
        cv2.drawMarker(out, c, COLOURS["pig"], cv2.MARKER_CROSS, 5, 1)
    for bird in scene.birds:
        c = (int(round(bird.x)), int(round(bird.y)))
        cv2.circle(out, c, 6 if bird.on_sling else 4, COLOURS["bird"], 1)
        cv2.putText(out, bird.type, (c[0] - 10, c[1] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.3,
                    (0, 0, 0), 1)
    if scene.ground_y is not None:
        cv2.line(out, (0, scene.ground_y), (w - 1, scene.ground_y), COLOURS["ground"], 1)
    s = scene.sling
    if s is not None:
        cv2.rectangle(out, (s.x, s.y), (s.x + s.w - 1, s.y + s.h - 1), COLOURS["sling"], 1)
        rx, ry = s.reference_point
        cv2.drawMarker(out, (int(round(rx)), int(round(ry))), COLOURS["sling"],
                       cv2.MARKER_TILTED_CROSS, 7, 1)
        cv2.putText(out, f"sling s={s.scale}", (s.x - 10, s.y - 4), cv2.FONT_HERSHEY_SIMPLEX,
                    0.35, COLOURS["sling"], 1)
    else:
        cv2.putText(out, scene.reason or "no sling", (10, h // 2), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5, (255, 0, 0), 1)
    return out
