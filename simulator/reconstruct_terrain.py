"""Static terrain from a pixel mask: hills and ledges as the level's (rotated, scaled) platforms.

Frame: screen pixels, y down (a pixel (i, j) covers [j, j+1) × [i, i+1)); the platforms come
out as :class:`SlabPx` rectangles in continuous px, which :mod:`simulator.reconstruct` maps to
world units. Angles are degrees counter-clockwise in the world frame (y up).

A level can only hold rectangles (``<Platform>``: a 0.64-unit square scaled and turned), but a
hill seen on the screen is any polygon — vision merges touching platforms, and the real game's
hills are drawn shapes. What a flying bird or a rolling block meets is the terrain's surface,
so each hill becomes a **shell of slabs**: one rectangle lying inside the hill along every edge
of its outline (the outline traced from the mask, simplified within 1 px, put on the pixel
boundary), as thick as the hill allows — :data:`SLAB_UNITS` at most, halved until no more than
a sliver of it leaves the mask. Every surface keeps its direction (a slope stays a slope, not a
staircase); thin ledges become one rectangle; the inside of a big hill stays hollow, which
nothing can reach through a slab (the world's substeps keep bodies from tunnelling through
0.15 units). Edges lying on the ground add nothing and are left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["SlabPx", "slabs_from_mask"]

#: The thickest slab, world units.
SLAB_UNITS = 0.4
#: A slab may put at most this share of its pixels outside the (1-px grown) hill.
MAX_OUTSIDE = 0.04
#: Outline simplification (px) and the shortest edge kept (px).
SIMPLIFY_PX = 1.0
MIN_EDGE_PX = 2.0
#: Hills smaller than this many px are specks.
MIN_HILL_PX = 12


@dataclass(frozen=True)
class SlabPx:
    """A static rectangle: centre (cx, cy) continuous screen px, ``length`` along its edge and
    ``thickness`` across it (px), ``rotation`` degrees CCW in the world frame (y up)."""

    cx: float
    cy: float
    length: float
    thickness: float
    rotation: float

    def corners(self) -> np.ndarray:
        """(4, 2) corners in screen px (y down)."""
        a = -math.radians(self.rotation)  # the screen turns the other way
        u = np.array([math.cos(a), math.sin(a)])
        n = np.array([-u[1], u[0]])
        c = np.array([self.cx, self.cy])
        hl, ht = self.length / 2, self.thickness / 2
        return np.array([c - hl * u - ht * n, c + hl * u - ht * n, c + hl * u + ht * n,
                         c - hl * u + ht * n])


def _boundary_polygon(contour: np.ndarray) -> np.ndarray:
    """A contour of pixel indices (N, 2) → its polygon on the pixel boundary, continuous px:
    each vertex moved from the boundary pixel's centre half a pixel outwards (the miter of
    its two edges' outward normals)."""
    pts = contour.reshape(-1, 2).astype(np.float64) + 0.5
    n = len(pts)
    area2 = float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1]))
    # sign·(−dy, dx) points into the polygon (y down: a positive shoelace sum is clockwise)
    sign = 1.0 if area2 > 0 else -1.0
    out = pts.copy()
    for i in range(n):
        prev, cur, nxt = pts[i - 1], pts[i], pts[(i + 1) % n]
        normals = []
        for a, b in ((prev, cur), (cur, nxt)):
            d = b - a
            length = float(np.hypot(*d)) or 1.0
            normals.append(-sign * np.array([-d[1], d[0]]) / length)
        m = normals[0] + normals[1]
        denom = 1.0 + float(normals[0] @ normals[1])
        if denom > 0.2:
            out[i] = cur + 0.5 * m / denom
        else:  # a spike: push along the bisector only
            out[i] = cur + 0.5 * normals[1]
    return out


def _outside_share(corners: np.ndarray, grown: np.ndarray) -> float:
    """Share of the slab's pixels (centres inside) that lie outside the ``grown`` mask."""
    x0, y0 = np.floor(corners.min(axis=0)).astype(int) - 1
    x1, y1 = np.ceil(corners.max(axis=0)).astype(int) + 1
    h, w = y1 - y0 + 1, x1 - x0 + 1
    canvas = np.zeros((h, w), np.uint8)
    pts = np.round((corners - [x0, y0] - 0.5) * 16).astype(np.int32)
    cv2.fillConvexPoly(canvas, pts, 1, cv2.LINE_8, 4)
    total = int(canvas.sum())
    if total == 0:
        return 0.0
    H, W = grown.shape
    xa, ya, xb, yb = max(0, x0), max(0, y0), min(W, x0 + w), min(H, y0 + h)
    inside = 0
    if xa < xb and ya < yb:
        inside = int(np.count_nonzero(canvas[ya - y0:yb - y0, xa - x0:xb - x0]
                                      & grown[ya:yb, xa:xb]))
    return 1.0 - inside / total


def _edge_slab(a: np.ndarray, b: np.ndarray, inward: np.ndarray, grown: np.ndarray,
               max_px: float) -> SlabPx | None:
    """The thickest slab (≤ max_px, halving) inside the hill along edge a→b."""
    d = b - a
    length = float(np.hypot(*d))
    if length < MIN_EDGE_PX:
        return None
    screen = math.atan2(float(d[1]), float(d[0]))
    rotation = -math.degrees(screen)
    rotation = (rotation + 90.0) % 180.0 - 90.0
    t = max_px
    while t >= 1.0:
        mid = (a + b) / 2 + inward * t / 2
        slab = SlabPx(float(mid[0]), float(mid[1]), length, t, rotation)
        if _outside_share(slab.corners(), grown) <= MAX_OUTSIDE:
            return slab
        t /= 2
    mid = (a + b) / 2 + inward * 0.5
    return SlabPx(float(mid[0]), float(mid[1]), length, 1.0, rotation)


def slabs_from_mask(mask: np.ndarray, ppu: float, ground_row: float | None = None) -> list[SlabPx]:
    """The slabs (module docstring) of every hill in an (H, W) bool mask at ``ppu`` px per
    unit; edges within a pixel of ``ground_row`` (continuous px, y down) are left out."""
    m = np.ascontiguousarray(mask, dtype=np.uint8)
    grown = cv2.dilate(m, np.ones((3, 3), np.uint8)).astype(bool)
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    slabs: list[SlabPx] = []
    max_px = SLAB_UNITS * ppu
    for contour in contours:
        if cv2.contourArea(contour) + len(contour) / 2 + 1 < MIN_HILL_PX:
            continue
        simple = cv2.approxPolyDP(contour, SIMPLIFY_PX, True)
        if len(simple) < 3:
            continue
        poly = _boundary_polygon(simple)
        area2 = float(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1)
                             - np.roll(poly[:, 0], -1) * poly[:, 1]))
        sign = 1.0 if area2 > 0 else -1.0
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            if ground_row is not None and max(abs(a[1] - ground_row),
                                              abs(b[1] - ground_row)) <= 1.0:
                continue
            d = b - a
            length = float(np.hypot(*d)) or 1.0
            inward = sign * np.array([-d[1], d[0]]) / length
            slab = _edge_slab(a, b, inward, grown, max_px)
            if slab is not None:
                slabs.append(slab)
    return slabs
