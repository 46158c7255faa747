"""Which shot to take: direct if free, else around the corner, else the naive fallback.

:func:`choose_shot` turns a scene (vision's :class:`game.scene.Scene`, or anything with the
same attributes) into a :class:`ShotPlan` that says what it aims at, how, and why.

Frames: screen pixels (x right, y down) for every point; angles in degrees counter-clockwise from
+x with y up. ``ShotPlan.launch_angle_deg`` and ``interval_deg`` are **launch** (drag) angles;
the rebound planner's intervals are **actual** flight directions and are converted with
:func:`game.launch.aibirds2014.launch_angle_for_actual`.

The full strategy, in order (every step's outcome goes into ``ShotPlan.reason``/``log``):

1. **Direct.** For each pig (and each TNT box whose blast — :data:`TNT_REACH_SCALE` × scale px —
   reaches a pig), the launch model's low and high arcs are checked against the representation
   (:func:`strategy.reachability.check_direct_path`: ice and thin wood are passable by material,
   stone/hills/ground/TNT never). TNT reaching two or more pigs comes first, then a pig (the low
   arc unless it spends more than half the bird's energy on blocks, then the least material),
   then TNT reaching one pig.
2. **Rebound.** Otherwise the rebound planner searches each target, most exposed first, within the
   time budget (each search gets an equal share of what is left, via its ``deadline``); the shot is
   the centre of the widest interval found (the most robust angle), moved to the nearest angle the
   launch model can fly. The planner flies one speed; the launch speed depends on the angle, so it
   plans with the mid speed ``V[6]`` and then re-checks the chosen angle with its own speed (one
   more search, if time is left), keeping it only if still inside an interval there (else the
   centre of the widest re-check interval of the same speed band). No tap on rebound shots: a tap
   would change the planned path.
3. **Naive.** Otherwise the naive direct shot at the most exposed pig, or at the structure holding
   most pigs when every pig is behind terrain; with no pigs at all, at the largest structure or a
   45° shot.

``strategy="naive"`` is the official naive agent: a random pig, the high arc one time in six,
a random tap in the bird's range, official (truncated) release points.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from game.cells import BLOCKS, Cell
from game.launch.aibirds2014 import (
    MID_SPEED_INDEX,
    SPEEDS,
    TrajectoryModel,
    actual_angle_for_launch,
    is_flyable,
    launch_angle_for_actual,
    planner_physics,
    reference_point,
    release_angle,
    release_point,
    scene_scale,
)
from strategy import naive
from strategy.reachability import (
    PathCheck,
    check_direct_path,
    penetration_for,
)

METHODS = ("direct", "rebound", "naive")
TARGET_KINDS = ("pig", "tnt", "structure")
#: A TNT box reaches pigs within this many scene scales (px per model unit) of its centre.
TNT_REACH_SCALE = 0.8
#: A free low arc is preferred to a free high arc unless it uses more than this much energy.
LOW_ARC_MAX_ENERGY = 0.5
#: Fraction of the budget kept back for the own-speed re-check of the rebound intervals.
RECHECK_SHARE = 0.15
#: The re-check flies actual angles on this lattice (degrees) ...
RECHECK_STEP_DEG = 0.05
#: ... over each planner interval widened by this much (degrees) ...
RECHECK_MARGIN_DEG = 0.5
#: ... for at most this many intervals, widest first.
RECHECK_MAX_INTERVALS = 6
#: A rebound search is not started with less than this much of the budget left (seconds): its
#: set-up alone (zones, distance field) takes about this long.
MIN_SEARCH_S = 0.05
#: Bounce parameters for the rebound planner and the numeric re-check (its BOUNCE rule is
#: v' = friction·w − restitution·u: ``friction`` is the tangential speed kept). Measured in the
#: simulator (a red bird, radius 0.225 u, on the ground and on static platforms): the normal speed
#: comes back at 0.41–0.43 (Unity's max(e_bird 0.43, e_surface 0)) and the bird leaves rolling
#: with 2/3 of its tangential speed (0.70 on a shallow fast hit: it slides, √(0.3·0.4) = 0.35).
#: The point-bird planner with 2/3 lets a bird skip too far along the ground (btc_01 missed);
#: 0.6 won 6 of the 9 bundled btc levels with the first planned shot at a 1 s budget (0.4/0.4,
#: the paper's: 5; 0.5 and 0.55: 5; 2/3: 5).
REBOUND_RESTITUTION = 0.43
REBOUND_FRICTION = 0.6


class StrategyError(ValueError):
    """A scene or argument the strategy cannot work with."""


class NoShotError(StrategyError):
    """The scene has no slingshot, so no shot can be computed."""


@dataclass(frozen=True)
class ShotPlan:
    """One chosen shot and why.

    ``target`` (x, y) screen px; ``target_kind`` pig/tnt/structure; ``method`` direct/rebound/
    naive; ``interval_deg`` the launch-angle interval (lo, hi) degrees the shot was chosen from
    (rebound) or None; ``launch_angle_deg`` the angle of the integer ``release`` point (absolute
    screen px); ``focus`` (fx, fy) the reference point in whole px; ``dx, dy`` = release − focus
    (the AIBirds ``cshoot`` drag); ``tap_ms`` ms after release (0 = none); ``reason`` one line;
    ``decision_s`` the wall time of the decision; ``bird`` the bird type assumed; ``log`` what
    was tried, one line per candidate.
    """

    target: tuple[float, float]
    target_kind: str
    method: str
    interval_deg: tuple[float, float] | None
    launch_angle_deg: float
    focus: tuple[int, int]
    release: tuple[int, int]
    dx: int
    dy: int
    tap_ms: int
    reason: str
    decision_s: float
    bird: str | None = None
    log: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise StrategyError(f"ShotPlan: expected a method in {METHODS}, got {self.method!r}")
        if self.target_kind not in TARGET_KINDS:
            raise StrategyError(
                f"ShotPlan: expected a target kind in {TARGET_KINDS}, got {self.target_kind!r}"
            )
        if self.interval_deg is not None and not self.interval_deg[0] <= self.interval_deg[1]:
            raise StrategyError(f"ShotPlan: expected interval lo <= hi, got {self.interval_deg}")
        if (self.release[0] - self.focus[0], self.release[1] - self.focus[1]) != (self.dx, self.dy):
            raise StrategyError(
                f"ShotPlan: expected dx, dy = release − focus, got {self.dx}, {self.dy} for "
                f"release {self.release} and focus {self.focus}"
            )
        if self.tap_ms < 0:
            raise StrategyError(f"ShotPlan: expected tap_ms >= 0, got {self.tap_ms}")

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict of every field (tuples as lists, floats rounded)."""
        return {
            "target": [round(self.target[0], 1), round(self.target[1], 1)],
            "target_kind": self.target_kind,
            "method": self.method,
            "interval_deg": None if self.interval_deg is None
            else [round(self.interval_deg[0], 3), round(self.interval_deg[1], 3)],
            "launch_angle_deg": round(self.launch_angle_deg, 4),
            "focus": list(self.focus),
            "release": list(self.release),
            "dx": self.dx,
            "dy": self.dy,
            "tap_ms": self.tap_ms,
            "reason": self.reason,
            "decision_s": round(self.decision_s, 4),
            "bird": self.bird,
            "log": list(self.log),
        }


# -- reading the scene (duck-typed: game.scene.Scene or a stand-in) ---------------------------
def _sling_box(scene: Any) -> tuple[int, int, int, int]:
    sling = getattr(scene, "sling", None)
    if sling is None:
        why = getattr(scene, "reason", "") or "no slingshot found"
        raise NoShotError(f"expected a scene with a slingshot, got none ({why})")
    box = getattr(sling, "box", sling)
    try:
        x, y, w, h = (int(v) for v in box)
    except (TypeError, ValueError) as exc:
        raise StrategyError(f"expected a sling box (x, y, w, h), got {box!r}") from exc
    return x, y, w, h


def _pigs(scene: Any) -> list[tuple[float, float, float]]:
    return [(float(p.x), float(p.y), float(p.r)) for p in getattr(scene, "pigs", ())]


def _tnt_centres(scene: Any) -> list[tuple[float, float, float]]:
    out = []
    for t in getattr(scene, "tnt", ()):
        x, y, w, h = getattr(t, "bbox", t)
        out.append((x + w / 2.0, y + h / 2.0, max(w, h) / 2.0))
    return out


def _bird(scene: Any, bird: str | None) -> str | None:
    if bird is not None:
        return bird
    on = getattr(scene, "bird_on_sling", None)
    return on if isinstance(on, str) else None


def _structures(scene: Any, scale: float) -> list[tuple[int, int, int, int]]:
    """Bounding boxes (x, y, w, h) px of block clusters: the representation's ice/wood/stone/TNT
    pixels (or vision's block boxes) merged when within 0.1·scale px of each other."""
    import cv2

    rep = getattr(scene, "representation", None)
    gap = max(1, int(round(0.1 * scale)))
    if rep is not None:
        mask = np.isin(rep[..., 0], (*BLOCKS, Cell.TNT)).astype(np.uint8)
    else:
        w, h = int(getattr(scene, "width", 0)), int(getattr(scene, "height", 0))
        boxes = [getattr(b, "bbox", None) for b in getattr(scene, "blocks", ())]
        boxes = [b for b in boxes if b is not None]
        if not boxes or w <= 0 or h <= 0:
            return []
        mask = np.zeros((h, w), np.uint8)
        for bx, by, bw, bh in boxes:
            mask[max(0, by): by + bh, max(0, bx): bx + bw] = 1
    if not mask.any():
        return []
    grown = cv2.dilate(mask, np.ones((2 * gap + 1, 2 * gap + 1), np.uint8))
    n, _, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    return [
        (int(stats[i, 0]) + gap, int(stats[i, 1]) + gap,
         max(1, int(stats[i, 2]) - 2 * gap), max(1, int(stats[i, 3]) - 2 * gap))
        for i in range(1, n)
    ]


# -- building plans -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Target:
    x: float
    y: float
    r: float
    kind: str  # "pig" | "tnt" | "structure"
    pigs_reached: int = 1

    @property
    def point(self) -> tuple[float, float]:
        return (self.x, self.y)

    def label(self) -> str:
        extra = f" reaching {self.pigs_reached} pig(s)" if self.kind == "tnt" else ""
        return f"{self.kind} at ({self.x:.0f}, {self.y:.0f}){extra}"


def _plan(
    sling: tuple[int, int, int, int],
    target: _Target,
    method: str,
    release: tuple[int, int],
    tap_ms: int,
    reason: str,
    t0: float,
    bird: str | None,
    log: list[str],
    interval: tuple[float, float] | None = None,
) -> ShotPlan:
    rx, ry = reference_point(sling)
    focus = (int(round(rx)), int(round(ry)))
    return ShotPlan(
        target=target.point,
        target_kind=target.kind,
        method=method,
        interval_deg=interval,
        launch_angle_deg=release_angle(sling, release),
        focus=focus,
        release=release,
        dx=release[0] - focus[0],
        dy=release[1] - focus[1],
        tap_ms=tap_ms,
        reason=reason,
        decision_s=time.monotonic() - t0,
        bird=bird,
        log=tuple(log),
    )


@dataclass(frozen=True)
class _Direct:
    target: _Target
    launch_rad: float
    high: bool
    check: PathCheck


def _direct_checks(
    rep: np.ndarray | None,
    sling: tuple[int, int, int, int],
    target: _Target,
    model: TrajectoryModel,
    bird: str | None,
) -> list[_Direct]:
    """The low and high arcs to a target with their path checks (free when no representation)."""
    out = []
    scale = scene_scale(sling)
    for k, rad in enumerate(model.solve_rad(sling, target.point)):
        release = release_point(sling, math.degrees(rad), nearest=True)
        flight = model.flight_from_release(sling, release)
        if rep is None:
            check = PathCheck(True, None, None, 0.0, {}, 0.0)
        else:
            check = check_direct_path(
                rep, flight, target.point, scale=scale,
                arrive_px=max(4.0, 0.6 * target.r), penetration=penetration_for(bird),
                target_type=(Cell.TNT if target.kind == "tnt" else Cell.PIG if target.kind == "pig"
                             else None),
                ignore_box=sling,
            )
        out.append(_Direct(target, rad, k == 1, check))
    return out


def _fmt(intervals: Sequence[tuple[float, float]]) -> str:
    return "[" + ", ".join(f"[{a:.2f}, {b:.2f}]" for a, b in intervals) + "]"


def _centre_flyable(lo: float, hi: float) -> float | None:
    """The flyable actual angle (degrees) nearest the interval's centre, inside it, or None."""
    centre = 0.5 * (lo + hi)
    if is_flyable(centre):
        return centre
    half = 0.5 * (hi - lo)
    for k in range(1, 2001):
        d = k * 0.005
        if d > half:
            break
        for a in (centre - d, centre + d):
            if is_flyable(a):
                return a
    return None


def _widest_flyable(intervals: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], float]:
    """The widest interval (actual degrees) with a flyable angle, and that angle."""
    for lo, hi in sorted(intervals, key=lambda iv: iv[1] - iv[0], reverse=True):
        angle = _centre_flyable(lo, hi)
        if angle is not None:
            return (lo, hi), angle
    raise LookupError("no interval holds a flyable angle")


def choose_shot(
    scene: Any,
    *,
    strategy: str = "full",
    bird: str | None = None,
    budget_s: float = 5.0,
    edge: int = 8,
    model: TrajectoryModel | None = None,
    rng: random.Random | None = None,
    planner: Callable[..., Any] | None = None,
) -> ShotPlan:
    """Choose the shot for ``scene`` (see the module docstring for the rules).

    ``bird`` overrides the scene's bird on the sling (for the tap and the passable materials);
    ``budget_s`` bounds the whole decision (the rebound search is cut off through its
    ``deadline`` and the best shot so far is taken); ``edge`` is the rebound planner's zone edge
    (px). ``model`` a (calibrated) launch model; ``rng`` the random source of the naive strategy
    (default ``random.Random(0)``: deterministic; an agent passes its own so that repeated
    decisions differ — the full strategy is deterministic and uses the middle of each bird's
    tap range); ``planner`` replaces
    :func:`planner.rebound.plan_rebounds` (same signature), e.g. in tests.

    Raises :class:`NoShotError` when the scene has no slingshot.
    """
    t0 = time.monotonic()
    if strategy not in ("full", "naive"):
        raise StrategyError(f"expected strategy 'full' or 'naive', got {strategy!r}")
    if not budget_s > 0:
        raise StrategyError(f"expected a time budget > 0 s, got {budget_s!r}")
    sling = _sling_box(scene)
    model = model or TrajectoryModel()
    rng = rng or random.Random(0)
    bird = _bird(scene, bird)
    pigs = [_Target(x, y, r, "pig") for x, y, r in _pigs(scene)]
    if strategy == "naive":
        return _official_naive(scene, sling, pigs, bird, model, rng, t0)
    return _full(scene, sling, pigs, bird, model, rng, t0, budget_s, edge, planner)


def _official_naive(
    scene: Any,
    sling: tuple[int, int, int, int],
    pigs: list[_Target],
    bird: str | None,
    model: TrajectoryModel,
    rng: random.Random,
    t0: float,
) -> ShotPlan:
    log: list[str] = []
    if not pigs:
        return _no_pig_fallback(scene, sling, bird, model, t0, log, nearest=False)
    index, high = naive.official_naive_choice(len(pigs), rng)
    target = pigs[index]
    pct = naive.tap_percent(bird, rng)
    shot = naive.naive_shot(sling, target.point, bird=bird, high=high, tap=pct, model=model)
    reason = (f"official naive agent: random pig {index + 1} of {len(pigs)}, {shot.reason}"
              + (f", tap at {pct} %" if pct else ""))
    log.append(reason)
    return _plan(sling, target, "naive", shot.release, shot.tap_ms, reason, t0, bird, log)


def _tap_for_direct(
    sling: tuple[int, int, int, int], target: _Target, release: tuple[int, int],
    bird: str | None, model: TrajectoryModel,
) -> tuple[int, str]:
    pct = naive.tap_percent(bird)
    if pct <= 0:
        return 0, ""
    return (model.tap_time_ms(sling, target.point, release_angle(sling, release), pct),
            f", tap at {pct} %")


def _full(
    scene: Any,
    sling: tuple[int, int, int, int],
    pigs: list[_Target],
    bird: str | None,
    model: TrajectoryModel,
    rng: random.Random,
    t0: float,
    budget_s: float,
    edge: int,
    planner: Callable[..., Any] | None,
) -> ShotPlan:
    rep = getattr(scene, "representation", None)
    scale = scene_scale(sling)
    log: list[str] = []
    if rep is None:
        log.append("no representation: direct paths cannot be checked")
    # TNT boxes that reach pigs
    tnts: list[_Target] = []
    for tx, ty, tr in _tnt_centres(scene):
        reach = TNT_REACH_SCALE * scale
        n = sum(1 for p in pigs if math.hypot(p.x - tx, p.y - ty) <= reach + p.r)
        if n:
            tnts.append(_Target(tx, ty, tr, "tnt", n))
    if not pigs:
        log.append("no pigs in the scene")
        return _no_pig_fallback(scene, sling, bird, model, t0, log, nearest=True)

    # 1. direct
    checks: dict[_Target, list[_Direct]] = {}
    for target in [*pigs, *tnts]:
        checks[target] = _direct_checks(rep, sling, target, model, bird)
        if not checks[target]:
            log.append(f"{target.label()}: out of the launch model's reach")
        for d in checks[target]:
            log.append(f"{target.label()}: direct {'high' if d.high else 'low'} arc "
                       f"{math.degrees(d.launch_rad):.2f}° {d.check.describe()}")

    def best_free(targets: list[_Target]) -> _Direct | None:
        free = [d for t in targets for d in checks[t] if d.check.free]
        if not free:
            return None
        # the low arc unless it spends more than half the bird's energy on blocks
        return min(free, key=lambda d: (d.check.energy > LOW_ARC_MAX_ENERGY, d.high,
                                        round(d.check.energy, 2), -d.target.pigs_reached))

    for group, note in (
        ([t for t in tnts if t.pigs_reached >= 2], "TNT reaching several pigs"),
        (pigs, "clearest direct path"),
        (tnts, "TNT reaching a pig"),
    ):
        d = best_free(group)
        if d is not None:
            release = release_point(sling, math.degrees(d.launch_rad), nearest=True)
            tap, tap_note = _tap_for_direct(sling, d.target, release, bird, model)
            reason = (f"direct {'high' if d.high else 'low'} arc at {d.target.label()}: path "
                      f"{d.check.describe()} ({note}){tap_note}")
            return _plan(sling, d.target, "direct", release, tap, reason, t0, bird, log)

    # exposure ranking: the least obstructed arc of each target
    def exposure(t: _Target) -> float:
        return min((d.check.exposure for d in checks[t]), default=math.inf)

    def behind_terrain(t: _Target) -> bool:
        return all(d.check.terrain_px > 0 for d in checks[t])

    ranked = sorted(pigs, key=exposure) + sorted(tnts, key=lambda t: (-t.pigs_reached, exposure(t)))

    # 2. rebound
    if rep is not None:
        plan = _rebound(rep, sling, ranked, model, t0, budget_s, edge, planner, log, bird)
        if plan is not None:
            return plan

    # 3. naive fallback
    reachable = [p for p in pigs if checks[p]]
    open_pigs = [p for p in reachable if not behind_terrain(p)]
    best = min(open_pigs or reachable, key=exposure) if reachable else None
    if best is not None and open_pigs:
        least = min(checks[best], key=lambda d: d.check.exposure).check
        return _naive_at(sling, best, bird, model, t0, log, checks[best],
                         f"most exposed pig (its least obstructed arc is {least.describe()})")
    structures = _structures(scene, scale)
    if structures:
        def holds(box: tuple[int, int, int, int]) -> int:
            x, y, w, h = box
            return sum(1 for p in pigs if x - p.r <= p.x <= x + w + p.r
                       and y - p.r <= p.y <= y + h + p.r)
        box = max(structures, key=lambda b: (holds(b), b[2] * b[3]))
        if holds(box) > 0:
            x, y, w, h = box
            target = _Target(x + w / 2.0, y + h / 2.0, min(w, h) / 2.0, "structure", holds(box))
            why = (f"every pig is behind terrain: structure {box} holding {holds(box)} pig(s)")
            return _naive_at(sling, target, bird, model, t0, log, None, why)
    if best is not None:
        return _naive_at(sling, best, bird, model, t0, log, checks[best],
                         "most exposed pig (behind terrain, no structure holds pigs)")
    return _naive_at(sling, pigs[0], bird, model, t0, log, None,
                     "no pig within the launch model's reach")


def _naive_at(
    sling: tuple[int, int, int, int],
    target: _Target,
    bird: str | None,
    model: TrajectoryModel,
    t0: float,
    log: list[str],
    directs: list[_Direct] | None,
    why: str,
) -> ShotPlan:
    high = False
    if directs:
        high = min(directs, key=lambda d: (d.check.exposure, d.high)).high
    shot = naive.naive_shot(sling, target.point, bird=bird, high=high, model=model, nearest=True)
    tap_note = f", tap at {shot.tap_percent} %" if shot.tap_percent else ""
    reason = f"naive shot at {target.label()}: {why}; {shot.reason}{tap_note}"
    return _plan(sling, target, "naive", shot.release, shot.tap_ms, reason, t0, bird, log)


def _no_pig_fallback(
    scene: Any,
    sling: tuple[int, int, int, int],
    bird: str | None,
    model: TrajectoryModel,
    t0: float,
    log: list[str],
    nearest: bool,
) -> ShotPlan:
    scale = scene_scale(sling)
    structures = _structures(scene, scale)
    if structures:
        x, y, w, h = max(structures, key=lambda b: b[2] * b[3])
        target = _Target(x + w / 2.0, y + h / 2.0, min(w, h) / 2.0, "structure", 0)
        shot = naive.naive_shot(sling, target.point, bird=bird, model=model, nearest=nearest)
        reason = f"no pigs seen: naive shot at the largest structure {(x, y, w, h)}"
        return _plan(sling, target, "naive", shot.release, shot.tap_ms, reason, t0, bird, log)
    release = release_point(sling, naive.FALLBACK_ANGLE_DEG, nearest=nearest)
    width = float(getattr(scene, "width", 840) or 840)
    ground = getattr(scene, "ground_y", None)
    target = _Target(0.75 * width, float(ground if ground is not None else sling[1] + sling[3]),
                     1.0, "structure", 0)
    reason = "no pigs and no structures seen: 45° shot"
    return _plan(sling, target, "naive", release, 0, reason, t0, bird, log)


def _rebound(
    rep: np.ndarray,
    sling: tuple[int, int, int, int],
    targets: list[_Target],
    model: TrajectoryModel,
    t0: float,
    budget_s: float,
    edge: int,
    planner: Callable[..., Any] | None,
    log: list[str],
    bird: str | None,
) -> ShotPlan | None:
    if planner is None:
        try:
            from planner.rebound import plan_rebounds as planner
        except ImportError as exc:  # the rebound planner is not there: fall through to naive
            log.append(f"rebound planner unavailable ({exc})")
            return None
    origin = reference_point(sling)
    v_mid, g = planner_physics(sling, None, model)
    end = t0 + budget_s
    search_end = t0 + budget_s * (1.0 - RECHECK_SHARE)
    found: list[tuple[tuple[float, float], _Target]] = []
    for k, target in enumerate(targets):
        now = time.monotonic()
        if search_end - now < MIN_SEARCH_S:
            log.append(f"{target.label()}: rebound search skipped (time budget used)")
            continue
        # the planner may overrun its deadline a little (refinement): give it 90 % of the share
        deadline = now + 0.9 * (search_end - now) / (len(targets) - k)
        try:
            result = planner(rep, origin, target.point, v_mid, gravity=g,
                             restitution=REBOUND_RESTITUTION, friction=REBOUND_FRICTION,
                             edge=edge, deadline=deadline, target_type=_type_of(target),
                             **_planner_kwargs(planner))
        except ValueError as exc:  # PlanError: origin/target outside the representation, ...
            log.append(f"{target.label()}: rebound planner refused ({exc})")
            continue
        intervals = [(float(a), float(b)) for a, b in getattr(result, "intervals", ())]
        log.append(f"{target.label()}: rebound search v={v_mid:.1f} px/u, g={g:.0f} px/u², "
                   f"{getattr(result, 'expansions', '?')} expansions, "
                   f"{len(intervals)} interval(s) {_fmt(intervals)}")
        found.extend((iv, target) for iv in intervals if iv[1] >= iv[0])
    if not found:
        return None
    # Re-check at each angle's own speed: numeric flight of a 0.05° fan over the widest
    # intervals, one speed band at a time.
    found.sort(key=lambda f: (f[0][1] - f[0][0], f[1].kind == "pig"), reverse=True)
    confirmed: list[tuple[tuple[float, float], float, _Target, tuple[float, float]]] = []
    checker: _OwnSpeedCheck | None = None
    for iv, target in found[:RECHECK_MAX_INTERVALS]:
        # a hard bound: no re-check once the budget is spent (the widest planner interval,
        # unconfirmed, is then the best shot so far)
        if time.monotonic() >= end:
            log.append("no time left for the own-speed re-check of further intervals")
            break
        checker = checker or _OwnSpeedCheck(rep, sling, model, g)
        runs = checker.runs(target, iv, deadline=end)
        log.append(f"{target.label()}: interval {_fmt([iv])} at its own speeds (numeric "
                   f"flight): hits {_fmt([r for r, _ in runs])}")
        confirmed.extend((run, angle, target, iv) for run, angle in runs)
    if confirmed:
        run, angle, target, iv = max(
            confirmed, key=lambda c: (c[0][1] - c[0][0], c[2].kind == "pig"))
        note = (f"centre of the widest run [{run[0]:.2f}°, {run[1]:.2f}°] (actual) that hits at "
                f"its own launch speed, in the planner's interval [{iv[0]:.2f}°, {iv[1]:.2f}°]")
        chosen = run
    else:
        try:
            (iv, angle), target = _widest_flyable([f[0] for f in found]), None
        except LookupError:
            return None
        target = next(t for v, t in found if v == iv)
        note = (f"centre of the widest interval [{iv[0]:.2f}°, {iv[1]:.2f}°] (actual), NOT "
                f"confirmed at its own launch speed")
        chosen = iv
    launch = launch_angle_for_actual(angle)
    release = release_point(sling, launch, nearest=True)
    interval = (launch_angle_for_actual(chosen[0]), launch_angle_for_actual(chosen[1]))
    flown = actual_angle_for_launch(release_angle(sling, release))
    reason = (f"rebound at {target.label()}: direct path blocked; {note}; actual "
              f"{flown:.2f}°, launch {release_angle(sling, release):.2f}°, no tap (it would "
              f"change the planned path)")
    return _plan(sling, target, "rebound", release, 0, reason, t0, bird, log,
                 interval=(min(interval), max(interval)))


def _planner_kwargs(planner: Callable[..., Any]) -> dict[str, Any]:
    """Extra arguments for the real rebound planner: its refinement flies each angle at the
    launch model's own table speed (``v_mid`` is the speed of table entry MID_SPEED_INDEX), as
    the game and the simulator launch. Stand-in planners (tests) get none."""
    from planner.rebound import SearchParams, plan_rebounds

    if planner is not plan_rebounds:
        return {}
    return {"params": SearchParams(speed_ref=SPEEDS[MID_SPEED_INDEX])}


def _type_of(target: _Target) -> int:
    return Cell.TNT if target.kind == "tnt" else Cell.PIG


class _OwnSpeedCheck:
    """Numeric flight (:func:`planner.flight.fly_fan`, the planner's bounce model) of actual
    angles at the launch model's own speed for each angle, grouped by speed band."""

    def __init__(self, rep: np.ndarray, sling: tuple[int, int, int, int],
                 model: TrajectoryModel, gravity: float) -> None:
        from planner.flight import PixelScene

        self.scene = PixelScene.from_representation(rep)
        self.sling, self.model, self.gravity = sling, model, gravity
        self.origin = reference_point(sling)

    def runs(self, target: _Target, iv: tuple[float, float], deadline: float | None = None
             ) -> list[tuple[tuple[float, float], float]]:
        """Hitting runs (lo, hi), actual degrees, near ``iv``; the centre sample of each.

        Past ``deadline`` (a ``time.monotonic()`` value) the remaining speed bands are not
        flown (their angles count as misses)."""
        from planner.flight import fly_fan
        from planner.refine import target_mask

        step = RECHECK_STEP_DEG
        lo = math.floor((iv[0] - RECHECK_MARGIN_DEG) / step)
        hi = math.ceil((iv[1] + RECHECK_MARGIN_DEG) / step)
        angles = np.arange(max(lo, int(-89 / step)), min(hi, int(89 / step)) + 1) * step
        if angles.size == 0:
            return []
        flyable = np.array([is_flyable(a) for a in angles])
        speeds = np.array([planner_physics(self.sling, a, self.model)[0] for a in angles])
        mask = target_mask(self.scene, target.point, _type_of(target))
        hit = np.zeros(angles.size, bool)
        # the band holding the interval's centre first: it matters most when time runs out
        bands = sorted(np.unique(speeds[flyable]),
                       key=lambda v: abs(float(np.mean(angles[speeds == v])) - 0.5 * sum(iv)))
        for v in bands:
            if deadline is not None and time.monotonic() >= deadline:
                break
            sel = flyable & (speeds == v)
            res = fly_fan(self.scene, self.origin, angles[sel], float(v), self.gravity,
                          REBOUND_RESTITUTION, REBOUND_FRICTION, mask)
            hit[np.nonzero(sel)[0]] = res.hit
        out = []
        k = 0
        while k < angles.size:
            if not hit[k]:
                k += 1
                continue
            j = k
            while j + 1 < angles.size and hit[j + 1]:
                j += 1
            mid = (k + j) // 2
            out.append(((float(angles[k] - step / 2), float(angles[j] + step / 2)),
                        float(angles[mid])))
            k = j + 1
        return out
