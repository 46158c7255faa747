"""The annotated overlay of one shot: what vision saw and what the agent chose, on the screenshot.

Drawn on a copy of the (H, W, 3) uint8 RGB screenshot, screen pixels (y down):

- the sling box (yellow) and its reference point; the release point and the pull line (white);
- pigs (green circles), TNT (orange boxes); the target (red cross-hair);
- the trajectory model's parabola for the chosen launch angle (yellow dots) and, for a planned
  interval, the parabolas of its two edges (cyan dots) — free flight, so a rebound shot's
  parabola runs on through the wall it will bounce off;
- a caption bar at the top with level, method, interval, tap time and state after.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

YELLOW = (255, 230, 0)
CYAN = (0, 220, 255)
RED = (255, 40, 40)
GREEN = (40, 255, 80)
WHITE = (255, 255, 255)
ORANGE = (255, 140, 0)
BLACK = (0, 0, 0)


def _parabola(sling: tuple[int, int, int, int], launch_deg: float, width: int, height: int):
    """Points (x, y) px of the model's flight for a launch angle, while on screen."""
    from game.launch.aibirds2014 import TrajectoryModel

    flight = TrajectoryModel().flight(sling, launch_deg)
    xs = np.arange(int(flight.origin[0]), width, 6, dtype=np.float64)
    ys = np.asarray(flight.y_at(xs), dtype=np.float64)
    keep = ys < height
    if not keep.all():  # stop where it falls off the bottom
        first_out = int(np.argmin(keep))
        xs, ys = xs[:first_out], ys[:first_out]
    return list(zip(xs.tolist(), ys.tolist()))


def _dots(draw: ImageDraw.ImageDraw, points, colour, r: float = 1.5) -> None:
    for x, y in points:
        draw.ellipse((x - r, y - r, x + r, y + r), fill=colour)


def draw_overlay(image: np.ndarray, scene: Any, plan: Any, label: str = "") -> np.ndarray:
    """The screenshot with the scene and the plan drawn on it; (H, W, 3) uint8 RGB.

    ``scene`` is a ``game.scene.Scene`` (or anything with ``sling``/``pigs``/``tnt``),
    ``plan`` a ``ShotPlan``-like object (``focus``, ``release``, ``target``,
    ``launch_angle_deg``, ``interval_deg``, ``method``); missing parts are not drawn.

    >>> from types import SimpleNamespace as NS
    >>> img = np.zeros((120, 200, 3), np.uint8)
    >>> out = draw_overlay(img, NS(sling=None, pigs=(), tnt=()), None, "nothing")
    >>> out.shape, out.dtype, bool(img.any())
    ((120, 200, 3), dtype('uint8'), False)
    """
    arr = np.ascontiguousarray(image[..., :3], dtype=np.uint8)
    height, width = arr.shape[:2]
    pic = Image.fromarray(arr.copy())
    draw = ImageDraw.Draw(pic)

    sling = getattr(scene, "sling", None)
    box = None if sling is None else tuple(int(v) for v in getattr(sling, "box", sling))
    if box is not None:
        x, y, w, h = box
        draw.rectangle((x, y, x + w, y + h), outline=YELLOW, width=2)
    for pig in getattr(scene, "pigs", ()) or ():
        r = float(getattr(pig, "r", 6.0))
        draw.ellipse((pig.x - r - 2, pig.y - r - 2, pig.x + r + 2, pig.y + r + 2),
                     outline=GREEN, width=2)
    for tnt in getattr(scene, "tnt", ()) or ():
        x, y, w, h = tnt.bbox
        draw.rectangle((x, y, x + w, y + h), outline=ORANGE, width=2)

    if plan is not None:
        focus = getattr(plan, "focus", None)
        release = getattr(plan, "release", None)
        if focus is not None and release is not None:
            draw.line((*release, *focus), fill=WHITE, width=1)
            draw.ellipse((release[0] - 3, release[1] - 3, release[0] + 3, release[1] + 3),
                         outline=WHITE, width=1)
        if focus is not None:
            draw.ellipse((focus[0] - 2, focus[1] - 2, focus[0] + 2, focus[1] + 2), fill=YELLOW)
        if box is not None:
            interval = getattr(plan, "interval_deg", None)
            if interval is not None:
                for edge in interval:  # launch angles, like launch_angle_deg
                    try:
                        _dots(draw, _parabola(box, float(edge), width, height), CYAN, 1.0)
                    except Exception:  # an angle outside the model: no edge drawn
                        pass
            launch = getattr(plan, "launch_angle_deg", None)
            if launch is not None and math.isfinite(launch):
                try:
                    _dots(draw, _parabola(box, float(launch), width, height), YELLOW)
                except Exception:  # a degenerate angle: no parabola, the rest still drawn
                    pass
        target = getattr(plan, "target", None)
        if target is not None:
            tx, ty = float(target[0]), float(target[1])
            draw.line((tx - 9, ty, tx + 9, ty), fill=RED, width=2)
            draw.line((tx, ty - 9, tx, ty + 9), fill=RED, width=2)
            draw.ellipse((tx - 6, ty - 6, tx + 6, ty + 6), outline=RED, width=1)

    if label:
        draw.rectangle((0, 0, width, 13), fill=BLACK)
        draw.text((3, 1), label, fill=WHITE)
    return np.asarray(pic)
