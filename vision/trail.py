"""The last shot's trail: the white dots both games leave along a bird's flight.

Frames: screen pixels, x right, **y down**. Trail points are continuous coordinates — pixel
(i, j) covers [i, i + 1) × [j, j + 1), its centre is (i + 0.5, j + 0.5) — the frame of the
ground truth's ``Trajectory`` (Science Birds, the simulator), so a trail seen here and one the
server sends compare directly. A sling box is (x, y, w, h) px as vision reports it.

Two steps, both pure array functions:

1. **Dots** (:func:`find_dots`). The dots are neutral white or grey (the Chrome game alternates
   white crosses, white squares and faint grey squares, about 3 px across; the simulator draws
   white discs) and the sky behind them is blue, so a dot is a small spot *less blue* than its
   surroundings in B − R — also where the Chrome game's grey dots are darker than a cloud,
   where plain brightness would miss them. A black-hat of B − R (closing minus image) with a
   square a little wider than a dot keeps only spots smaller than the square; its local maxima
   that stand alone (few strong pixels around: no texture, no cloud edge, no HUD digit) are
   the dots, each placed at the centroid of the response around it. Orange, brown and green
   things (wood, the sling, hills, pigs, grass) have no blue to lose: they do not respond.
2. **The trail** (:func:`chain`). The flight starts at the sling and is smooth: from the dots
   nearest the sling's reference point (not on the sling: a white dot over its wood has no
   blue to lose), a chain is grown dot by dot — the next dot is the first one ahead of the
   last within a small lateral tolerance of the path's continuation, the parabola (in the
   frame of its chord) through the ends and the middle of the last few dots — with up to
   :data:`MAX_GAP` dots missing in a row (hidden behind a block, lost on a cloud). The
   longest chain of at least :data:`MIN_DOTS` dots whose path bends downward (gravity) is the
   trail, in flight order. Clutter that happens to be dot-like (ice glints, debris, an egg,
   snow on a hill, grass tips) is not on a smooth chain from the sling.

It ends where the dots stop being one smooth path: an impact, a tap (a yellow bird's faster,
farther dots; a blue bird's split, of which one branch is followed), the screen's edge. Sizes
follow the sling (its w + h, 62–91 px fully zoomed out), the black-hat's square never below 5
px (the Chrome game's dots keep their size at any zoom). :func:`find_trail` does both;
``vision.pipeline.analyse`` calls it (``Scene.trail``). About 1.5 ms per 840×480 screenshot
(``cornershot bench vision --trail-only``; ``benchmarks/RESULTS.md``).

>>> img = np.zeros((480, 840, 3), np.uint8); img[:] = (148, 206, 222)     # blue sky
>>> xs = np.arange(200, 600, 10)
>>> ys = 280 - 1.2 * (xs - 190) + 0.003 * (xs - 190) ** 2                  # a flight, y down
>>> for x, y in zip(xs, ys):
...     _ = cv2.circle(img, (int(x), int(round(y))), 1, (255, 255, 255), -1)
>>> trail = find_trail(img, (180, 262, 18, 64))
>>> len(trail), trail[0], trail[-1]
(40, (200.5, 268.5), (590.5, 280.5))
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from game.launch.aibirds2014 import reference_point

Point = tuple[float, float]

#: The sling's w + h at which the sizes below are given (the 2014 game fully zoomed out).
REFERENCE_SCALE = 85.0
#: Side of the black-hat's square (px at the reference scale): a little wider than a dot; never
#: less than 5 px, as the Chrome game draws its dots 3–4 px wide at any zoom (the simulator
#: 0.12 units).
KERNEL_PX = 7
MIN_KERNEL_PX = 5
#: A dot's response (B − R units) must reach this much.
MIN_RESPONSE = 10
#: A dot's core is white or grey: its channels differ by at most this much (the blue sky's
#: by 30–75, grass and pigs by more).
MAX_CHROMA = 40
#: At most this share of a dot's window (the kernel + 2 px on each side) may respond: a dot
#: stands alone, texture and edges do not.
MAX_BUSY = 0.25
#: Steps between dots, as shares of the sling's w + h (the games: 0.09–0.13).
MIN_STEP, MAX_STEP = 0.035, 0.3
#: Seeds: dots within this many sling sizes of the reference point, nearest first.
SEED_RADIUS = 0.8
MAX_SEEDS = 10
#: The next dot lies within BASE + REL × (its distance ahead) px of the path's continuation.
TOL_BASE, TOL_REL = 1.5, 0.08
#: The path's continuation is the parabola through the ends and the middle of its last SPAN
#: dots, or of its last SHORT_SPAN where that finds no dot.
SPAN, SHORT_SPAN = 7, 4
#: Dots that may be missing in a row.
MAX_GAP = 3
#: Fewest dots in a trail, and the least it turns (gravity) between its halves.
MIN_DOTS = 6
MIN_TURN_DEG = 1.5
#: Dots are looked for from this many sling sizes left of the sling's box on.
LEFT_OF_SLING = 0.5
#: Dots this close above the ground row are grass, not trail (px at the reference scale: the
#: Chrome game's blades stand 15 px tall).
GRASS_PX = 16


def _scaled(px: float, scale: float) -> float:
    return px * max(scale, 1.0) / REFERENCE_SCALE


def _odd(v: float) -> int:
    return max(3, 2 * int(round((v - 1) / 2)) + 1)


def find_dots(image: np.ndarray, scale: float = REFERENCE_SCALE, mask: np.ndarray | None = None,
              rows: int | None = None, x0: int = 0) -> np.ndarray:
    """The trail-dot candidates of an (H, W, 3) uint8 RGB screenshot: an (N, 3) float array
    of (x, y, response), continuous screen px (y down), in row order.

    ``scale`` is the sling's w + h (sizes follow it); ``mask`` an optional (H, W) bool array,
    True where dots may be (e.g. not the HUD); only rows above ``rows`` and columns from
    ``x0`` on are looked at.
    """
    end = image.shape[0] if rows is None else max(0, min(int(rows), image.shape[0]))
    x0 = max(0, min(int(x0), image.shape[1]))
    if end < 8 or image.shape[1] - x0 < 8:
        return np.empty((0, 3))
    sub = image[:end, x0:]
    k = max(MIN_KERNEL_PX, _odd(_scaled(KERNEL_PX, scale)))
    blueness = cv2.subtract(cv2.extractChannel(sub, 2), cv2.extractChannel(sub, 0))
    resp = cv2.morphologyEx(blueness, cv2.MORPH_BLACKHAT,
                            cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)))
    strong = cv2.threshold(resp, MIN_RESPONSE - 1, 1, cv2.THRESH_BINARY)[1]   # 0/1
    peaks = cv2.compare(resp, cv2.dilate(resp, _SQUARE5), cv2.CMP_GE)
    peaks = cv2.bitwise_and(peaks, peaks, mask=strong)
    found = cv2.findNonZero(_first_of_ties(peaks))
    if found is None:
        return np.empty((0, 3))
    xy = found.reshape(-1, 2)
    rgb = sub[xy[:, 1], xy[:, 0]].astype(np.int16)
    xy = xy[rgb.max(axis=1) - rgb.min(axis=1) <= MAX_CHROMA]   # white or grey, not green
    if mask is not None:
        xy = xy[mask[xy[:, 1], xy[:, 0] + x0]]
    xy = xy[_alone(strong, xy, k + 2)]
    out = _centroids(resp, xy)
    out[:, 0] += x0
    return out


_SQUARE5 = np.ones((5, 5), np.uint8)


_ROWS_BEFORE = np.ones((2, 5), np.uint8)
_LEFT = np.ones((1, 2), np.uint8)


def _first_of_ties(peaks: np.ndarray) -> np.ndarray:
    """Of the equal maxima a flat-topped spot has, the first in row order: a peak stays
    unless another lies 1–2 rows above it (±2 columns) or 1–2 columns left in its row."""
    above = np.zeros_like(peaks)
    # a dilation with the anchor on the kernel's last row (column) reaches rows y-1…y
    # (columns x-1…x); one row (column) of shift makes that y-2…y-1 (x-2…x-1)
    above[1:] = cv2.dilate(peaks, _ROWS_BEFORE, anchor=(2, 1))[:-1]
    above[:, 1:] |= cv2.dilate(peaks, _LEFT, anchor=(1, 0))[:, :-1]
    return cv2.bitwise_and(peaks, cv2.bitwise_not(above))


def _alone(strong: np.ndarray, xy: np.ndarray, win: int) -> np.ndarray:
    """(N,) bool: at most :data:`MAX_BUSY` of the ``win`` × ``win`` window around each peak
    responds (``strong``: (h, w) 0/1, where the response reaches :data:`MIN_RESPONSE`; a dot
    stands alone, texture, edges and digits do not)."""
    r = win // 2
    padded = cv2.copyMakeBorder(strong, r, r + 1, r, r + 1, cv2.BORDER_CONSTANT, value=0)
    sums = cv2.integral(padded).ravel()             # (h + 2r + 2, w + 2r + 2) int32
    stride = strong.shape[1] + 2 * r + 2
    top_left = xy[:, 1] * stride + xy[:, 0]          # the window's corners, padded frame
    busy = (sums[top_left + win * stride + win] - sums[top_left + win]
            - sums[top_left + win * stride] + sums[top_left])
    return busy <= max(MAX_BUSY * win * win, 16)  # a 4 × 4 dot, with its rim


#: (25, 3): for the 5 × 5 window in row order, the weights of its sum and first moments.
_MOMENTS = np.array([(1.0, dx, dy) for dy in range(-2, 3) for dx in range(-2, 3)])


def _centroids(resp: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Each peak at (x, y) (pixel indices) moved to the response-weighted centroid of the 5×5
    window around it, twice (the first window, around the first of a spot's tied maxima, may
    cut the spot's far side); returns (N, 3) (x, y, peak response) in continuous px."""
    pad = np.pad(resp, 2)
    flat = pad.ravel()
    stride = pad.shape[1]
    offs = np.array([dy * stride + dx for dy in range(-2, 3) for dx in range(-2, 3)])
    h, w = resp.shape
    ix, iy = xy[:, 0].astype(np.int64), xy[:, 1].astype(np.int64)
    cx, cy = ix.astype(np.float64), iy.astype(np.float64)
    for _ in range(2):
        win = flat[((iy + 2) * stride + ix + 2)[:, None] + offs[None, :]]   # (N, 25)
        m = win.astype(np.float64) @ _MOMENTS                              # sum, Σdx, Σdy
        total = np.maximum(m[:, 0], 1e-9)
        cx, cy = ix + m[:, 1] / total, iy + m[:, 2] / total
        ix = np.clip(np.rint(cx).astype(np.int64), 0, w - 1)
        iy = np.clip(np.rint(cy).astype(np.int64), 0, h - 1)
    peak = resp[xy[:, 1], xy[:, 0]].astype(np.float64)
    return np.stack([cx + 0.5, cy + 0.5, peak], axis=1)


class _Grid:
    """Dots bucketed by cell for the nearest-dot queries of :func:`chain`."""

    def __init__(self, xs: list[float], ys: list[float], cell: float) -> None:
        self.xs, self.ys, self.cell = xs, ys, cell
        self.cells: dict[tuple[int, int], list[tuple[int, float, float]]] = {}
        for i, (x, y) in enumerate(zip(xs, ys)):
            self.cells.setdefault((int(x // cell), int(y // cell)), []).append((i, x, y))

    def in_box(self, x0: float, y0: float, x1: float,
               y1: float) -> list[tuple[int, float, float]]:
        """The dots (index, x, y) in the cells that the box [x0, x1] × [y0, y1] touches."""
        c, cells = self.cell, self.cells
        out: list[tuple[int, float, float]] = []
        gy0, gy1 = int(y0 // c), int(y1 // c) + 1
        for gx in range(int(x0 // c), int(x1 // c) + 1):
            for gy in range(gy0, gy1):
                found = cells.get((gx, gy))
                if found:
                    out.extend(found)
        return out


def _frame(a: Point, c: Point) -> tuple[float, float, float, float]:
    """The local frame of a chord a → c: its origin a and unit direction (ux, uy)."""
    dx, dy = c[0] - a[0], c[1] - a[1]
    n = math.hypot(dx, dy) or 1.0
    return a[0], a[1], dx / n, dy / n


def _next(grid: _Grid, pts: list[Point], reach: float, lo: float, taken: set[int],
          span: int) -> int | None:
    """The dot that continues the path ``pts`` (screen px): ahead of its last point by lo…reach
    px along the path, within a lateral tolerance of the path's continuation — the parabola
    (in the frame of its chord) through the oldest, a middle and the last of its last ``span``
    points, or the straight line through two — the first such dot along it."""
    window = pts[-span:]
    a, c = window[0], window[-1]
    b = window[len(window) // 2]
    ox, oy, ux, uy = _frame(a, c)
    uc = (c[0] - ox) * ux + (c[1] - oy) * uy
    k = 0.0
    if len(window) >= 3:
        ub = (b[0] - ox) * ux + (b[1] - oy) * uy
        vb = -(b[0] - ox) * uy + (b[1] - oy) * ux
        den = ub * (ub - uc)
        k = vb / den if abs(den) > 1e-6 else 0.0
    # the continuation's end, for the box of dots to look at
    ue = uc + reach
    ve = k * ue * reach
    ex, ey = ox + ue * ux - ve * uy, oy + ue * uy + ve * ux
    pad = TOL_BASE + TOL_REL * reach
    best, best_u = None, math.inf
    for j, x, y in grid.in_box(min(c[0], ex) - pad, min(c[1], ey) - pad,
                               max(c[0], ex) + pad, max(c[1], ey) + pad):
        if j in taken:
            continue
        dx, dy = x - ox, y - oy
        u = dx * ux + dy * uy
        ahead = u - uc
        if ahead < lo or ahead > reach or u >= best_u:
            continue
        v = -dx * uy + dy * ux
        if abs(v - k * u * (u - uc)) <= TOL_BASE + TOL_REL * ahead:
            best, best_u = j, u
    return best


def _grow(grid: _Grid, first: int, second: int, lo: float, hi: float,
          grown: dict[int, tuple[list[int], int]]) -> list[int]:
    """The chain of dot indices from ``first`` through ``second`` onwards (see the module
    docstring): each next dot up to :data:`MAX_GAP` typical steps ahead. ``grown`` maps each
    dot of the chains grown before to (its chain, its place in it): a chain that meets one of
    them in two consecutive dots goes on as that one did."""
    xs, ys = grid.xs, grid.ys
    chain = [first, second]
    pts = [(xs[first], ys[first]), (xs[second], ys[second])]
    taken = {first, second}
    steps = [math.hypot(pts[1][0] - pts[0][0], pts[1][1] - pts[0][1])]
    while True:
        typical = sorted(steps[-8:])[len(steps[-8:]) // 2]
        near = 0.5 * min(typical, lo * 2)
        far = min((MAX_GAP + 1) * typical * 1.25, (MAX_GAP + 1) * hi)
        j = None
        # the next dot, mostly; else one after a gap. A long window predicts best where the
        # path bends gently, a short one where it bends fast (the apex of a lob)
        spans = (SPAN, SHORT_SPAN) if len(pts) > SHORT_SPAN else (SPAN,)  # else the same
        for reach in (min(1.6 * typical, hi), far):
            for span in spans:
                j = _next(grid, pts, reach, near, taken, span)
                if j is not None:
                    break
            if j is not None:
                break
        if j is None:
            return chain
        before, here = grown.get(chain[-1]), grown.get(j)
        if before and here and here[0] is before[0] and here[1] == before[1] + 1:
            return chain + here[0][here[1]:]
        p = (xs[j], ys[j])
        gap = max(1, round(math.hypot(p[0] - pts[-1][0], p[1] - pts[-1][1]) / typical))
        steps.append(math.hypot(p[0] - pts[-1][0], p[1] - pts[-1][1]) / gap)
        chain.append(j)
        taken.add(j)
        pts.append(p)


def _bends_down(xs: Sequence[float], ys: Sequence[float]) -> bool:
    """Whether a path (screen px, y down) turns clockwise in the y-up frame by at least
    :data:`MIN_TURN_DEG` between its first and its second half, as gravity bends a flight (a
    row of grass tips or a cloud's edge does not turn)."""
    h = len(xs) // 2
    ax, ay = xs[h] - xs[0], ys[h] - ys[0]
    bx, by = xs[-1] - xs[h], ys[-1] - ys[h]
    cross = ax * by - ay * bx   # y down: a clockwise turn in the y-up frame is positive here
    return cross >= math.sin(math.radians(MIN_TURN_DEG)) * math.hypot(ax, ay) * math.hypot(bx, by)


def chain(dots: np.ndarray, sling: Sequence[float]) -> tuple[Point, ...]:
    """The trail among ``dots`` ((N, ≥ 2) x, y continuous px, y down) of a shot from the sling
    box ``sling`` = (x, y, w, h): points in flight order, () when no chain qualifies."""
    sx, sy, sw, sh = (float(v) for v in sling[:4])
    # the sling and the bird on it are no trail (a dot over them has no blue to lose anyway)
    inside = ((dots[:, 0] >= sx - 2) & (dots[:, 0] <= sx + sw + 2) & (dots[:, 1] >= sy - 2)
              & (dots[:, 1] <= sy + sh + 2))
    dots = dots[~inside]
    if len(dots) < MIN_DOTS:
        return ()
    scale = sw + sh
    rx, ry = reference_point(sling)
    lo, hi = MIN_STEP * scale, MAX_STEP * scale
    xs, ys = dots[:, 0].tolist(), dots[:, 1].tolist()
    grid = _Grid(xs, ys, max(6.0, hi / 2))
    d0 = np.hypot(dots[:, 0] - rx, dots[:, 1] - ry)
    seeds = [int(i) for i in np.argsort(d0, kind="stable")[:MAX_SEEDS]
             if d0[i] <= SEED_RADIUS * scale]
    best: list[int] = []
    grown: dict[int, tuple[list[int], int]] = {}
    for s in seeds:
        if s in best:
            continue
        for nxt in _firsts(dots, d0, s, lo, hi):
            new = _grow(grid, s, nxt, lo, hi, grown)
            for place, i in enumerate(new):
                grown.setdefault(i, (new, place))
            if len(new) > len(best) and _bends_down([xs[i] for i in new],
                                                     [ys[i] for i in new]):
                best = new
            if len(new) >= 2 * MIN_DOTS:
                break
    if len(best) < MIN_DOTS:
        return ()
    return tuple((round(xs[i], 2), round(ys[i], 2)) for i in best)


def _firsts(dots: np.ndarray, d0: np.ndarray, s: int, lo: float, hi: float) -> list[int]:
    """Candidates for the dot after seed ``s``: a step of lo…hi px away, farther from the
    reference point than the seed, nearest first (at most three)."""
    step = np.hypot(dots[:, 0] - dots[s, 0], dots[:, 1] - dots[s, 1])
    ok = (step >= lo) & (step <= hi) & (d0 > d0[s] + 0.3 * step)
    idx = np.flatnonzero(ok)
    return [int(i) for i in idx[np.argsort(step[idx], kind="stable")][:3]]


def find_trail(image: np.ndarray, sling: Sequence[float] | None,
               mask: np.ndarray | None = None, ground_y: int | None = None) -> tuple[Point, ...]:
    """The last shot's trail in an (H, W, 3) uint8 RGB screenshot: (x, y) continuous screen
    px (y down) in flight order, () when there is none (or no sling). ``sling`` the sling
    box (x, y, w, h); ``mask`` optional (H, W) bool, True where dots may be (not the HUD);
    ``ground_y`` the ground row (the grass just above it is left out)."""
    if sling is None:
        return ()
    scale = float(sling[2] + sling[3])
    rows = None if ground_y is None else int(ground_y - _scaled(GRASS_PX, scale))
    x0 = int(sling[0] - LEFT_OF_SLING * scale)   # a flight goes right, from about the sling
    return chain(find_dots(image, scale, mask, rows, x0), sling)
