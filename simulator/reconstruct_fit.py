"""Blocks from pixel masks: fit Science Birds block types to one material's regions.

Frame: screen pixels, y down; a pixel (row i, column j) covers [j, j+1) × [i, i+1), so a
position is continuous px (a pixel's centre is its index + 0.5). Rotations are degrees
counter-clockwise in the world frame (y up), as in level files: a block turned by +θ in the
world appears turned by −θ on the screen.

Vision reports touching blocks of one material as one region (the thin outlines between them
are not a material; with the screenshot :mod:`simulator.reconstruct_masks` cuts them out).
:func:`fit_region` explains a region as a set of nominal blocks (``../shared/science-birds.md``
§1.2, :data:`simulator.geometry.BLOCK_SIZES`, rasterised at ``ppu`` px per unit under each
distinct quarter turn — :func:`templates`):

1. **one block** (:func:`fit_single`): a region that one type explains at any angle (a disc of
   a round type's size; a minimum-area rectangle of a rectangular type's size, ±1.5 px + 10 %,
   filled to at least :data:`SINGLE_SCORE`) is that block, turned;
2. **scan**: take the first free pixel in reading order (top row, then leftmost). A block that
   covers it and leaves no free pixel above or left of it has that pixel as *its own* first
   pixel, so every template is tried with its first pixel there (±1 px, and further left or up
   over hidden pixels: a pig in front, an outline). A candidate needs :data:`MIN_FREE` of its
   pixels free and at most :data:`MAX_BAD` outside the region and its hidden pixels or on
   blocks already placed; a slanted or round shape also needs the pixels just outside its
   slanted or round sides to be mostly not the region (:data:`MAX_RING`). The placed one
   maximises ``free − 2·bad − 0.25·hidden − 0.5·imbalance`` (imbalance: how unevenly what is
   seen lies in a rectangle's halves). A row run with no candidate is set aside; the fringe a
   placed block leaves is opened away;
3. **residue**: a leftover piece that one block explains (step 1) becomes that block.

Ambiguous tilings cannot be told apart from the outline alone — two RectSmall stacked look like
one RectFat, two RectSmall end to end like a RectMedium — and the larger block is chosen (see
``docs/reconstruct.md``). The work is bounded by counts (:data:`MAX_STEPS` scan steps per
region), never by the clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np

from simulator.geometry import BLOCK_SIZES, circle_radius, local_outline, rotate_exact
from simulator.reconstruct_masks import opened

__all__ = ["BlockFit", "Template", "fit_region", "fit_single", "templates"]

#: Scan steps (placements and set-aside runs) per region at most.
MAX_STEPS = 400
#: A candidate needs this share of its pixels free (the rest may be hidden: outlines, pigs
#: in front), and at most ``MAX_BAD`` outside the region and its hidden pixels, or overlapping.
MIN_FREE = 0.5
MAX_BAD = 0.12
#: A slanted or round shape is only where at most this share of the pixels along its slanted
#: or round sides (inside its box) is more of the region.
MAX_RING = 0.25
#: Leftovers thinner than about this (units; 3 px at 28 px/unit) are fringe, not blocks.
FRINGE_PX = 0.11
#: Weights of the pixels a candidate puts outside the region or on placed blocks, and of
#: those it claims under something hidden (a little, so the smaller of two blocks that fit
#: what is seen is chosen).
BAD_WEIGHT = 2.0
HIDDEN_WEIGHT = 0.25
#: Weight of the difference between what is seen in a rectangle's left and right (top and
#: bottom) halves: of two placements that fit alike, the centred one wins.
BALANCE_WEIGHT = 0.5
#: Anchor jitter (px) around the first free pixel, and the most hidden pixels (in front of
#: the block: a pig, a neighbour's outline) the anchor may move over to the left or upwards.
JITTER = (-1, 0, 1)
MAX_HIDDEN = 24
#: A residue piece smaller than this share of the smallest block is noise.
MIN_PIECE = 0.5
#: A whole region that one block explains this well (at any angle) is that block.
SINGLE_SCORE = 0.9

#: Quarter turns (degrees) under which each type looks different.
_TURNS: dict[str, tuple[float, ...]] = {
    "Circle": (0.0,), "CircleSmall": (0.0,),
    "SquareHole": (0.0,), "SquareSmall": (0.0,), "SquareTiny": (0.0,),
    "Triangle": (0.0, 90.0, 180.0, 270.0), "TriangleHole": (0.0, 90.0, 180.0, 270.0),
}
_RECTS = ("RectBig", "RectFat", "RectMedium", "RectSmall", "RectTiny", "SquareHole",
          "SquareSmall", "SquareTiny")
_SHIFT = 4
_ONE = 1 << _SHIFT


@dataclass(frozen=True)
class BlockFit:
    """One fitted block: ``type`` (a level block type), ``material``, position (cx, cy) in
    continuous screen px (y down; the block's level position, its outline's centre),
    ``rotation`` degrees CCW in the world frame, ``score`` the share of its template that lay
    on the region (0–1)."""

    type: str
    material: str
    cx: float
    cy: float
    rotation: float
    score: float


@dataclass(frozen=True, eq=False)
class Template:
    """A block type under one rotation rasterised at some ppu: ``mask`` (h, w) bool, pixel
    (i, j) covering [j, j+1) × [i, i+1) from the template's corner; ``origin`` the block's
    position in those continuous px (y down); ``first`` (row, col) of its first pixel in
    reading order; ``run`` the length of its first row; ``rect`` True for a full rectangle;
    ``ring`` the pixels of its box just outside its slanted or round sides (empty for a
    rectangle): where this shape is, they are not the same material."""

    type: str
    rotation: float
    mask: np.ndarray
    origin: tuple[float, float]
    first: tuple[int, int]
    run: int
    rect: bool
    ring: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "area", int(self.mask.sum()))
        object.__setattr__(self, "ring_area", int(self.ring.sum()))
        object.__setattr__(self, "kernel", self.mask.astype(np.float32))
        object.__setattr__(self, "ring_kernel", self.ring.astype(np.float32))

    area: int = field(init=False)
    ring_area: int = field(init=False)
    kernel: np.ndarray = field(init=False, repr=False)
    ring_kernel: np.ndarray = field(init=False, repr=False)


def outline_px(block_type: str, rotation: float, ppu: float) -> np.ndarray:
    """A block type's outline (N, 2) float64 in px relative to its position (screen axes,
    y down) at ``rotation`` degrees CCW and ``ppu`` px per world unit; circles as 32-gons."""
    r = circle_radius(block_type)
    if r is not None:
        a = np.arange(32) * (2 * math.pi / 32)
        pts = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    else:
        pts = np.asarray(rotate_exact(local_outline(block_type), rotation), np.float64)
    return np.stack([pts[:, 0] * ppu, -pts[:, 1] * ppu], axis=1)


def _raster(poly: np.ndarray, phase: float) -> tuple[np.ndarray, tuple[float, float]]:
    """Rasterise a convex polygon (px, y down) with its bbox corner at (phase, phase): the
    (h, w) bool mask of the pixels whose centres lie inside, and the polygon's origin there."""
    shift = np.array([phase, phase]) - poly.min(axis=0)
    pts = poly + shift
    w = int(math.ceil(pts[:, 0].max())) + 1
    h = int(math.ceil(pts[:, 1].max())) + 1
    mask = np.zeros((h, w), np.uint8)
    fixed = np.round((pts - 0.5) * _ONE).astype(np.int32)
    cv2.fillConvexPoly(mask, fixed, 1, cv2.LINE_8, _SHIFT)
    return mask.astype(bool), (float(shift[0]), float(shift[1]))


def _template(block_type: str, rotation: float, mask: np.ndarray,
              origin: tuple[float, float], rect: bool) -> Template | None:
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    mask = mask[rows[0]:rows[-1] + 1]
    cols = np.flatnonzero(mask.any(axis=0))
    mask = mask[:, cols[0]:cols[-1] + 1]
    origin = (origin[0] - cols[0], origin[1] - rows[0])
    top = mask[0]
    c0 = int(np.argmax(top))
    run = int(np.argmin(np.append(top[c0:], False)))
    grown = cv2.dilate(mask.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    return Template(block_type, rotation, mask, origin, (0, c0), run, rect, grown & ~mask)


@lru_cache(maxsize=16)
def templates(ppu: float) -> tuple[Template, ...]:
    """Every block type under each of its distinct quarter turns, rasterised at ``ppu`` px per
    unit. Rectangles come in the whole-pixel sizes around their true size (a block covers
    ⌊w⌋ or ⌈w⌉ columns depending on where it sits); other shapes at two sub-pixel phases."""
    out: list[Template] = []
    for block_type in BLOCK_SIZES:
        for rot in _TURNS.get(block_type, (0.0, 90.0)):
            if block_type in _RECTS:
                w, h = BLOCK_SIZES[block_type]
                if rot == 90.0:
                    w, h = h, w
                wp, hp = w * ppu, h * ppu
                for wi in sorted({max(1, math.floor(wp)), max(1, math.ceil(wp))}):
                    for hi in sorted({max(1, math.floor(hp)), max(1, math.ceil(hp))}):
                        t = _template(block_type, rot, np.ones((hi, wi), bool),
                                      (wi / 2, hi / 2), True)
                        if t is not None:
                            out.append(t)
                continue
            poly = outline_px(block_type, rot, ppu)
            seen: set[bytes] = set()
            for phase in (0.0, 0.5):
                mask, origin = _raster(poly, phase)
                t = _template(block_type, rot, mask, origin, False)
                if t is not None and t.mask.tobytes() + bytes(t.mask.shape) not in seen:
                    seen.add(t.mask.tobytes() + bytes(t.mask.shape))
                    out.append(t)
    return tuple(out)


def _box_sums(integral: np.ndarray, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray,
              y1: np.ndarray) -> np.ndarray:
    """Sums of the integral image's source over [y0, y1) × [x0, x1), clipped to it."""
    h, w = integral.shape[0] - 1, integral.shape[1] - 1
    x0, x1 = np.minimum(np.maximum(x0, 0), w), np.minimum(np.maximum(x1, 0), w)
    y0, y1 = np.minimum(np.maximum(y0, 0), h), np.minimum(np.maximum(y1, 0), h)
    return integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0]


@dataclass
class _Best:
    gain: float
    template: Template
    x: int
    y: int
    free: int


def _offsets(left: int, up: int) -> tuple[np.ndarray, np.ndarray]:
    """Anchor offsets (dx, dy), flattened: the jitter, widened to the left and upwards over
    the ``left`` / ``up`` hidden pixels next to the first free pixel."""
    xs = np.arange(JITTER[0] - left, JITTER[-1] + 1)
    ys = np.arange(JITTER[0] - up, JITTER[-1] + 1)
    dx, dy = np.meshgrid(xs, ys)
    return dx.ravel(), dy.ravel()


class _Rects:
    """The rectangle templates as arrays, for one vectorised evaluation per scan step."""

    def __init__(self, rects: list[Template]):
        self.templates = rects
        self.w = np.array([t.mask.shape[1] for t in rects])[:, None]
        self.h = np.array([t.mask.shape[0] for t in rects])[:, None]
        self.area = (self.w * self.h).astype(np.float64)

    def best(self, avail_i: np.ndarray, unknown_i: np.ndarray, r: int, c: int, left: int,
             up: int) -> _Best | None:
        """The best rectangle with its corner at (row r, col c) plus the offsets."""
        if not self.templates:
            return None
        dx, dy = _offsets(left, up)
        x0 = np.broadcast_to(c + dx[None, :], (len(self.templates), len(dx)))
        y0 = np.broadcast_to(r + dy[None, :], x0.shape)
        x1, y1 = x0 + self.w, y0 + self.h
        free = _box_sums(avail_i, x0, y0, x1, y1)
        hidden = _box_sums(unknown_i, x0, y0, x1, y1)
        # outside the region or on placed blocks, and not hidden by something in front
        bad = self.area - free - hidden
        ok = (free >= MIN_FREE * self.area) & (bad <= MAX_BAD * self.area)
        if not ok.any():
            return None
        # what is seen of a block lies evenly in it (its outline all round is hidden)
        xm, ym = x0 + self.w // 2, y0 + self.h // 2
        xr, yr = x1 - self.w // 2, y1 - self.h // 2
        tilt = (np.abs(_box_sums(avail_i, x0, y0, xm, y1) - _box_sums(avail_i, xr, y0, x1, y1))
                + np.abs(_box_sums(avail_i, x0, y0, x1, ym) - _box_sums(avail_i, x0, yr, x1, y1)))
        gain = np.where(ok, free - BAD_WEIGHT * bad - HIDDEN_WEIGHT * hidden
                        - BALANCE_WEIGHT * tilt, -np.inf)
        i, j = np.unravel_index(int(np.argmax(gain)), gain.shape)
        return _Best(float(gain[i, j]), self.templates[i], int(x0[i, j]), int(y0[i, j]),
                     int(free[i, j]))


def _window(src: np.ndarray, x: int, y: int, w: int, h: int) -> np.ndarray:
    """src[y:y+h, x:x+w] as float32, zero outside ``src``."""
    H, W = src.shape
    out = np.zeros((h, w), np.float32)
    xa, ya, xb, yb = max(0, x), max(0, y), min(W, x + w), min(H, y + h)
    if xa < xb and ya < yb:
        out[ya - y:yb - y, xa - x:xb - x] = src[ya:yb, xa:xb]
    return out


def _best_shape(shapes: list[Template], avail: np.ndarray, avail_i: np.ndarray,
                unknown: np.ndarray, run: int, r: int, c: int, left: int,
                up: int) -> _Best | None:
    """The best non-rectangular template with its first pixel at (r, c) plus the offsets.

    A shape's box sum bounds what it can hold (its free pixels at most the box's, its ring at
    least the box's minus the shape), so most shapes are ruled out by the integral image;
    for the rest one correlation (cv2.matchTemplate) per template gives the counts of all
    offsets."""
    best: _Best | None = None
    lo, hi = JITTER[0], JITTER[-1]
    dx, dy = _offsets(left, up)
    src = avail.view(np.uint8)
    hidden = unknown.view(np.uint8)
    cand = [t for t in shapes if run + left >= t.run - 2]
    if not cand:
        return None
    fr = np.array([t.first[0] for t in cand])[:, None]
    fc = np.array([t.first[1] for t in cand])[:, None]
    hs = np.array([t.mask.shape[0] for t in cand])[:, None]
    ws = np.array([t.mask.shape[1] for t in cand])[:, None]
    areas = np.array([t.area for t in cand], np.float64)[:, None]
    rings = np.array([t.ring_area for t in cand], np.float64)[:, None]
    bx, by = c - fc + dx[None, :], r - fr + dy[None, :]
    in_box = _box_sums(avail_i, bx, by, bx + ws, by + hs)
    feasible = ((in_box >= MIN_FREE * areas) & (in_box <= areas + MAX_RING * rings)).any(axis=1)
    for k in np.flatnonzero(feasible).tolist():
        t = cand[k]
        h, w = t.mask.shape
        area, ring_area = t.area, t.ring_area
        x, y = c - t.first[1] + lo - left, r - t.first[0] + lo - up
        ww, wh = w + hi - lo + left, h + hi - lo + up
        window = _window(src, x, y, ww, wh)
        counts = cv2.matchTemplate(window, t.kernel, cv2.TM_CCORR)
        veiled = cv2.matchTemplate(_window(hidden, x, y, ww, wh), t.kernel, cv2.TM_CCORR)
        bad = area - counts - veiled
        ring = cv2.matchTemplate(window, t.ring_kernel, cv2.TM_CCORR)
        ok = ((counts >= MIN_FREE * area) & (bad <= MAX_BAD * area)
              & (ring <= MAX_RING * ring_area))
        if not ok.any():
            continue
        gain = np.where(ok, counts - BAD_WEIGHT * bad - HIDDEN_WEIGHT * veiled, -np.inf)
        i, j = np.unravel_index(int(np.argmax(gain)), gain.shape)
        if best is None or gain[i, j] > best.gain:
            best = _Best(float(gain[i, j]), t, x + int(j), y + int(i), int(round(counts[i, j])))
    return best


def _hidden_run(line: np.ndarray) -> int:
    """How many hidden pixels precede the end of ``line`` (bool), at most :data:`MAX_HIDDEN`."""
    tail = line[::-1][:MAX_HIDDEN]
    return int(np.argmin(np.append(tail, False)))


def _integral(mask: np.ndarray) -> np.ndarray:
    return cv2.integral(mask.view(np.uint8))


def _place(covered: np.ndarray, best: _Best) -> None:
    h, w = best.template.mask.shape
    H, W = covered.shape
    xa, ya, xb, yb = max(0, best.x), max(0, best.y), min(W, best.x + w), min(H, best.y + h)
    covered[ya:yb, xa:xb] |= best.template.mask[ya - best.y:yb - best.y, xa - best.x:xb - best.x]


def _scan(region: np.ndarray, unknown: np.ndarray,
          ppu: float) -> tuple[list[_Best], np.ndarray]:
    """Step 1 of the module docstring: the placed templates and the covered mask."""
    all_t = templates(round(ppu, 4))
    rects = _Rects([t for t in all_t if t.rect])
    shapes = [t for t in all_t if not t.rect]
    covered = np.zeros_like(region)
    aside = np.zeros_like(region)
    placed: list[_Best] = []
    width = region.shape[1]
    unknown_i = _integral(unknown)
    k = 2 if FRINGE_PX * ppu < 3 else 3
    for _ in range(MAX_STEPS):
        avail = region & ~covered
        # what a placed block leaves of the region's fringe (its outline, rounding) is no block
        todo = opened(avail, k) & ~aside
        first = np.flatnonzero(todo)
        if first.size == 0:
            break
        r, c = divmod(int(first[0]), width)
        row = todo[r, c:]
        run = int(np.argmin(np.append(row, False)))
        veil = unknown & ~covered
        left, up = _hidden_run(veil[r, :c]), _hidden_run(veil[:r, c])
        avail_i = _integral(avail)
        best = rects.best(avail_i, unknown_i, r, c, left, up)
        shape = _best_shape(shapes, avail, avail_i, unknown, run, r, c, left, up)
        if shape is not None and (best is None or shape.gain > best.gain):
            best = shape
        if best is None:
            aside[r, c:c + run] = True
            continue
        _place(covered, best)
        placed.append(best)
    return placed, covered


def _rect_match(long_px: float, short_px: float, ppu: float) -> tuple[str, float] | None:
    """The rectangular type whose nominal size best matches (long, short) px, and its error
    (px), if within 1.5 px + 10 % on each side."""
    best: tuple[str, float] | None = None
    for block_type in _RECTS:
        w, h = BLOCK_SIZES[block_type]
        lo, sh = max(w, h) * ppu, min(w, h) * ppu
        err = max(abs(long_px - lo) / (1.5 + 0.1 * lo), abs(short_px - sh) / (1.5 + 0.1 * sh))
        if err <= 1.0 and (best is None or err < best[1]):
            best = (block_type, err)
    return best


def fit_single(piece: np.ndarray, ppu: float, material: str, ox: float = 0.0,
               oy: float = 0.0) -> BlockFit | None:
    """One block explaining a whole piece (bool mask, corner at px (ox, oy)) at any angle: a
    disc of a round type's size or a rectangle of a rectangular type's; None otherwise."""
    pts = cv2.findNonZero(piece.view(np.uint8))
    if pts is None or len(pts) < 3:
        return None
    area = float(len(pts))
    (ccx, ccy), rad = cv2.minEnclosingCircle(pts)
    for block_type in ("Circle", "CircleSmall"):
        r = (circle_radius(block_type) or 0.0) * ppu
        if abs(rad + 0.5 - r) <= 1.0 + 0.1 * r and area >= 0.8 * math.pi * r * r:
            return BlockFit(block_type, material, ox + ccx + 0.5, oy + ccy + 0.5, 0.0,
                            min(1.0, area / (math.pi * r * r)))
    (cx, cy), (w, h), _ = cv2.minAreaRect(pts)
    w, h = w + 1.0, h + 1.0  # pixel centres → pixel extents
    if area < 0.85 * w * h:
        return None
    match = _rect_match(max(w, h), min(w, h), ppu)
    if match is None:
        return None
    box = cv2.boxPoints(((cx, cy), (w, h), _))
    edges = [box[(i + 1) % 4] - box[i] for i in range(4)]
    longest = max(edges, key=lambda e: float(np.hypot(*e)))
    screen_deg = math.degrees(math.atan2(float(longest[1]), float(longest[0])))
    block_type = match[0]
    bw, bh = BLOCK_SIZES[block_type]
    world = -screen_deg if bw >= bh else 90.0 - screen_deg
    world = (world + 90.0) % 180.0 - 90.0
    if abs(world) < 1.0:
        world = 0.0
    elif abs(abs(world) - 90.0) < 1.0:
        world = 90.0
    return BlockFit(block_type, material, ox + cx + 0.5, oy + cy + 0.5, world,
                    min(1.0, area / (w * h)))


def _grown(piece: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """``piece`` grown by a pixel into the hidden pixels around it (its outline, removed as
    a seam, or a pig's rim in front of it)."""
    near = cv2.dilate(piece.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    return piece | (near & unknown)


def fit_region(region: np.ndarray, ppu: float, material: str, ox: int = 0, oy: int = 0,
               unknown: np.ndarray | None = None) -> tuple[list[BlockFit], int]:
    """Blocks explaining one region (bool (h, w) mask, its corner at screen px (ox, oy)) at
    ``ppu`` px per unit (module docstring). ``unknown`` (bool, same shape) marks pixels the
    region may hide under (a pig or bird in front, a neighbour's outline): a block may cover
    them without penalty. Returns the fits (positions in screen px) and the number of region
    pixels no fit explains."""
    region = np.ascontiguousarray(region, dtype=bool)
    unknown = (np.zeros_like(region) if unknown is None
               else np.ascontiguousarray(unknown, dtype=bool) & ~region)
    single = fit_single(_grown(region, unknown), ppu, material, ox, oy)
    if single is not None and single.score >= SINGLE_SCORE:
        return [single], 0
    placed, covered = _scan(region, unknown, ppu)
    fits = [BlockFit(b.template.type, material, ox + b.x + b.template.origin[0],
                     oy + b.y + b.template.origin[1], b.template.rotation,
                     b.free / b.template.area) for b in placed]
    rest = (region & ~covered).view(np.uint8)
    smallest = min(t.area for t in templates(round(ppu, 4)))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(rest, connectivity=4)
    unexplained = 0
    for i in range(1, n):
        x, y, w, h, a = (int(v) for v in stats[i])
        if a < MIN_PIECE * smallest:
            continue
        piece = labels[y:y + h, x:x + w] == i
        fit = fit_single(_grown(piece, unknown[y:y + h, x:x + w]), ppu, material, ox + x,
                         oy + y)
        if fit is None:
            unexplained += a
        else:
            fits.append(fit)
    return fits, unexplained
