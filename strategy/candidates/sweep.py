"""The exploration sweep: launch angles coarse to fine, for a scene nothing else solved.

Used when the plan, the deep plan, the model's arcs and the fan all missed on a scene: one shot
per angle of :func:`sweep_angles`, no tap, each prefix of the list spread over the whole range
so that a few shots already cover it.

Frames: screen pixels (y down); angles degrees CCW from +x, y up (launch angles).
"""

from __future__ import annotations

from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from game.scene import Scene
from strategy.launch_physics import shot_release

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


def sweep(scene: Scene, n: int = SWEEP_SHOTS, model: LaunchModel | None = None
          ) -> list[ShotPlan]:
    """One shot per :func:`sweep_angles` angle (released as ``model``, default the 2014 one,
    shoots it), aimed (for the record) at the pig nearest the sling; ``[]`` without a sling."""
    if scene.sling is None:
        return []
    sling = scene.sling.box
    model = model or AIBirds2014()
    rx = scene.sling.reference_point[0]
    target = None
    if scene.pigs:
        pig = min(scene.pigs, key=lambda p: abs(p.x - rx))
        target = (float(pig.x), float(pig.y))
    return [
        ShotPlan.from_release(
            sling, shot_release(model, sling, angle), target=target, method="sweep",
            reason=f"exploring: sweep shot {k} at launch {angle:.1f}° (every planned shot missed)")
        for k, angle in enumerate(sweep_angles(n), start=1)
    ]
