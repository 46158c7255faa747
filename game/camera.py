"""World ↔ screen mapping of the fully zoomed-out Science Birds camera, and the sling box.

Science Birds draws the level with an orthographic camera; "fully zoom out" (which the game
does on load) makes the view ``max_width`` world units wide, centred on x = 0 and on the
level's ``Camera.y`` vertically (../shared/science-birds.md §1.4). With ``ppu = W / max_width``
pixels per unit:

* ``px = W/2 + ppu·X``
* ``py = H/2 − ppu·(Y − camera_y)``

World coordinates are units with y up (origin the level centre, ground surface at y = −3.5);
screen coordinates are pixels with the origin top-left and y down.

Zooming in (the protocol's 35) narrows the view to the level's ``minWidth`` with its left edge
kept where the zoomed-out view has it (``LeftBound``): the centre moves to
``x = width/2 − maxWidth/2``, so ``px = W/2 + ppu·(X − x)``; :attr:`Camera.x` is that centre.

The sling box is the rectangle vision and the ground truth report for the slingshot. Its
reference point ``(x + 0.5·w, y + 0.65·w)`` (the AIBirds trajectory model's focus point) is
placed on the bird's rest point ``sling + (−0.15, 0.8)``. Its size is ``18 × 64`` px at
28 px/unit (scaled with ``ppu``), so the scene scale ``s = w + h = 82`` px: with the model's
gravity 1 and speed ≈ 2.8 in units of ``s`` per 0.815 s, the bird then flies at ≈ 10 units/s
under ≈ 4.4 units/s², close to Science Birds' own 10 units/s and 0.48·9.81 = 4.7 units/s².
(The Chrome game's slings measure about 15–25 × 46–79 px, depending on the level's zoom.)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

#: Offset of the bird's rest point from the Slingshot element, world units (SLING_SELECT_POS).
BIRD_REST_OFFSET: tuple[float, float] = (-0.15, 0.8)
#: Sling box size in px at 28 px per world unit (840 px over a 30-unit view).
SLING_BOX_AT_28PPU: tuple[int, int] = (18, 64)
#: Ground surface height in world units (every Science Birds level).
GROUND_Y: float = -3.5


class CameraError(ValueError):
    """A camera was given impossible parameters."""


@dataclass(frozen=True)
class Camera:
    """The view: ``max_width`` world units across ``width`` px, centred on (``x``, ``y``) in
    world units (``x`` is 0 when fully zoomed out).

    >>> cam = Camera(y=2.0, max_width=30.0)
    >>> cam.ppu
    28.0
    >>> cam.to_screen([[-8.15, -1.7]]).round(1).tolist()
    [[191.8, 343.6]]
    >>> cam.to_world(cam.to_screen([[1.0, 2.0]])).round(6).tolist()
    [[1.0, 2.0]]
    >>> cam.ground_row
    394
    """

    y: float = 2.0
    max_width: float = 30.0
    width: int = 840
    height: int = 480
    x: float = 0.0

    def __post_init__(self) -> None:
        if not (self.max_width > 0 and np.isfinite(self.max_width)):
            raise CameraError(f"max_width must be a positive number of units, got {self.max_width}")
        if not (np.isfinite(self.y) and np.isfinite(self.x)):
            raise CameraError(f"camera x and y must be finite, got {self.x}, {self.y}")
        if self.width < 16 or self.height < 16:
            raise CameraError(f"screen must be at least 16×16 px, got {self.width}×{self.height}")

    @property
    def ppu(self) -> float:
        """Pixels per world unit."""
        return self.width / self.max_width

    def to_screen(self, points: np.ndarray | list) -> np.ndarray:
        """World points (N, 2) float, y up → screen points (N, 2) float64 px, y down."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty_like(p)
        out[:, 0] = self.width / 2 + self.ppu * (p[:, 0] - self.x)
        out[:, 1] = self.height / 2 - self.ppu * (p[:, 1] - self.y)
        return out

    def to_world(self, points: np.ndarray | list) -> np.ndarray:
        """Screen points (N, 2) px, y down → world points (N, 2) float64 units, y up."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty_like(p)
        out[:, 0] = self.x + (p[:, 0] - self.width / 2) / self.ppu
        out[:, 1] = self.y - (p[:, 1] - self.height / 2) / self.ppu
        return out

    def length_to_screen(self, units: float) -> float:
        """A length in world units → px."""
        return units * self.ppu

    def zoomed(self, view_width: float, full_width: float) -> Camera:
        """This camera narrowed to ``view_width`` units with the left edge of the
        ``full_width`` view kept (Science Birds' zoom).

        >>> Camera(max_width=30.0).zoomed(20.0, 30.0).to_screen([[-15.0, 2.0]]).tolist()
        [[0.0, 240.0]]
        """
        return replace(self, max_width=view_width, x=view_width / 2 - full_width / 2)

    @property
    def ground_row(self) -> int:
        """Screen row (px, y down) of the ground surface y = −3.5, rounded."""
        return int(round(self.height / 2 - self.ppu * (GROUND_Y - self.y)))


def sling_box(camera: Camera, slingshot_xy: tuple[float, float]) -> tuple[int, int, int, int]:
    """The rendered sling box ``(x, y, w, h)`` in screen px (y down) for the Slingshot element
    at ``slingshot_xy`` (world units, y up).

    Its reference point ``(x + 0.5·w, y + 0.65·w)`` lies within 0.5 px of the bird's rest point
    (``game.launch.aibirds2014.reference_point`` truncates it to whole pixels; the launch starts
    there).

    >>> sling_box(Camera(), (-8.0, -2.5))
    (183, 332, 18, 64)
    >>> sling_box(Camera(width=640), (-8.0, -2.5))
    (139, 310, 14, 49)
    """
    k = camera.ppu / 28.0
    w = max(3, int(round(SLING_BOX_AT_28PPU[0] * k)))
    h = max(8, int(round(SLING_BOX_AT_28PPU[1] * k)))
    rest = camera.to_screen([[slingshot_xy[0] + BIRD_REST_OFFSET[0],
                              slingshot_xy[1] + BIRD_REST_OFFSET[1]]])[0]
    x = int(round(rest[0] - 0.5 * w))
    y = int(round(rest[1] - 0.65 * w))
    return (x, y, w, h)

