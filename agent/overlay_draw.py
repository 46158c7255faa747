"""The annotated overlay of one shot: what vision saw and what the agent chose, on the screenshot.

Drawn on a copy of the (H, W, 3) uint8 RGB screenshot, screen pixels (y down):

- the sling box (yellow) and its reference point; the release point and the pull line (white);
- pigs (green circles), TNT (orange boxes); the target (red cross-hair);
- a simulated shot (``plan.predicted``): the bird's simulated path (yellow line) with its
  contacts — where it bounces, slides or breaks through (red rings, numbered) — and the two
  runners-up's paths (cyan and magenta), with the predicted pigs and score in the caption;
- otherwise the trajectory model's parabola for the chosen launch angle (yellow dots) and, for
  a planned interval, the parabolas of its two edges (cyan dots) — free flight, so a rebound
  shot's parabola runs on through the wall it will bounce off;
- a caption bar at the top with level, method, interval, tap time and state after.
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from game.launch.aibirds2014 import SlingBox, TrajectoryModel
from game.plan import ShotPlan
from game.scene import Scene

YELLOW = (255, 230, 0)
CYAN = (0, 220, 255)
RED = (255, 40, 40)
GREEN = (40, 255, 80)
WHITE = (255, 255, 255)
ORANGE = (255, 140, 0)
BLACK = (0, 0, 0)
MAGENTA = (255, 60, 255)


def _parabola(sling: SlingBox, launch_deg: float, width: int, height: int
              ) -> list[tuple[float, float]]:
    """Points (x, y) px of the model's flight for a launch angle, while on screen."""
    flight = TrajectoryModel().flight(sling, launch_deg)
    xs = np.arange(int(flight.origin[0]), width, 6, dtype=np.float64)
    ys = np.asarray(flight.y_at(xs), dtype=np.float64)
    keep = ys < height
    if not keep.all():  # stop where it falls off the bottom
        first_out = int(np.argmin(keep))
        xs, ys = xs[:first_out], ys[:first_out]
    return list(zip(xs.tolist(), ys.tolist()))


def _dots(draw: ImageDraw.ImageDraw, points: list[tuple[float, float]],
          colour: tuple[int, int, int], r: float = 1.5) -> None:
    for x, y in points:
        draw.ellipse((x - r, y - r, x + r, y + r), fill=colour)


def draw_overlay(image: np.ndarray, scene: Scene, plan: ShotPlan | None, label: str = ""
                 ) -> np.ndarray:
    """The screenshot with the scene and the plan drawn on it; (H, W, 3) uint8 RGB.

    >>> img = np.zeros((120, 200, 3), np.uint8)
    >>> out = draw_overlay(img, Scene(200, 120, None, "black screenshot"), None, "nothing")
    >>> out.shape, out.dtype, bool(img.any())
    ((120, 200, 3), dtype('uint8'), False)
    """
    arr = np.ascontiguousarray(image[..., :3], dtype=np.uint8)
    height, width = arr.shape[:2]
    pic = Image.fromarray(arr.copy())
    draw = ImageDraw.Draw(pic)
    box = None if scene.sling is None else scene.sling.box
    if box is not None:
        x, y, w, h = box
        draw.rectangle((x, y, x + w, y + h), outline=YELLOW, width=2)
    for pig in scene.pigs:
        draw.ellipse((pig.x - pig.r - 2, pig.y - pig.r - 2, pig.x + pig.r + 2, pig.y + pig.r + 2),
                     outline=GREEN, width=2)
    for tnt in scene.tnt:
        x, y, w, h = tnt.bbox
        draw.rectangle((x, y, x + w, y + h), outline=ORANGE, width=2)
    if plan is not None and plan.predicted is not None:
        _draw_simulated(draw, plan)
        pred = plan.predicted
        label = (f"{label}  predicted {pred.pigs_killed}/{pred.pigs_before} pigs, {pred.score} "
                 f"pts, wins in {pred.win_share:.0%} of {pred.worlds} worlds").strip()
    if plan is not None:
        _draw_plan(draw, plan, box if plan.predicted is None else None, width, height)
    if label:
        draw.rectangle((0, 0, width, 13), fill=BLACK)
        draw.text((3, 1), label, fill=WHITE)
    return np.asarray(pic)


def _draw_simulated(draw: ImageDraw.ImageDraw, plan: ShotPlan) -> None:
    """The runners-up's simulated paths, then the chosen one's with its numbered contacts."""
    for cand, colour in zip(plan.candidates[1:3], (CYAN, MAGENTA)):
        if len(cand.path) > 1:
            draw.line([tuple(p) for p in cand.path], fill=colour, width=1)
    pred = plan.predicted
    if pred is None:
        return
    if len(pred.path) > 1:
        draw.line([tuple(p) for p in pred.path], fill=YELLOW, width=2)
    for i, (x, y) in enumerate(pred.contacts[:6], start=1):
        draw.ellipse((x - 5, y - 5, x + 5, y + 5), outline=RED, width=2)
        draw.text((x + 6, y - 12), str(i), fill=RED)


def _draw_plan(draw: ImageDraw.ImageDraw, plan: ShotPlan, box: SlingBox | None, width: int,
               height: int) -> None:
    """The pull line, the focus, the parabolas of the launch angle and the interval's edges,
    and the target's cross-hair."""
    draw.line((*plan.release, *plan.focus), fill=WHITE, width=1)
    rx, ry = plan.release
    draw.ellipse((rx - 3, ry - 3, rx + 3, ry + 3), outline=WHITE, width=1)
    fx, fy = plan.focus
    draw.ellipse((fx - 2, fy - 2, fx + 2, fy + 2), fill=YELLOW)
    if box is not None:
        edges = () if plan.interval_deg is None else plan.interval_deg
        curves = [(e, CYAN, 1.0) for e in edges] + [(plan.launch_angle_deg, YELLOW, 1.5)]
        for angle, colour, r in curves:  # launch angles (degrees)
            _dots(draw, _parabola(box, float(angle), width, height), colour, r)
    if plan.target is not None:
        tx, ty = plan.target
        draw.line((tx - 9, ty, tx + 9, ty), fill=RED, width=2)
        draw.line((tx, ty - 9, tx, ty + 9), fill=RED, width=2)
        draw.ellipse((tx - 6, ty - 6, tx + 6, ty + 6), outline=RED, width=1)
