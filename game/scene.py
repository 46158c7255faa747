"""What vision sees in one screenshot: frozen dataclasses, all in screen pixels (y down).

Every coordinate here is in the screenshot's pixel frame: origin top-left, x right, y down.
Boxes are ``(x, y, w, h)`` with ``(x, y)`` the top-left pixel. Polygons are tuples of ``(x, y)``
integer vertices in the same frame, outer outline, no repeated closing vertex.

>>> s = Sling(179, 262, 18, 73)
>>> s.reference_point, s.scale
((188.0, 273.0), 91)
>>> scene = Scene(840, 480, s, "", pigs=(Pig(560.0, 330.0, 8.0),))
>>> scene.to_json()["reference_point"]
[188.0, 273.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from game.launch import aibirds2014

BIRD_TYPES: tuple[str, ...] = ("red", "yellow", "blue", "black", "white")
MATERIALS: tuple[str, ...] = ("wood", "ice", "stone")

Box = tuple[int, int, int, int]
Polygon = tuple[tuple[int, int], ...]


class SceneError(ValueError):
    """A scene value is malformed (negative size, unknown bird type, ...)."""


def _check_box(name: str, box: tuple) -> Box:
    if len(box) != 4:
        raise SceneError(f"{name}: expected a box (x, y, w, h), got {box!r}")
    x, y, w, h = (int(v) for v in box)
    if w < 0 or h < 0:
        raise SceneError(f"{name}: expected w, h >= 0, got w={w}, h={h}")
    return (x, y, w, h)


def _check_polygon(name: str, polygon: tuple) -> Polygon:
    try:
        return tuple((int(x), int(y)) for x, y in polygon)
    except (TypeError, ValueError) as exc:
        raise SceneError(
            f"{name}: expected a sequence of (x, y) vertices, got {polygon!r}") from exc


def _check_trail(trail: Any) -> tuple[tuple[float, float], ...]:
    try:
        points = tuple((float(x), float(y)) for x, y in trail)
    except (TypeError, ValueError) as exc:
        raise SceneError(f"Scene.trail: expected a sequence of (x, y) points, got {trail!r}"
                         ) from exc
    if not all(math.isfinite(x) and math.isfinite(y) for x, y in points):
        raise SceneError(f"Scene.trail: expected finite (x, y) points, got {points!r}")
    return points


@dataclass(frozen=True)
class Sling:
    """The slingshot's bounding box in screen pixels (y down).

    ``reference_point`` is the AIBirds focus point (x + 0.5·w, y + 0.65·w) truncated to whole
    pixels — the y offset uses the width — as defined once in
    :func:`game.launch.aibirds2014.reference_point`; ``scale`` is w + h (pixels per model unit).
    """

    x: int
    y: int
    w: int
    h: int

    def __post_init__(self) -> None:
        for name in ("x", "y", "w", "h"):
            object.__setattr__(self, name, int(getattr(self, name)))
        if self.w <= 0 or self.h <= 0:
            raise SceneError(f"Sling: expected w, h > 0, got w={self.w}, h={self.h}")

    @property
    def box(self) -> Box:
        return (self.x, self.y, self.w, self.h)

    @property
    def reference_point(self) -> tuple[float, float]:
        return aibirds2014.reference_point(self.box)

    @property
    def scale(self) -> int:
        return self.w + self.h


@dataclass(frozen=True)
class Pig:
    """A pig: centre (x, y) and radius r, screen pixels (y down)."""

    x: float
    y: float
    r: float

    def __post_init__(self) -> None:
        if not self.r > 0:
            raise SceneError(f"Pig: expected a radius > 0, got {self.r!r}")


@dataclass(frozen=True)
class Bird:
    """A bird: type (red/yellow/blue/black/white), centre (x, y) px, on the sling or not."""

    type: str
    x: float
    y: float
    on_sling: bool = False

    def __post_init__(self) -> None:
        if self.type not in BIRD_TYPES:
            raise SceneError(f"Bird: expected a type in {BIRD_TYPES}, got {self.type!r}")


@dataclass(frozen=True)
class Block:
    """A block of wood/ice/stone: axis-aligned bbox (x, y, w, h) and its outline polygon."""

    material: str
    bbox: Box
    polygon: Polygon = ()

    def __post_init__(self) -> None:
        if self.material not in MATERIALS:
            raise SceneError(f"Block: expected a material in {MATERIALS}, got {self.material!r}")
        object.__setattr__(self, "bbox", _check_box("Block.bbox", self.bbox))
        object.__setattr__(self, "polygon", _check_polygon("Block.polygon", self.polygon))


@dataclass(frozen=True)
class TNT:
    """A TNT box: axis-aligned bbox (x, y, w, h) px."""

    bbox: Box

    def __post_init__(self) -> None:
        object.__setattr__(self, "bbox", _check_box("TNT.bbox", self.bbox))


@dataclass(frozen=True)
class Hill:
    """Static terrain (a hill, a ledge, the sling's platform): outline polygon in px."""

    polygon: Polygon

    def __post_init__(self) -> None:
        object.__setattr__(self, "polygon", _check_polygon("Hill.polygon", self.polygon))


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything vision found in one (height × width) screenshot, screen pixels (y down).

    ``sling`` is None when no slingshot was found; ``reason`` then says why ("black screenshot",
    "menu screen", ...) and is "" otherwise. ``ground_y`` is the row of the ground surface (or
    None). ``representation`` is the (height, width, 3) uint8 zone image in the BTC encoding
    (channel 0 type id, channels 1–2 outward normal + 127), or None for unusable input.
    ``trail`` is the last shot's trail (:mod:`vision.trail`): (x, y) points in flight order,
    continuous screen px (pixel (i, j) covers [i, i + 1) × [j, j + 1), as the ground truth's
    ``Trajectory``), () when none is seen.
    """

    width: int
    height: int
    sling: Sling | None
    reason: str = ""
    pigs: tuple[Pig, ...] = ()
    birds: tuple[Bird, ...] = ()
    blocks: tuple[Block, ...] = ()
    tnt: tuple[TNT, ...] = ()
    hills: tuple[Hill, ...] = ()
    ground_y: int | None = None
    representation: np.ndarray | None = field(default=None, repr=False)
    trail: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.width < 0 or self.height < 0:
            raise SceneError(f"Scene: expected a size >= 0, got {self.width}x{self.height}")
        if self.sling is None and not self.reason:
            raise SceneError("Scene: a scene without a sling needs a reason")
        for name in ("pigs", "birds", "blocks", "tnt", "hills"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "trail", _check_trail(self.trail))
        rep = self.representation
        if rep is not None and (rep.dtype != np.uint8 or rep.shape != (self.height, self.width, 3)):
            raise SceneError(
                f"Scene.representation: expected ({self.height}, {self.width}, 3) uint8, "
                f"got {rep.shape} {rep.dtype}"
            )

    @property
    def bird_on_sling(self) -> str | None:
        """The type of the bird sitting on the sling, or None."""
        for bird in self.birds:
            if bird.on_sling:
                return bird.type
        return None

    def to_json(self) -> dict[str, Any]:
        """The ``cornershot vision --json`` record (without its "file" key)."""
        sling = self.sling
        return {
            "width": self.width,
            "height": self.height,
            "sling": None if sling is None else {"x": sling.x, "y": sling.y, "w": sling.w,
                                                 "h": sling.h},
            "reference_point": None if sling is None else list(sling.reference_point),
            "scale": None if sling is None else sling.scale,
            "reason": self.reason,
            "pigs": [{"x": round(p.x, 1), "y": round(p.y, 1), "r": round(p.r, 1)}
                     for p in self.pigs],
            "birds": [{"type": b.type, "x": round(b.x, 1), "y": round(b.y, 1),
                       "on_sling": b.on_sling} for b in self.birds],
            "blocks": [{"material": b.material, "bbox": list(b.bbox),
                        "polygon": [list(v) for v in b.polygon]} for b in self.blocks],
            "tnt": [{"bbox": list(t.bbox)} for t in self.tnt],
            "hills": [{"polygon": [list(v) for v in h.polygon]} for h in self.hills],
            "ground_y": self.ground_y,
            "trail": [[round(x, 2), round(y, 2)] for x, y in self.trail],
        }
