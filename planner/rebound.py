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

import bisect
import heapq
import math
import time
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from game.cells import FLIGHT_FREE, Cell
from planner.heuristic import distance_field, line_pixels
from planner.zones import ZoneGrid, check_representation


class Motion(IntEnum):
    """Type of motion M of a qualitative state."""

    FLY = 0
    BOUNCE = 1
    SLIDE = 2


# Zone edges (image space): the neighbour through BOTTOM is one zone further down the image.
LEFT, BOTTOM, RIGHT, TOP = 0, 1, 2, 3
_STEP = {LEFT: (0, -1), BOTTOM: (1, 0), RIGHT: (0, 1), TOP: (-1, 0)}
_OPP = {LEFT: RIGHT, RIGHT: LEFT, TOP: BOTTOM, BOTTOM: TOP}
#: unit normal (y up) of an edge, pointing out of the zone through it
_OUT = {LEFT: (-1.0, 0.0), RIGHT: (1.0, 0.0), TOP: (0.0, 1.0), BOTTOM: (0.0, -1.0)}
_EPS = 1e-3
_SAMPLES = 9  # launch-angle samples of a turn point's map


class PlanError(ValueError):
    """Bad planner input (origin/target outside the scene, non-positive velocity …)."""


@dataclass(frozen=True)
class Solution:
    """One goal path of the qualitative search.

    ``interval`` (lo_deg, hi_deg): launch angles (deg CCW from +x, y up) of this path.
    ``turn_points``: the rebound/slide points in image px (y down), origin and target excluded.
    ``expansions``: the expansion count when it was found. ``motions``: the motion of each
    turn ("BOUNCE"/"SLIDE"). ``refined``: the sub-intervals the numeric refinement confirmed
    near it (empty without refinement).
    """

    interval: tuple[float, float]
    turn_points: tuple[tuple[float, float], ...]
    expansions: int
    motions: tuple[str, ...] = ()
    refined: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        lo, hi = self.interval
        if not lo <= hi:
            raise ValueError(f"solution interval must have lo <= hi, got {self.interval}")


@dataclass(frozen=True)
class PlanResult:
    """What :func:`plan_rebounds` found.

    ``intervals``: merged launch intervals, tuple of (lo_deg, hi_deg), lo < hi (the refined
    ones when refinement ran, else the qualitative ones). ``qualitative_intervals``: the merged
    intervals of the qualitative search alone. ``solutions``: the goal paths in the order found.
    ``expansions``: states expanded; ``first_solution_expansions``: expansions when the first
    goal was found (None if none); ``seconds``: total wall time; ``setup_seconds``: zone grid and
    heuristic; ``refine_seconds``: the numeric stage. ``visited``: (N, 2) int32 image px centres
    of the expanded zones (for overlays), ``edge``: the zone edge length used.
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
    visited: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int32),
                                repr=False, compare=False)

    def __post_init__(self) -> None:
        for lo, hi in self.intervals:
            if not lo < hi:
                raise ValueError(f"intervals must have lo < hi, got {(lo, hi)}")

    def to_json(self) -> dict:
        """The ``cornershot plan --json`` object."""
        return {
            "intervals": [[round(lo, 3), round(hi, 3)] for lo, hi in self.intervals],
            "solutions": [
                {"interval": [round(s.interval[0], 3), round(s.interval[1], 3)],
                 "turn_points": [[round(x, 1), round(y, 1)] for x, y in s.turn_points],
                 "expansions": s.expansions}
                for s in self.solutions
            ],
            "expansions": self.expansions,
            "seconds": round(self.seconds, 4),
        }


def merge_intervals(
    intervals: list[tuple[float, float]] | tuple[tuple[float, float], ...], gap: float = 0.0
) -> tuple[tuple[float, float], ...]:
    """Sort and merge intervals that overlap or are at most ``gap`` apart.

    >>> merge_intervals([(3, 4), (1, 2), (1.5, 2.5), (4.05, 5)], gap=0.1)
    ((1.0, 2.5), (3.0, 5.0))
    """
    out: list[list[float]] = []
    for lo, hi in sorted((float(a), float(b)) for a, b in intervals if b >= a):
        if out and lo <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return tuple((a, b) for a, b in out)


# --------------------------------------------------------------------------- turn points
class _Turn:
    """A turn point T: where a parabola starts (the launch point, a bounce, a slide's end).

    ``launch`` (K floats, ascending) launch angles at the origin (deg) and ``angle`` (K floats)
    the angle (deg, mirrored frame of this turn) leaving T for each: a sampled forward map
    launch → angle, linear between samples. ``collapsed`` turns (after a SLIDE) have no such
    map: every launch angle of the domain leaves them in the whole range of ``angle``.
    Plain Python floats: K is 9, where numpy's per-call overhead would dominate.
    """

    __slots__ = ("x", "y", "speed", "sign", "launch", "angle", "collapsed", "parent",
                 "motion", "serial", "bounces")

    def __init__(self, x, y, speed, sign, launch, angle, collapsed, parent, motion, serial):
        self.x, self.y, self.speed, self.sign = float(x), float(y), float(speed), int(sign)
        self.launch = [float(v) for v in launch]
        self.angle = [float(v) for v in angle]
        self.collapsed, self.parent, self.motion, self.serial = collapsed, parent, motion, serial
        self.bounces = 0 if parent is None else parent.bounces + 1

    def domain(self) -> tuple[float, float]:
        return (self.launch[0], self.launch[-1])

    def forward(self, launch: float) -> float:
        """The angle leaving T for one launch angle (clamped to the sampled domain)."""
        ls, ms = self.launch, self.angle
        if launch <= ls[0]:
            return ms[0]
        if launch >= ls[-1]:
            return ms[-1]
        i = bisect.bisect_right(ls, launch) - 1
        l0, l1 = ls[i], ls[i + 1]
        if l1 <= l0:
            return ms[i]
        return ms[i] + (launch - l0) / (l1 - l0) * (ms[i + 1] - ms[i])

    def preimage(self, lo: float, hi: float) -> list[tuple[float, float]]:
        """Launch intervals whose angle at this turn lies in [lo, hi] (piecewise linear)."""
        ms = self.angle
        if self.collapsed:
            if hi >= min(ms) and lo <= max(ms):
                return [self.domain()]
            return []
        ls = self.launch
        out: list[tuple[float, float]] = []
        for i in range(len(ls) - 1):
            m0, m1, l0, l1 = ms[i], ms[i + 1], ls[i], ls[i + 1]
            if m1 == m0:
                if lo <= m0 <= hi:
                    piece = (l0, l1)
                else:
                    continue
            else:
                ta, tb = (lo - m0) / (m1 - m0), (hi - m0) / (m1 - m0)
                if ta > tb:
                    ta, tb = tb, ta
                ta, tb = max(ta, 0.0), min(tb, 1.0)
                if ta > tb:
                    continue
                piece = (l0 + ta * (l1 - l0), l0 + tb * (l1 - l0))
            if out and piece[0] <= out[-1][1] + 1e-9:
                out[-1] = (out[-1][0], max(out[-1][1], piece[1]))
            else:
                out.append(piece)
        return out


def _launch_of(turn: _Turn, lo: float, hi: float, backpropagate: bool) -> list[tuple[float, float]]:
    """Launch intervals of a state at ``turn`` with angles [lo, hi] there."""
    if backpropagate:
        return turn.preimage(lo, hi)
    # Authors' extraction: the launch angles that reach the first turn point (or the goal).
    first = turn
    while first.parent is not None and first.parent.parent is not None:
        first = first.parent
    if first.parent is None:  # no rebound at all
        return turn.preimage(lo, hi)
    return [first.domain()]


# --------------------------------------------------------------------------- Algorithm 1
def _cur(x: float, th: float, v2: float, g: float) -> float:
    """Eq. (3) for one angle (scalar twin of ballistics.angle_at_x, for the hot path)."""
    t = math.radians(th)
    c = math.cos(t)
    return math.degrees(math.atan(math.tan(t) - g * x / (v2 * c * c)))


def gravity_intervals(
    xa: np.ndarray, ya: np.ndarray, xb: np.ndarray, yb: np.ndarray, speed: np.ndarray,
    g: float, lo0: np.ndarray, hi0: np.ndarray, plo: np.ndarray, phi: np.ndarray,
    split: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1, vectorised over N edge crossings: launch angles at the turn point (deg,
    mirrored frame, |θ| < 90) whose parabola reaches the edge with vertices (xa, ya), (xb, yb)
    (px relative to the turn point, y up, x > 0), intersected with [lo0, hi0], whose direction
    at the edge lies in [plo, phi].

    For each of the low and the high parabolas: the angles hitting the two vertices (eq. 1;
    the apex angle for a vertex out of reach), intersected with the state's interval; the
    current angles at the vertices (eq. 3) are intersected with the possible directions and,
    if that clipped them, the launch bounds are recomputed from the clipped directions (eq. 2).
    Returns (lo, hi), each (N, 2) float64 — column 0 low, column 1 high parabolas, NaN where
    empty; with ``split=False`` (the paper's "united without regarding space between") or
    when they overlap, the hull is in column 0.
    """
    v2 = speed * speed
    n = xa.shape[0]
    out_lo = np.full((n, 2), np.nan)
    out_hi = np.full((n, 2), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        da = v2 * v2 - g * (g * xa * xa + 2.0 * ya * v2)
        db = v2 * v2 - g * (g * xb * xb + 2.0 * yb * v2)
        ra = np.sqrt(np.maximum(da, 0.0))
        rb = np.sqrt(np.maximum(db, 0.0))
        apex_a = np.degrees(np.arctan(v2 / (g * xa)))
        apex_b = np.degrees(np.arctan(v2 / (g * xb)))
        reach = (da >= 0) | (db >= 0)
        clip_rows = np.nonzero((plo > -90.0) | (phi < 90.0))[0]
        for k, sgn in enumerate((-1.0, 1.0)):
            a = np.where(da >= 0, np.degrees(np.arctan((v2 + sgn * ra) / (g * xa))), apex_a)
            b = np.where(db >= 0, np.degrees(np.arctan((v2 + sgn * rb) / (g * xb))), apex_b)
            lo = np.maximum(np.minimum(a, b), lo0)
            hi = np.minimum(np.maximum(a, b), hi0)
            valid = reach & (lo <= hi)
            rows = clip_rows[valid[clip_rows]]
            if rows.size:
                lo_c, hi_c, ok = _clip_directions(xa[rows], xb[rows], v2[rows], g, lo[rows],
                                                  hi[rows], plo[rows], phi[rows])
                lo[rows], hi[rows] = lo_c, hi_c
                valid[rows] = ok
            out_lo[:, k] = np.where(valid, lo, np.nan)
            out_hi[:, k] = np.where(valid, hi, np.nan)
    both = ~np.isnan(out_lo[:, 0]) & ~np.isnan(out_lo[:, 1])
    join = both & ((not split) | (out_hi[:, 0] >= out_lo[:, 1]))
    if join.any():
        out_lo[join, 0] = np.minimum(out_lo[join, 0], out_lo[join, 1])
        out_hi[join, 0] = np.maximum(out_hi[join, 0], out_hi[join, 1])
        out_lo[join, 1] = np.nan
        out_hi[join, 1] = np.nan
    return out_lo, out_hi


def _cur_v(x: np.ndarray, th: np.ndarray, v2: np.ndarray, g: float) -> np.ndarray:
    t = np.radians(th)
    c = np.cos(t)
    return np.degrees(np.arctan(np.tan(t) - g * x / (v2 * c * c)))


def _clip_directions(xa, xb, v2, g, lo, hi, plo, phi):
    """Steps 8–11 of Algorithm 1 for rows whose possible directions are limited."""
    curs = np.stack([_cur_v(xa, lo, v2, g), _cur_v(xa, hi, v2, g),
                     _cur_v(xb, lo, v2, g), _cur_v(xb, hi, v2, g)], axis=1)
    clo, chi = curs.min(axis=1), curs.max(axis=1)
    ok = ~((chi < plo) | (clo > phi))
    need = ok & ((clo < plo) | (chi > phi))
    if need.any():
        cands = [lo, hi]
        for bound in (plo, phi):
            tb = np.tan(np.radians(bound))
            for x in (xa, xb):
                disc = v2 * v2 - 4.0 * g * x * (g * x + v2 * tb)
                r = np.sqrt(np.where(disc >= 0, disc, np.nan))
                for sgn in (-1.0, 1.0):
                    t = np.degrees(np.arctan((v2 + sgn * r) / (2.0 * g * x)))
                    cands.append(np.where((t > lo) & (t < hi), t, np.nan))
        c = np.sort(np.stack(cands, axis=1), axis=1)  # NaN sort last
        t0, t1 = c[:, :-1], c[:, 1:]
        mid = 0.5 * (t0 + t1)
        inside = np.zeros(mid.shape, bool)
        for x in (xa, xb):
            cm = _cur_v(x[:, None], mid, v2[:, None], g)
            inside |= (cm >= plo[:, None]) & (cm <= phi[:, None])
        seg = inside & ~np.isnan(t0) & ~np.isnan(t1)
        has = seg.any(axis=1)
        first = np.argmax(seg, axis=1)
        last = seg.shape[1] - 1 - np.argmax(seg[:, ::-1], axis=1)
        rix = np.arange(seg.shape[0])
        lo = np.where(need & has, t0[rix, first], lo)
        hi = np.where(need & has, t1[rix, last], hi)
        ok = ok & (~need | has)
    return lo, hi, ok


def gravity_interval(
    verts: tuple[tuple[float, float], tuple[float, float]],
    speed: float,
    g: float,
    theta: tuple[float, float],
    pos: tuple[float, float],
    split: bool = True,
) -> list[tuple[float, float]]:
    """Algorithm 1 for one edge (see :func:`gravity_intervals`): the launch-angle intervals.

    >>> [tuple(round(a, 2) for a in iv) for iv in gravity_interval(
    ...     ((100.0, 0.0), (100.0, 10.0)), 75.0, 9.81, (-89.0, 89.0), (-90.0, 90.0))]
    [(5.02, 10.78), (84.93, 84.98)]
    """
    (xa, ya), (xb, yb) = verts

    def one(v):
        return np.array([float(v)])

    lo, hi = gravity_intervals(one(xa), one(ya), one(xb), one(yb), one(speed), g,
                               one(theta[0]), one(theta[1]), one(pos[0]), one(pos[1]), split)
    return [(float(lo[0, k]), float(hi[0, k])) for k in range(2) if not np.isnan(lo[0, k])]


# --------------------------------------------------------------------------- states
class _State:
    __slots__ = ("r", "c", "entry", "motion", "turn", "lo", "hi", "g", "parent",
                 "tx", "ty", "nx", "ny", "v", "sector", "popped")

    def __init__(self, r, c, entry, motion, turn, lo, hi, g, parent,
                 tx=0.0, ty=0.0, nx=0.0, ny=0.0, v=0.0):
        self.r, self.c, self.entry, self.motion, self.turn = r, c, entry, motion, turn
        self.lo, self.hi, self.g, self.parent = lo, hi, g, parent
        self.tx, self.ty, self.nx, self.ny, self.v = tx, ty, nx, ny, v
        self.sector = 0
        self.popped = False


@dataclass(frozen=True)
class SearchParams:
    """Tunables of the qualitative search (defaults are the ones benchmarked)."""

    goal_radius: float = 10.0  # px added to e in the goal distance test (README of btc)
    split_branches: bool = True  # keep low and high parabolas apart (paper: hull)
    backpropagate: bool = True  # constraints after a bounce narrow the launch interval
    max_bounces: int = 5
    min_speed_frac: float = 0.04  # a bird slower than this fraction of v0 is spent
    slide_hop: float = 0.5  # in zone edges: a rebound lifting less than this slides
    slide_deg: float = 8.0  # a rebound within this angle of the surface slides
    slide_spread_deg: float = 4.0  # direction spread of a bird leaving a slide
    g_weight: float = 0.0  # f = h + g_weight·(path length): 0 = greedy best-first
    solid_fraction: float = 0.5
    sector_deg: float = 2.0  # launch sectors searched round-robin (0 = one sector)
    batch_quota: int = 96  # states popped per round over all live sectors
    patience: int = 8000  # stop this many expansions after the last new region (0 = never)
    novelty_deg: float = 1.0  # a solution farther than this from all found is a new region
    merge_fans: bool = True  # join adjacent angle intervals of one zone/edge/turn (exact union)
    merge_within_sector: bool = False  # only merge inside a launch sector (keeps them apart)
    round_sectors: int = 0  # sectors served per round by fair share (0 = all: round-robin)
    share_penalty: float = 0.5  # px of priority per expansion a sector has already spent
    # numeric refinement's model (None = planner.flight.BIRD_RADIUS_PX / planner.refine.CORE_DEG;
    # 0 and 0 = the paper's point bird keeping every hitting angle)
    bird_radius: float | None = None  # px, the bird disc (obstacles but the ground dilated)
    core_deg: float | None = None  # keep angles whose ±core_deg neighbours also hit
    # None: the refinement flies every angle at `velocity` (the paper). A number: the AIBirds
    # launch-speed table applies, `velocity` being the speed of table speed `speed_ref`
    speed_ref: float | None = None

    def __post_init__(self) -> None:
        if self.max_bounces < 0 or self.goal_radius < 0 or self.min_speed_frac < 0:
            raise ValueError(f"search parameters must be non-negative: {self}")
        if (self.bird_radius is not None and self.bird_radius < 0) or (
                self.core_deg is not None and self.core_deg < 0):
            raise ValueError(f"bird_radius and core_deg must be non-negative: {self}")
        if self.speed_ref is not None and not self.speed_ref > 0:
            raise ValueError(f"speed_ref must be a positive table speed, got {self.speed_ref}")


class _Search:
    """One run of the qualitative simulation (internal; see :func:`plan_rebounds`)."""

    def __init__(self, grid: ZoneGrid, origin, target, velocity, gravity, restitution,
                 friction, target_type, params: SearchParams):
        self.grid, self.e = grid, float(grid.edge)
        self.origin, self.target = origin, target
        self.v0, self.g = float(velocity), float(gravity)
        self.rest, self.fric = float(restitution), float(friction)
        self.p = params
        self.rows, self.cols = grid.shape
        self.solid = grid.solid
        self.inside_col = grid.inside_columns()
        rep = grid.representation
        self.types_px = rep[..., 0]
        has_t = grid.contains_type(target_type)
        tr, tc = grid.zone_of(*target)
        tr = min(max(tr, 0), self.rows - 1)
        tc = min(max(tc, 0), self.cols - 1)
        passable = ~self.solid | has_t
        self.h = distance_field(passable, (tr, tc), self.e)
        self.goal = self._goal_zones(has_t, target_type)
        self.zone_class = np.where(self.goal, 1, np.where(self.solid, 3, 2)).astype(np.int8)
        self.serial = 0

    def _goal_zones(self, has_t: np.ndarray, target_type: int) -> np.ndarray:
        """(R, C) bool: zones passing the goal test (type, distance, clear line)."""
        e, (tx, ty) = self.e, self.target
        goal = np.zeros_like(has_t)
        radius = self.p.goal_radius + e
        h, w = self.types_px.shape
        blocking = ~np.isin(self.types_px, (*FLIGHT_FREE, target_type))
        for r, c in zip(*np.nonzero(has_t)):
            cx, cy = self.grid.centre(int(r), int(c))
            if math.hypot(cx - tx, cy - ty) > radius:
                continue
            xs, ys = line_pixels(cx, cy, tx, ty)
            ok = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
            if not blocking[ys[ok], xs[ok]].any():
                goal[r, c] = True
        return goal

    # -- zone queries (rows above the image are air, columns outside are out of the game)
    def is_solid(self, r: int, c: int) -> bool:
        if r < 0:
            return False
        if r >= self.rows:
            return True
        return bool(self.solid[r, c])

    def col_ok(self, c: int) -> bool:
        return 0 <= c < self.cols and bool(self.inside_col[c])

    def heur(self, r: int, c: int) -> float:
        if r < 0:
            return float(self.h[0, c]) + (-r) * self.e
        return float(self.h[min(r, self.rows - 1), c])

    def is_goal(self, r: int, c: int) -> bool:
        return 0 <= r < self.rows and bool(self.goal[r, c])

    def zone_normal(self, r: int, c: int, edge: int, d: tuple[float, float]) -> tuple[float, float]:
        """Outward normal (y up) of the solid zone (r, c) hit through ``edge`` of the zone
        before it, moving in direction ``d``: the zone's own normal if it faces the bird,
        else the normal of the crossed edge."""
        if 0 <= r < self.rows:
            n = self.grid.normal[r, c]
            nx, ny = float(n[0]), float(n[1])
            if nx * d[0] + ny * d[1] < -1e-6:
                return nx, ny
        ox, oy = _OUT[edge]
        return -ox, -oy

    def edge_verts(self, r: int, c: int, edge: int) -> tuple[tuple[float, float], ...]:
        x0 = self.grid.x0 + c * self.e
        y0 = self.grid.y0 + r * self.e
        e = self.e
        if edge == LEFT:
            return ((x0, y0), (x0, y0 + e))
        if edge == RIGHT:
            return ((x0 + e, y0), (x0 + e, y0 + e))
        if edge == TOP:
            return ((x0, y0), (x0 + e, y0))
        return ((x0, y0 + e), (x0 + e, y0 + e))

    # -- Algorithm 1 for the exit edges of a batch of states, vectorised
    def crossings(self, batch: list[_State]) -> list[tuple[_State, int, float, float]]:
        """All (state, exit edge, lo, hi) transitions of the FLY/BOUNCE states in ``batch``."""
        e = self.e
        rows = []
        for i, st in enumerate(batch):
            for edge in (RIGHT, TOP, BOTTOM, LEFT):
                if edge != st.entry:
                    rows.append((i, edge))
        if not rows:
            return []
        idx = np.array([r[0] for r in rows], np.int64)
        edges = np.array([r[1] for r in rows], np.int64)
        rr = np.array([st.r for st in batch], np.float64)[idx]
        cc = np.array([st.c for st in batch], np.float64)[idx]
        tx = np.array([st.turn.x for st in batch])[idx]
        ty = np.array([st.turn.y for st in batch])[idx]
        sg = np.array([st.turn.sign for st in batch], np.float64)[idx]
        sp = np.array([st.turn.speed for st in batch])[idx]
        lo0 = np.array([st.lo for st in batch])[idx]
        hi0 = np.array([st.hi for st in batch])[idx]
        left = self.grid.x0 + cc * e
        top = self.grid.y0 + rr * e
        ax = np.where(edges == RIGHT, left + e, left)
        bx = np.where((edges == LEFT), left, left + e)
        ay = np.where(edges == BOTTOM, top + e, top)
        by = np.where(edges == TOP, top, top + e)
        xa, xb = sg * (ax - tx), sg * (bx - tx)
        ya, yb = ty - ay, ty - by
        vertical = (edges == LEFT) | (edges == RIGHT)
        swap = ~vertical & (xa > xb)
        xa, xb = np.where(swap, xb, xa), np.where(swap, xa, xb)
        ya, yb = np.where(swap, yb, ya), np.where(swap, ya, yb)
        ok = np.where(vertical, xa > _EPS, xb > _EPS)
        xa = np.maximum(xa, _EPS)
        plo = np.where(edges == TOP, 0.0, -90.0)
        phi = np.where(edges == BOTTOM, 0.0, 90.0)
        sel = np.nonzero(ok)[0]
        if sel.size == 0:
            return []
        lo, hi = gravity_intervals(xa[sel], ya[sel], xb[sel], yb[sel], sp[sel], self.g,
                                   lo0[sel], hi0[sel], plo[sel], phi[sel], self.p.split_branches)
        jj, kk = np.nonzero(~np.isnan(lo))
        if jj.size == 0:
            return []
        rows_ = sel[jj]
        ed = edges[rows_]
        nr = rr[rows_].astype(np.int64) + np.where(ed == BOTTOM, 1, np.where(ed == TOP, -1, 0))
        nc = cc[rows_].astype(np.int64) + np.where(ed == RIGHT, 1, np.where(ed == LEFT, -1, 0))
        # class of the zone entered: 0 out of the game, 1 goal, 2 free, 3 solid; and its h
        ncc = np.clip(nc, 0, self.cols - 1)
        nrc = np.clip(nr, 0, self.rows - 1)
        code = np.where(nr < 0, 2, self.zone_class[nrc, ncc])
        code = np.where(nr >= self.rows, 3, code)
        code = np.where((nc < 0) | (nc >= self.cols) | ~self.inside_col[ncc], 0, code)
        hh = self.h[nrc, ncc] + np.maximum(-nr, 0) * self.e
        los, his = lo[jj, kk], hi[jj, kk]
        return list(zip([batch[i] for i in idx[rows_].tolist()], ed.tolist(), los.tolist(),
                        his.tolist(), code.tolist(), hh.tolist()))

    def new_turn(self, x, y, speed, sign, launch, angle, collapsed, parent, motion) -> _Turn:
        self.serial += 1
        return _Turn(x, y, speed, sign, launch, angle, collapsed, parent, motion, self.serial)

    # -- FLY -> BOUNCE / SLIDE physics
    def bounce(self, st: _State, edge: int, lo: float, hi: float, normal: tuple[float, float],
               bx: float, by: float) -> list[tuple[str, _Turn, float, float, tuple]]:
        """Rebound of the parabolas of ``st`` with launch angles [lo, hi] (at its turn point)
        at the midpoint (bx, by) of ``edge`` (the centre of the edge is used for rebounds, as
        in the paper), sampled at K launch angles. Splits the outgoing directions into a SLIDE
        group (weak rebounds) and rightward/leftward BOUNCE groups, each a new turn point.
        Returns (kind "B"/"S", turn, lo, hi, slide info (tx, ty, nx, ny, speed))."""
        t = st.turn
        g, v = self.g, t.speed
        xr = max(t.sign * (bx - t.x), _EPS)
        k = _SAMPLES
        if t.collapsed:
            theta0 = [lo + (hi - lo) * i / (k - 1) for i in range(k)]
            launch = [math.nan] * k
        else:
            pieces = t.preimage(lo, hi)
            if not pieces:
                return []
            a, b = pieces[0][0], pieces[-1][1]
            launch, theta0 = [], []
            for i in range(k):
                la = a + (b - a) * i / (k - 1)
                th = t.forward(la)
                if lo - 1e-6 <= th <= hi + 1e-6:
                    launch.append(la)
                    theta0.append(th)
            if not launch:
                return []
        nx, ny = normal
        rest, fric = self.rest, self.fric
        slide_l, slide_w, slide_sp = [], [], []
        bnc_l, bnc_d, bnc_sp = [], [], []
        hop_min = self.p.slide_hop * self.e
        sin_min = math.sin(math.radians(self.p.slide_deg))
        for la, th in zip(launch, theta0):
            tr = math.radians(th)
            vx = v * math.cos(tr)
            vy = v * math.sin(tr) - g * xr / vx
            vx *= t.sign
            un = vx * nx + vy * ny
            if un >= 0.0:
                continue  # this parabola does not move into the surface here
            wx, wy = vx - un * nx, vy - un * ny
            ox = fric * wx - rest * un * nx
            oy = fric * wy - rest * un * ny
            osp = math.hypot(ox, oy)
            reb = -rest * un
            # Only a surface gravity presses the bird onto (facing up) can carry a slide; the
            # hop is measured along the normal, against gravity's normal component.
            if ny > 0.3 and (reb * reb / (2.0 * g) < hop_min or reb < sin_min * osp):
                tsp = math.hypot(wx, wy)
                keep = max(0.0, 1.0 - fric * (-un) / tsp) if tsp > 1e-12 else 0.0
                slide_l.append(la)
                slide_w.append((wx, wy))
                slide_sp.append(tsp * keep)
            else:
                bnc_l.append(la)
                bnc_d.append(math.degrees(math.atan2(oy, ox)))
                bnc_sp.append(osp)
        results = []
        vmin = self.p.min_speed_frac * self.v0
        dom = t.domain()
        if slide_l:
            sp = max(slide_sp)
            mx = sum(w[0] for w in slide_w) / len(slide_w)
            my = sum(w[1] for w in slide_w) / len(slide_w)
            ml = math.hypot(mx, my)
            if ml > 1e-9 and sp > vmin:
                sdom = dom if t.collapsed else (min(slide_l), max(slide_l))
                tn = self.new_turn(bx, by, sp, 1 if mx >= 0 else -1, (sdom[0], sdom[1] + 1e-9),
                                   (0.0, 0.0), True, t, Motion.SLIDE)
                results.append(("S", tn, 0.0, 0.0, (mx / ml, my / ml, nx, ny, sp)))
        if bnc_l:
            sp = sorted(bnc_sp)[len(bnc_sp) // 2]
            if sp > vmin:
                for sign in (1, -1):
                    ls, ang = [], []
                    for la, d in zip(bnc_l, bnc_d):
                        if math.cos(math.radians(d)) * sign > 1e-9:
                            m = d if sign == 1 else 180.0 - d
                            m = (m + 180.0) % 360.0 - 180.0
                            ls.append(la)
                            ang.append(min(max(m, -89.99), 89.99))
                    if not ls:
                        continue
                    if t.collapsed:
                        tn = self.new_turn(bx, by, sp, sign, (dom[0], dom[1] + 1e-9),
                                           (min(ang), max(ang)), True, t, Motion.BOUNCE)
                    else:
                        if len(ls) == 1:
                            ls = [ls[0], ls[0] + 1e-6]
                            ang = [ang[0], ang[0]]
                        tn = self.new_turn(bx, by, sp, sign, ls, ang, False, t, Motion.BOUNCE)
                    results.append(("B", tn, min(ang), max(ang), ()))
        return results

    # -- the search
    def run(self, max_expansions: int, deadline: float | None):
        """Best-first search, round-robin over launch sectors, expanding in vectorised batches.

        The launch interval is cut into sectors of ``sector_deg``; each sector has its own
        priority queue (f = h + g_weight·g) and every round pops up to ``batch_quota``
        states from each live sector, so that no part of the launch fan starves while the
        heuristic pulls another towards the target (the paper: shots far from the shortest
        path are found late). Deterministic: ties break by insertion order.
        """
        p = self.p
        ox, oy = self.origin
        r0, c0 = self.grid.zone_of(ox, oy)
        root = self.new_turn(float(ox), float(oy), self.v0, 1, np.array([-89.0, 89.0]),
                             np.array([-89.0, 89.0]), False, None, Motion.FLY)
        width = p.sector_deg if p.sector_deg > 0 else 178.0
        n_sec = max(1, int(math.ceil(178.0 / width - 1e-9)))
        heaps: list[list] = [[] for _ in range(n_sec)]
        counter = 0
        seen: set = set()
        open_fans: dict[tuple, list[_State]] = {}
        solutions: list[Solution] = []
        found: list[tuple[float, float]] = []
        merged_found: list[tuple[tuple[float, float], ...]] = [()]
        first = None
        visited: list[tuple[int, int]] = []
        expansions = 0
        h0 = self.heur(r0, c0)
        for k in range(n_sec):
            lo = -89.0 + k * width
            hi = min(lo + width, 89.0)
            st = _State(r0, c0, -1, Motion.FLY, root, lo, hi, 0.0, None)
            st.sector = k
            counter += 1
            heapq.heappush(heaps[k], (h0, counter, st))

        def push(st: _State, sector: int, h: float | None = None) -> None:
            nonlocal counter
            if st.motion == Motion.SLIDE:
                key = (st.r, st.c, 2, round(math.degrees(math.atan2(st.ty, st.tx)) / 5.0),
                       round(st.v / (0.02 * self.v0)))
            else:
                key = (st.r, st.c, st.entry, int(st.motion), st.turn.serial,
                       round(st.lo, 4), round(st.hi, 4))
            if key in seen:
                return
            seen.add(key)
            if p.merge_fans and st.motion != Motion.SLIDE:
                # the same zone, entry edge and parabola family, reached by an adjacent part of
                # the fan through another zone path: one state with the union of both angles
                mkey = (*key[:5], sector) if p.merge_within_sector else key[:5]
                for q in open_fans.get(mkey, ()):
                    if not q.popped and st.lo <= q.hi + 1e-9 and st.hi >= q.lo - 1e-9:
                        q.lo, q.hi = min(q.lo, st.lo), max(q.hi, st.hi)
                        return
                open_fans.setdefault(mkey, []).append(st)
            st.sector = sector
            counter += 1
            f = (self.heur(st.r, st.c) if h is None else h) + p.g_weight * st.g
            heapq.heappush(heaps[sector], (f, counter, st))

        def covered(ivs: list[tuple[float, float]]) -> bool:
            m = merged_found[0]
            return bool(m) and all(any(a - 1e-6 <= lo and hi <= b + 1e-6 for a, b in m)
                                   for lo, hi in ivs)

        def add_solution(st: _State, turn: _Turn, lo: float, hi: float) -> None:
            nonlocal first
            ivs = _launch_of(turn, lo, hi, p.backpropagate)
            if not ivs or covered(ivs):
                return
            pts: list[tuple[float, float]] = []
            mots: list[str] = []
            tt = turn
            while tt.parent is not None:
                pts.append((round(tt.x, 2), round(tt.y, 2)))
                mots.append(tt.motion.name)
                tt = tt.parent
            for a, b in ivs:
                if all(a > fb + p.novelty_deg or b < fa - p.novelty_deg for fa, fb in found):
                    progress[0] = expansions  # a new region of launch angles
                solutions.append(Solution((a, b), tuple(reversed(pts)), expansions,
                                          tuple(reversed(mots))))
                found.append((a, b))
            merged_found[0] = merge_intervals(found, gap=1e-6)
            if first is None:
                first = expansions

        def launch_set(st: _State) -> list[tuple[float, float]]:
            if st.turn.parent is None:
                return [(st.lo, st.hi)]
            if st.motion == Motion.SLIDE:
                return [st.turn.domain()]
            return _launch_of(st.turn, st.lo, st.hi, p.backpropagate)

        live = list(range(n_sec))
        spent = [0] * n_sec
        progress = [0]  # expansions when the last new region of launch angles was found
        while live and expansions < max_expansions:
            if deadline is not None and time.monotonic() > deadline:
                break
            if p.patience and solutions and expansions - progress[0] > p.patience:
                break
            # fair share: the sectors whose best state is closest to the target, penalised by
            # what they have already spent, get this round's pops
            if p.round_sectors and len(live) > p.round_sectors:
                ranked = sorted(live, key=lambda k: (heaps[k][0][0] + p.share_penalty * spent[k],
                                                     k))
                chosen = sorted(ranked[:p.round_sectors])
            else:
                chosen = live
            quota = max(1, p.batch_quota // len(chosen))
            batch: list[_State] = []
            for k in chosen:
                hp = heaps[k]
                taken = 0
                while hp and taken < quota and expansions + len(batch) < max_expansions:
                    _, _, st = heapq.heappop(hp)
                    st.popped = True
                    if merged_found[0] and covered(launch_set(st)):
                        continue  # pruned: inside a launch interval already found
                    batch.append(st)
                    taken += 1
                spent[k] += taken
            if not batch:
                live = [k for k in range(n_sec) if heaps[k]]
                continue
            expansions += len(batch)
            visited.extend((st.r, st.c) for st in batch)
            flying = []
            for st in batch:
                if st.motion == Motion.SLIDE:
                    self.expand_slide(st, lambda s2, k=st.sector: push(s2, k), add_solution)
                else:
                    flying.append(st)
            for st, edge, lo, hi, code, h in self.crossings(flying):
                self.transition(st, edge, lo, hi, code, h, push, add_solution)
            live = [k for k in range(n_sec) if heaps[k]]
        return solutions, expansions, first, visited

    def transition(self, st: _State, edge: int, lo: float, hi: float, code: int, h: float,
                   push, add_solution):
        """FLY/BOUNCE → FLY, BOUNCE or SLIDE through ``edge`` (Figure 1), or the goal;
        ``code``/``h`` are the class (0 out, 1 goal, 2 free, 3 solid) and heuristic of the zone
        entered, looked up for the whole batch in :meth:`crossings`."""
        if code == 0:
            return
        if code == 1:
            add_solution(st, st.turn, lo, hi)
            return
        dr, dc = _STEP[edge]
        nr, nc = st.r + dr, st.c + dc
        k = st.sector
        if code == 2:
            push(_State(nr, nc, _OPP[edge], Motion.FLY, st.turn, lo, hi, st.g + self.e, st), k,
                 h)
            return
        if st.turn.bounces >= self.p.max_bounces:
            return
        (ax, ay), (bx, by) = self.edge_verts(st.r, st.c, edge)
        mx, my = 0.5 * (ax + bx), 0.5 * (ay + by)
        d = _direction(st.turn, 0.5 * (lo + hi), mx, self.g)
        normal = self.zone_normal(nr, nc, edge, d)
        for kind, tn, blo, bhi, sl in self.bounce(st, edge, lo, hi, normal, mx, my):
            if kind == "B":
                push(_State(st.r, st.c, edge, Motion.BOUNCE, tn, blo, bhi, st.g + self.e, st),
                     k)
            else:
                tx, ty, snx, sny, sp = sl
                push(_State(st.r, st.c, edge, Motion.SLIDE, tn, 0.0, 0.0, st.g + self.e, st,
                            tx, ty, snx, sny, sp), k)

    def expand_slide(self, st: _State, push, add_solution) -> None:
        """SLIDE: one zone along the surface tangent (see the module docstring)."""
        p, e, g = self.p, self.e, self.g
        tx, ty, nx, ny = st.tx, st.ty, st.nx, st.ny
        if abs(tx) >= abs(ty):
            edge = RIGHT if tx > 0 else LEFT
        else:
            edge = TOP if ty > 0 else BOTTOM
        dr, dc = _STEP[edge]
        nr, nc = st.r + dr, st.c + dc
        if not self.col_ok(nc):
            return
        acc = -g * ty - self.fric * g * max(ny, 0.0)
        v2 = st.v * st.v + 2.0 * e * acc
        if v2 <= (p.min_speed_frac * self.v0) ** 2:
            return
        v = math.sqrt(v2)
        if self.is_goal(nr, nc):
            add_solution(st, st.turn, 0.0, 0.0)
            return
        (ax, ay), (bx, by) = self.edge_verts(st.r, st.c, edge)
        mx, my = 0.5 * (ax + bx), 0.5 * (ay + by)
        if self.is_solid(nr, nc):
            n2 = self.zone_normal(nr, nc, edge, (tx, ty))
            dot = tx * n2[0] + ty * n2[1]
            if dot >= 0:
                return
            # a new surface ahead: slide on along it if the bird can follow it, else bounce
            t2x, t2y = tx - dot * n2[0], ty - dot * n2[1]
            tl = math.hypot(t2x, t2y)
            turn_deg = math.degrees(math.acos(max(-1.0, min(1.0, -dot))))
            if tl > 1e-9 and turn_deg > 90.0 - 35.0:
                push(_State(st.r, st.c, edge, Motion.SLIDE, st.turn, 0.0, 0.0, st.g + e, st,
                            t2x / tl, t2y / tl, n2[0], n2[1], v * tl))
                return
            if st.turn.bounces >= p.max_bounces:
                return
            ang = math.degrees(math.atan2(ty, tx))
            sign = 1 if tx >= 0 else -1
            m = ang if sign == 1 else 180.0 - ang
            m = (m + 180.0) % 360.0 - 180.0
            sp = p.slide_spread_deg
            pseudo = self.new_turn(mx - sign * _EPS * 2, my, v, sign, st.turn.launch,
                                   np.array([m - sp, m + sp]), True, st.turn, Motion.SLIDE)
            carrier = _State(st.r, st.c, st.entry, Motion.FLY, pseudo, m - sp, m + sp, st.g, st)
            for kind, tn, blo, bhi, _sl in self.bounce(carrier, edge, m - sp, m + sp, n2, mx, my):
                if kind == "B":
                    push(_State(st.r, st.c, edge, Motion.BOUNCE, tn, blo, bhi, st.g + e, st))
            return
        # zone ahead free: is it supported on the surface side?
        sup = []
        if ny > 0.3:
            sup.append((nr + 1, nc))
        if nx > 0.3:
            sup.append((nr, nc - 1))
        if nx < -0.3:
            sup.append((nr, nc + 1))
        if ny < -0.3:
            sup.append((nr - 1, nc))
        for sr, sc in sup:
            if self.col_ok(sc) and self.is_solid(sr, sc):
                n2 = self.grid.normal[sr, sc] if 0 <= sr < self.rows else np.array([0.0, 1.0])
                n2x, n2y = float(n2[0]), float(n2[1])
                if math.hypot(n2x, n2y) < 0.5:
                    n2x, n2y = nx, ny
                dot = tx * n2x + ty * n2y
                t2x, t2y = tx - dot * n2x, ty - dot * n2y
                tl = math.hypot(t2x, t2y)
                if tl < 1e-9:
                    return
                push(_State(nr, nc, _OPP[edge], Motion.SLIDE, st.turn, 0.0, 0.0, st.g + e, st,
                            t2x / tl, t2y / tl, n2x, n2y, v))
                return
        # the surface ends: the bird flies off along the tangent
        if abs(tx) < 1e-6:
            return
        sign = 1 if tx > 0 else -1
        ang = math.degrees(math.atan2(ty, tx))
        m = ang if sign == 1 else 180.0 - ang
        m = (m + 180.0) % 360.0 - 180.0
        sp = p.slide_spread_deg
        tn = self.new_turn(mx, my, v, sign, st.turn.launch, np.array([m - sp, m + sp]), True,
                           st.turn, Motion.SLIDE)
        push(_State(nr, nc, _OPP[edge], Motion.FLY, tn, max(m - sp, -89.9), min(m + sp, 89.9),
                    st.g + e, st))


def _direction(turn: _Turn, theta0: float, x_img: float, g: float) -> tuple[float, float]:
    """Unit direction (y up, actual frame) at image column x of the parabola from ``turn``."""
    xr = max(turn.sign * (x_img - turn.x), _EPS)
    a = math.radians(_cur(xr, theta0, turn.speed * turn.speed, g))
    return (turn.sign * math.cos(a), math.sin(a))


def plan_rebounds(
    representation: np.ndarray,
    origin: tuple[float, float],
    target: tuple[float, float],
    velocity: float,
    gravity: float = 9.81,
    restitution: float = 0.4,
    friction: float = 0.4,
    edge: int = 8,
    max_expansions: int = 50000,
    deadline: float | None = None,
    target_type: int = Cell.PIG,
    *,
    refine: bool = True,
    params: SearchParams | None = None,
) -> PlanResult:
    """Launch-angle intervals (deg CCW from +x, y up) from ``origin`` that hit ``target``.

    ``representation``: (H, W, 3) uint8 type/normal image (see :mod:`planner.zones`);
    ``origin``/``target``: image px (y down); ``velocity`` and ``gravity`` in consistent units
    (only v²/g, in px, matters); ``edge``: zone edge length in px; ``deadline``: a
    ``time.monotonic()`` value after which the search stops and returns what it has;
    ``refine``: run the numeric refinement of :mod:`planner.refine` on the qualitative
    intervals (``False`` = the qualitative search alone). Deterministic.
    """
    t_start = time.monotonic()
    rep = check_representation(representation)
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
    params = params or SearchParams()
    e = int(edge)
    # Grid anchored so the launch point is a zone centre: the zones depend on the scene
    # relative to the launch point, not on where the scene sits in the image.
    anchor = (int(math.floor(ox - e / 2.0 + 0.5)), int(math.floor(oy - e / 2.0 + 0.5)))
    grid = ZoneGrid(rep, e, anchor=anchor, solid_fraction=params.solid_fraction)
    search = _Search(grid, (ox, oy), (tx, ty), velocity, gravity, restitution, friction,
                     int(target_type), params)
    t_setup = time.monotonic() - t_start
    sols, expansions, first, visited = search.run(int(max_expansions), deadline)
    qual = merge_intervals([s.interval for s in sols if s.interval[1] > s.interval[0]])
    if not qual:
        # zero-width solutions (a sliding path) still say where to look
        qual = merge_intervals([(s.interval[0] - 0.01, s.interval[1] + 0.01) for s in sols])
    intervals = qual
    t_ref = 0.0
    if refine and sols:
        from planner.flight import PixelScene
        from planner.refine import refine_solutions

        t0 = time.monotonic()
        ref_kw: dict = {} if params.core_deg is None else {"core_deg": params.core_deg}
        if params.speed_ref is not None:
            ref_kw["speed_ref"] = params.speed_ref
        intervals, sols = refine_solutions(
            rep, (ox, oy), (tx, ty), velocity, gravity, restitution, friction,
            int(target_type), sols, deadline=deadline,
            scene=PixelScene.from_representation(rep, bird_radius=params.bird_radius), **ref_kw)
        t_ref = time.monotonic() - t0
    vis = np.array([grid.centre(r, c) for r, c in visited], np.float64).reshape(-1, 2)
    return PlanResult(
        intervals=tuple(iv for iv in intervals if iv[1] > iv[0]),
        solutions=tuple(sols),
        expansions=expansions,
        seconds=time.monotonic() - t_start,
        qualitative_intervals=tuple(iv for iv in qual if iv[1] > iv[0]),
        first_solution_expansions=first,
        setup_seconds=t_setup,
        refine_seconds=t_ref,
        edge=e,
        visited=np.rint(vis).astype(np.int32),
    )
