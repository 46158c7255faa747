"""Step 1 of the search (paper Section 3.5): shortest zone paths from the target, and the
straight-line visibility test of the goal check.

Zone arrays are indexed [row, col] of a :class:`planner.zones.ZoneGrid`; distances are in
image pixels.
"""

from __future__ import annotations

import math

import numpy as np

#: distance given to zones from which the target cannot be reached through free zones
UNREACHABLE = 1.0e6


def distance_field(passable: np.ndarray, source: tuple[int, int], edge: float) -> np.ndarray:
    """Shortest 8-connected path length (px) from ``source`` to every zone through
    ``passable`` zones, moves costing ``edge`` (straight) or ``edge·√2`` (diagonal).

    The result equals Dijkstra's; it is computed by vectorised relaxation sweeps (numpy over
    the whole grid, one sweep per path step) instead of a per-zone priority queue.
    Impassable or unreachable zones get :data:`UNREACHABLE`.

    >>> p = np.ones((3, 4), bool); p[0:2, 1] = False
    >>> distance_field(p, (0, 0), 1.0).round(3).tolist()[0]
    [0.0, 1000000.0, 4.828, 5.243]
    """
    if passable.ndim != 2:
        raise ValueError(f"expected a 2-D passable mask, got shape {passable.shape}")
    rows, cols = passable.shape
    r0, c0 = source
    dist = np.full((rows + 2, cols + 2), np.inf)
    ok = np.zeros((rows + 2, cols + 2), bool)
    ok[1:-1, 1:-1] = passable
    if not (0 <= r0 < rows and 0 <= c0 < cols):
        raise ValueError(f"source zone {source} outside the {rows}x{cols} grid")
    dist[r0 + 1, c0 + 1] = 0.0
    ok[r0 + 1, c0 + 1] = True
    diag = edge * math.sqrt(2.0)
    moves = [(-1, 0, edge), (1, 0, edge), (0, -1, edge), (0, 1, edge),
             (-1, -1, diag), (-1, 1, diag), (1, -1, diag), (1, 1, diag)]
    inner = (slice(1, -1), slice(1, -1))
    for _ in range(4 * (rows + cols) + 8):
        best = dist[inner].copy()
        for dr, dc, cost in moves:
            nb = dist[1 + dr:rows + 1 + dr, 1 + dc:cols + 1 + dc] + cost
            np.minimum(best, nb, out=best)
        best = np.where(ok[inner], best, np.inf)
        if np.array_equal(best, dist[inner]):
            break
        dist[inner] = best
    out = dist[inner]
    return np.where(np.isfinite(out), out, UNREACHABLE)


def line_pixels(x0: float, y0: float, x1: float, y1: float) -> tuple[np.ndarray, np.ndarray]:
    """Integer pixels of the digital straight line from (x0, y0) to (x1, y1), both ends
    included — the pixels Bresenham's algorithm visits (one per step of the major axis).

    >>> xs, ys = line_pixels(0, 0, 4, 2)
    >>> list(zip(xs.tolist(), ys.tolist()))
    [(0, 0), (1, 0), (2, 1), (3, 1), (4, 2)]
    """
    ax, ay, bx, by = (int(round(v)) for v in (x0, y0, x1, y1))
    n = max(abs(bx - ax), abs(by - ay))
    if n == 0:
        return np.array([ax]), np.array([ay])
    t = np.arange(n + 1) / n
    # ceil(v - 0.5) rounds halves down, the tie rule of the integer Bresenham formulation
    xs = np.ceil(ax + t * (bx - ax) - 0.5).astype(np.int64)
    ys = np.ceil(ay + t * (by - ay) - 0.5).astype(np.int64)
    return xs, ys
