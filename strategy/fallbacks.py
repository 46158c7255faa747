"""The shots of last resort: when choosing a shot failed, still shoot something sensible.

The agent's resilience boundary (:mod:`agent.guard`) calls :func:`fallback_plan` when the
policy raised (a bug; in strict mode the error is raised instead): the official naive shot,
else — should even that fail — :func:`default_plan`, a 45° lob at the rightmost pig. Each
names its fallback in the plan's ``reason`` (prefixed ``fallback:``).

Frames: screen pixels (y down); angles degrees CCW from +x, y up.
"""

from __future__ import annotations

import logging
import random
from dataclasses import replace

from game.launch.aibirds2014 import release_point
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from game.scene import Scene
from strategy.ladder import NoShotError, choose_shot

log = logging.getLogger(__name__)

#: the launch angle of the last-resort shot (degrees): a lob that clears low structures
DEFAULT_ANGLE_DEG = 45.0


def default_plan(scene: Scene, reason: str, angle_deg: float = DEFAULT_ANGLE_DEG) -> ShotPlan:
    """The last-resort shot: launch angle ``angle_deg`` from the sling (the official truncated
    release point, :func:`game.launch.aibirds2014.release_point`), no tap, aimed (for the
    record) at the rightmost pig. Raises :class:`strategy.ladder.NoShotError` without a sling.

    >>> from game.scene import Sling
    >>> p = default_plan(Scene(840, 480, Sling(179, 262, 18, 73)), "test")
    >>> p.focus, p.release, p.method, p.reason
    ((188, 273), (-328, 789), 'default', 'fallback: test')
    """
    if scene.sling is None:
        raise NoShotError(scene.reason or "no sling in the scene")
    box = scene.sling.box
    target = None
    if scene.pigs:
        pig = max(scene.pigs, key=lambda p: p.x)
        target = (float(pig.x), float(pig.y))
    return ShotPlan.from_release(box, release_point(box, angle_deg), target=target,
                                 method="default", reason=f"fallback: {reason}")


def fallback_plan(scene: Scene, why: str, model: LaunchModel | None = None) -> ShotPlan:
    """The official naive shot of the game of ``model`` (default the 2014 one; its random
    choices seeded, so the fallback is reproducible), its reason prefixed ``fallback: why``;
    the :func:`default_plan` if that fails too."""
    try:
        plan = choose_shot(scene, strategy="naive", rng=random.Random(0), model=model)
    except Exception as exc:  # the fallback's own fallback: the 45° lob
        log.warning("naive shot failed too (%s: %s); using the default 45° shot",
                    type(exc).__name__, exc)
        return default_plan(scene, f"{why}; naive failed: {exc}")
    return replace(plan, reason=f"fallback: {why}; {plan.reason}")
