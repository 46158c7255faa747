"""Which camera and sling show a screenshot: the screen ↔ world mapping of a rebuilt level.

Frames: screen px, y down (continuous: pixel i covers [i, i+1)); world units, y up, ground
surface at Y = −3.5. The simulator's camera (:mod:`game.camera`, ``../shared/science-birds.md``
§1.4) maps ``px = W/2 + ppu·X``, ``py = H/2 − ppu·(Y − camera_y)`` with ``ppu = W / view``
(``view`` the level's Camera ``maxWidth``), and draws the sling box ``18 × 64`` px at
28 px/unit (scaled with ppu), its reference point on the bird's rest point
``Slingshot + (−0.15, 0.8)``.

Four measurements (:class:`Measured`) fix the four unknowns (view, camera_y, Slingshot x, y):
the box's centre column, its top row, its scale ``s = w + h`` (the sum, because vision may
trade a pixel of width for one of height) and the ground surface row. The scale is the least
precise: ``s`` is good to a pixel or two of ~80, a few per cent of the view. Level files use
round numbers, so :func:`view_from` tries every view width on the 0.5-unit grid within
:data:`VIEW_SEARCH` of the scale's estimate, puts camera_y and the sling on the 0.5-unit grid
too, and keeps the hypothesis whose *predicted* sling box and ground row (drawn exactly as the
simulator draws them) lie within :data:`SNAP_PX` of the measurements — the sling's distance
from the screen's centre (hundreds of px) then pins the scale to a fraction of a per cent.
Where no round hypothesis fits (a real game, an odd level), the continuous estimates are used
and :attr:`ViewFit.snapped` is False.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from game.camera import BIRD_REST_OFFSET, GROUND_Y, SLING_BOX_AT_28PPU, Camera, sling_box

__all__ = ["Measured", "ViewFit", "view_from"]

#: The sling box scale s = w + h (px) at 28 px per unit (game.camera.SLING_BOX_AT_28PPU).
SLING_SCALE_AT_28PPU = float(sum(SLING_BOX_AT_28PPU))
#: The grid (units) level files put camera and sling on, the largest miss (px) of a snapped
#: hypothesis, and the view widths tried, as a share around the sling box's estimate.
SNAP_UNITS = 0.5
SNAP_PX = 1.5
VIEW_SEARCH = 0.04


@dataclass(frozen=True)
class Measured:
    """What a screenshot says about its camera (px, y down): ``width`` × ``height`` the
    screen, ``cx`` the sling box's centre column, ``top`` its top row, ``s`` its scale
    w + h, ``ground`` the ground surface row."""

    width: int
    height: int
    cx: float
    top: float
    s: float
    ground: float

    def __post_init__(self) -> None:
        if self.width < 16 or self.height < 16:
            raise ValueError(f"expected a screen of at least 16×16 px, got "
                             f"{self.width}×{self.height}")
        if not self.s > 0 or not all(math.isfinite(v) for v in (self.cx, self.top,
                                                                  self.ground)):
            raise ValueError(f"expected a sling box of positive size and finite rows, got "
                             f"s={self.s}, cx={self.cx}, top={self.top}, ground={self.ground}")


@dataclass(frozen=True)
class ViewFit:
    """Where a screenshot sits in the world: ``camera`` (screen ↔ world), ``slingshot`` the
    level's Slingshot element (world units), ``snapped`` True when the values are the round
    ones that reproduce the measurements, ``residual_px`` the largest difference between
    what this camera and sling predict and what was measured (px)."""

    camera: Camera
    slingshot: tuple[float, float]
    snapped: bool
    residual_px: float


def _on_grid(value: float) -> float:
    return round(value / SNAP_UNITS) * SNAP_UNITS + 0.0


def _hypothesis(m: Measured, view: float, on_grid: bool) -> ViewFit:
    """The camera and sling of view width ``view`` that reproduce the measurements (their
    values on the grid if ``on_grid``), and how well they do."""
    ppu = m.width / view
    cam_y = (m.ground - m.height / 2) / ppu + GROUND_Y
    if on_grid:
        cam_y = _on_grid(cam_y)
    cam = Camera(y=float(cam_y), max_width=float(view), width=m.width, height=m.height)
    w_model = max(3, int(round(SLING_BOX_AT_28PPU[0] * ppu / 28.0)))
    rest = cam.to_world([[m.cx, m.top + 0.65 * w_model]])[0]
    sling = (float(rest[0]) - BIRD_REST_OFFSET[0], float(rest[1]) - BIRD_REST_OFFSET[1])
    if on_grid:
        sling = (_on_grid(sling[0]), _on_grid(sling[1]))
    bx, by, bw, bh = sling_box(cam, sling)
    residual = max(abs(bx + bw / 2 - m.cx), abs(by - m.top), abs(cam.ground_row - m.ground),
                   abs(bw + bh - m.s) / 2)
    return ViewFit(cam, sling, on_grid, float(residual))


def view_from(m: Measured) -> ViewFit:
    """The camera and sling that show the measurements (module docstring).

    >>> fit = view_from(Measured(840, 480, 192.0, 332.0, 83.0, 394.0))
    >>> fit.camera.max_width, fit.camera.y, fit.slingshot, fit.snapped
    (30.0, 2.0, (-8.0, -2.5), True)
    >>> view_from(Measured(640, 480, 97.5, 245.0, 54.0, 286.0)).camera.max_width
    35.0
    >>> odd = view_from(Measured(840, 480, 203.0, 330.0, 80.0, 400.0))
    >>> odd.snapped, round(odd.camera.max_width, 2)
    (False, 30.75)
    """
    view0 = m.width * SLING_SCALE_AT_28PPU / (28.0 * m.s)
    lo, hi = view0 * (1 - VIEW_SEARCH), view0 * (1 + VIEW_SEARCH)
    grid = np.arange(math.ceil(lo / SNAP_UNITS), math.floor(hi / SNAP_UNITS) + 1) * SNAP_UNITS
    best: ViewFit | None = None
    best_score = math.inf
    for view in grid.tolist():
        fit = _hypothesis(m, float(view), True)
        # a tie is broken towards the scale the sling box itself suggests
        score = fit.residual_px + abs(view - view0) / view0 * m.s / 2
        if fit.residual_px <= SNAP_PX and score < best_score:
            best, best_score = fit, score
    return best if best is not None else _hypothesis(m, view0, False)
