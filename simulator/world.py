"""The simulated Science Birds world: pymunk 7 physics for one level.

Frame: world units, y up, origin at the level centre (as in the level files); the ground
surface is the line y = −3.5; angles are radians counter-clockwise. Time is simulated seconds,
advanced in fixed steps of ``PhysicsParams.dt`` = 0.02 s; nothing reads the wall clock.

Determinism: every :class:`World` builds a fresh ``pymunk.Space`` and adds bodies in level-file
order; objects are processed in id order; no hash-ordered containers are iterated. The same
level and the same launches give bit-identical :meth:`World.objects` and :attr:`World.score`.

Rules (science-birds.md §1.3, Phy-Q's game, see :mod:`simulator.params`): when two bodies
start touching, each takes ``max(|v_rel| · m_other · 11.22 · 0.5 − defense, 0)`` damage (from a
bird: ``|v_rel| · m_bird · factor · 11.22 − defense``); at zero life a block is destroyed
(+500), a pig killed (+5000), a TNT explodes (impulse and damage falling off as
``1 − d/area``). Nothing takes damage during the first 2 s after load, nor before the level has
first come to rest (at most 10 s), so authored structures settle. Objects whose centre leaves
|x| > width·17.5/2 are removed (a pig leaving counts as killed). A launched bird flies the exact
parabola of its launch velocity and own gravity until it touches something, and dies once it
has rested for a while after that. Won: no pig left (plus 10 000 per unused bird); lost: no
bird left, the scene is stable and pigs remain.

Collision shapes: blocks at their nominal sizes, scaled by the level's scaleX/scaleY (negative
mirrors) then rotated; SquareHole and TriangleHole as the convex pieces around their holes;
Circle/CircleSmall as flat-bottomed 12-gons, pigs as flat-bottomed octagons (Unity's colliders
are polygons too), birds and eggs as circles, the ground a static box with its top at y = −3.5,
platforms static boxes. :meth:`World.objects` reports round things as circles.

Tunnelling: each fixed step is split into enough substeps that no body moves more than
``ccd_travel`` (0.15 units) per substep (at least ``substeps``, at most ``max_substeps``), so a
fast bird or block cannot pass through a thin block between two collision checks.

>>> from simulator.levels import parse_level
>>> level = parse_level('''<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
... <Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
... <Pig type="BasicSmall" x="-4" y="-3.265" /></GameObjects></Level>''')
>>> world = World(level)
>>> round(world.run_until_stable(), 2) > 0, world.pigs_left, world.birds_waiting
(True, 1, ('BirdRed',))
>>> world.launch((5.0, 0.0), gravity=4.709)
>>> _ = world.run_until_stable()
>>> world.pigs_left, world.outcome, world.score
(0, 'won', 5000)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymunk
import pymunk.batch as batch

from simulator.geometry import (
    box,
    circle_outline,
    circle_radius,
    convex_parts,
    flat_polygon,
    local_outline,
    rotate_exact,
    scaled,
    transform,
)
from simulator.levels import Level
from simulator.params import BirdProps, PhysicsParams

__all__ = ["PhysicsParams", "World", "WorldError", "WorldEvent", "WorldObject"]

_CIRCLE_SIDES = 16
Outline = tuple[tuple[float, float], ...]

_F = batch.BodyFields
_SCAN_FIELDS = _F.BODY_ID | _F.POSITION | _F.VELOCITY | _F.ANGULAR_VELOCITY
_LAYOUT = batch.get_body_layout(_SCAN_FIELDS)
_COLUMNS = [_LAYOUT[_F.POSITION][0], _LAYOUT[_F.POSITION][0] + 1, _LAYOUT[_F.VELOCITY][0],
            _LAYOUT[_F.VELOCITY][0] + 1, _LAYOUT[_F.ANGULAR_VELOCITY][0]]
_STRIDE = _LAYOUT.float_stride
_POSE_FIELDS = _F.BODY_ID | _F.POSITION | _F.ANGLE
_POSE_LAYOUT = batch.get_body_layout(_POSE_FIELDS)
_POSE_COLUMNS = [_POSE_LAYOUT[_F.POSITION][0], _POSE_LAYOUT[_F.POSITION][0] + 1,
                 _POSE_LAYOUT[_F.ANGLE][0]]
_POSE_STRIDE = _POSE_LAYOUT.float_stride


def _body_table(space: pymunk.Space, buffer: batch.Buffer) -> tuple[np.ndarray, np.ndarray]:
    """Body ids (N,) uint and rows (N, 5) float64 [x, y, vx, vy, ω] of every body in
    ``space`` (world units, y up), in pymunk's internal order."""
    buffer.clear()
    batch.get_space_bodies(space, _SCAN_FIELDS, buffer)
    rows = np.frombuffer(buffer.float_buf(), dtype=np.float64).reshape(-1, _STRIDE)
    return np.frombuffer(buffer.int_buf(), dtype=np.uintp), rows[:, _COLUMNS]


def _pose_table(space: pymunk.Space,
                buffer: batch.Buffer) -> dict[int, tuple[float, float, float]]:
    """Body id -> (x, y, angle) for every body in ``space`` (world units, radians)."""
    buffer.clear()
    batch.get_space_bodies(space, _POSE_FIELDS, buffer)
    rows = np.frombuffer(buffer.float_buf(), dtype=np.float64).reshape(-1, _POSE_STRIDE)
    ids = np.frombuffer(buffer.int_buf(), dtype=np.uintp).tolist()
    return dict(zip(ids, rows[:, _POSE_COLUMNS].tolist()))


def _area(points: Outline) -> float:
    """Area of a simple polygon (shoelace), units²."""
    n = len(points)
    return abs(sum(points[i][0] * points[(i + 1) % n][1] - points[(i + 1) % n][0] * points[i][1]
                   for i in range(n))) / 2.0


class WorldError(RuntimeError):
    """An action the world cannot take now (no bird left, scene not stable, level over)."""


@dataclass(frozen=True)
class WorldObject:
    """A snapshot of one simulated object (world units, y up; angle radians CCW).

    ``kind`` is "block", "pig", "tnt", "bird", "platform" or "egg"; ``type`` the level name
    ("RectFat", "BasicSmall", "BirdRed", "TNT", "Platform", "Egg"); ``material`` "wood", "ice",
    "stone" or None; ``shape`` "poly" or "circle"; ``vertices`` the CCW outline in world
    coordinates (for circles a 16-gon inscribed in the circle); ``center`` the object's position
    (the level file's x, y for an unmoved object); ``radius`` the circle radius (0.0 for polys);
    ``health`` the remaining life fraction in [0, 1].
    """

    id: int
    kind: str
    type: str
    material: str | None
    shape: str
    vertices: Outline
    center: tuple[float, float]
    radius: float
    angle: float
    health: float

    def __post_init__(self) -> None:
        if self.kind not in ("block", "pig", "tnt", "bird", "platform", "egg"):
            raise ValueError(f"unknown kind {self.kind!r}")
        if self.shape not in ("poly", "circle"):
            raise ValueError(f"shape must be 'poly' or 'circle', got {self.shape!r}")


@dataclass(frozen=True)
class WorldEvent:
    """Something that happened at simulated ``time`` to object ``id`` (of ``kind``/``type``):
    ``what`` is "launch", "tap", "destroyed" (a block), "killed" (a pig), "exploded" (TNT, a
    black bird, an egg), "removed" (left the world) or "bird_died"; ``points`` scored by it.
    Bird-hit bonus points are counted in the score without an event."""

    time: float
    what: str
    id: int
    kind: str
    type: str
    points: int = 0


class _Obj:
    """Mutable bookkeeping for one simulated object (internal)."""

    __slots__ = ("id", "kind", "type", "material", "body", "shapes", "life", "max_life",
                 "radius", "outline", "alive", "bird", "launched_at", "first_contact",
                 "next_check", "tap_at", "tapped", "fuse_at", "gravity", "group", "primary",
                 "angle0", "exploding", "snapshot", "bid", "mass", "defense")

    def __init__(self, oid: int, kind: str, type_: str, material: str | None,
                 body: pymunk.Body, shapes: Sequence[pymunk.Shape], life: float, radius: float,
                 outline: Outline):
        self.id, self.kind, self.type, self.material = oid, kind, type_, material
        self.body, self.shapes = body, tuple(shapes)
        self.life = self.max_life = life
        self.radius, self.outline = radius, outline
        self.alive = True
        self.bird: BirdProps | None = None
        self.launched_at: int | None = None
        self.first_contact: int | None = None
        self.next_check: int | None = None
        self.tap_at: int | None = None
        self.fuse_at: int | None = None
        self.tapped = False
        self.gravity = 0.0
        self.group = 0
        self.primary = False
        self.angle0 = 0.0   # level rotation baked into a polygon's outline (radians)
        self.exploding = False
        self.snapshot: tuple | None = None   # (x, y, angle, life, WorldObject) of last objects()
        self.bid = body.id                    # pymunk's body id (cached: the property is slow)
        self.mass = 0.0
        self.defense = 0.0


def _velocity_func(gravity: float, angular_drag: float = 0.0) -> Callable[..., None]:
    """A pymunk velocity function with its own gravity, no linear drag and Unity's angular
    drag (ω *= 1/(1 + dt·drag)) for birds and eggs."""
    g = (0.0, -gravity)

    def update(body: pymunk.Body, _gravity: Any, _damping: float, dt: float) -> None:
        pymunk.Body.update_velocity(body, g, 1.0, dt)
        if angular_drag:
            body.angular_velocity = body.angular_velocity / (1.0 + dt * angular_drag)

    return update


@dataclass(frozen=True)
class _Spec:
    """How to build one dynamic body (internal): ``parts`` its convex collider polygons in the
    body frame (None: a circle of ``radius``), ``outline`` what :meth:`World.objects` reports,
    ``radius`` not None for things drawn as circles; ``gravity`` None for the space's."""

    kind: str
    type: str
    material: str | None
    x: float
    y: float
    angle: float
    mass: float
    life: float
    defense: float
    friction: float
    restitution: float
    radius: float | None
    parts: tuple[Outline, ...] | None
    outline: Outline
    gravity: float | None = None
    collider_radius: float | None = None   # a circle's collision radius (None: ``radius``)


class World:
    """One level in pymunk; see the module docstring for frame, rules and determinism.

    ``World(level, params=PhysicsParams())`` builds the scene at time 0 (not yet settled: call
    :meth:`run_until_stable` before the first :meth:`launch`). The bird on the sling is not in
    the physics until it is launched.
    """

    def __init__(self, level: Level, params: PhysicsParams | None = None):
        self.level = level
        self.params = params = params if params is not None else PhysicsParams()
        self._steps = 0
        self._substeps = params.substeps
        self._objs: dict[int, _Obj] = {}      # insertion order == id order
        self._by_shape: dict[pymunk.Shape, _Obj] = {}   # lookup only, never iterated
        self._by_body: dict[int, _Obj] = {}    # pymunk body id -> object; lookup only
        self._birds: dict[int, _Obj] = {}      # flying birds and eggs, id order
        self._dead: list[_Obj] = []            # alive=False, not yet removed
        self._touching: dict[tuple[int, int], int] = {}   # body pair -> live arbiters
        self._next_id = 1
        self._next_group = 1
        self._points = 0
        self._waiting: list[str] = list(level.birds)
        self._trajectory: list[tuple[float, float]] = []
        self._events: list[WorldEvent] = []
        self._last_launch_event = 0
        self._pending: list[tuple[str, tuple[float, float], tuple[float, float, float], int]] = []
        self._stable_steps = 0
        self._vmax = 0.0
        self._vulnerable = False   # no damage while the level settles after load
        self._launched = False
        self._restitution: dict[int, float] = {}   # per object id, for max() mixing
        self.ground_y = params.ground_y
        sx, sy = level.slingshot
        self.sling_anchor: tuple[float, float] = (float(sx), float(sy))
        self.bird_rest: tuple[float, float] = (sx - 0.15, sy + 0.8)
        self.half_width = level.world_width / 2
        self._space = self._new_space()
        self._buffer = batch.Buffer()
        self._build(level)

    def _new_space(self) -> pymunk.Space:
        p = self.params
        space = pymunk.Space()
        space.gravity = (0.0, -p.gravity * p.block_gravity_scale)
        space.iterations = p.iterations
        space.collision_slop = p.collision_slop
        # Unity's linear drag: v *= 1/(1 + dt·drag) per fixed step == damping^dt per second.
        space.damping = (1.0 / (1.0 + p.dt * p.block_linear_drag)) ** (1.0 / p.dt)
        space.sleep_time_threshold = p.sleep_time
        # Sleeping bodies keep their last (tiny) velocity: sleep well below the rest limits.
        space.idle_speed_threshold = p.stable_speed / 2
        space.on_collision(None, None, begin=self._begin, separate=self._separate)
        margin = 20.0
        ground = pymunk.Poly(space.static_body, [
            (-self.half_width - margin, self.ground_y - 10.0),
            (self.half_width + margin, self.ground_y - 10.0),
            (self.half_width + margin, self.ground_y),
            (-self.half_width - margin, self.ground_y),
        ])
        ground.friction = math.sqrt(p.ground_friction)
        ground.elasticity = 0.0
        space.add(ground)
        return space

    # ----------------------------------------------------------------- building
    def _new_id(self) -> int:
        oid = self._next_id
        self._next_id += 1
        return oid

    def _add_dynamic(self, spec: _Spec) -> _Obj:
        """Add a dynamic body built as ``spec`` says."""
        body = pymunk.Body()
        body.position = (spec.x, spec.y)
        shapes: list[pymunk.Shape] = []
        if spec.parts is None:
            body.angle = math.radians(spec.angle)
            shapes.append(pymunk.Circle(body, spec.collider_radius or spec.radius or 0.1))
            areas = [1.0]
        else:
            # The rotation is baked into the polygons so quarter turns are exact.
            parts = [rotate_exact(part, spec.angle) for part in spec.parts]
            shapes.extend(pymunk.Poly(body, part) for part in parts)
            areas = [_area(part) for part in parts]
        total = sum(areas)
        for shape, area in zip(shapes, areas):
            shape.mass = spec.mass * area / total
            # pymunk multiplies the two frictions: sqrt makes the product Unity's sqrt(f1*f2).
            shape.friction = math.sqrt(spec.friction)
            shape.elasticity = 0.0   # restitution is set per contact in _begin
        if spec.gravity is not None:
            body.velocity_func = _velocity_func(spec.gravity)
        outline = spec.outline if spec.radius is None else circle_outline(spec.radius,
                                                                          _CIRCLE_SIDES)
        if spec.parts is not None:
            outline = rotate_exact(outline, spec.angle)
        obj = _Obj(self._new_id(), spec.kind, spec.type, spec.material, body, shapes, spec.life,
                   spec.radius or 0.0, outline)
        obj.gravity = spec.gravity if spec.gravity is not None else -self._space.gravity[1]
        obj.mass, obj.defense = spec.mass, spec.defense
        if spec.parts is not None:
            obj.angle0 = math.radians(spec.angle)
        self._space.add(body, *shapes)
        self._register(obj, spec.restitution)
        return obj

    def _register(self, obj: _Obj, restitution: float) -> None:
        self._objs[obj.id] = obj
        for shape in obj.shapes:
            self._by_shape[shape] = obj
        if obj.kind != "platform":
            self._by_body[obj.bid] = obj
        if obj.kind in ("bird", "egg"):
            self._birds[obj.id] = obj
        self._restitution[obj.id] = restitution

    def _block_spec(self, b: Any) -> _Spec:
        p = self.params
        mat = p.material(b.material)
        r = circle_radius(b.type)
        sx, sy = b.scale_x, b.scale_y
        if r is not None:
            parts: tuple[Outline, ...] = (scaled(flat_polygon(2 * r, 2 * r, 12), sx, sy),)
            outline = parts[0]
        else:
            parts = tuple(scaled(part, sx, sy) for part in convex_parts(b.type))
            outline = scaled(local_outline(b.type), sx, sy)
        drawn_round = r is not None and abs(sx) == abs(sy)
        mass = mat.density * sum(_area(q) for q in parts) * p.collider_area_factor
        return _Spec("block", b.type, b.material, b.x, b.y, b.rotation, mass,
                     p.block_life(b.type, b.material), mat.defense, mat.friction,
                     mat.restitution, r * abs(sx) if drawn_round and r else None, parts, outline)

    def _build(self, level: Level) -> None:
        p = self.params
        for b in level.blocks:
            self._add_dynamic(self._block_spec(b))
        for pig in level.pigs:
            props = p.pig(pig.type)
            sx, sy = pig.scale_x, pig.scale_y
            drawn = scaled(flat_polygon(props.width, props.height, 8), sx, sy)
            c = props.collider
            poly = scaled(flat_polygon(c, c, 8), sx, sy) if c else drawn
            round_ = abs(sx) == abs(sy)
            self._add_dynamic(_Spec("pig", pig.type, None, pig.x, pig.y, pig.rotation,
                                    props.mass * abs(sx * sy), props.life, p.pig_defense,
                                    p.pig_friction, p.pig_restitution,
                                    props.radius * abs(sx) if round_ else None, (poly,), drawn))
        for t in level.tnt:
            poly = scaled(box(p.tnt_size, p.tnt_size), t.scale_x, t.scale_y)
            mass = p.tnt_density * _area(poly) * p.collider_area_factor
            gravity = p.gravity * p.tnt_gravity_scale
            own = None if gravity == p.gravity * p.block_gravity_scale else gravity
            self._add_dynamic(_Spec("tnt", "TNT", None, t.x, t.y, t.rotation, mass, p.tnt_life,
                                    p.tnt_defense, p.tnt_friction, 0.0, None, (poly,), poly,
                                    own))
        static = self._space.static_body
        for pl in level.platforms:
            outline = scaled(box(p.platform_size, p.platform_size), pl.scale_x, pl.scale_y)
            world_pts = transform(rotate_exact(outline, pl.rotation), pl.x, pl.y, 0.0)
            shape = pymunk.Poly(static, world_pts)
            shape.friction = math.sqrt(p.platform_friction)
            shape.elasticity = 0.0
            self._space.add(shape)
            obj = _Obj(self._new_id(), "platform", "Platform", None, static, [shape], 1.0, 0.0,
                       world_pts)
            self._register(obj, 0.0)

    # ------------------------------------------------------------------ queries
    @property
    def time(self) -> float:
        """Simulated seconds since the level was loaded."""
        return self._steps * self.params.dt

    @property
    def birds_waiting(self) -> tuple[str, ...]:
        """Bird types not yet launched, the one on the sling first."""
        return tuple(self._waiting)

    @property
    def pigs_left(self) -> int:
        """Pigs still alive."""
        return sum(1 for o in self._objs.values() if o.kind == "pig")

    @property
    def score(self) -> int:
        """Points so far; once won, plus ``bird_bonus`` for every unused bird."""
        bonus = self.params.bird_bonus * len(self._waiting) if self.outcome == "won" else 0
        return self._points + bonus

    @property
    def outcome(self) -> str:
        """"won" (no pig left), "lost" (no bird left to launch, the scene stable, pigs remain)
        or "playing"."""
        if self.pigs_left == 0:
            return "won"
        if not self._waiting and self.is_stable():
            return "lost"
        return "playing"

    @property
    def trajectory(self) -> tuple[tuple[float, float], ...]:
        """World points of the last launched bird, one per fixed step since its launch."""
        return tuple(self._trajectory)

    @property
    def events(self) -> tuple[WorldEvent, ...]:
        """Everything that happened since the level was loaded."""
        return tuple(self._events)

    @property
    def last_events(self) -> tuple[WorldEvent, ...]:
        """Events since the last launch (since load before the first one)."""
        return tuple(self._events[self._last_launch_event:])

    @property
    def bird_on_sling(self) -> WorldObject | None:
        """The next bird resting at :attr:`bird_rest` (id 0; not simulated), or None."""
        if not self._waiting:
            return None
        kind = self._waiting[0]
        r = self.params.bird(kind).radius
        x, y = self.bird_rest
        return WorldObject(0, "bird", kind, None, "circle",
                           transform(circle_outline(r, _CIRCLE_SIDES), x, y, 0.0),
                           (x, y), r, 0.0, 1.0)

    def objects(self) -> list[WorldObject]:
        """Snapshots of every simulated object (blocks, pigs, TNT, platforms, flying birds,
        eggs), in id order."""
        out = []
        poses = _pose_table(self._space, self._buffer)
        for o in self._objs.values():
            snap = o.snapshot
            if o.kind == "platform":
                if snap is None:
                    verts = o.outline
                    cx = sum(v[0] for v in verts) / len(verts)
                    cy = sum(v[1] for v in verts) / len(verts)
                    o.snapshot = snap = (0.0, 0.0, 0.0, 1.0, WorldObject(
                        o.id, "platform", "Platform", None, "poly", verts, (cx, cy), 0.0, 0.0,
                        1.0))
                out.append(snap[4])
                continue
            x, y, ang = poses[o.bid]
            # Resting bodies do not move: reuse their snapshot (most of a scene, most frames).
            if snap is not None and snap[0] == x and snap[1] == y and snap[2] == ang and \
                    snap[3] == o.life:
                out.append(snap[4])
                continue
            obj = WorldObject(
                o.id, o.kind, o.type, o.material, "circle" if o.radius else "poly",
                transform(o.outline, x, y, ang), (x, y), float(o.radius), float(ang + o.angle0),
                max(0.0, min(1.0, o.life / o.max_life)),
            )
            o.snapshot = (x, y, ang, o.life, obj)
            out.append(obj)
        return out

    def is_stable(self) -> bool:
        """True when every body has rested (speed < stable_speed, spin < stable_spin) for
        ``stable_time``, no tap, fuse or explosion is pending, and the settling period after
        load (``invulnerable_seconds``, during which nothing takes damage) is over."""
        return self._vulnerable and self._resting()

    def _resting(self) -> bool:
        if self._pending or any(o.tap_at is not None or o.fuse_at is not None
                                for o in self._birds.values()):
            return False
        return self._stable_steps * self.params.dt >= self.params.stable_time - 1e-9

    # ------------------------------------------------------------------ actions
    def step(self, n: int = 1) -> None:
        """Advance ``n`` fixed steps of ``params.dt`` simulated seconds."""
        for _ in range(int(n)):
            self._step_once()

    def run_until_stable(self, max_seconds: float = 20.0) -> float:
        """Step until :meth:`is_stable` or ``max_seconds`` simulated seconds have passed;
        returns the simulated seconds run (0.0 when already stable)."""
        if self.is_stable():
            return 0.0
        start = self._steps
        limit = max(1, int(round(max_seconds / self.params.dt)))
        while True:
            self._step_once()
            if self.is_stable() or self._steps - start >= limit:
                break
        return (self._steps - start) * self.params.dt

    def launch(self, velocity: tuple[float, float], gravity: float,
               tap_time: float | None = None, *, require_stable: bool = True,
               origin: tuple[float, float] | None = None) -> None:
        """Launch the bird on the sling from :attr:`bird_rest` (or from ``origin``, world
        units, e.g. the exact world point of the screen reference point).

        ``velocity`` (vx, vy) world units/s; ``gravity`` the bird's own gravity magnitude
        (u/s², applied to it and its children only); ``tap_time`` simulated seconds after the
        launch at which the ability fires (None or ≤ 0: no tap). Raises :class:`WorldError`
        when no bird is left, the level is over or (unless ``require_stable=False``, for a
        scene that never comes to rest) the scene is not stable.
        """
        if not self._waiting:
            raise WorldError("no bird left to launch")
        if self.outcome != "playing":
            raise WorldError(f"the level is over ({self.outcome})")
        if require_stable and not self.is_stable():
            raise WorldError("the scene is not stable yet; call run_until_stable() first")
        vx, vy = float(velocity[0]), float(velocity[1])
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(gravity)) or gravity < 0:
            raise ValueError(
                f"velocity must be finite and gravity finite and >= 0, got {velocity}, {gravity}"
            )
        start = self.bird_rest if origin is None else (float(origin[0]), float(origin[1]))
        if not (math.isfinite(start[0]) and math.isfinite(start[1])):
            raise ValueError(f"origin must be finite, got {origin}")
        for old in self._active_birds():      # resting leftovers of earlier shots
            self._remove(old, "bird_died", 0)
        kind = self._waiting.pop(0)
        self._launched = True
        self._last_launch_event = len(self._events)
        # Chipmunk moves bodies with the previous substep's velocity before it applies
        # gravity, which would put the bird ½·g·h·t above the parabola (h the substep);
        # starting half a substep of gravity lower cancels that: the flight samples
        # y0 + vy·t − ½·g·t² (at the substep count the bird's own speed needs).
        h = self.params.dt / self._substeps_for(math.hypot(vx, vy))
        bird = self._spawn_bird(kind, start, (vx, vy - 0.5 * float(gravity) * h), float(gravity))
        bird.primary = True
        bird.launched_at = self._steps
        if tap_time is not None and tap_time > 0:
            bird.tap_at = self._steps + max(1, int(round(tap_time / self.params.dt)))
        self._trajectory = [start]
        self._stable_steps = 0
        self._vmax = max(self._vmax, math.hypot(vx, vy))
        self._event("launch", bird)

    # ----------------------------------------------------------------- internals
    def _spawn_bird(self, kind: str, pos: tuple[float, float], vel: tuple[float, float],
                    gravity: float, group: int | None = None) -> _Obj:
        props = self.params.bird(kind)
        obj = self._add_dynamic(_Spec("bird", kind, None, pos[0], pos[1], 0.0, props.mass, 1.0,
                                      0.0, props.friction, props.restitution, props.radius,
                                      None, (), gravity, props.collides_radius))
        obj.body.velocity_func = _velocity_func(gravity, self.params.bird_angular_drag)
        obj.bird = props
        obj.body.velocity = vel
        if group is None:
            group = self._next_group
            self._next_group += 1
        obj.group = group
        for shape in obj.shapes:
            shape.filter = pymunk.ShapeFilter(group=group)
        return obj

    def _active_birds(self) -> list[_Obj]:
        return list(self._birds.values())

    def _kill(self, obj: _Obj) -> None:
        """Mark ``obj`` dead; :meth:`_reap` removes and scores it after the physics step."""
        if obj.alive:
            obj.alive = False
            self._dead.append(obj)

    def _event(self, what: str, obj: _Obj, points: int = 0) -> None:
        self._events.append(WorldEvent(round(self.time, 6), what, obj.id, obj.kind, obj.type,
                                       points))

    def _pair(self, arbiter: pymunk.Arbiter) -> tuple[int, int]:
        """The touching objects' ids (the ground: 0), smaller first."""
        oa, ob = (self._by_shape.get(s) for s in arbiter.shapes)
        a, b = (oa.id if oa else 0), (ob.id if ob else 0)
        return (a, b) if a <= b else (b, a)

    def _separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        key = self._pair(arbiter)
        left = self._touching.get(key, 0) - 1
        if left > 0:
            self._touching[key] = left
        else:
            self._touching.pop(key, None)

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        sa, sb = arbiter.shapes
        oa, ob = self._by_shape.get(sa), self._by_shape.get(sb)
        ba, bb = sa.body, sb.body
        if ba is None or bb is None:   # a shape being removed
            return
        va = ba.velocity if ba.body_type == pymunk.Body.DYNAMIC else (0.0, 0.0)
        vb = bb.velocity if bb.body_type == pymunk.Body.DYNAMIC else (0.0, 0.0)
        rx, ry = vb[0] - va[0], vb[1] - va[1]
        n = arbiter.normal
        if abs(rx * n.x + ry * n.y) > self.params.restitution_threshold:
            ea = self._restitution.get(oa.id, 0.0) if oa else 0.0
            eb = self._restitution.get(ob.id, 0.0) if ob else 0.0
            arbiter.restitution = max(ea, eb)
        key = self._pair(arbiter)
        count = self._touching.get(key, 0)
        self._touching[key] = count + 1
        if count:   # these two bodies already touch elsewhere: one Unity collision, one hit
            return
        speed = math.hypot(rx, ry)
        for me, other in ((oa, ob), (ob, oa)):
            if me is None or not me.alive:
                continue
            if me.kind in ("bird", "egg"):
                self._bird_contact(me)
            else:
                self._damage_by_hit(me, other, speed)

    def _bird_contact(self, bird: _Obj) -> None:
        if bird.first_contact is not None:
            return
        p = self.params
        bird.first_contact = self._steps
        bird.next_check = self._steps + int(round(p.bird_die_after / p.dt))
        if bird.kind == "egg":
            self._pending.append(("egg", _pos(bird), p.egg_explosion, bird.id))
            bird.exploding = True
            self._kill(bird)
        elif bird.type == "BirdBlack" and bird.fuse_at is None:
            bird.fuse_at = self._steps + max(1, int(round(p.black_fuse / p.dt)))

    def _damage_by_hit(self, me: _Obj, other: _Obj | None, speed: float) -> None:
        """PQ damage of a new contact: the other body's momentum (a static body: ``me``'s)."""
        if me.kind == "platform" or not self._vulnerable:
            return
        p = self.params
        if other is not None and other.kind == "bird" and other.bird is not None:
            factor = other.bird.factor(me.material) if me.kind == "block" and me.material else 1.0
            damage = speed * other.mass * factor * p.damage_scale - me.defense
            if p.bird_hit_points and me.kind == "block" and damage > 0:
                pts = int(round(damage)) * 10
                if pts > 10 and me.life - damage > 0:
                    self._points += pts
        else:
            mass = other.mass if other is not None and other.kind != "platform" else me.mass
            damage = speed * mass * p.damage_scale * p.contact_damage_share - me.defense
        self._hurt(me, damage)

    def _hurt(self, obj: _Obj, damage: float) -> None:
        if not obj.alive or damage <= 0 or obj.kind not in ("block", "pig", "tnt"):
            return
        obj.life -= damage
        if obj.life <= 0:
            self._kill(obj)

    def _remove(self, obj: _Obj, what: str, points: int) -> None:
        self._points += points
        self._event(what, obj, points)
        self._space.remove(obj.body, *obj.shapes)
        del self._objs[obj.id]
        for shape in obj.shapes:
            del self._by_shape[shape]
        del self._by_body[obj.bid]
        self._birds.pop(obj.id, None)
        obj.alive = False

    def _reap(self) -> None:
        """Remove dead objects (id order), score them, and set off explosions."""
        p = self.params
        while self._dead or self._pending:
            dead = sorted(self._dead, key=lambda o: o.id)
            self._dead = []
            for o in dead:
                if o.id not in self._objs:
                    continue
                if o.kind == "block":
                    self._remove(o, "destroyed", p.block_points)
                elif o.kind == "pig":
                    self._remove(o, "killed", p.pig_points)
                elif o.kind == "tnt":
                    self._pending.append(("tnt", _pos(o), p.tnt_explosion, o.id))
                    self._remove(o, "exploded", 0)
                else:
                    self._remove(o, "exploded" if o.exploding else "bird_died", 0)
            pending, self._pending = self._pending, []
            for _, center, (area, power, damage), _src in pending:
                self._explode(center, area, power, damage)

    def _explode(self, center: tuple[float, float], area: float, power: float,
                 damage: float) -> None:
        """PQ explosion: impulse ``power·(1 − d/area)`` away from ``center`` and damage
        ``damage·(1 − d/area)`` to every object whose shape lies within ``area`` of it (d the
        distance from the centre to the shape)."""
        cx, cy = center
        hurt = self._vulnerable
        for o in list(self._objs.values()):
            if o.kind == "platform" or not o.alive:
                continue
            d = min(s.point_query(center).distance for s in o.shapes)
            if d > area:
                continue
            f = 1.0 - max(0.0, d) / area
            dx, dy = o.body.position.x - cx, o.body.position.y - cy
            r = math.hypot(dx, dy)
            ux, uy = (dx / r, dy / r) if r > 1e-9 else (0.0, 1.0)
            o.body.activate()
            o.body.apply_impulse_at_world_point((ux * power * f, uy * power * f),
                                                o.body.local_to_world(o.body.center_of_gravity))
            if hurt:
                self._hurt(o, damage * f)

    def _ability(self, bird: _Obj) -> None:
        bird.tapped = True
        self._event("tap", bird)
        if bird.type == "BirdBlack":
            bird.fuse_at = self._steps
            return
        if bird.first_contact is not None:   # abilities work in flight only
            return
        if bird.type == "BirdYellow":
            self._yellow(bird)
        elif bird.type == "BirdBlue":
            self._blue(bird)
        elif bird.type == "BirdWhite":
            self._white(bird)

    def _yellow(self, bird: _Obj) -> None:
        body, impulse = bird.body, self.params.yellow_impulse
        v = body.velocity
        speed = math.hypot(v.x, v.y)
        if speed > 0:
            body.apply_impulse_at_world_point((v.x / speed * impulse, v.y / speed * impulse),
                                              body.local_to_world(body.center_of_gravity))

    def _blue(self, bird: _Obj) -> None:
        p = self.params
        v = bird.body.velocity
        a = math.radians(p.blue_angle_deg)
        for k in range(1, p.blue_children):
            sign = 1 if k % 2 else -1
            turn = sign * a * ((k + 1) // 2)
            c, s = math.cos(turn), math.sin(turn)
            child = self._spawn_bird("BirdBlue", _pos(bird),
                                     (c * v.x - s * v.y, s * v.x + c * v.y),
                                     bird.gravity, bird.group)
            child.launched_at = bird.launched_at
            child.tapped = True

    def _white(self, bird: _Obj) -> None:
        p = self.params
        body = bird.body
        egg_body = pymunk.Body()
        egg_body.position = body.position
        egg = pymunk.Circle(egg_body, p.egg_radius)
        egg.mass = p.egg_mass
        egg.friction = math.sqrt(0.4)
        egg.elasticity = 0.0
        egg.filter = pymunk.ShapeFilter(group=bird.group)
        egg_body.velocity_func = _velocity_func(p.gravity * p.block_gravity_scale)
        self._space.add(egg_body, egg)
        obj = _Obj(self._new_id(), "egg", "Egg", None, egg_body, [egg], 1.0, p.egg_radius,
                   circle_outline(p.egg_radius, _CIRCLE_SIDES))
        obj.group = bird.group
        obj.mass = p.egg_mass
        self._register(obj, 0.0)
        egg_body.apply_impulse_at_local_point((0.0, -p.egg_impulse))
        body.apply_impulse_at_world_point((0.0, p.white_push_up),
                                          body.local_to_world(body.center_of_gravity))

    def _substeps_for(self, speed: float) -> int:
        """Substeps of a fixed step in which a body at ``speed`` (u/s) moves at most
        ``ccd_travel`` per substep."""
        p = self.params
        need = math.ceil(speed * p.dt / p.ccd_travel - 1e-9) if speed > 0 else 1
        return max(p.substeps, min(p.max_substeps, need))

    def _step_once(self) -> None:
        p = self.params
        n = self._substeps_for(self._vmax)
        self._substeps = n
        for _ in range(n):
            self._space.step(p.dt / n)
            self._reap()
        self._steps += 1
        self._birds_tick()
        primary = next((o for o in self._birds.values() if o.primary), None)
        if primary is not None and primary.alive:
            self._trajectory.append(_pos(primary))
        resting = self._scan_bodies()
        self._reap()
        self._stable_steps = self._stable_steps + 1 if resting else 0
        if not self._vulnerable and self.time >= p.invulnerable_seconds - 1e-9 and (
                not p.invulnerable_until_stable or self._resting()
                or self.time >= p.invulnerable_max_seconds - 1e-9 or self._launched):
            self._vulnerable = True

    def _birds_tick(self) -> None:
        """Taps, fuses and the death of resting birds, once per fixed step."""
        p = self.params
        now = self._steps
        for o in self._active_birds():
            if o.tap_at is not None and now >= o.tap_at:
                o.tap_at = None
                self._ability(o)
            if o.fuse_at is not None and now >= o.fuse_at:
                o.fuse_at = None
                self._pending.append(("black", _pos(o), p.black_explosion, o.id))
                o.exploding = True
                self._kill(o)
            if o.alive and o.next_check is not None and now >= o.next_check:
                v = o.body.velocity
                if math.hypot(v.x, v.y) < p.bird_die_speed and o.fuse_at is None:
                    self._kill(o)
                else:
                    o.next_check = now + int(round(1.0 / p.dt))

    def _scan_bodies(self) -> bool:
        """One vectorised pass over all bodies: remove those out of the world (id order),
        apply the blocks' angular drag, note the fastest speed and tell whether every
        remaining body rests."""
        p = self.params
        ids, rows = _body_table(self._space, self._buffer)
        x, y = rows[:, 0], rows[:, 1]
        out = (np.abs(x) > self.half_width) | (y < self.ground_y - p.out_of_world_below)
        if out.any():
            gone = sorted((self._by_body[int(b)] for b in ids[out] if int(b) in self._by_body),
                          key=lambda o: o.id)
            for o in gone:
                if o.kind == "pig":
                    self._remove(o, "killed", p.pig_points)
                elif o.kind == "block":
                    self._remove(o, "removed", p.block_points)
                else:
                    self._remove(o, "removed", 0)
            ids, rows = ids[~out], rows[~out]
        self._angular_drag(ids, rows[:, 4])
        v2 = rows[:, 2] ** 2 + rows[:, 3] ** 2
        self._vmax = float(np.sqrt(v2.max())) if len(v2) else 0.0
        return bool((v2 < p.stable_speed ** 2).all() and (np.abs(rows[:, 4]) < p.stable_spin).all())

    def _angular_drag(self, ids: np.ndarray, spin: np.ndarray) -> None:
        """Unity's angular drag on spinning blocks, once per fixed step: ω *= 1/(1 + dt·drag)
        (resting bodies are left alone, so nothing asleep is woken)."""
        p = self.params
        if not p.block_angular_drag:
            return
        k = 1.0 / (1.0 + p.dt * p.block_angular_drag)
        for i in np.nonzero(np.abs(spin) > 1e-3)[0].tolist():
            o = self._by_body.get(int(ids[i]))
            if o is not None and o.kind == "block":
                o.body.angular_velocity = float(spin[i]) * k


def _pos(o: _Obj) -> tuple[float, float]:
    pos = o.body.position
    return (float(pos.x), float(pos.y))
