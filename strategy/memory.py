"""What the agent has tried on which scene, and how it went: think harder, don't repeat misses.

Levels replay identically after a restart (the simulator is deterministic, and the real game
starts every attempt from the same scene), so a scene seen before is recognised by its
:func:`scene_signature` (level and pig positions, matched within 6 px) and the agent:

- replays a shot that made progress there before (a pig died, or the level was won);
- when the quick plan is only the naive fallback, or it missed before, thinks once more with
  the deep budget (the rebound search often needs more than the quick budget);
- when that finds nothing either, tries the launch model's plain low and high arcs at each pig
  (:mod:`strategy.candidates.arcs`: the path check may be stricter than the game), then the
  numeric fan search (:mod:`strategy.candidates.fan`), widest hitting run first, then a
  coarse-to-fine sweep of launch angles (:mod:`strategy.candidates.sweep`, skipping angles
  within 1° of a miss);
- never repeats a plan that missed on that scene with the same bird (misses are keyed by the
  bird type: a miss with one bird bans nothing for another): when every plan it has missed,
  it explores with the official naive agent's random shot.

Plans are compared by :func:`plan_key`: the drag and tap time the shot sends. The order in
which all this is tried is :class:`strategy.policy.Policy`'s; this module only remembers.
"""

from __future__ import annotations

from dataclasses import dataclass

from game.plan import ShotPlan
from game.scene import Scene

PigCentres = tuple[tuple[int, int], ...]
Signature = tuple[int, PigCentres]


def scene_signature(level: int, scene: Scene) -> Signature:
    """``(level, pig centres)``: the pigs' centres in screen px (whole px), sorted.

    Two signatures name the same scene when :meth:`ShotMemory.key` finds them within a few
    pixels of each other (vision's pig centres jitter by a pixel or two between screenshots).

    >>> from game.scene import Pig
    >>> scene_signature(3, Scene(840, 480, None, "x", pigs=(Pig(517.2, 390.0, 5),
    ...                                                     Pig(301.0, 88.4, 5))))
    (3, ((301, 88), (517, 390)))
    """
    return (level, tuple(sorted((int(round(p.x)), int(round(p.y))) for p in scene.pigs)))


def plan_key(plan: ShotPlan) -> tuple[int, int, int]:
    """Identity of a shot: what is sent — the drag (dx, dy) px and the tap time (ms)."""
    return (plan.dx, plan.dy, plan.tap_ms)


@dataclass
class Tried:
    """One plan used on one scene; ``outcome`` "hit", "miss" or None (not known yet)."""

    plan: ShotPlan
    kind: str  # how it was chosen: "quick", "deep", "fan", ... (see strategy.policy)
    outcome: str | None = None


class ShotMemory:
    """Per scene signature: the quick plan, the deep plan, and every plan's outcome."""

    def __init__(self) -> None:
        self._known: list[Signature] = []
        self._quick: dict[Signature, ShotPlan] = {}
        self._deep: dict[Signature, ShotPlan | None] = {}
        self._ideas: dict[tuple[Signature, str], list[ShotPlan]] = {}
        self._tried: dict[Signature, list[Tried]] = {}

    def key(self, sig: Signature, tolerance_px: float = 6.0) -> Signature:
        """The signature under which this scene is remembered: an earlier one of the same level
        with the same number of pigs, each within ``tolerance_px``, else ``sig`` itself."""
        level, pigs = sig
        for known in self._known:
            k_level, k_pigs = known
            if k_level == level and len(k_pigs) == len(pigs) and all(
                abs(a[0] - b[0]) <= tolerance_px and abs(a[1] - b[1]) <= tolerance_px
                for a, b in zip(k_pigs, pigs)
            ):
                return known
        self._known.append(sig)
        return sig

    # --- plans ------------------------------------------------------------------------------
    def quick(self, sig: Signature) -> ShotPlan | None:
        return self._quick.get(sig)

    def set_quick(self, sig: Signature, plan: ShotPlan) -> None:
        self._quick[sig] = plan

    def deep_done(self, sig: Signature) -> bool:
        """Whether the deep think was started for this scene (None: it failed)."""
        return sig in self._deep

    def deep(self, sig: Signature) -> ShotPlan | None:
        return self._deep.get(sig)

    def set_deep(self, sig: Signature, plan: ShotPlan | None) -> None:
        self._deep[sig] = plan

    def ideas_done(self, sig: Signature, name: str) -> bool:
        """Whether the ``name`` ideas ("arc", "fan") were worked out for this scene."""
        return (sig, name) in self._ideas

    def ideas(self, sig: Signature, name: str) -> list[ShotPlan]:
        return self._ideas.get((sig, name), [])

    def set_ideas(self, sig: Signature, name: str, plans: list[ShotPlan]) -> None:
        self._ideas[(sig, name)] = list(plans)

    # --- outcomes ---------------------------------------------------------------------------
    def used(self, sig: Signature, plan: ShotPlan, kind: str) -> Tried:
        tried = Tried(plan, kind)
        self._tried.setdefault(sig, []).append(tried)
        return tried

    def good(self, sig: Signature) -> ShotPlan | None:
        """The latest plan that made progress on this scene, if any."""
        for t in reversed(self._tried.get(sig, ())):
            if t.outcome == "hit":
                return t.plan
        return None

    def missed(self, sig: Signature, plan: ShotPlan) -> bool:
        """Whether this plan (by :func:`plan_key`) missed on this scene before with the same
        bird (a miss with one bird says nothing of another)."""
        key = plan_key(plan)
        return any(
            t.outcome == "miss" and plan_key(t.plan) == key and t.plan.bird == plan.bird
            for t in self._tried.get(sig, ())
        )

    def near_miss(self, sig: Signature, plan: ShotPlan, tolerance_deg: float = 1.0) -> bool:
        """Whether a shot within ``tolerance_deg`` of this plan's launch angle missed here with
        the same bird."""
        return any(
            t.outcome == "miss" and t.plan.bird == plan.bird
            and abs(t.plan.launch_angle_deg - plan.launch_angle_deg) <= tolerance_deg
            for t in self._tried.get(sig, ())
        )

    def misses(self, sig: Signature, *, bird: str | None) -> list[ShotPlan]:
        """The plans that missed on this scene with ``bird``."""
        return [t.plan for t in self._tried.get(sig, ())
                if t.outcome == "miss" and t.plan.bird == bird]
