"""The qualitative rebound planner of *Behind The Corner* (Haase & Wolter, QR 2021).

:func:`plan_rebounds` finds the launch-angle intervals from which a bird reaches a target,
possibly after rebounds, in a zone representation (:class:`planner.zones.ZoneGrid`):

1. **Heuristic** (Section 3.5 step 1): shortest zone paths from the target
   (:func:`planner.heuristic.distance_field`).
2. **Qualitative simulation** (Section 3.3, step 2): best-first search over states
   ⟨Z, T, E, M, Θ, V⟩ — zone, last turn point, entry edge, motion FLY/BOUNCE/SLIDE, the interval
   of angles at the turn point that lead into Z, the speed at the turn point — with the
   transition rules of Figure 1 and Algorithm 1 (high and low parabolas) for the angles.
3. **Goal test**: the entered zone holds the target's type, lies within 10 + e px of the target
   point and no obstacle pixel lies on the straight (Bresenham) line between them.
4. **Launch intervals**: every turn point keeps a sampled map from the launch angle at the
   origin to the angle leaving it, so the angles that reach the goal are propagated back through
   all turn points to the launch (``backpropagate=False`` reproduces the paper's/authors'
   extraction: the launch angles that reach the first bounce).
5. **Refinement** (optional, on by default): :mod:`planner.refine` flies a dense fan of launch
   angles (0.05°) numerically around every qualitative interval and keeps those that really hit.

Where each step lives: the zones :mod:`planner.zones`, step 1 :mod:`planner.heuristic` and
:mod:`planner.space`, Algorithm 1 :mod:`planner.intervals`, the turn points and step 4
:mod:`planner.turns`, the transitions FLY/BOUNCE/SLIDE :mod:`planner.transitions`, the
best-first search :mod:`planner.search`, the tunables :mod:`planner.params`; this module
checks the input, wires them together and returns a :class:`PlanResult`.

Work is bounded by counts (expansions, ``SearchParams.patience``, angles flown by the
refinement), so the same input gives the same result whatever the machine's load; a
``deadline`` is only a safety net (``PlanResult.deadline_hit`` says when it cut the work).

SLIDE, which the paper leaves unspecified, is defined here as: a bounce whose rebound would lift
the bird less than ``slide_hop`` px (or leaves it within ``slide_deg`` of the surface) becomes
a SLIDE along the surface tangent; a sliding bird moves one zone per step along the tangent,
its speed changed by the slope (v² += 2·e·(−g·t_y − μ·g·n_y), μ = friction as a Coulomb
coefficient); it keeps sliding while the zone ahead is free and supported by a solid zone on the
surface side, starts to FLY (a new turn point, direction = the tangent ± ``slide_spread_deg``)
where the support ends, and BOUNCEs when the zone ahead is solid with a different surface.

Frames: positions in **image pixels (y down)**; physics relative to the turn point with
**y up**; angles in **degrees counter-clockwise from +x, y up**. Leftward parabolas are flown
in a mirrored frame (x → −x) so that the ballistic formulas only see x > 0. Sling and bird
pixels count as free space (the launch point sits on them). Deterministic: no randomness,
no dependence on object identities or hash order.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from game.cells import Cell
from planner.defaults import MAX_EXPANSIONS
from planner.flight import PixelScene
from planner.intervals import merge_intervals
from planner.params import SearchParams
from planner.refine import MARGIN_DEG, refine_intervals
from planner.search import SearchOutcome, Solution, StopReason, run_search
from planner.space import ZoneSpace
from planner.transitions import Transitions
from planner.zones import ZoneGrid, check_representation

__all__ = ["MAX_EXPANSIONS", "PlanError", "PlanResult", "SearchParams", "Solution",
           "plan_rebounds"]


class PlanError(ValueError):
    """Bad planner input (origin/target outside the scene, non-positive velocity …)."""


@dataclass(frozen=True)
class PlanResult:
    """What :func:`plan_rebounds` found.

    ``intervals``: merged launch intervals, tuple of (lo_deg, hi_deg), lo < hi (the refined
    ones when refinement ran, else the qualitative ones). ``qualitative_intervals``: the merged
    intervals of the qualitative search alone. ``solutions``: the goal paths in the order found.
    ``expansions``: states expanded; ``first_solution_expansions``: expansions when the first
    goal was found (None if none); ``stop``: why the search stopped ("exhausted", "patience",
    "max_expansions" or "deadline"); ``refine_angles``: launch angles the refinement flew;
    ``deadline_hit``: the safety-net deadline cut the search or the refinement (the result
    then depends on the machine's speed). ``seconds``: total wall time; ``setup_seconds``: zone
    grid and heuristic; ``refine_seconds``: the numeric stage. ``visited``: (N, 2) int32 image
    px centres of the expanded zones (for overlays), ``edge``: the zone edge length used.
    """

    intervals: tuple[tuple[float, float], ...]
    solutions: tuple[Solution, ...]
    expansions: int
    seconds: float
    qualitative_intervals: tuple[tuple[float, float], ...] = ()
    first_solution_expansions: int | None = None
    setup_seconds: float = 0.0
    refine_seconds: float = 0.0
    edge: int = 8
    stop: StopReason = "exhausted"
    refine_angles: int = 0
    deadline_hit: bool = False
    visited: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int32),
                                repr=False, compare=False)

    def __post_init__(self) -> None:
        for lo, hi in self.intervals:
            if not lo < hi:
                raise ValueError(f"intervals must have lo < hi, got {(lo, hi)}")

    def to_json(self) -> dict[str, object]:
        """The ``cornershot plan --json`` object (angles rounded to 0.001°, px to 0.1)."""
        return {
            "intervals": [[round(lo, 3), round(hi, 3)] for lo, hi in self.intervals],
            "solutions": [
                {"interval": [round(s.interval[0], 3), round(s.interval[1], 3)],
                 "turn_points": [[round(x, 1), round(y, 1)] for x, y in s.turn_points],
                 "motions": list(s.motions),
                 "expansions": s.expansions}
                for s in self.solutions
            ],
            "expansions": self.expansions,
            "stop": self.stop,
            "refine_angles": self.refine_angles,
            "deadline_hit": self.deadline_hit,
            "seconds": round(self.seconds, 4),
        }


def plan_rebounds(
    representation: np.ndarray,
    origin: tuple[float, float],
    target: tuple[float, float],
    velocity: float,
    gravity: float = 9.81,
    restitution: float = 0.4,
    friction: float = 0.4,
    edge: int = 8,
    max_expansions: int = MAX_EXPANSIONS,
    deadline: float | None = None,
    target_type: int = Cell.PIG,
    *,
    refine: bool = True,
    params: SearchParams | None = None,
) -> PlanResult:
    """Launch-angle intervals (deg CCW from +x, y up) from ``origin`` that hit ``target``.

    ``representation``: (H, W, 3) uint8 type/normal image (see :mod:`planner.zones`);
    ``origin``/``target``: image px (y down); ``velocity`` and ``gravity`` in consistent units
    (only v²/g, in px, matters; with the default ``params.speed_ref`` the refinement flies each
    angle at the AIBirds table's speed for it, ``velocity`` being that of table speed 2.763);
    ``edge``: zone edge length in px; ``max_expansions``: the search's work bound;
    ``deadline``: a ``time.monotonic()`` value after which the search and the refinement stop
    and return what they have — a safety net, never reached in normal use (see
    ``PlanResult.deadline_hit``); ``refine``: run the numeric refinement of
    :mod:`planner.refine` on the qualitative intervals (``False`` = the qualitative search
    alone); ``params``: :class:`SearchParams` (default: the benchmarked model).
    Deterministic for a given input when the deadline is not hit.
    """
    t_start = time.monotonic()
    rep = check_representation(representation)
    _check_inputs(rep, origin, target, velocity, gravity, restitution, friction, max_expansions)
    params = params or SearchParams()
    ox, oy = float(origin[0]), float(origin[1])
    tx, ty = float(target[0]), float(target[1])
    e = int(edge)
    # Grid anchored so the launch point is a zone centre: the zones depend on the scene
    # relative to the launch point, not on where the scene sits in the image.
    anchor = (int(math.floor(ox - e / 2.0 + 0.5)), int(math.floor(oy - e / 2.0 + 0.5)))
    grid = ZoneGrid(rep, e, anchor=anchor, solid_fraction=params.solid_fraction)
    space = ZoneSpace(grid, (tx, ty), int(target_type), params.goal_radius)
    moves = Transitions(space, velocity, gravity, restitution, friction, params)
    t_setup = time.monotonic() - t_start
    found = run_search(moves, (ox, oy), int(max_expansions), deadline)
    qual = _qualitative(found.solutions)
    intervals, sols = qual, found.solutions
    t_ref, n_angles, ref_deadline = 0.0, 0, False
    if refine and sols:
        t0 = time.monotonic()
        intervals, sols, n_angles, ref_deadline = _refine(
            rep, (ox, oy), (tx, ty), velocity, gravity, restitution, friction, int(target_type),
            sols, params, deadline)
        t_ref = time.monotonic() - t0
    return PlanResult(
        intervals=tuple(iv for iv in intervals if iv[1] > iv[0]),
        solutions=sols,
        expansions=found.expansions,
        seconds=time.monotonic() - t_start,
        qualitative_intervals=tuple(iv for iv in qual if iv[1] > iv[0]),
        first_solution_expansions=found.first_solution,
        setup_seconds=t_setup,
        refine_seconds=t_ref,
        edge=e,
        stop=found.stop,
        refine_angles=n_angles,
        deadline_hit=found.stop == "deadline" or ref_deadline,
        visited=_visited_px(grid, found),
    )


def _check_inputs(rep: np.ndarray, origin: tuple[float, float], target: tuple[float, float],
                  velocity: float, gravity: float, restitution: float, friction: float,
                  max_expansions: int) -> None:
    """Raise :class:`PlanError` saying what was expected and what came."""
    h, w = rep.shape[:2]
    ox, oy = float(origin[0]), float(origin[1])
    tx, ty = float(target[0]), float(target[1])
    if not (0 <= ox < w and 0 <= oy < h):
        raise PlanError(f"origin {origin} outside the {w}x{h} representation")
    if not (0 <= tx < w and 0 <= ty < h):
        raise PlanError(f"target {target} outside the {w}x{h} representation")
    if not velocity > 0 or not gravity > 0:
        raise PlanError(f"velocity and gravity must be > 0, got {velocity}, {gravity}")
    if not (0 <= restitution <= 1 and 0 <= friction <= 1):
        raise PlanError(f"restitution and friction must be in [0, 1], got {restitution}, "
                        f"{friction}")
    if max_expansions < 0:
        raise PlanError(f"max_expansions must be >= 0, got {max_expansions}")


def _qualitative(sols: tuple[Solution, ...]) -> tuple[tuple[float, float], ...]:
    """The merged launch intervals of the search's solutions."""
    qual = merge_intervals([s.interval for s in sols if s.interval[1] > s.interval[0]])
    if not qual:
        # zero-width solutions (a sliding path) still say where to look
        qual = merge_intervals([(s.interval[0] - 0.01, s.interval[1] + 0.01) for s in sols])
    return qual


def _refine(rep: np.ndarray, origin: tuple[float, float], target: tuple[float, float],
            velocity: float, gravity: float, restitution: float, friction: float,
            target_type: int, sols: tuple[Solution, ...], params: SearchParams,
            deadline: float | None
            ) -> tuple[tuple[tuple[float, float], ...], tuple[Solution, ...], int, bool]:
    """The numeric refinement around the solutions' intervals: (merged refined intervals,
    the solutions with the refined pieces near each, angles flown, deadline hit)."""
    cands = merge_intervals([s.interval for s in sols], gap=2 * MARGIN_DEG)
    ref = refine_intervals(rep, origin, target, velocity, gravity, restitution, friction,
                           target_type, cands, margin_deg=MARGIN_DEG,
                           max_angles=params.max_refine_angles, deadline=deadline,
                           scene=PixelScene.from_representation(
                               rep, bird_radius=params.bird_radius),
                           core_deg=params.core_deg, speed_ref=params.speed_ref)
    merged = merge_intervals(ref.intervals)
    out = []
    for s in sols:
        lo, hi = s.interval
        near = tuple(iv for iv in merged
                     if iv[1] >= lo - MARGIN_DEG and iv[0] <= hi + MARGIN_DEG)
        out.append(replace(s, refined=near))
    return merged, tuple(out), ref.angles, ref.deadline_hit


def _visited_px(grid: ZoneGrid, found: SearchOutcome) -> np.ndarray:
    """(N, 2) int32 image px centres of the expanded zones, in expansion order."""
    vis = np.array([grid.centre(r, c) for r, c in found.visited], np.float64).reshape(-1, 2)
    return np.rint(vis).astype(np.int32)
