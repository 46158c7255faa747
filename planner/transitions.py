"""The transitions of a qualitative state (Figure 1 of the paper, Algorithm 1, and SLIDE).

A state ⟨Z, T, E, M, Θ, V⟩ is a zone Z, the last turn point T, the entry edge E, the motion M
(FLY/BOUNCE/SLIDE), the interval Θ of angles at T that lead into Z and the speed at T. From a
FLY or BOUNCE state, Algorithm 1 (:func:`planner.intervals.gravity_intervals`, vectorised over
all exit edges of a batch of states: :meth:`Transitions.crossings`) gives the angles that cross
each other edge; the zone behind it decides (:meth:`Transitions.fly`): a free zone is a FLY
successor, a goal zone a :class:`Goal`, a solid one a bounce at the centre of the edge — the
velocity split into normal and tangential parts (restitution on the normal, friction on the
tangential part) — that becomes one BOUNCE state per direction (rightward, leftward) or, if the
rebound is too weak, a SLIDE (:meth:`Transitions.bounce`). A SLIDE state moves one zone along
its surface (:meth:`Transitions.slide`; the rule is in :mod:`planner.rebound`'s docstring).

Transitions return their successors as events (:class:`Child`, :class:`Goal`) in a fixed
order; the search (:mod:`planner.search`) decides what to do with them. Frames: positions
**image px (y down)**, velocities and normals **y up**, angles **degrees CCW from +x** in the
turn point's mirrored frame (see :mod:`planner.turns`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from planner.intervals import gravity_intervals
from planner.params import SearchParams
from planner.space import (
    BOTTOM,
    FREE,
    GOAL,
    LEFT,
    OPPOSITE,
    OUT,
    RIGHT,
    SOLID,
    STEP,
    TOP,
    ZoneSpace,
)
from planner.turns import EPS_PX, SAMPLES, Motion, Turn, direction_at


@dataclass(eq=False, slots=True)
class State:
    """A qualitative state (see the module docstring). ``lo``/``hi``: Θ (deg, the turn's
    mirrored frame); ``g``: path length so far (px); for a SLIDE, (tx, ty) the unit tangent it
    moves along, (nx, ny) its surface normal (y up) and ``v`` its speed. ``sector``: the launch
    sector it descends from; ``popped``: taken off the queue. Mutable on purpose: the search
    widens Θ of a queued state when an adjacent part of the fan joins it."""

    r: int
    c: int
    entry: int
    motion: Motion
    turn: Turn
    lo: float
    hi: float
    g: float
    parent: State | None
    tx: float = 0.0
    ty: float = 0.0
    nx: float = 0.0
    ny: float = 0.0
    v: float = 0.0
    sector: int = 0
    popped: bool = False


class Child(NamedTuple):
    """A successor state; ``h`` its zone's heuristic when already looked up, else None."""

    state: State
    h: float | None


class Goal(NamedTuple):
    """The goal test passed: the parabolas leaving ``turn`` at angles [lo, hi] reach it."""

    turn: Turn
    lo: float
    hi: float


Event = Child | Goal

#: one edge crossing of a batch: (state, exit edge, lo, hi, class of the zone entered, its h)
Crossing = tuple[State, int, float, float, int, float]


class Bounced(NamedTuple):
    """A rebound group leaving a new turn point with angles [lo, hi] (its mirrored frame)."""

    turn: Turn
    lo: float
    hi: float


class Slid(NamedTuple):
    """A weak rebound that slides: new turn point, unit tangent, surface normal, speed."""

    turn: Turn
    tx: float
    ty: float
    nx: float
    ny: float
    speed: float


def _mirrored(angle_deg: float, sign: int) -> float:
    """An actual direction (deg) in the mirrored frame of a parabola going ``sign`` (±1)."""
    m = angle_deg if sign == 1 else 180.0 - angle_deg
    return (m + 180.0) % 360.0 - 180.0


class Transitions:
    """The successors of states in one scene (internal; see :func:`planner.rebound.plan_rebounds`).

    ``velocity`` and ``gravity`` in consistent units (only v²/g, in px, matters). Turn points
    get serial numbers in creation order, so a run is deterministic.
    """

    def __init__(self, space: ZoneSpace, velocity: float, gravity: float, restitution: float,
                 friction: float, params: SearchParams) -> None:
        self.space, self.e = space, space.e
        self.v0, self.g = float(velocity), float(gravity)
        self.rest, self.fric = float(restitution), float(friction)
        self.p = params
        self.serial = 0

    def new_turn(self, x: float, y: float, speed: float, sign: int, launch: Sequence[float],
                 angle: Sequence[float], collapsed: bool, parent: Turn | None,
                 motion: Motion) -> Turn:
        self.serial += 1
        return Turn(x, y, speed, sign, launch, angle, collapsed, parent, motion, self.serial)

    # -- FLY / BOUNCE states: Algorithm 1 for every exit edge of a batch, vectorised
    def crossings(self, batch: list[State]) -> list[Crossing]:
        """All (state, exit edge, lo, hi, zone class, h) crossings of the FLY/BOUNCE states in
        ``batch`` (one per parabola branch that reaches an edge other than the entry)."""
        e = self.e
        pairs = [(i, edge) for i, st in enumerate(batch)
                 for edge in (RIGHT, TOP, BOTTOM, LEFT) if edge != st.entry]
        if not pairs:
            return []
        idx = np.array([r[0] for r in pairs], np.int64)
        edges = np.array([r[1] for r in pairs], np.int64)
        rr = np.array([st.r for st in batch], np.float64)[idx]
        cc = np.array([st.c for st in batch], np.float64)[idx]
        tx = np.array([st.turn.x for st in batch])[idx]
        ty = np.array([st.turn.y for st in batch])[idx]
        sg = np.array([st.turn.sign for st in batch], np.float64)[idx]
        sp = np.array([st.turn.speed for st in batch])[idx]
        lo0 = np.array([st.lo for st in batch])[idx]
        hi0 = np.array([st.hi for st in batch])[idx]
        left = self.space.grid.x0 + cc * e
        top = self.space.grid.y0 + rr * e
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
        ok = np.where(vertical, xa > EPS_PX, xb > EPS_PX)
        xa = np.maximum(xa, EPS_PX)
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
        code, hh = self._entered(rr[rows_].astype(np.int64), cc[rows_].astype(np.int64),
                                 edges[rows_])
        return list(zip([batch[i] for i in idx[rows_].tolist()], edges[rows_].tolist(),
                        lo[jj, kk].tolist(), hi[jj, kk].tolist(), code.tolist(), hh.tolist()))

    def _entered(self, r: np.ndarray, c: np.ndarray, ed: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Class (OUT, GOAL, FREE, SOLID) and heuristic of the zones entered from zones
        (r, c) through edges ``ed``; above the grid is FREE air, below it SOLID ground."""
        sp = self.space
        nr = r + np.where(ed == BOTTOM, 1, np.where(ed == TOP, -1, 0))
        nc = c + np.where(ed == RIGHT, 1, np.where(ed == LEFT, -1, 0))
        ncc = np.clip(nc, 0, sp.cols - 1)
        nrc = np.clip(nr, 0, sp.rows - 1)
        code = np.where(nr < 0, FREE, sp.zone_class[nrc, ncc])
        code = np.where(nr >= sp.rows, SOLID, code)
        code = np.where((nc < 0) | (nc >= sp.cols) | ~sp.inside_col[ncc], OUT, code)
        hh = sp.h[nrc, ncc] + np.maximum(-nr, 0) * self.e
        return code, hh

    def fly(self, crossing: Crossing) -> list[Event]:
        """FLY/BOUNCE → FLY, BOUNCE or SLIDE through the crossed edge (Figure 1), or the goal."""
        st, edge, lo, hi, code, h = crossing
        if code == OUT:
            return []
        if code == GOAL:
            return [Goal(st.turn, lo, hi)]
        dr, dc = STEP[edge]
        nr, nc = st.r + dr, st.c + dc
        if code == FREE:
            return [Child(State(nr, nc, OPPOSITE[edge], Motion.FLY, st.turn, lo, hi,
                                st.g + self.e, st), h)]
        if st.turn.bounces >= self.p.max_bounces:
            return []
        mx, my = self.space.edge_midpoint(st.r, st.c, edge)
        d = direction_at(st.turn, 0.5 * (lo + hi), mx, self.g)
        normal = self.space.zone_normal(nr, nc, edge, d)
        out: list[Event] = []
        for reb in self.bounce(st.turn, lo, hi, normal, mx, my):
            if isinstance(reb, Bounced):
                out.append(Child(State(st.r, st.c, edge, Motion.BOUNCE, reb.turn, reb.lo,
                                       reb.hi, st.g + self.e, st), None))
            else:
                out.append(Child(State(st.r, st.c, edge, Motion.SLIDE, reb.turn, 0.0, 0.0,
                                       st.g + self.e, st, reb.tx, reb.ty, reb.nx, reb.ny,
                                       reb.speed), None))
        return out

    # -- the rebound at a turn point
    def bounce(self, t: Turn, lo: float, hi: float, normal: tuple[float, float], bx: float,
               by: float) -> list[Bounced | Slid]:
        """Rebound of the parabolas leaving ``t`` at angles [lo, hi] at the point (bx, by)
        (image px: the centre of the crossed edge, as in the paper) off a surface with outward
        ``normal`` (y up), sampled at K launch angles. The outgoing directions are split into a
        SLIDE group (weak rebounds on an upward-facing surface) and rightward/leftward BOUNCE
        groups, each a new turn point; groups slower than ``min_speed_frac``·v0 are dropped."""
        sampled = self._samples(t, lo, hi)
        if sampled is None:
            return []
        xr = max(t.sign * (bx - t.x), EPS_PX)
        slides, bounces = self._contacts(t, sampled[0], sampled[1], xr, normal)
        out: list[Bounced | Slid] = []
        if slides:
            slid = self._slide_group(t, slides, normal, bx, by)
            if slid is not None:
                out.append(slid)
        if bounces:
            out.extend(self._bounce_groups(t, bounces, bx, by))
        return out

    @staticmethod
    def _samples(t: Turn, lo: float, hi: float) -> tuple[list[float], list[float]] | None:
        """K (launch angle, angle at ``t``) samples of the parabolas with angles [lo, hi] at
        ``t`` (launch angles NaN for a collapsed turn, which has no map); None if none."""
        k = SAMPLES
        if t.collapsed:
            return [math.nan] * k, [lo + (hi - lo) * i / (k - 1) for i in range(k)]
        pieces = t.preimage(lo, hi)
        if not pieces:
            return None
        a, b = pieces[0][0], pieces[-1][1]
        launch, theta0 = [], []
        for i in range(k):
            la = a + (b - a) * i / (k - 1)
            th = t.forward(la)
            if lo - 1e-6 <= th <= hi + 1e-6:
                launch.append(la)
                theta0.append(th)
        return (launch, theta0) if launch else None

    def _contacts(self, t: Turn, launch: list[float], theta0: list[float], xr: float,
                  normal: tuple[float, float]
                  ) -> tuple[list[tuple[float, tuple[float, float], float]],
                             list[tuple[float, float, float]]]:
        """Each sample's contact, at horizontal distance ``xr`` px from ``t``: slides
        (launch, tangential velocity, speed kept) and bounces (launch, direction deg, speed)."""
        g, v = self.g, t.speed
        nx, ny = normal
        rest, fric = self.rest, self.fric
        hop_min = self.p.slide_hop * self.e
        sin_min = math.sin(math.radians(self.p.slide_deg))
        slides: list[tuple[float, tuple[float, float], float]] = []
        bounces: list[tuple[float, float, float]] = []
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
                slides.append((la, (wx, wy), tsp * keep))
            else:
                bounces.append((la, math.degrees(math.atan2(oy, ox)), osp))
        return slides, bounces

    def _slide_group(self, t: Turn, slides: list[tuple[float, tuple[float, float], float]],
                     normal: tuple[float, float], bx: float, by: float) -> Slid | None:
        """One SLIDE turn point for the weak rebounds: mean tangent, fastest speed."""
        sp = max(s[2] for s in slides)
        mx = sum(s[1][0] for s in slides) / len(slides)
        my = sum(s[1][1] for s in slides) / len(slides)
        ml = math.hypot(mx, my)
        if not (ml > 1e-9 and sp > self.p.min_speed_frac * self.v0):
            return None
        sdom = t.domain() if t.collapsed else (min(s[0] for s in slides),
                                               max(s[0] for s in slides))
        tn = self.new_turn(bx, by, sp, 1 if mx >= 0 else -1, (sdom[0], sdom[1] + 1e-9),
                           (0.0, 0.0), True, t, Motion.SLIDE)
        return Slid(tn, mx / ml, my / ml, normal[0], normal[1], sp)

    def _bounce_groups(self, t: Turn, bounces: list[tuple[float, float, float]], bx: float,
                       by: float) -> list[Bounced]:
        """The BOUNCE turn points: one for the rightward, one for the leftward directions, each
        at the median rebound speed; its map launch → angle from the samples."""
        sp = sorted(b[2] for b in bounces)[len(bounces) // 2]
        if not sp > self.p.min_speed_frac * self.v0:
            return []
        dom = t.domain()
        out: list[Bounced] = []
        for sign in (1, -1):
            ls, ang = [], []
            for la, d, _ in bounces:
                if math.cos(math.radians(d)) * sign > 1e-9:
                    ls.append(la)
                    ang.append(min(max(_mirrored(d, sign), -89.99), 89.99))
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
            out.append(Bounced(tn, min(ang), max(ang)))
        return out

    # -- SLIDE states
    def slide(self, st: State) -> list[Event]:
        """SLIDE: one zone along the surface tangent (see :mod:`planner.rebound`)."""
        tx, ty = st.tx, st.ty
        if abs(tx) >= abs(ty):
            edge = RIGHT if tx > 0 else LEFT
        else:
            edge = TOP if ty > 0 else BOTTOM
        dr, dc = STEP[edge]
        nr, nc = st.r + dr, st.c + dc
        if not self.space.col_ok(nc):
            return []
        acc = -self.g * ty - self.fric * self.g * max(st.ny, 0.0)
        v2 = st.v * st.v + 2.0 * self.e * acc
        if v2 <= (self.p.min_speed_frac * self.v0) ** 2:
            return []
        v = math.sqrt(v2)
        if self.space.is_goal(nr, nc):
            return [Goal(st.turn, 0.0, 0.0)]
        mx, my = self.space.edge_midpoint(st.r, st.c, edge)
        if self.space.is_solid(nr, nc):
            return self._slide_into(st, edge, nr, nc, v, mx, my)
        supported = self._slide_on(st, edge, nr, nc, v)
        if supported is not None:
            return supported
        return self._slide_off(st, edge, nr, nc, v, mx, my)

    def _slide_into(self, st: State, edge: int, nr: int, nc: int, v: float, mx: float,
                    my: float) -> list[Event]:
        """A new surface ahead: slide on along it if the bird can follow it (≤ 35° turn),
        else bounce off it (one BOUNCE state per direction)."""
        tx, ty = st.tx, st.ty
        n2 = self.space.zone_normal(nr, nc, edge, (tx, ty))
        dot = tx * n2[0] + ty * n2[1]
        if dot >= 0:
            return []
        t2x, t2y = tx - dot * n2[0], ty - dot * n2[1]
        tl = math.hypot(t2x, t2y)
        turn_deg = math.degrees(math.acos(max(-1.0, min(1.0, -dot))))
        if tl > 1e-9 and turn_deg > 90.0 - 35.0:
            return [Child(State(st.r, st.c, edge, Motion.SLIDE, st.turn, 0.0, 0.0, st.g + self.e,
                                st, t2x / tl, t2y / tl, n2[0], n2[1], v * tl), None)]
        if st.turn.bounces >= self.p.max_bounces:
            return []
        sign = 1 if tx >= 0 else -1
        m = _mirrored(math.degrees(math.atan2(ty, tx)), sign)
        sp = self.p.slide_spread_deg
        pseudo = self.new_turn(mx - sign * EPS_PX * 2, my, v, sign, st.turn.launch,
                               (m - sp, m + sp), True, st.turn, Motion.SLIDE)
        return [Child(State(st.r, st.c, edge, Motion.BOUNCE, reb.turn, reb.lo, reb.hi,
                            st.g + self.e, st), None)
                for reb in self.bounce(pseudo, m - sp, m + sp, n2, mx, my)
                if isinstance(reb, Bounced)]

    def _slide_on(self, st: State, edge: int, nr: int, nc: int, v: float) -> list[Event] | None:
        """The zone ahead is free: slide into it if a solid zone supports it on the surface
        side (taking that zone's normal); None if nothing supports it."""
        nx, ny = st.nx, st.ny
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
            if self.space.col_ok(sc) and self.space.is_solid(sr, sc):
                n2x, n2y = self.space.support_normal(sr, sc, (nx, ny))
                dot = st.tx * n2x + st.ty * n2y
                t2x, t2y = st.tx - dot * n2x, st.ty - dot * n2y
                tl = math.hypot(t2x, t2y)
                if tl < 1e-9:
                    return []
                return [Child(State(nr, nc, OPPOSITE[edge], Motion.SLIDE, st.turn, 0.0, 0.0,
                                    st.g + self.e, st, t2x / tl, t2y / tl, n2x, n2y, v), None)]
        return None

    def _slide_off(self, st: State, edge: int, nr: int, nc: int, v: float, mx: float,
                   my: float) -> list[Event]:
        """The surface ends: the bird flies off along the tangent (± ``slide_spread_deg``)
        from a new turn point at the edge's centre."""
        if abs(st.tx) < 1e-6:
            return []
        sign = 1 if st.tx > 0 else -1
        m = _mirrored(math.degrees(math.atan2(st.ty, st.tx)), sign)
        sp = self.p.slide_spread_deg
        tn = self.new_turn(mx, my, v, sign, st.turn.launch, (m - sp, m + sp), True, st.turn,
                           Motion.SLIDE)
        return [Child(State(nr, nc, OPPOSITE[edge], Motion.FLY, tn, max(m - sp, -89.9),
                            min(m + sp, 89.9), st.g + self.e, st), None)]
