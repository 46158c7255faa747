"""The zone world as the search sees it: which zones are solid, which pass the goal test, the
heuristic distance of each (steps 1 and 3 of the paper's Section 3.5), and zone queries.

Zones are indexed [row, col] of a :class:`planner.zones.ZoneGrid`; rows above the image are
air, rows below it ground, columns outside it out of the game (a bird leaving left or right is
lost). Positions in **image px (y down)**; normals **y up**.
"""

from __future__ import annotations

import math

import numpy as np

from game.cells import FLIGHT_FREE
from planner.heuristic import distance_field, line_pixels
from planner.zones import ZoneGrid

# Zone edges (image space): the neighbour through BOTTOM is one zone further down the image.
LEFT, BOTTOM, RIGHT, TOP = 0, 1, 2, 3
#: (row, col) step to the neighbour through each edge
STEP = {LEFT: (0, -1), BOTTOM: (1, 0), RIGHT: (0, 1), TOP: (-1, 0)}
#: the same edge seen from that neighbour
OPPOSITE = {LEFT: RIGHT, RIGHT: LEFT, TOP: BOTTOM, BOTTOM: TOP}
#: unit normal (y up) of an edge, pointing out of the zone through it
OUTWARD = {LEFT: (-1.0, 0.0), RIGHT: (1.0, 0.0), TOP: (0.0, 1.0), BOTTOM: (0.0, -1.0)}

#: class of a zone entered (``ZoneSpace.zone_class``)
OUT, GOAL, FREE, SOLID = 0, 1, 2, 3


class ZoneSpace:
    """Solidity, goal zones and heuristic of one scene and target (built once per plan).

    ``h`` (R, C) float: shortest free-zone path length (px) to the target's zone;
    ``goal`` (R, C) bool: zones passing the goal test — they hold the target's type, their
    centre lies within ``goal_radius`` + e px of the target point and no obstacle pixel lies on
    the straight line between them; ``zone_class`` (R, C) int8: GOAL, SOLID or FREE.
    """

    def __init__(self, grid: ZoneGrid, target: tuple[float, float], target_type: int,
                 goal_radius: float) -> None:
        self.grid, self.e = grid, float(grid.edge)
        self.target = target
        self.rows, self.cols = grid.shape
        self.solid = grid.solid
        self.inside_col = grid.inside_columns()
        has_t = grid.contains_type(target_type)
        tr, tc = grid.zone_of(*target)
        tr = min(max(tr, 0), self.rows - 1)
        tc = min(max(tc, 0), self.cols - 1)
        passable = ~self.solid | has_t
        self.h = distance_field(passable, (tr, tc), self.e)
        self.goal = self._goal_zones(has_t, target_type, goal_radius)
        self.zone_class = np.where(self.goal, GOAL,
                                   np.where(self.solid, SOLID, FREE)).astype(np.int8)

    def _goal_zones(self, has_t: np.ndarray, target_type: int, goal_radius: float) -> np.ndarray:
        """(R, C) bool: zones passing the goal test (type, distance, clear line)."""
        e, (tx, ty) = self.e, self.target
        types_px = self.grid.representation[..., 0]
        goal = np.zeros_like(has_t)
        radius = goal_radius + e
        h, w = types_px.shape
        blocking = ~np.isin(types_px, (*FLIGHT_FREE, target_type))
        for r, c in zip(*np.nonzero(has_t)):
            cx, cy = self.grid.centre(int(r), int(c))
            if math.hypot(cx - tx, cy - ty) > radius:
                continue
            xs, ys = line_pixels(cx, cy, tx, ty)
            ok = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
            if not blocking[ys[ok], xs[ok]].any():
                goal[r, c] = True
        return goal

    def is_solid(self, r: int, c: int) -> bool:
        """Zone (r, c) is an obstacle (rows below the grid are ground, above it air)."""
        if r < 0:
            return False
        if r >= self.rows:
            return True
        return bool(self.solid[r, c])

    def col_ok(self, c: int) -> bool:
        """Column ``c`` is inside the game."""
        return 0 <= c < self.cols and bool(self.inside_col[c])

    def heur(self, r: int, c: int) -> float:
        """Heuristic distance (px) of zone (r, c) to the target; air above the image costs
        its height on top of the top row's distance."""
        if r < 0:
            return float(self.h[0, c]) + (-r) * self.e
        return float(self.h[min(r, self.rows - 1), c])

    def is_goal(self, r: int, c: int) -> bool:
        """Zone (r, c) passes the goal test."""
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
        ox, oy = OUTWARD[edge]
        return -ox, -oy

    def support_normal(self, r: int, c: int, fallback: tuple[float, float]
                       ) -> tuple[float, float]:
        """Outward normal (y up) of the solid zone (r, c) carrying a slide; ``fallback`` where
        the zone has none (below the grid, or no edge pixels)."""
        if not 0 <= r < self.rows:
            return (0.0, 1.0)  # the ground below the grid faces up
        n = self.grid.normal[r, c]
        nx, ny = float(n[0]), float(n[1])
        if math.hypot(nx, ny) < 0.5:
            return fallback
        return nx, ny

    def edge_verts(self, r: int, c: int, edge: int
                   ) -> tuple[tuple[float, float], tuple[float, float]]:
        """The two end points (image px) of ``edge`` of zone (r, c)."""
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

    def edge_midpoint(self, r: int, c: int, edge: int) -> tuple[float, float]:
        """Centre (image px) of ``edge`` of zone (r, c): where the paper's rebounds happen."""
        (ax, ay), (bx, by) = self.edge_verts(r, c, edge)
        return 0.5 * (ax + bx), 0.5 * (ay + by)
