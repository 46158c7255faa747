"""The scene representation R of *Behind The Corner* (Section 3.2): square zones of edge e.

A **representation** is an (H, W, 3) uint8 image, whatever produced it (the authors' BTC PNGs,
840×385, or vision on an 840×480 screenshot): channel 0 the object type id (0 background,
1 ground, 2 hill, 3 sling, 4–8 birds red/yellow/blue/black/white, 9 pig, 10 ice, 11 wood,
12 stone, 18 TNT), channels 1–2 the outward edge normal stored as (n_x + 127, n_y + 127) in
image coordinates (y down); (0, 0) means "no edge here". Everything below the image is ground.

A :class:`ZoneGrid` reduces it to zones: per zone the object type and the outward normal. Unlike
the authors' grid (anchored at the image corner, so a scene shifted by a few pixels is cut
differently), the grid is **anchored at a chosen point** — the planner uses the launch point —
so a translated scene gives the same zones relative to the launch point.

Frames: zone (row, col) covers image pixels x ∈ [x0 + col·e, x0 + (col+1)·e),
y ∈ [y0 + row·e, y0 + (row+1)·e) (image px, y down). Normals are stored as unit vectors in the
**y-up** physics frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from game.cells import FLIGHT_FREE, Cell


class RepresentationError(ValueError):
    """A representation image is not the expected (H, W, 3) uint8 type/normal encoding."""


def check_representation(representation: np.ndarray) -> np.ndarray:
    """Return ``representation`` as a C-contiguous (H, W, 3) uint8 array or raise.

    >>> check_representation(np.zeros((4, 5, 3), np.uint8)).shape
    (4, 5, 3)
    """
    arr = np.asarray(representation)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise RepresentationError(f"expected an (H, W, 3) representation, got shape {arr.shape}")
    if arr.dtype != np.uint8:
        raise RepresentationError(f"expected dtype uint8, got {arr.dtype}")
    return np.ascontiguousarray(arr)


def load_representation(path: str | Path) -> np.ndarray:
    """Read a representation PNG into an (H, W, 3) uint8 array (channel 0 = type id)."""
    p = Path(path)
    if not p.is_file():
        raise RepresentationError(f"no representation image at {p}")
    try:
        with Image.open(p) as img:
            if img.mode not in ("RGB", "RGBA"):
                raise RepresentationError(
                    f"expected an RGB representation PNG, got mode {img.mode} ({p})")
            arr = np.array(img.convert("RGB"))
    except (OSError, SyntaxError) as exc:  # PIL: not an image, truncated, unreadable
        raise RepresentationError(f"cannot read the representation image {p} ({exc})") from exc
    return check_representation(arr)


def decode_normals(representation: np.ndarray) -> np.ndarray:
    """Per-pixel outward normals, (H, W, 2) float32 in the **y-up** frame; 0 where no edge.

    >>> r = np.zeros((1, 1, 3), np.uint8); r[0, 0] = (1, 127, 0)   # ground: (0, -127) image = up
    >>> decode_normals(r)[0, 0].tolist()
    [0.0, 127.0]
    """
    ch1 = representation[..., 1].astype(np.float32)
    ch2 = representation[..., 2].astype(np.float32)
    has = (representation[..., 1] != 0) | (representation[..., 2] != 0)
    out = np.zeros((*representation.shape[:2], 2), np.float32)
    out[..., 0] = np.where(has, ch1 - 127.0, 0.0)
    out[..., 1] = np.where(has, -(ch2 - 127.0), 0.0)
    return out


@dataclass(frozen=True, eq=False)
class ZoneGrid:
    """Zones of edge ``edge`` px over a representation, grid anchored so that ``anchor`` (image
    px) is a zone corner.

    Attributes (arrays indexed [row, col]):
    ``types`` (R, C) uint8 — the zone's object type: the most frequent obstacle type if the zone
    is solid, else 0 (background). ``solid`` (R, C) bool — at least ``solid_fraction`` of the
    zone's pixels are obstacles (any type but background, sling and birds). ``normal`` (R, C, 2)
    float64 — mean outward unit normal of the zone's edge pixels, y-up, (0, 0) if none.
    ``x0, y0`` — image px of zone (0, 0)'s top-left corner (may be negative). Rows extend at
    least one zone below the image, where everything is ground with normal up.
    """

    representation: np.ndarray
    edge: int
    anchor: tuple[int, int] = (0, 0)
    solid_fraction: float = 0.5
    types: np.ndarray = field(init=False, repr=False)
    solid: np.ndarray = field(init=False, repr=False)
    normal: np.ndarray = field(init=False, repr=False)
    x0: int = field(init=False)
    y0: int = field(init=False)

    def __post_init__(self) -> None:
        rep = check_representation(self.representation)
        e = int(self.edge)
        if e < 1 or e > 64:
            raise ValueError(f"edge length must be 1..64 px, got {self.edge}")
        if not 0.0 < self.solid_fraction <= 1.0:
            raise ValueError(f"solid_fraction must be in (0, 1], got {self.solid_fraction}")
        h, w = rep.shape[:2]
        ax, ay = (int(round(self.anchor[0])), int(round(self.anchor[1])))
        # Zone (0, 0) starts at the last grid line at or left of / above the image corner.
        x0 = ax % e - e if ax % e else 0
        y0 = ay % e - e if ay % e else 0
        cols = -(-(w - x0) // e)
        rows = -(-(h - y0) // e) + 1  # at least one full row of ground below the image
        pw, ph = cols * e, rows * e
        types = np.zeros((ph, pw), np.uint8)
        normals = np.zeros((ph, pw, 2), np.float32)
        types[-y0:-y0 + h, -x0:-x0 + w] = rep[..., 0]
        normals[-y0:-y0 + h, -x0:-x0 + w] = decode_normals(rep)
        types[-y0 + h:, :] = Cell.GROUND
        normals[-y0 + h:-y0 + h + 1, -x0:-x0 + w, 1] = 127.0  # the ground's surface faces up
        obstacle = ~np.isin(types, FLIGHT_FREE)
        blocks = obstacle.reshape(rows, e, cols, e)
        frac = blocks.mean(axis=(1, 3))
        solid = frac >= self.solid_fraction - 1e-12
        # Most frequent obstacle type per zone, vectorised over the few types present.
        tblocks = types.reshape(rows, e, cols, e)
        present = [int(t) for t in np.unique(types) if int(t) not in FLIGHT_FREE]
        zone_types = np.zeros((rows, cols), np.uint8)
        if present:
            counts = np.stack([(tblocks == t).sum(axis=(1, 3)) for t in present], axis=-1)
            zone_types = np.asarray(present, np.uint8)[np.argmax(counts, axis=-1)]
        zone_types = np.where(solid, zone_types, Cell.BACKGROUND).astype(np.uint8)
        nsum = normals.reshape(rows, e, cols, e, 2).sum(axis=(1, 3)).astype(np.float64)
        nlen = np.hypot(nsum[..., 0], nsum[..., 1])
        unit = np.where(nlen[..., None] > 1e-9, nsum / np.maximum(nlen, 1e-9)[..., None], 0.0)
        object.__setattr__(self, "representation", rep)
        object.__setattr__(self, "edge", e)
        object.__setattr__(self, "types", zone_types)
        object.__setattr__(self, "solid", solid)
        object.__setattr__(self, "normal", unit)
        object.__setattr__(self, "x0", int(x0))
        object.__setattr__(self, "y0", int(y0))

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the zone grid."""
        rows, cols = self.solid.shape
        return int(rows), int(cols)

    def zone_of(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the zone holding image pixel (x, y) (y down).

        >>> g = ZoneGrid(np.zeros((20, 30, 3), np.uint8), 8, anchor=(5, 5))
        >>> g.x0, g.y0, g.zone_of(5, 5), g.zone_of(4.9, 5)
        (-3, -3, (1, 1), (1, 0))
        """
        return (int(np.floor((y - self.y0) / self.edge)), int(np.floor((x - self.x0) / self.edge)))

    def corner(self, row: int, col: int) -> tuple[float, float]:
        """Image px of the top-left corner of zone (row, col)."""
        return (float(self.x0 + col * self.edge), float(self.y0 + row * self.edge))

    def centre(self, row: int, col: int) -> tuple[float, float]:
        """Image px of the centre of zone (row, col)."""
        return (self.x0 + (col + 0.5) * self.edge, self.y0 + (row + 0.5) * self.edge)

    def contains_type(self, type_id: int) -> np.ndarray:
        """(R, C) bool: the zone holds at least one pixel of ``type_id`` (the goal test's
        "any value in the range of the edge length equals T(H)")."""
        rows, cols = self.shape
        e = self.edge
        h, w = self.representation.shape[:2]
        full = np.zeros((rows * e, cols * e), bool)
        full[-self.y0:-self.y0 + h, -self.x0:-self.x0 + w] = self.representation[..., 0] == type_id
        return np.asarray(full.reshape(rows, e, cols, e).any(axis=(1, 3)))

    def inside_columns(self) -> np.ndarray:
        """(C,) bool: the zone column overlaps the image (a bird leaving left/right is lost)."""
        w = self.representation.shape[1]
        left = self.x0 + np.arange(self.shape[1]) * self.edge
        return (left + self.edge > 0) & (left < w)
