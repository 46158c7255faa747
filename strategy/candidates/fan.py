"""The last idea before shooting blind: fly a dense fan of launch angles numerically.

When neither the quick nor the deep plan found a direct or rebound shot for a scene (or all of
them missed), :func:`fan_plans` flies every actual launch angle from −60° to 80° in 0.1° steps
over the scene's representation (:func:`strategy.own_speed.own_speed_hits`: each angle at its
own launch speed, the planner's bounce model with the simulator's bounce) and returns one shot
per contiguous run of angles that reaches a pig, widest run first (the most robust to model
error). These are rebound shots too — found by brute force over the angle, not by the
qualitative search — and are logged with method ``"fan"``.

Frames: screen pixels (y down) for points; angles degrees CCW from +x, y up; the plan's
``launch_angle_deg``/``interval_deg`` are launch (drag) angles.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np

from game.cells import Cell
from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from game.scene import Scene
from planner.flight import PixelScene
from planner.refine import target_mask
from strategy.launch_physics import planner_flight
from strategy.own_speed import hit_runs, own_speed_hits

log = logging.getLogger(__name__)

FAN_LO_DEG = -60.0
FAN_HI_DEG = 80.0
FAN_STEP_DEG = 0.1


def fan_plans(
    scene: Scene,
    *,
    budget_s: float = 3.0,
    step_deg: float = FAN_STEP_DEG,
    max_plans: int = 8,
    clock: Callable[[], float] = time.monotonic,
    model: LaunchModel | None = None,
) -> list[ShotPlan]:
    """Shots whose numeric flight (``model``'s, default the 2014 one) reaches a pig, widest
    angle run first; ``[]`` if none (or without a sling, pigs or representation). Pigs are
    tried from the sling outwards, one fan (a fixed count of flights) each, until ``budget_s``
    is spent."""
    start = clock()
    rep = scene.representation
    if scene.sling is None or rep is None or not scene.pigs:
        return []
    sling = scene.sling.box
    flight = planner_flight(model or AIBirds2014(), sling)
    pixels = PixelScene.from_representation(rep)
    angles = np.round(np.arange(FAN_LO_DEG, FAN_HI_DEG + step_deg / 2, step_deg), 4)
    rx = scene.sling.reference_point[0]
    found: list[tuple[float, ShotPlan]] = []
    for pig in sorted(scene.pigs, key=lambda p: abs(p.x - rx)):
        if clock() - start > budget_s:
            break
        mask = target_mask(pixels, (pig.x, pig.y), Cell.PIG)
        hits = own_speed_hits(pixels, flight, angles, mask)
        for run in hit_runs(angles, hits, step_deg):
            width = run.n * step_deg
            edges = (flight.to_launch(run.first), flight.to_launch(run.last))
            plan = ShotPlan.from_release(
                sling, flight.release(flight.to_launch(run.centre)),
                target=(float(pig.x), float(pig.y)), method="fan",
                interval_deg=(min(edges), max(edges)),
                reason=(f"fan search at pig at ({pig.x:.0f}, {pig.y:.0f}): numeric flight hits "
                        f"over actual [{run.first:.1f}°, {run.last:.1f}°] ({width:.1f}° wide); "
                        f"shooting its centre {run.centre:.2f}°"),
                decision_s=clock() - start,
            )
            found.append((width, plan))
    found.sort(key=lambda wp: -wp[0])
    log.debug("fan search: %d hitting runs in %.2f s", len(found), clock() - start)
    return [p for _, p in found[:max_plans]]
