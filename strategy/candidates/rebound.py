"""Rebound shots: the rebound planner's intervals, re-flown at each angle's own launch speed.

The planner (:func:`planner.rebound.plan_rebounds`) searches each target, most exposed first,
within the time budget (each search gets an equal share of what is left, via its ``deadline``;
:data:`RECHECK_SHARE` of the budget is kept for the re-check). It flies the game's launch model
as :func:`strategy.launch_physics.planner_flight` gives it — origin, speed, gravity and the speed
of each direction (the 2014 table; Science Birds' speed past its rest point) — so its intervals
are those of the game being played. The widest intervals are then re-flown numerically at each
angle's own speed (:mod:`strategy.own_speed`, a :data:`RECHECK_STEP_DEG` lattice over each
interval widened by :data:`RECHECK_MARGIN_DEG`, at most :data:`RECHECK_MAX_INTERVALS`), and the
shot is the centre of the widest run that still hits — or, when no time is left for the
re-check or nothing hits there, the centre of the widest planner interval, marked "NOT
confirmed". No tap on rebound shots: a tap would change the planned path.

Angles: the planner's intervals are **actual** flight directions at the planner's origin
(degrees CCW from +x, y up); the plan's ``interval_deg`` and ``launch_angle_deg`` are launch
angles (:meth:`strategy.launch_physics.PlannerFlight.to_launch`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from game.plan import ShotPlan
from planner.flight import PixelScene
from planner.rebound import PlanError, SearchParams, plan_rebounds
from planner.refine import target_mask
from strategy.aim import Aim
from strategy.launch_physics import PlannerFlight, planner_flight
from strategy.own_speed import REBOUND_FRICTION, REBOUND_RESTITUTION, hit_runs, own_speed_hits
from strategy.targets import Target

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

Interval = tuple[float, float]


class PlanOutcome(Protocol):
    """What the strategy reads of a rebound search (:class:`planner.rebound.PlanResult`)."""

    @property
    def intervals(self) -> Sequence[Interval]: ...

    @property
    def expansions(self) -> int: ...

    @property
    def qualitative_intervals(self) -> Sequence[Interval]: ...


class ReboundPlanner(Protocol):
    """:func:`planner.rebound.plan_rebounds`, or a stand-in with its signature (tests)."""

    def __call__(self, representation: np.ndarray, origin: tuple[float, float],
                 target: tuple[float, float], velocity: float, /, *, gravity: float,
                 restitution: float, friction: float, edge: int, deadline: float | None,
                 target_type: int, params: SearchParams) -> PlanOutcome: ...


@dataclass(frozen=True)
class _Found:
    interval: Interval  # actual degrees, from the planner
    target: Target


def _fmt(intervals: Sequence[Interval]) -> str:
    return "[" + ", ".join(f"[{a:.2f}, {b:.2f}]" for a, b in intervals) + "]"


def rebound_plan(
    aim: Aim,
    representation: np.ndarray,
    targets: list[Target],
    budget_s: float,
    edge: int,
    planner: ReboundPlanner = plan_rebounds,
) -> ShotPlan | None:
    """The rebound shot at the first of ``targets`` (most exposed first) that the planner
    reaches, or None; every search and re-check is one line of ``aim.log``."""
    found = _search(aim, representation, targets, budget_s, edge, planner)
    if not found:
        return None
    flight = planner_flight(aim.model, aim.sling)
    found.sort(key=lambda f: (f.interval[1] - f.interval[0], f.target.kind == "pig"),
               reverse=True)
    confirmed = _recheck(aim, flight, representation, found[:RECHECK_MAX_INTERVALS],
                         aim.t0 + budget_s)
    if confirmed:
        run, angle, target, iv = max(
            confirmed, key=lambda c: (c[0][1] - c[0][0], c[2].kind == "pig"))
        note = (f"centre of the widest run [{run[0]:.2f}°, {run[1]:.2f}°] (actual) that hits at "
                f"its own launch speed, in the planner's interval [{iv[0]:.2f}°, {iv[1]:.2f}°]")
        chosen = run
    else:
        widest = _widest_flyable(flight, found)
        if widest is None:
            return None
        (iv, angle), target = widest
        note = (f"centre of the widest interval [{iv[0]:.2f}°, {iv[1]:.2f}°] (actual), NOT "
                f"confirmed at its own launch speed")
        chosen = iv
    release = flight.release(flight.to_launch(angle))
    launch = (flight.to_launch(chosen[0]), flight.to_launch(chosen[1]))
    shot = aim.model.release_angle(aim.sling, release)
    reason = (f"rebound at {target.label()}: direct path blocked; {note}; actual "
              f"{flight.to_actual(shot):.2f}°, launch {shot:.2f}°, no tap (it would "
              f"change the planned path)")
    return aim.plan(target, "rebound", release, reason, interval=(min(launch), max(launch)))


#: The physics policy's deadline for a rebound search: generous, a safety net only — the search
#: is bounded by work (the planner's ``max_expansions`` and ``max_refine_angles``).
SAFETY_DEADLINE_S = 30.0


def rebound_intervals(aim: Aim, representation: np.ndarray, targets: list[Target], *,
                      edge: int = 8, planner: ReboundPlanner = plan_rebounds,
                      core_deg: float | None = None, qualitative: bool = False
                      ) -> list[tuple[Interval, Target]]:
    """Every interval (actual degrees, CCW, y up) the planner finds at each of ``targets``,
    bounded by the planner's work limits (the deadline only a safety net); the searches are
    lines of ``aim.log``. ``core_deg`` the refinement's robust core (None: the planner's
    default); ``qualitative``: where the refinement keeps nothing, the qualitative search's
    intervals (where to look, for a caller that tries them in a simulator)."""
    found = _search(aim, representation, targets, SAFETY_DEADLINE_S * max(1, len(targets)),
                    edge, planner, core_deg=core_deg, qualitative=qualitative)
    return [(f.interval, f.target) for f in found]


def _search(aim: Aim, rep: np.ndarray, targets: list[Target], budget_s: float, edge: int,
            planner: ReboundPlanner, *, core_deg: float | None = None,
            qualitative: bool = False) -> list[_Found]:
    """The planner's intervals for each target, each search within its share of the budget."""
    flight = planner_flight(aim.model, aim.sling)
    origin, v_mid, g = flight.origin, flight.velocity, flight.gravity
    params = flight.params() if core_deg is None else flight.params(core_deg=core_deg)
    search_end = aim.t0 + budget_s * (1.0 - RECHECK_SHARE)
    found: list[_Found] = []
    for k, target in enumerate(targets):
        now = time.monotonic()
        if search_end - now < MIN_SEARCH_S:
            aim.note(f"{target.label()}: rebound search skipped (time budget used)")
            continue
        # the planner may overrun its deadline a little (refinement): give it 90 % of the share
        deadline = now + 0.9 * (search_end - now) / (len(targets) - k)
        try:
            result = planner(rep, origin, target.point, v_mid, gravity=g,
                             restitution=REBOUND_RESTITUTION, friction=REBOUND_FRICTION,
                             edge=edge, deadline=deadline, target_type=target.cell,
                             params=params)
        except PlanError as exc:  # origin or target outside the representation, ...
            aim.note(f"{target.label()}: rebound planner refused ({exc})")
            continue
        intervals = [(float(a), float(b)) for a, b in result.intervals]
        if qualitative and not intervals:
            intervals = [(float(a), float(b)) for a, b in result.qualitative_intervals]
            if intervals:
                aim.note(f"{target.label()}: refinement kept nothing; the qualitative "
                         f"intervals {_fmt(intervals)} are tried")
        aim.note(f"{target.label()}: rebound search ({aim.model.name}) v={v_mid:.1f}, "
                 f"g={g:.0f} (px per time unit), "
                 f"{result.expansions} expansions, {len(intervals)} interval(s) "
                 f"{_fmt(intervals)}")
        found.extend(_Found(iv, target) for iv in intervals if iv[1] >= iv[0])
    return found


def _recheck(aim: Aim, flight: PlannerFlight, rep: np.ndarray, found: list[_Found], end: float
             ) -> list[tuple[Interval, float, Target, Interval]]:
    """Runs that hit at their own speeds: (run, its centre angle, target, planner interval).

    A hard bound: no interval is re-flown once the budget is spent (``end``, a
    ``time.monotonic()`` value); each costs at most its lattice's count of numeric flights."""
    pixels: PixelScene | None = None
    out: list[tuple[Interval, float, Target, Interval]] = []
    step = RECHECK_STEP_DEG
    for f in found:
        if time.monotonic() >= end:
            aim.note("no time left for the own-speed re-check of further intervals")
            break
        pixels = pixels or PixelScene.from_representation(rep)
        lo = math.floor((f.interval[0] - RECHECK_MARGIN_DEG) / step)
        hi = math.ceil((f.interval[1] + RECHECK_MARGIN_DEG) / step)
        angles = np.arange(max(lo, int(-89 / step)), min(hi, int(89 / step)) + 1) * step
        mask = target_mask(pixels, f.target.point, f.target.cell)
        runs = hit_runs(angles, own_speed_hits(pixels, flight, angles, mask), step)
        aim.note(f"{f.target.label()}: interval {_fmt([f.interval])} at its own speeds "
                 f"(numeric flight): hits {_fmt([(r.lo, r.hi) for r in runs])}")
        out.extend(((r.lo, r.hi), r.centre, f.target, f.interval) for r in runs)
    return out


def _centre_flyable(flight: PlannerFlight, lo: float, hi: float) -> float | None:
    """The flyable actual angle (degrees) nearest the interval's centre, inside it, or None."""
    centre = 0.5 * (lo + hi)
    if flight.flyable(centre):
        return centre
    half = 0.5 * (hi - lo)
    for k in range(1, 2001):
        d = k * 0.005
        if d > half:
            break
        for a in (centre - d, centre + d):
            if flight.flyable(a):
                return a
    return None


def _widest_flyable(flight: PlannerFlight, found: list[_Found]
                    ) -> tuple[tuple[Interval, float], Target] | None:
    """The widest planner interval holding a flyable angle, that angle, and its target."""
    for f in sorted(found, key=lambda f: f.interval[1] - f.interval[0], reverse=True):
        angle = _centre_flyable(flight, *f.interval)
        if angle is not None:
            return (f.interval, angle), f.target
    return None
