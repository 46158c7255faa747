"""The official naive agents — the honest baseline — and the naive shot the strategy falls back on.

Frames: screen pixels (x right, y down); angles in degrees counter-clockwise from +x, y up.

**The official naive agents** (:class:`OfficialNaive`), one per game, as their code does it
(facts from fantastdd/AngryBirdsSoftware ``src/ab/demo/ClientNaiveAgent.java``, the client that
plays the 2014 server, and the organisers' Science Birds ``naive_agent_groundtruth.py``;
``../shared/science-birds.md`` §4). Per shot, in this order, from one random stream:

1. a random pig (uniform); its centre in whole pixels is the target;
2. if that target is within 10 px of the previous one, a random direction φ moves it 10 px:
   2014 ``+(int)(10·cos φ), +(int)(10·sin φ)``; Science Birds ``+int(cos φ)·10,
   +int(sin φ)·10`` (its quirk: the move is almost always zero, the draw is still made);
3. the release points of the game's planner: 2014 the official trajectory planner
   (:func:`game.launch.aibirds2014.official_release_points` at the model's scale factor: always
   one point, the unreachable target's at 0.025 rad, its NaN quirk), Science Birds the
   organisers' planner (:func:`game.launch.sciencebirds.organisers_release_points`; none:
   the release point (−100, 450));
4. two points: 2014 takes the **high** one on the first shot (see below), else the high one
   one time in six (a draw of 0 in 6); Science Birds always the one-in-six draw;
5. the tap: red none, yellow 65–89 %, blue 65–84 %, white 50–69 %, black none (a draw in the
   range), any other bird 60 %; the tap time of the game's planner for that share of the way
   from the sling to the target (2014 also for 0 %: its getTapTime then gives the time at the
   sling);
6. the drag from the planner's reference point (2014 ``(x + 0.5·w, y + 0.65·w)``, Science Birds
   ``(x + 0.45·w, y + 0.35·w)``, truncated).

"The first shot" (2014 only): true at the start and after every win; it becomes false after a
shot that leaves the level PLAYING (the official agent then calibrates its planner on the
trail). A shot that loses the level keeps it, so after a lost attempt whose last shot was the
first, the next attempt starts high again. The level order of the official agents is
:mod:`agent.levels`' "naive" order (:data:`NaiveRules.restarts`).

Departures (said here, not hidden): the official agents re-check the sling's size after a
zoom-out before shooting, and shoot only when ``dx < 0`` (always so for these release points);
the 2014 planner's calibration is the agent's (:mod:`agent.launch_model`), not reset after a
win. The standalone ``NaiveAgent.java`` demo (not the client) taps white and black birds at
70–89 %; :data:`TAP_PERCENT_RANGES` keeps those ranges for the full strategy's taps.

**The naive shot** (:func:`naive_shot`, :func:`naive_plan_at`, :func:`no_pig_plan`): the launch
model's low (or high) arc at a target with the middle of the bird's tap range, 45° when out of
reach — what the full strategy shoots when it has nothing better; :func:`official_naive_plan`
the official agent's random shot without its memory (the fallbacks and exploration use it).
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

from game.launch.aibirds2014 import (
    AIBirds2014,
    TrajectoryModel,
    official_release_points,
    official_tap_ms,
    release_angle,
    release_point,
)
from game.launch.base import LaunchModel
from game.launch.sciencebirds import organisers_release_points, organisers_tap_ms
from game.plan import ShotPlan
from game.scene import Scene
from protocol.gamestate import GameState
from strategy.aim import Aim
from strategy.targets import Target, structure_target, structures

#: Tap percentages (inclusive ranges) per bird type for the strategy's own shots (the
#: standalone NaiveAgent.java demo's ranges; their middles are the full strategy's taps);
#: None: no tap.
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
    model: LaunchModel | None = None,
    nearest: bool = False,
) -> NaiveShot:
    """The direct shot at ``target`` (screen px) from ``sling`` (x, y, w, h) with ``model``
    (default the 2014 one).

    ``high`` asks for the high arc (the low one is used when there is only one); ``tap`` is the
    tap percentage (default: the middle of the bird's range, see :func:`tap_percent`);
    ``nearest`` (2014) picks the integer release point closest to the angle instead of the
    official truncation (see :func:`game.launch.aibirds2014.release_point`); other models shoot
    their own release points (:meth:`LaunchModel.aim`).

    >>> s = naive_shot((179, 262, 18, 73), (560, 330), bird="yellow", tap=60)
    >>> s.release, s.tap_ms, s.high, s.reachable
    ((-537, 356), 787, False, True)
    """
    model = model or TrajectoryModel()
    tgt = (float(target[0]), float(target[1]))
    pct = tap_percent(bird) if tap is None else int(tap)
    if isinstance(model, AIBirds2014):
        angles = model.solve_rad(sling, tgt)
        use_high = high and len(angles) > 1
        chosen = math.degrees(angles[1 if use_high else 0]) if angles else FALLBACK_ANGLE_DEG
        rel = release_point(sling, chosen, nearest=nearest)
        angle = release_angle(sling, rel)
        tap_ms = model.tap_time_ms(sling, tgt, angle, pct) if pct > 0 else 0
        return NaiveShot(tgt, angle, rel, use_high, bool(angles), pct, tap_ms)
    aims = model.aim(sling, tgt)
    use_high = high and len(aims) > 1
    rel = aims[1 if use_high else 0].release if aims else model.release_point(
        sling, FALLBACK_ANGLE_DEG)
    tap_ms = model.tap_ms(sling, rel, tgt, pct) if pct > 0 else 0
    return NaiveShot(tgt, model.release_angle(sling, rel), (int(rel[0]), int(rel[1])), use_high,
                     bool(aims), pct, max(0, tap_ms))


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
    """The official naive agent's shot (of the game of ``aim.model``) without its memory (no
    previous target, not a first shot), its random choices drawn from ``rng``: a random pig,
    the high arc one time in six, a random tap in the bird's range (:class:`OfficialNaive`)."""
    if not pigs:
        return no_pig_plan(aim, scene, nearest=False)
    game = aim.model.name if aim.model.name in OFFICIAL_RULES else "aibirds2014"
    agent = OfficialNaive(game, model=aim.model)
    agent.rng, agent.first_shot = rng, False
    plan = agent.plan(scene)
    aim.note(plan.reason)
    return replace(plan, decision_s=time.monotonic() - aim.t0, log=tuple(aim.log))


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
    release = (release_point(aim.sling, FALLBACK_ANGLE_DEG, nearest=nearest)
               if isinstance(aim.model, AIBirds2014)
               else aim.model.release_point(aim.sling, FALLBACK_ANGLE_DEG))
    ground = scene.ground_y if scene.ground_y is not None else aim.sling[1] + aim.sling[3]
    target = Target(0.75 * float(scene.width or 840), float(ground), 1.0, "structure", 0)
    return aim.plan(target, "naive", release, "no pigs and no structures seen: 45° shot")


# -- the official naive agents ----------------------------------------------------------------
#: The official client agents' taps (ClientNaiveAgent.java and the organisers' Science Birds
#: agent agree): inclusive ranges of a random draw; None: no tap (0 %).
CLIENT_TAP_RANGES: dict[str, tuple[int, int] | None] = {
    "red": None,
    "yellow": (65, 89),
    "blue": (65, 84),
    "white": (50, 69),
    "black": None,
}
#: A target within this many px of the previous one is moved this far in a random direction.
JITTER_PX = 10
#: The organisers' Science Birds agent's release point when its planner finds none (absolute px).
SB_UNREACHABLE_RELEASE = (-100, 450)


class NaiveError(ValueError):
    """A scene the official naive agent cannot shoot in (no sling); says what came."""


@dataclass(frozen=True)
class NaiveRules:
    """One official naive agent: its ``game`` (a launch model's name), its taps by bird and
    for any other bird, whether the first shot takes the high arc, and ``restarts``: how many
    losses in a row it restarts before it loads the next level (2014: ``failedCounter > 3``,
    Science Birds: every loss moves on)."""

    game: str
    taps: dict[str, tuple[int, int] | None]
    other_tap: int
    first_shot_high: bool
    restarts: int


#: The rules of each game's official naive agent, by launch model name.
OFFICIAL_RULES: dict[str, NaiveRules] = {
    "aibirds2014": NaiveRules("aibirds2014", CLIENT_TAP_RANGES, UNKNOWN_BIRD_TAP_PERCENT,
                              first_shot_high=True, restarts=3),
    "sciencebirds": NaiveRules("sciencebirds", CLIENT_TAP_RANGES, UNKNOWN_BIRD_TAP_PERCENT,
                               first_shot_high=False, restarts=0),
}


@dataclass(frozen=True)
class NaiveChoice:
    """One shot of an official naive agent: the pig drawn (its index in vision's order), the
    target (whole px, after the 10 px move if ``moved``), the planner's release points, which
    was taken (``high``), the tap (% and ms), the drag's focus and release point (screen px)."""

    pig_index: int
    target: tuple[int, int]
    moved: bool
    releases: tuple[tuple[int, int], ...]
    high: bool
    tap_percent: int
    tap_ms: int
    focus: tuple[int, int]
    release: tuple[int, int]


class OfficialNaive:
    """The official naive agent of one game, over a whole round (see the module docstring):
    its random stream (``seed``), the previous target and the first-shot flag.

    It is a :class:`strategy.policy.Thinker` (its quick plan is its shot; it has no ideas and
    explores by shooting again); :meth:`booked` takes each shot's outcome and
    :meth:`use_model` the game's launch model (its name picks the rules, a 2014 model's
    scale factor is the planner's).

    >>> from game.scene import Pig, Sling
    >>> agent = OfficialNaive("aibirds2014", seed=1)
    >>> scene = Scene(840, 480, Sling(179, 262, 18, 73), "", pigs=(Pig(560.4, 330.9, 8),))
    >>> c = agent.choose(scene)   # no bird seen on the sling: a 60 % tap
    >>> c.target, c.releases, c.high, c.release, c.tap_percent, c.tap_ms
    ((560, 330), ((-537, 356),), False, (-537, 356), 60, 787)
    """

    def __init__(self, game: str = "aibirds2014", *, seed: int = 0,
                 model: LaunchModel | None = None) -> None:
        if game not in OFFICIAL_RULES:
            raise NaiveError(f"expected a game in {tuple(OFFICIAL_RULES)}, got {game!r}")
        self.rules = OFFICIAL_RULES[game]
        self.rng = random.Random(seed)
        self.model = model
        self.first_shot = True
        self.prev_target: tuple[int, int] | None = None

    # --- what the agent tells it ------------------------------------------------------------
    def use_model(self, model: LaunchModel) -> None:
        """Play the game of ``model`` (its rules, its scale factor)."""
        self.model = model
        self.rules = OFFICIAL_RULES.get(model.name, self.rules)

    def booked(self, outcome: GameState) -> None:
        """A shot's outcome: a win is a new level (first shot again), a level still PLAYING
        ends the first shot; a loss changes nothing."""
        if outcome == GameState.WON:
            self.first_shot = True
        elif outcome == GameState.PLAYING:
            self.first_shot = False

    # --- its shot ---------------------------------------------------------------------------
    def choose(self, scene: Scene) -> NaiveChoice | None:
        """The official agent's shot at ``scene`` (None: no pig, it would not shoot)."""
        if scene.sling is None:
            raise NaiveError(f"expected a scene with a sling, got none ({scene.reason})")
        if not scene.pigs:
            return None
        sling = scene.sling.box
        index = self.rng.randrange(len(scene.pigs))
        pig = scene.pigs[index]
        target = (int(pig.x), int(pig.y))
        moved = False
        if self.prev_target is not None and math.dist(self.prev_target, target) < JITTER_PX:
            phi = self.rng.random() * 2.0 * math.pi
            if self.rules.game == "sciencebirds":   # int() before the factor: its quirk
                step = (int(math.cos(phi)) * JITTER_PX, int(math.sin(phi)) * JITTER_PX)
            else:
                step = (int(math.cos(phi) * JITTER_PX), int(math.sin(phi) * JITTER_PX))
            target, moved = (target[0] + step[0], target[1] + step[1]), True
        self.prev_target = target
        releases = tuple(self._releases(sling, target))
        high = False
        if len(releases) == 2:
            high = (self.first_shot and self.rules.first_shot_high) or self.rng.randrange(6) == 0
        release = releases[1] if high else releases[0]
        pct = self._tap_percent(scene.bird_on_sling)
        tap_ms, focus = self._tap_and_focus(sling, release, target, pct)
        return NaiveChoice(index, target, moved, releases, high, pct, tap_ms, focus, release)

    def _releases(self, sling: tuple[int, int, int, int], target: tuple[int, int]
                  ) -> list[tuple[int, int]]:
        if self.rules.game == "sciencebirds":
            return organisers_release_points(sling, target) or [SB_UNREACHABLE_RELEASE]
        factor = getattr(self.model, "scale_factor", None)
        if isinstance(factor, float):
            return official_release_points(sling, target, factor)
        return official_release_points(sling, target)

    def _tap_percent(self, bird: str | None) -> int:
        if bird is None or bird.lower() not in self.rules.taps:
            return self.rules.other_tap
        span = self.rules.taps[bird.lower()]
        return 0 if span is None else span[0] + self.rng.randrange(span[1] - span[0] + 1)

    def _tap_and_focus(self, sling: tuple[int, int, int, int], release: tuple[int, int],
                       target: tuple[int, int], pct: int) -> tuple[int, tuple[int, int]]:
        """The tap time (ms, never negative) and the drag's focus of the game's planner."""
        x, y, w, _ = sling
        if self.rules.game == "sciencebirds":
            focus = (int(x + 0.45 * w), int(y + 0.35 * w))
            return max(0, organisers_tap_ms(sling, release, target, pct)), focus
        factor = getattr(self.model, "scale_factor", None)
        tap = (official_tap_ms(sling, release, target, pct, factor)
               if isinstance(factor, float) else official_tap_ms(sling, release, target, pct))
        return max(0, tap), (int(x + 0.5 * w), int(y + 0.65 * w))

    def plan(self, scene: Scene) -> ShotPlan:
        """The official agent's shot as a plan (no pig: the naive shot at the largest
        structure, where the official agent would wait)."""
        choice = self.choose(scene)
        if choice is None:
            aim = Aim(_sling_box(scene), self.model or TrajectoryModel(), scene.bird_on_sling)
            return no_pig_plan(aim, scene, nearest=False)
        fx, fy = choice.focus
        rx, ry = choice.release
        arc = "high" if choice.high else "low"
        first = " (first shot: high)" if choice.high and self.first_shot else ""
        reason = (f"official naive agent ({self.rules.game}): random pig {choice.pig_index + 1} "
                  f"of {len(scene.pigs)}{', moved 10 px' if choice.moved else ''}, {arc} arc"
                  f"{first} of {len(choice.releases)}"
                  + (f", tap at {choice.tap_percent} %" if choice.tap_percent else ""))
        return ShotPlan(target=(float(choice.target[0]), float(choice.target[1])),
                        target_kind="pig", method="naive", interval_deg=None,
                        launch_angle_deg=math.degrees(math.atan2(ry - fy, fx - rx)),
                        focus=choice.focus, release=choice.release, dx=rx - fx, dy=ry - fy,
                        tap_ms=choice.tap_ms, reason=reason, bird=scene.bird_on_sling)

    # --- the Thinker protocol ---------------------------------------------------------------
    def quick(self, scene: Scene, budget_s: float) -> ShotPlan:
        return self.plan(scene)

    def ideas(self, kind: str, scene: Scene, budget_s: float) -> list[ShotPlan]:
        return []

    def explore(self, scene: Scene, budget_s: float) -> ShotPlan:
        return self.plan(scene)


def _sling_box(scene: Scene) -> tuple[int, int, int, int]:
    if scene.sling is None:
        raise NaiveError(f"expected a scene with a sling, got none ({scene.reason})")
    return scene.sling.box
