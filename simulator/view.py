"""What the camera sees of a world: flat shapes in world units, ready to draw or to report.

:func:`view_of` reads a :class:`simulator.world.World` once and returns a frozen
:class:`SceneView`: the camera, the rendered sling box (screen px), the bird on the sling, the
waiting birds, and one :class:`Sprite` per visible body (a polygon or a circle in world units,
y up). Both the renderer (:mod:`simulator.render`) and the ground truth
(:mod:`simulator.groundtruth`) draw from the same view, so the picture and the truth agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from game.camera import Camera, sling_box
from game.launch.aibirds2014 import reference_point
from simulator.levels import Level
from simulator.world import World, WorldObject

#: Sprite kinds: block materials, static platforms, TNT, pigs, the five birds and eggs.
KINDS: tuple[str, ...] = ("wood", "ice", "stone", "platform", "tnt", "pig",
                          "red", "yellow", "blue", "black", "white", "egg")

#: Level bird type → sprite kind.
BIRD_KIND: dict[str, str] = {"BirdRed": "red", "BirdYellow": "yellow", "BirdBlue": "blue",
                             "BirdBlack": "black", "BirdWhite": "white"}

#: Radii (world units) for birds drawn on the sling and in the queue when the world gives none;
#: sized like the game's sprites (about 7 px for red at 28 px/unit).
DEFAULT_BIRD_RADIUS: dict[str, float] = {"red": 0.25, "yellow": 0.25, "blue": 0.18,
                                         "black": 0.3, "white": 0.32}


class ViewError(ValueError):
    """The world could not be read into a view (missing level, sling or body shapes)."""


@dataclass(frozen=True, eq=False)
class Sprite:
    """One visible body. ``polygon`` (N, 2) float64 world units (y up, counter-clockwise or
    not) or ``circle`` (cx, cy, r) world units; exactly one is set. ``ident`` is a stable id
    (the body's) for the ground truth; ``life`` its remaining hit points (None if unknown);
    ``name`` the level's type name (``RectFat``, ``BasicSmall``, ``BirdRed``…) or ""."""

    kind: str
    polygon: np.ndarray | None = None
    circle: tuple[float, float, float] | None = None
    ident: int = 0
    life: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ViewError(f"sprite kind must be one of {KINDS}, got {self.kind!r}")
        if (self.polygon is None) == (self.circle is None):
            raise ViewError(f"{self.kind} sprite needs exactly one of polygon or circle")
        if self.polygon is not None:
            poly = np.asarray(self.polygon, dtype=np.float64)
            if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
                raise ViewError(f"{self.kind} polygon must be (N>=3, 2), got {poly.shape}")
            object.__setattr__(self, "polygon", poly)


@dataclass(frozen=True, eq=False)
class SceneView:
    """A world as the camera shows it. ``sling_box`` (x, y, w, h) screen px or None;
    ``bird_on_sling`` (kind, radius units) or None; ``waiting_birds`` the queue after it,
    nearest first; ``trajectory`` (N, 2) world units of the last flight, or None."""

    camera: Camera
    sling_box: tuple[int, int, int, int] | None
    sprites: tuple[Sprite, ...] = ()
    bird_on_sling: tuple[str, float] | None = None
    waiting_birds: tuple[tuple[str, float], ...] = ()
    trajectory: np.ndarray | None = None
    ground_y: float = -3.5
    extras: dict = field(default_factory=dict)


def camera_for(level: Level, width: int = 840, height: int = 480) -> Camera:
    """The fully zoomed-out camera of a :class:`simulator.levels.Level` at a screen size."""
    cam = getattr(level, "camera", None)
    if cam is None:
        return Camera(width=width, height=height)
    return Camera(y=float(cam.y), max_width=float(cam.max_width), width=width, height=height)


def _bird_kind(name: str) -> str:
    if name in BIRD_KIND:
        return BIRD_KIND[name]
    low = str(name).lower().replace("bird", "")
    if low in DEFAULT_BIRD_RADIUS:
        return low
    raise ViewError(f"unknown bird type {name!r}")


#: Trajectory dots: at least this far apart (world units), none this close to the launch point.
DOT_SPACING = 0.35
DOT_CLEAR_OF_SLING = 0.8


def dotted(points: np.ndarray) -> np.ndarray | None:
    """Thin a recorded flight (N, 2) world units to dots ``DOT_SPACING`` apart, leaving the
    sling clear (the bird on it stays visible); None when nothing is left.

    >>> dotted(np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.1, 0.0], [1.5, 0.0]])).tolist()
    [[1.0, 0.0], [1.5, 0.0]]
    """
    if len(points) < 2:
        return None
    far = np.hypot(*(points - points[0]).T) >= DOT_CLEAR_OF_SLING
    if not far.any():
        return None
    pts = points[np.argmax(far):]
    # one dot each time the arc length passes another multiple of the spacing (vectorised)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    slot = np.floor(arc / DOT_SPACING + 1e-9)
    first = np.concatenate([[True], slot[1:] != slot[:-1]])
    return pts[first]


def sprite_of(obj: WorldObject) -> Sprite:
    """A :class:`Sprite` for one :class:`simulator.world.WorldObject`."""
    kind = obj.kind
    if kind == "block":
        kind = str(obj.material)
    elif kind == "bird":
        kind = _bird_kind(obj.type)
    if obj.shape == "circle" and obj.radius > 0:
        return Sprite(kind, circle=(float(obj.center[0]), float(obj.center[1]), float(obj.radius)),
                      ident=int(obj.id), life=obj.health, name=obj.type)
    return Sprite(kind, polygon=np.asarray(obj.vertices, dtype=np.float64), ident=int(obj.id),
                  life=obj.health, name=obj.type)


def view_of(world: World, width: int = 840, height: int = 480,
            camera: Camera | None = None) -> SceneView:
    """Read a :class:`simulator.world.World` into a :class:`SceneView` for a ``width`` ×
    ``height`` screenshot (``camera`` overrides the level's zoomed-out camera)."""
    level = getattr(world, "level", None)
    if level is None:
        raise ViewError(f"expected a simulator World with a level, got {type(world).__name__}")
    cam = camera or camera_for(level, width, height)
    box = sling_box(cam, level.slingshot)
    sprites = tuple(sprite_of(o) for o in world.objects())
    params = world.params
    queue = [(_bird_kind(b), params.bird(b).radius) for b in world.birds_waiting]
    on_sling = queue[0] if queue else None
    traj = dotted(np.asarray(world.trajectory, dtype=np.float64).reshape(-1, 2))
    return SceneView(camera=cam, sling_box=box, sprites=sprites, bird_on_sling=on_sling,
                     waiting_birds=tuple(queue[1:]), trajectory=traj,
                     ground_y=float(getattr(world, "ground_y", -3.5)))


def circle_polygon(cx: float, cy: float, r: float, n: int = 16) -> np.ndarray:
    """A regular n-gon approximating a circle, (n, 2) float64, same frame as the centre.

    >>> circle_polygon(0.0, 0.0, 1.0, 4).round(6).tolist()
    [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0]]
    """
    a = np.arange(n) * (2 * math.pi / n)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)


def queue_px(view: SceneView) -> list[tuple[str, float, float, float, bool]]:
    """Where the bird on the sling and the waiting birds are drawn: ``(kind, x, y, r, on_sling)``
    with centre and radius in continuous screen px (y down; pixel i covers [i, i+1)).

    The bird on the sling sits on the sling box's reference point (whole pixels, as
    ``game.launch.aibirds2014.reference_point`` gives it: the launch starts there); the queue
    stands at the sling's foot (two rows above the box bottom: the ground row for a sling on
    the ground), to its left, nearest first.
    """
    if view.sling_box is None:
        return []
    cam = view.camera
    x = view.sling_box[0]
    out: list[tuple[str, float, float, float, bool]] = []
    if view.bird_on_sling is not None:
        kind, r_units = view.bird_on_sling
        rx, ry = reference_point(view.sling_box)
        out.append((kind, rx, ry, r_units * cam.ppu, True))
    base = view.sling_box[1] + view.sling_box[3] - 2  # the sling's foot (the ground row)
    x_next = x - 0.25 * cam.ppu
    for kind, r_units in view.waiting_birds:
        r = r_units * cam.ppu
        out.append((kind, x_next - r, base - r, r, False))
        x_next -= 2 * r + 0.12 * cam.ppu
    return out
