"""Turn points T of the search and the back-propagation of launch constraints through them.

A turn point is where a parabola starts: the launch point, a bounce, the end of a slide. Each
keeps a sampled map *launch angle at the origin → angle leaving T*, composed bounce by bounce,
so that the angles found at a goal are pulled back through every turn to the launch
(:meth:`Turn.preimage`) instead of being reported as "everything that reached the first bounce"
(the authors' extraction, :func:`launch_intervals` with ``backpropagate=False``).

Frames: T's position in **image px (y down)**; angles in **degrees CCW from +x, y up**, the
angle leaving T in T's *mirrored* frame (x → −x for a leftward parabola, ``sign`` = −1).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from enum import IntEnum

from planner.intervals import current_angle

#: launch-angle samples of a turn point's map
SAMPLES = 9

#: smallest horizontal distance (px) a parabola is evaluated at (x > 0 in the physics frame)
EPS_PX = 1e-3


class Motion(IntEnum):
    """Type of motion M of a qualitative state (and how a turn point was made)."""

    FLY = 0
    BOUNCE = 1
    SLIDE = 2


class Turn:
    """A turn point T: where a parabola starts (the launch point, a bounce, a slide's end).

    ``launch`` (K floats, ascending) launch angles at the origin (deg) and ``angle`` (K floats)
    the angle (deg, mirrored frame of this turn) leaving T for each: a sampled forward map
    launch → angle, linear between samples. ``collapsed`` turns (after a SLIDE) have no such
    map: every launch angle of the domain leaves them in the whole range of ``angle``.
    ``speed`` leaving T; ``sign`` +1 rightward, −1 leftward; ``serial`` a creation number
    (deterministic identity for the search's duplicate test); ``bounces`` turns since the launch.
    Plain Python floats and ``__slots__``: K is 9, where numpy's per-call overhead would
    dominate, and a search creates tens of thousands of turns.
    """

    __slots__ = ("x", "y", "speed", "sign", "launch", "angle", "collapsed", "parent",
                 "motion", "serial", "bounces")

    def __init__(self, x: float, y: float, speed: float, sign: int, launch: Sequence[float],
                 angle: Sequence[float], collapsed: bool, parent: Turn | None, motion: Motion,
                 serial: int) -> None:
        self.x, self.y, self.speed, self.sign = float(x), float(y), float(speed), int(sign)
        self.launch = [float(v) for v in launch]
        self.angle = [float(v) for v in angle]
        self.collapsed, self.parent, self.motion, self.serial = collapsed, parent, motion, serial
        self.bounces: int = 0 if parent is None else parent.bounces + 1

    def domain(self) -> tuple[float, float]:
        """(lo, hi) launch angles (deg) that lead to this turn point."""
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

    def path(self) -> tuple[tuple[tuple[float, float], ...], tuple[str, ...]]:
        """The turn points from the launch to here, origin excluded: ((x, y) image px rounded
        to 0.01, …) and their motions ("BOUNCE"/"SLIDE")."""
        pts: list[tuple[float, float]] = []
        mots: list[str] = []
        t: Turn | None = self
        while t is not None and t.parent is not None:
            pts.append((round(t.x, 2), round(t.y, 2)))
            mots.append(t.motion.name)
            t = t.parent
        return tuple(reversed(pts)), tuple(reversed(mots))


def launch_intervals(turn: Turn, lo: float, hi: float,
                     backpropagate: bool) -> list[tuple[float, float]]:
    """Launch intervals (deg) of the parabolas leaving ``turn`` with angles [lo, hi] there.

    ``backpropagate``: pulled back through every turn point (:meth:`Turn.preimage`); else the
    authors' extraction: the launch angles that reach the first turn point."""
    if backpropagate:
        return turn.preimage(lo, hi)
    first = turn
    while first.parent is not None and first.parent.parent is not None:
        first = first.parent
    if first.parent is None:  # no rebound at all
        return turn.preimage(lo, hi)
    return [first.domain()]


def direction_at(turn: Turn, theta0: float, x_img: float, g: float) -> tuple[float, float]:
    """Unit direction (y up, actual frame, not mirrored) at image column ``x_img`` of the
    parabola leaving ``turn`` at ``theta0`` (deg, the turn's mirrored frame)."""
    xr = max(turn.sign * (x_img - turn.x), EPS_PX)
    a = math.radians(current_angle(xr, theta0, turn.speed * turn.speed, g))
    return (turn.sign * math.cos(a), math.sin(a))
