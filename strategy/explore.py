"""Exploration shots for a scene where every planned shot missed: the model's plain arcs.

The strategy rejects a direct arc when its path crosses terrain or hard material in the
representation; the game may disagree (a bird breaks through, the check is conservative, vision
drew an edge a few pixels off). So before shooting at random, the agent tries the launch model's
own arcs — low and high — at every pig, nearest the sling first, whatever the path check said.

Frames: screen pixels (y down); angles degrees CCW from +x, y up (launch angles).
"""

from __future__ import annotations

from typing import Any

from strategy.decider import FallbackPlan, plan_from_release, sling_box


def model_arcs(scene: Any) -> list[FallbackPlan]:
    """One shot per launch-model solution (low, then high arc) per pig; ``[]`` without sling.

    >>> from types import SimpleNamespace as NS
    >>> plans = model_arcs(NS(sling=(179, 262, 18, 73), pigs=[NS(x=700.0, y=330.0)]))
    >>> [(p.method, round(p.launch_angle_deg)) for p in plans]
    [('arc', 18), ('arc', 69)]
    """
    from game.launch.aibirds2014 import TrajectoryModel, reference_point, release_point

    sling = sling_box(scene)
    pigs = list(getattr(scene, "pigs", ()) or ())
    if sling is None or not pigs:
        return []
    model = TrajectoryModel()
    rx, _ = reference_point(sling)
    plans: list[FallbackPlan] = []
    for pig in sorted(pigs, key=lambda p: abs(p.x - rx)):
        try:
            angles = model.solve(sling, (pig.x, pig.y))
        except Exception:  # an unreachable pig has no arc
            continue
        for k, angle in enumerate(angles):
            plans.append(plan_from_release(
                sling, release_point(sling, angle, nearest=True),
                target=(float(pig.x), float(pig.y)), method="arc",
                reason=(f"exploring: the model's {'low' if k == 0 else 'high'} arc at pig at "
                        f"({pig.x:.0f}, {pig.y:.0f}), whatever the path check says"),
            ))
    return plans


#: the launch-angle range (degrees) an exploration sweep covers, and how many shots it holds
SWEEP_LO_DEG = -10.0
SWEEP_HI_DEG = 75.0
SWEEP_SHOTS = 32


def sweep_angles(n: int = SWEEP_SHOTS, lo: float = SWEEP_LO_DEG, hi: float = SWEEP_HI_DEG
                 ) -> list[float]:
    """``n`` launch angles covering [lo, hi] coarse to fine (base-2 van der Corput order), so
    that every prefix of the list is spread over the whole range.

    >>> [round(a, 2) for a in sweep_angles(5, 0.0, 80.0)]
    [40.0, 20.0, 60.0, 10.0, 50.0]
    """
    out = []
    for i in range(1, n + 1):
        f, denom, k = 0.0, 1.0, i
        while k:
            denom *= 2.0
            f += (k & 1) / denom
            k >>= 1
        out.append(lo + f * (hi - lo))
    return out


def sweep(scene: Any, n: int = SWEEP_SHOTS) -> list[FallbackPlan]:
    """The exploration sweep: one shot per :func:`sweep_angles` angle, no tap; ``[]`` without
    a sling. Used when the plan, the deep plan, the arcs and the fan all missed on a scene."""
    from game.launch.aibirds2014 import reference_point, release_point

    sling = sling_box(scene)
    if sling is None:
        return []
    rx, _ = reference_point(sling)
    pigs = list(getattr(scene, "pigs", ()) or ())
    target = None
    if pigs:
        pig = min(pigs, key=lambda p: abs(p.x - rx))
        target = (float(pig.x), float(pig.y))
    plans = []
    for k, angle in enumerate(sweep_angles(n), start=1):
        plans.append(plan_from_release(
            sling, release_point(sling, angle, nearest=True), target=target, method="sweep",
            reason=f"exploring: sweep shot {k} at launch {angle:.1f}° (every planned shot missed)",
        ))
    return plans
