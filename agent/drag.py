"""A drag the 2014 server accepts: shorten a shot whose release point it would refuse.

The 2014 AIBirds server silently skips a shot unless ``fx, fx + dx <= 600`` and
``fy, fy + dy >= 100`` (screen px, y down): steep downward shots put their release point above
y = 100. The game clamps the stretch, so a long drag and a shortened one in the same direction
launch alike; :func:`fit_region` shortens the drag along its own direction.
"""

from __future__ import annotations

import math
from dataclasses import replace

from game.plan import ShotPlan

#: the 2014 AIBirds server silently skips a shot unless fx, fx + dx <= 600 and fy, fy + dy >= 100
REGION_MAX_X = 600
REGION_MIN_Y = 100
#: never shorten a drag below this many px (the game's full stretch is ~0.4 scene scales)
MIN_DRAG_PX = 120


def fit_region(fx: int, fy: int, dx: int, dy: int) -> tuple[int, int]:
    """The drag ``(dx, dy)`` from the focus ``(fx, fy)`` shortened along its own direction so
    that the release point ``(fx + dx, fy + dy)`` passes the 2014 server's region check;
    unchanged when it already does or when that would leave less than :data:`MIN_DRAG_PX`. Of
    the integer points near the shortened one, the one whose angle seen from the focus (the
    sling's reference point, whole px) is closest to the original's is taken.

    >>> fit_region(192, 343, -536, -348)          # a -33° shot: its release is above y = 100
    (-371, -241)
    >>> fit_region(192, 343, -628, 116)           # a normal shot: unchanged
    (-628, 116)
    """
    x, y = fx + dx, fy + dy
    if x <= REGION_MAX_X and y >= REGION_MIN_Y:
        return dx, dy
    k = 1.0
    if y < REGION_MIN_Y and dy < 0:
        k = min(k, (fy - REGION_MIN_Y) / -dy)
    if x > REGION_MAX_X and dx > 0:
        k = min(k, (REGION_MAX_X - fx) / dx)
    if k <= 0 or k * math.hypot(dx, dy) < MIN_DRAG_PX:
        return dx, dy
    angle = math.atan2(dy, dx)
    best: tuple[float, int, int] | None = None
    bx, by = int(dx * k), int(dy * k)  # toward zero: stays inside the region
    for ex in range(-3, 4):
        for ey in range(-3, 4):
            cx, cy = bx + ex, by + ey
            if fx + cx > REGION_MAX_X or fy + cy < REGION_MIN_Y:
                continue
            err = abs(math.atan2(cy, cx) - angle)
            if best is None or err < best[0]:
                best = (err, cx, cy)
    return (dx, dy) if best is None else (best[1], best[2])


def fitted(plan: ShotPlan) -> ShotPlan:
    """``plan`` with its drag shortened by :func:`fit_region` (the same plan if it passes)."""
    fx, fy = plan.focus
    dx, dy = fit_region(fx, fy, plan.dx, plan.dy)
    if (dx, dy) == (plan.dx, plan.dy):
        return plan
    return replace(plan, dx=dx, dy=dy, release=(fx + dx, fy + dy))
