"""Interval arithmetic of the search: Algorithm 1 of the paper (eqs. 1–3) and interval merging.

Which launch angles at a turn point lead a parabola through one edge of a zone, and in which
directions it crosses it. Frame: the turn point's physics frame — **px relative to the turn
point, y up, x > 0** (leftward parabolas are mirrored, x → −x, by the caller); angles in
**degrees counter-clockwise from +x, |θ| < 90°**. The vectorised functions work on N edge
crossings at once (numpy over the batch of states the search expands together).

>>> merge_intervals([(3, 4), (1, 2), (1.5, 2.5)])
((1.0, 2.5), (3.0, 4.0))
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


def merge_intervals(
    intervals: Iterable[tuple[float, float]], gap: float = 0.0
) -> tuple[tuple[float, float], ...]:
    """Sort and merge intervals that overlap or are at most ``gap`` apart (empty ones dropped).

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


def current_angle(x: float, theta_deg: float, v2: float, g: float) -> float:
    """Eq. (3) for one angle: the direction (deg) at distance ``x`` px of the parabola leaving
    at ``theta_deg`` with squared speed ``v2`` (the scalar twin of
    :func:`planner.ballistics.angle_at_x`, for the hot path).

    >>> round(current_angle(100.0, 45.0, 75.0 ** 2, 9.81), 3)
    33.072
    """
    t = math.radians(theta_deg)
    c = math.cos(t)
    return math.degrees(math.atan(math.tan(t) - g * x / (v2 * c * c)))


def current_angles(x: np.ndarray, theta_deg: np.ndarray, v2: np.ndarray, g: float) -> np.ndarray:
    """Eq. (3) vectorised: :func:`current_angle` element-wise (arrays broadcast together)."""
    t = np.radians(theta_deg)
    c = np.cos(t)
    return np.degrees(np.arctan(np.tan(t) - g * x / (v2 * c * c)))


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
                lo_c, hi_c, ok = clip_directions(xa[rows], xb[rows], v2[rows], g, lo[rows],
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


def clip_directions(
    xa: np.ndarray, xb: np.ndarray, v2: np.ndarray, g: float, lo: np.ndarray, hi: np.ndarray,
    plo: np.ndarray, phi: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps 8–11 of Algorithm 1 for rows whose possible directions [plo, phi] are limited:
    the launch interval [lo, hi] narrowed to the angles whose direction at a vertex (x = xa or
    xb) lies in [plo, phi]; returns (lo, hi, ok) — ``ok`` False where nothing is left."""
    curs = np.stack([current_angles(xa, lo, v2, g), current_angles(xa, hi, v2, g),
                     current_angles(xb, lo, v2, g), current_angles(xb, hi, v2, g)], axis=1)
    clo, chi = curs.min(axis=1), curs.max(axis=1)
    ok = ~((chi < plo) | (clo > phi))
    need = ok & ((clo < plo) | (chi > phi))
    if not need.any():
        return lo, hi, ok
    c = np.sort(np.stack(_direction_bounds(xa, xb, v2, g, lo, hi, plo, phi), axis=1),
                axis=1)  # NaN sort last
    t0, t1 = c[:, :-1], c[:, 1:]
    mid = 0.5 * (t0 + t1)
    inside = np.zeros(mid.shape, bool)
    for x in (xa, xb):
        cm = current_angles(x[:, None], mid, v2[:, None], g)
        inside |= (cm >= plo[:, None]) & (cm <= phi[:, None])
    seg = inside & ~np.isnan(t0) & ~np.isnan(t1)
    has = seg.any(axis=1)
    first = np.argmax(seg, axis=1)
    last = seg.shape[1] - 1 - np.argmax(seg[:, ::-1], axis=1)
    rix = np.arange(seg.shape[0])
    lo = np.where(need & has, t0[rix, first], lo)
    hi = np.where(need & has, t1[rix, last], hi)
    return lo, hi, ok & (~need | has)


def _direction_bounds(
    xa: np.ndarray, xb: np.ndarray, v2: np.ndarray, g: float, lo: np.ndarray, hi: np.ndarray,
    plo: np.ndarray, phi: np.ndarray,
) -> list[np.ndarray]:
    """Eq. (2): the launch angles inside (lo, hi) whose direction at x = xa or xb equals a
    bound plo or phi (NaN where none), plus lo and hi themselves: the candidate ends of the
    clipped interval."""
    cands = [lo, hi]
    for bound in (plo, phi):
        tb = np.tan(np.radians(bound))
        for x in (xa, xb):
            disc = v2 * v2 - 4.0 * g * x * (g * x + v2 * tb)
            r = np.sqrt(np.where(disc >= 0, disc, np.nan))
            for sgn in (-1.0, 1.0):
                t = np.degrees(np.arctan((v2 + sgn * r) / (2.0 * g * x)))
                cands.append(np.where((t > lo) & (t < hi), t, np.nan))
    return cands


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

    def one(v: float) -> np.ndarray:
        return np.array([float(v)])

    lo, hi = gravity_intervals(one(xa), one(ya), one(xb), one(yb), one(speed), g,
                               one(theta[0]), one(theta[1]), one(pos[0]), one(pos[1]), split)
    return [(float(lo[0, k]), float(hi[0, k])) for k in range(2) if not np.isnan(lo[0, k])]
