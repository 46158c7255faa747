"""Exploration shots for a scene where every planned shot missed: the model's plain arcs.

The strategy rejects a direct arc when its path crosses terrain or hard material in the
representation; the game may disagree (a bird breaks through, the check is conservative, vision
drew an edge a few pixels off). So before shooting at random, the agent tries the launch model's
own arcs — low and high — at every pig, nearest the sling first, whatever the path check said.

Frames: screen pixels (y down); angles degrees CCW from +x, y up (launch angles).
"""

from __future__ import annotations

from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from game.scene import Scene
from strategy.launch_physics import aimed_releases


def model_arcs(scene: Scene, model: LaunchModel | None = None) -> list[ShotPlan]:
    """One shot per solution (low, then high arc) of ``model`` (default the 2014 one) per pig;
    ``[]`` without sling.

    >>> from game.scene import Pig, Sling
    >>> plans = model_arcs(Scene(840, 480, Sling(179, 262, 18, 73), "", pigs=(Pig(700, 330, 8),)))
    >>> [p.method for p in plans], plans[0].launch_angle_deg < 30 < 60 < plans[1].launch_angle_deg
    (['arc', 'arc'], True)
    """
    if scene.sling is None or not scene.pigs:
        return []
    sling = scene.sling.box
    model = model or AIBirds2014()
    rx = scene.sling.reference_point[0]
    plans: list[ShotPlan] = []
    for pig in sorted(scene.pigs, key=lambda p: abs(p.x - rx)):
        for arc in aimed_releases(model, sling, (pig.x, pig.y)):  # [] out of reach
            plans.append(ShotPlan.from_release(
                sling, arc.release, target=(float(pig.x), float(pig.y)), method="arc",
                reason=(f"exploring: the model's {arc.label} arc at pig at "
                        f"({pig.x:.0f}, {pig.y:.0f}), whatever the path check says"),
            ))
    return plans
