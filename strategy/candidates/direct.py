"""Direct shots: the launch model's low and high arcs at a target, each with its path check.

An arc is *free* when its parabola reaches the target through passable material only
(:func:`strategy.reachability.check_direct_path`: ice and thin wood by the bird's allowance;
stone, hills, the ground and TNT never). Of the free arcs :func:`best_free` prefers the low arc
unless it spends more than :data:`LOW_ARC_MAX_ENERGY` of the bird's energy on blocks, then the
least material. Direct shots tap by arrival (:func:`strategy.physics.candidates.first_tap`).

Frames: screen px (y down); launch angles in radians CCW from +x, y up (``launch_rad``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from game.plan import ShotPlan
from strategy.aim import Aim
from strategy.launch_physics import aimed_releases
from strategy.physics.candidates import first_tap
from strategy.reachability import PathCheck, check_direct_path, penetration_for
from strategy.targets import Target

#: A free low arc is preferred to a free high arc unless it uses more than this much energy.
LOW_ARC_MAX_ENERGY = 0.5


@dataclass(frozen=True)
class DirectArc:
    """One of the launch model's arcs at ``target``: the launch angle (rad) of its whole-pixel
    ``release`` point (screen px), whether it is the high one, and what its path crosses."""

    target: Target
    launch_rad: float
    high: bool
    check: PathCheck
    release: tuple[int, int]

    def describe(self) -> str:
        return (f"{self.target.label()}: direct {'high' if self.high else 'low'} arc "
                f"{math.degrees(self.launch_rad):.2f}° {self.check.describe()}")

    def plan(self, aim: Aim, note: str) -> ShotPlan:
        """The shot along this arc (its release point, the bird's tap); ``note`` says why this
        arc was chosen."""
        release = self.release
        # by arrival: the tap fires when the flight nears the target, not at a share of the
        # horizontal distance (on a steep lob that is far above the pig)
        tap_ms = first_tap(aim.model, aim.sling, aim.bird, release, self.target.point)
        tap_note = f", tap at {tap_ms} ms (by arrival)" if tap_ms else ""
        reason = (f"direct {'high' if self.high else 'low'} arc at {self.target.label()}: path "
                  f"{self.check.describe()} ({note}){tap_note}")
        return aim.plan(self.target, "direct", release, reason, tap_ms=tap_ms)


def direct_arcs(aim: Aim, representation: np.ndarray | None, target: Target) -> list[DirectArc]:
    """The low and high arcs to ``target`` (none when it is out of the model's reach) with their
    path checks over ``representation`` (every arc free when there is none)."""
    out = []
    for k, arc in enumerate(aimed_releases(aim.model, aim.sling, target.point)):
        release = (int(arc.release[0]), int(arc.release[1]))
        flight = aim.model.fly(aim.sling, release)
        if representation is None:
            check = PathCheck(True, None, None, 0.0, {}, 0.0)
        else:
            check = check_direct_path(
                representation, flight, target.point, scale=aim.scale,
                arrive_px=max(4.0, 0.6 * target.r), penetration=penetration_for(aim.bird),
                target_type=target.cell if target.kind != "structure" else None,
                ignore_box=aim.sling,
            )
        out.append(DirectArc(target, math.radians(arc.launch_angle_deg), k == 1, check, release))
    return out


def best_free(arcs: list[DirectArc]) -> DirectArc | None:
    """The free arc to shoot: low unless it spends more than half the bird's energy on blocks,
    then the least energy, then the TNT reaching most pigs; None when no arc is free."""
    free = [a for a in arcs if a.check.free]
    if not free:
        return None
    return min(free, key=lambda a: (a.check.energy > LOW_ARC_MAX_ENERGY, a.high,
                                    round(a.check.energy, 2), -a.target.pigs_reached))


def exposure(arcs: list[DirectArc]) -> float:
    """How obstructed a target is: its least obstructed arc's weighted obstruction (inf when
    the model cannot reach it)."""
    return min((a.check.exposure for a in arcs), default=math.inf)


def behind_terrain(arcs: list[DirectArc]) -> bool:
    """Whether every arc to the target crosses hills or ground."""
    return all(a.check.terrain_px > 0 for a in arcs)
