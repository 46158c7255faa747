"""Let rebuilt bodies rest on each other: small gaps closed, small overlaps removed.

Frame: world units, y up; the ground surface is y = ``ground_y`` (−3.5).

Positions measured on a screenshot are good to a pixel, but a pixel is 0.04 units: a block
floating a pixel above its support falls and hits it, one sunk a pixel into it is pushed out —
both shake a structure that stood still in the game. :func:`rest_on_supports` moves each body
that stands upright (any quarter turn; pigs, TNT, round blocks) vertically by at most ``tol``
so that its bottom lies exactly on the highest support under it (the ground, an upright
platform, a body already placed), lowest bodies first; then it pushes apart side-by-side bodies
that overlap by at most ``tol``. Bodies further than ``tol`` from any support (held by
something unseen, or tilted) are left where they were seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Body", "Support", "rest_on_supports"]


@dataclass
class Body:
    """A movable body for the relaxation: ``y`` its position (mutable), ``x0``–``x1`` its
    horizontal extent, ``below``/``above`` the distances from ``y`` down to its bottom and up to
    its top (units); ``upright`` False for bodies not to move."""

    x0: float
    x1: float
    y: float
    below: float
    above: float
    upright: bool = True

    @property
    def bottom(self) -> float:
        return self.y - self.below

    @property
    def top(self) -> float:
        return self.y + self.above


@dataclass(frozen=True)
class Support:
    """A static top surface: height ``top`` (units) over ``x0``–``x1``."""

    x0: float
    x1: float
    top: float


def _overlap(a0: float, a1: float, b0: float, b1: float) -> float:
    return min(a1, b1) - max(a0, b0)


def _lift(body: Body, tops: np.ndarray, n: int, tol: float, min_overlap: float) -> None:
    """Snap ``body``'s bottom onto the highest of the first ``n`` tops (rows x0, x1, top)
    under it within ``tol``."""
    t = tops[:n]
    over = np.minimum(body.x1, t[:, 1]) - np.maximum(body.x0, t[:, 0])
    ok = (over >= min_overlap) & (t[:, 2] <= body.bottom + tol)
    if ok.any():
        best = float(t[ok, 2].max())
        if body.bottom - best <= tol:
            body.y += best - body.bottom


def _separate(bodies: list[Body], tol: float) -> None:
    """Push apart upright neighbours that overlap sideways by at most ``tol`` (half each)."""
    order = sorted(range(len(bodies)), key=lambda i: bodies[i].x0)
    for ii, i in enumerate(order):
        a = bodies[i]
        for j in order[ii + 1:]:
            b = bodies[j]
            if b.x0 >= a.x1:
                break
            if not (a.upright and b.upright):
                continue
            if _overlap(a.bottom, a.top, b.bottom, b.top) <= tol:
                continue  # one stands on the other (or they barely touch)
            dx = a.x1 - b.x0
            if 0 < dx <= tol and b.x1 > a.x1:
                a.x0, a.x1 = a.x0 - dx / 2 - 1e-4, a.x1 - dx / 2 - 1e-4
                b.x0, b.x1 = b.x0 + dx / 2 + 1e-4, b.x1 + dx / 2 + 1e-4


def rest_on_supports(bodies: list[Body], supports: list[Support], tol: float,
                     min_overlap: float) -> list[tuple[float, float]]:
    """Relax ``bodies`` (module docstring) over ``supports`` and one another; returns each
    body's (dx, dy) move in units, in the order given. ``tol`` the largest move, units;
    ``min_overlap`` the horizontal overlap (units) that makes one body another's support."""
    start = [(b.x0, b.y) for b in bodies]
    tops = np.empty((len(supports) + len(bodies), 3))
    tops[:len(supports)] = [(s.x0, s.x1, s.top) for s in supports]
    n = len(supports)
    for i in sorted(range(len(bodies)), key=lambda k: bodies[k].bottom):
        body = bodies[i]
        if body.upright:
            _lift(body, tops, n, tol, min_overlap)
        tops[n] = (body.x0, body.x1, body.top)
        n += 1
    _separate(bodies, tol)
    return [(b.x0 - x0, b.y - y0) for b, (x0, y0) in zip(bodies, start)]
