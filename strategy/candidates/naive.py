"""The official AIBirds naive agent's shot: straight at a pig, low arc mostly, tap by bird type.

Frames: screen pixels (x right, y down); angles in degrees counter-clockwise from +x, y up.

The official naive agent picks a random pig, takes the low solution of the launch model (the
high one with probability 1/6 when there are two), shoots 45° when the pig is out of reach, and
taps yellow birds at 65–89 %, blue at 65–84 %, white and black at 70–89 % of the way from the
sling to the target (red: no tap; an unknown bird 60 %). :func:`naive_shot` computes such a shot;
:func:`official_naive_choice` makes the agent's random choices from a ``random.Random``;
:func:`official_naive_plan` is the whole official shot as a plan, :func:`naive_plan_at` the
naive shot at a target the strategy chose, :func:`no_pig_plan` the shot when no pig is seen.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

from game.launch.aibirds2014 import TrajectoryModel, release_angle, release_point
from game.plan import ShotPlan
from game.scene import Scene
from strategy.aim import Aim
from strategy.targets import Target, structure_target, structures

#: Tap percentages (inclusive ranges) per bird type; None: no tap.
TAP_PERCENT_RANGES: dict[str, tuple[int, int] | None] = {
    "red": None,
    "yellow": (65, 89),
    "blue": (65, 84),
    "white": (70, 89),
    "black": (70, 89),
}
#: The official agent's tap for a bird it does not know.
UNKNOWN_BIRD_TAP_PERCENT = 60
#: Launch angle of the official fallback when the pig is out of reach.
FALLBACK_ANGLE_DEG = 45.0
#: Probability that the official agent takes the high arc when there are two.
HIGH_ARC_PROBABILITY = 1 / 6


def tap_percent(bird: str | None, rng: random.Random | None = None) -> int:
    """Tap percentage for a bird type: random in its range with ``rng``, else the range's middle.

    >>> tap_percent("red"), tap_percent("yellow"), tap_percent("blue"), tap_percent(None)
    (0, 77, 74, 60)
    >>> 65 <= tap_percent("yellow", random.Random(1)) <= 89
    True
    """
    if bird is None or bird.lower() not in TAP_PERCENT_RANGES:
        return UNKNOWN_BIRD_TAP_PERCENT
    span = TAP_PERCENT_RANGES[bird.lower()]
    if span is None:
        return 0
    lo, hi = span
    return rng.randint(lo, hi) if rng is not None else (lo + hi) // 2


@dataclass(frozen=True)
class NaiveShot:
    """A direct shot at ``target`` (screen px).

    ``launch_angle_deg`` is the angle of the integer ``release`` point (absolute screen px);
    ``high`` whether the high arc was taken; ``reachable`` False when the launch model has no
    solution and the 45° fallback was used; ``tap_percent`` / ``tap_ms`` (0 = no tap).
    """

    target: tuple[float, float]
    launch_angle_deg: float
    release: tuple[int, int]
    high: bool
    reachable: bool
    tap_percent: int
    tap_ms: int

    def __post_init__(self) -> None:
        if self.tap_ms < 0 or not 0 <= self.tap_percent <= 100:
            raise ValueError(f"expected tap 0–100 % and >= 0 ms, got {self.tap_percent} %, "
                             f"{self.tap_ms} ms")

    @property
    def reason(self) -> str:
        """Why this angle, in words."""
        if not self.reachable:
            return f"target out of the model's reach: official {FALLBACK_ANGLE_DEG:.0f}° fallback"
        return f"{'high' if self.high else 'low'} arc of the launch model"


def naive_shot(
    sling: Sequence[int],
    target: Sequence[float],
    *,
    bird: str | None = None,
    high: bool = False,
    tap: int | None = None,
    model: TrajectoryModel | None = None,
    nearest: bool = False,
) -> NaiveShot:
    """The direct shot at ``target`` (screen px) from ``sling`` (x, y, w, h).

    ``high`` asks for the high arc (the low one is used when there is only one); ``tap`` is the
    tap percentage (default: the middle of the bird's range, see :func:`tap_percent`);
    ``nearest`` picks the integer release point closest to the angle instead of the official
    truncation (see :func:`game.launch.aibirds2014.release_point`).

    >>> s = naive_shot((179, 262, 18, 73), (560, 330), bird="yellow", tap=60)
    >>> s.release, s.tap_ms, s.high, s.reachable
    ((-537, 356), 787, False, True)
    """
    model = model or TrajectoryModel()
    tgt = (float(target[0]), float(target[1]))
    angles = model.solve_rad(sling, tgt)
    pct = tap_percent(bird) if tap is None else int(tap)
    if not angles:
        rel = release_point(sling, FALLBACK_ANGLE_DEG, nearest=nearest)
        reachable, use_high = False, False
    else:
        use_high = high and len(angles) > 1
        rel = release_point(sling, math.degrees(angles[1 if use_high else 0]), nearest=nearest)
        reachable = True
    angle = release_angle(sling, rel)
    tap_ms = model.tap_time_ms(sling, tgt, angle, pct) if pct > 0 else 0
    return NaiveShot(tgt, angle, rel, use_high, reachable, pct, tap_ms)


def official_naive_choice(
    n_pigs: int, rng: random.Random
) -> tuple[int, bool]:
    """The official naive agent's random choices: (index of the pig, take the high arc).

    >>> official_naive_choice(3, random.Random(0))
    (1, False)
    """
    if n_pigs < 1:
        raise ValueError(f"expected at least one pig, got {n_pigs}")
    index = rng.randrange(n_pigs)
    high = rng.randrange(6) == 0  # 1 in 6, as the official agent's nextInt(6) == 0
    return index, high


# -- naive shots as plans ---------------------------------------------------------------------
def official_naive_plan(aim: Aim, scene: Scene, pigs: list[Target], rng: random.Random
                        ) -> ShotPlan:
    """The official naive agent's shot: a random pig, the high arc one time in six, a random tap
    in the bird's range, the official (truncated) release point."""
    if not pigs:
        return no_pig_plan(aim, scene, nearest=False)
    index, high = official_naive_choice(len(pigs), rng)
    target = pigs[index]
    pct = tap_percent(aim.bird, rng)
    shot = naive_shot(aim.sling, target.point, bird=aim.bird, high=high, tap=pct, model=aim.model)
    reason = (f"official naive agent: random pig {index + 1} of {len(pigs)}, {shot.reason}"
              + (f", tap at {pct} %" if pct else ""))
    aim.note(reason)
    return aim.plan(target, "naive", shot.release, reason, tap_ms=shot.tap_ms)


def naive_plan_at(aim: Aim, target: Target, why: str, *, high: bool = False) -> ShotPlan:
    """The naive shot at ``target`` (the middle of the bird's tap range, the release point
    nearest the angle); ``why`` says why this target."""
    shot = naive_shot(aim.sling, target.point, bird=aim.bird, high=high, model=aim.model,
                      nearest=True)
    tap_note = f", tap at {shot.tap_percent} %" if shot.tap_percent else ""
    reason = f"naive shot at {target.label()}: {why}; {shot.reason}{tap_note}"
    return aim.plan(target, "naive", shot.release, reason, tap_ms=shot.tap_ms)


def no_pig_plan(aim: Aim, scene: Scene, *, nearest: bool) -> ShotPlan:
    """No pig seen: the naive shot at the largest structure, else a 45° shot at three quarters
    of the screen's width (the ground, or the sling's foot)."""
    boxes = structures(scene, aim.scale)
    if boxes:
        box = max(boxes, key=lambda b: b[2] * b[3])
        target = structure_target(box, 0)
        shot = naive_shot(aim.sling, target.point, bird=aim.bird, model=aim.model,
                          nearest=nearest)
        reason = f"no pigs seen: naive shot at the largest structure {box}"
        return aim.plan(target, "naive", shot.release, reason, tap_ms=shot.tap_ms)
    release = release_point(aim.sling, FALLBACK_ANGLE_DEG, nearest=nearest)
    ground = scene.ground_y if scene.ground_y is not None else aim.sling[1] + aim.sling[3]
    target = Target(0.75 * float(scene.width or 840), float(ground), 1.0, "structure", 0)
    return aim.plan(target, "naive", release, "no pigs and no structures seen: 45° shot")
