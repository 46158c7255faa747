"""One decision by rules: direct if a path is free, else around the corner, else naive.

:func:`choose_shot` turns vision's :class:`game.scene.Scene` into a :class:`game.plan.ShotPlan`
that says what it aims at, how, and why. The full strategy climbs this ladder (every step's
outcome goes into ``ShotPlan.reason``/``log``):

1. **Direct** (:mod:`strategy.candidates.direct`). For each pig, and each TNT box whose blast
   reaches a pig (:data:`strategy.targets.TNT_REACH_SCALE`), the launch model's low and high
   arcs are checked against the representation. TNT reaching two or more pigs comes first,
   then a pig, then TNT reaching one pig.
2. **Rebound** (:mod:`strategy.candidates.rebound`). Otherwise the rebound planner searches
   each target, most exposed first, within the time budget, and the shot is the centre of the
   widest interval that still hits at its own launch speed.
3. **Naive** (:mod:`strategy.candidates.naive`). Otherwise the naive shot at the most exposed
   pig, or at the structure holding most pigs when every pig is behind terrain; with no pig
   at all, at the largest structure or a 45° shot.

``strategy="naive"`` is the official naive agent: a random pig, the high arc one time in six,
a random tap in the bird's range, official (truncated) release points.

Frames: screen pixels (x right, y down); angles degrees CCW from +x with y up.
"""

from __future__ import annotations

import random
import time

from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from game.scene import Scene
from planner.rebound import plan_rebounds
from strategy.aim import Aim
from strategy.candidates.direct import DirectArc, behind_terrain, best_free, direct_arcs, exposure
from strategy.candidates.naive import naive_plan_at, no_pig_plan, official_naive_plan
from strategy.candidates.rebound import ReboundPlanner, rebound_plan
from strategy.targets import (
    Target,
    pig_targets,
    pigs_held,
    structure_target,
    structures,
    tnt_targets,
)

STRATEGIES = ("full", "naive")


class StrategyError(ValueError):
    """A scene or argument the strategy cannot work with."""


class NoShotError(StrategyError):
    """The scene has no slingshot, so no shot can be computed."""


def choose_shot(
    scene: Scene,
    *,
    strategy: str = "full",
    bird: str | None = None,
    budget_s: float = 5.0,
    edge: int = 8,
    model: LaunchModel | None = None,
    rng: random.Random | None = None,
    planner: ReboundPlanner = plan_rebounds,
) -> ShotPlan:
    """Choose the shot for ``scene`` (see the module docstring for the rules).

    ``bird`` overrides the scene's bird on the sling (for the tap and the passable materials);
    ``budget_s`` bounds the whole decision (the rebound search is cut off through its
    ``deadline`` and the best shot so far is taken); ``edge`` is the rebound planner's zone edge
    (px). ``model`` the (calibrated) launch model of the game (default the 2014 one): every
    arc, rebound interval, release point and tap is that game's; ``rng`` the random source of
    the naive strategy (default ``random.Random(0)``: deterministic; an agent passes its own so
    that repeated decisions differ — the full strategy is deterministic and uses the middle of
    each bird's tap range); ``planner`` replaces :func:`planner.rebound.plan_rebounds` (tests).

    Raises :class:`NoShotError` when the scene has no slingshot.
    """
    t0 = time.monotonic()
    if strategy not in STRATEGIES:
        raise StrategyError(f"expected strategy 'full' or 'naive', got {strategy!r}")
    if not budget_s > 0:
        raise StrategyError(f"expected a time budget > 0 s, got {budget_s!r}")
    if scene.sling is None:
        raise NoShotError(
            f"expected a scene with a slingshot, got none ({scene.reason or 'no slingshot found'})")
    aim = Aim(scene.sling.box, model or AIBirds2014(), bird or scene.bird_on_sling, t0)
    pigs = pig_targets(scene)
    if strategy == "naive":
        return official_naive_plan(aim, scene, pigs, rng or random.Random(0))
    return _full(aim, scene, pigs, budget_s, edge, planner)


def _full(aim: Aim, scene: Scene, pigs: list[Target], budget_s: float, edge: int,
          planner: ReboundPlanner) -> ShotPlan:
    rep = scene.representation
    if rep is None:
        aim.note("no representation: direct paths cannot be checked")
    tnts = tnt_targets(scene, pigs, aim.scale)
    if not pigs:
        aim.note("no pigs in the scene")
        return no_pig_plan(aim, scene, nearest=True)

    # 1. direct
    arcs: dict[Target, list[DirectArc]] = {}
    for target in [*pigs, *tnts]:
        arcs[target] = direct_arcs(aim, rep, target)
        if not arcs[target]:
            aim.note(f"{target.label()}: out of the launch model's reach")
        for arc in arcs[target]:
            aim.note(arc.describe())
    for group, note in (
        ([t for t in tnts if t.pigs_reached >= 2], "TNT reaching several pigs"),
        (pigs, "clearest direct path"),
        (tnts, "TNT reaching a pig"),
    ):
        best = best_free([a for t in group for a in arcs[t]])
        if best is not None:
            return best.plan(aim, note)

    # 2. rebound, most exposed target first
    ranked = (sorted(pigs, key=lambda t: exposure(arcs[t]))
              + sorted(tnts, key=lambda t: (-t.pigs_reached, exposure(arcs[t]))))
    if rep is not None:
        plan = rebound_plan(aim, rep, ranked, budget_s, edge, planner)
        if plan is not None:
            return plan

    # 3. naive
    return _naive_fallback(aim, scene, pigs, arcs)


def _naive_fallback(aim: Aim, scene: Scene, pigs: list[Target],
                    arcs: dict[Target, list[DirectArc]]) -> ShotPlan:
    """The naive shot at the most exposed open pig, else at the structure holding most pigs,
    else at the most exposed pig behind terrain."""
    reachable = [p for p in pigs if arcs[p]]
    open_pigs = [p for p in reachable if not behind_terrain(arcs[p])]
    best = min(open_pigs or reachable, key=lambda p: exposure(arcs[p])) if reachable else None
    if best is not None and open_pigs:
        least = min(arcs[best], key=lambda a: a.check.exposure).check
        return naive_plan_at(aim, best, f"most exposed pig (its least obstructed arc is "
                             f"{least.describe()})", high=_least_obstructed_high(arcs[best]))
    boxes = structures(scene, aim.scale)
    if boxes:
        box = max(boxes, key=lambda b: (pigs_held(b, pigs), b[2] * b[3]))
        held = pigs_held(box, pigs)
        if held > 0:
            why = f"every pig is behind terrain: structure {box} holding {held} pig(s)"
            return naive_plan_at(aim, structure_target(box, held), why)
    if best is not None:
        return naive_plan_at(aim, best, "most exposed pig (behind terrain, no structure holds "
                             "pigs)", high=_least_obstructed_high(arcs[best]))
    return naive_plan_at(aim, pigs[0], "no pig within the launch model's reach")


def _least_obstructed_high(arcs: list[DirectArc]) -> bool:
    """Whether the least obstructed arc (the low one on a tie) is the high one."""
    return bool(arcs) and min(arcs, key=lambda a: (a.check.exposure, a.high)).high
