"""The agent's last idea before shooting blind: fly a dense fan of launch angles numerically.

When neither the quick nor the deep plan found a direct or rebound shot for a scene (or all of
them missed), :func:`fan_plans` flies every actual launch angle from −60° to 80° in 0.1° steps
over the scene's representation with the planner's own bounce model
(:func:`planner.flight.fly_fan` with the strategy's ``REBOUND_RESTITUTION`` and
``REBOUND_FRICTION``, each angle at the launch model's speed for it) and returns one shot per
contiguous run of angles that reaches a pig, widest run first (the most robust to model error).
These are rebound shots too — found by brute force over the angle, not by the qualitative
search — and are logged with method ``"fan"``.

Frames: screen pixels (y down) for points; angles degrees CCW from +x, y up; the plan's
``launch_angle_deg``/``interval_deg`` are launch (drag) angles, like ``ShotPlan``'s.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from game.cells import Cell
from strategy.decider import FallbackPlan, plan_from_release, sling_box

log = logging.getLogger(__name__)

FAN_LO_DEG = -60.0
FAN_HI_DEG = 80.0
FAN_STEP_DEG = 0.1


def _runs(hit: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [k, j] of consecutive True values.

    >>> _runs(np.array([0, 1, 1, 0, 1], bool))
    [(1, 2), (4, 4)]
    """
    runs = []
    k = 0
    n = hit.size
    while k < n:
        if not hit[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and hit[j + 1]:
            j += 1
        runs.append((k, j))
        k = j + 1
    return runs


def fan_plans(
    scene: Any,
    *,
    budget_s: float = 3.0,
    step_deg: float = FAN_STEP_DEG,
    max_plans: int = 8,
    clock: Callable[[], float] = time.monotonic,
) -> list[FallbackPlan]:
    """Shots whose numeric flight reaches a pig, widest angle run first; ``[]`` if none.

    ``scene`` needs ``sling``, ``pigs`` and an (H, W, 3) uint8 ``representation``. Pigs are
    tried from the sling outwards until ``budget_s`` is spent.
    """
    from game.launch.aibirds2014 import (
        is_flyable,
        launch_angle_for_actual,
        planner_physics,
        reference_point,
        release_point,
    )
    from planner.flight import PixelScene, fly_fan
    from planner.refine import target_mask
    from strategy.rules import REBOUND_FRICTION, REBOUND_RESTITUTION

    start = clock()
    sling = sling_box(scene)
    rep = getattr(scene, "representation", None)
    pigs = list(getattr(scene, "pigs", ()) or ())
    if sling is None or rep is None or not pigs:
        return []
    pixels = PixelScene.from_representation(rep)
    angles = np.round(np.arange(FAN_LO_DEG, FAN_HI_DEG + step_deg / 2, step_deg), 4)
    flyable = np.array([is_flyable(float(a)) for a in angles])
    speeds = np.array([planner_physics(sling, float(a))[0] for a in angles])
    gravity = planner_physics(sling)[1]
    origin = reference_point(sling)
    rx = origin[0]
    found: list[tuple[float, FallbackPlan]] = []
    for pig in sorted(pigs, key=lambda p: abs(p.x - rx)):
        if clock() - start > budget_s:
            break
        mask = target_mask(pixels, (pig.x, pig.y), Cell.PIG)
        hit = np.zeros(angles.size, bool)
        bounces = np.zeros(angles.size, np.int32)
        for v in np.unique(speeds[flyable]):
            sel = np.nonzero(flyable & (speeds == v))[0]
            res = fly_fan(pixels, origin, angles[sel], float(v), gravity,
                          REBOUND_RESTITUTION, REBOUND_FRICTION, mask)
            hit[sel] = res.hit
            bounces[sel] = res.bounces
        for k, j in _runs(hit):
            mid = (k + j) // 2
            actual = float(angles[mid])
            launch = launch_angle_for_actual(actual)
            release = release_point(sling, launch, nearest=True)
            lo, hi = launch_angle_for_actual(float(angles[k])), launch_angle_for_actual(
                float(angles[j])
            )
            width = (j - k + 1) * step_deg
            plan = plan_from_release(
                sling, release,
                target=(float(pig.x), float(pig.y)),
                method="fan",
                interval_deg=(min(lo, hi), max(lo, hi)),
                reason=(
                    f"fan search at pig at ({pig.x:.0f}, {pig.y:.0f}): numeric flight hits "
                    f"over actual [{angles[k]:.1f}°, {angles[j]:.1f}°] ({width:.1f}° wide, "
                    f"{int(bounces[mid])} bounce(s)); shooting its centre {actual:.2f}°"
                ),
                decision_s=clock() - start,
            )
            found.append((width, plan))
    found.sort(key=lambda wp: -wp[0])
    log.debug("fan search: %d hitting runs in %.2f s", len(found), clock() - start)
    return [p for _, p in found[:max_plans]]
