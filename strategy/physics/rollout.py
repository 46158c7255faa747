"""One candidate shot flown to rest in a simulated world, and what it achieved.

:class:`Rollouts` holds the settled worlds of one :class:`~strategy.physics.sight.Sight`: the
nominal one (variant 0), the perturbed ones (variant 1 ≤ k < :data:`SIZE_VARIANT`:
:func:`simulator.perturb.robust` of the seed), each built once (``World(level)`` run past its
settling) and forked for every rollout, so a rollout costs only the shot; and the flight-size
variants (k = :data:`SIZE_VARIANT` + j: :func:`simulator.perturb.sized` at :func:`size_of`
``j``), which fly in the nominal world itself. :meth:`Rollouts.fly` launches a
:class:`Candidate` the way the game would (:func:`simulator.launch.plan_launch` under the
policy's launch model, from the sling box the game draws) and runs the world to rest.

Frames: candidates and outcomes speak screen px (y down); the worlds world units (y up).
Work is counted in rollouts and simulated steps, never by the clock.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import pymunk.batch

from game.launch.aibirds2014 import reference_point
from game.launch.base import LaunchModel
from protocol.backend import Shot
from simulator.backend import launch_bird, settle
from simulator.launch import plan_launch
from simulator.params import PhysicsParams
from simulator.perturb import (
    NONE,
    ROBUST_PHYSICS,
    ROBUST_SHIFT_PX,
    ROBUST_SIZE,
    ROBUST_SPEED,
    Perturbation,
    apply_launch,
    apply_level,
    apply_params,
    launch_only,
    robust,
    sized,
)
from simulator.world import World
from strategy.physics.sight import Sight

#: How a candidate was proposed (see :mod:`strategy.physics.candidates`).
KINDS = ("rebound", "pig", "tnt", "support", "tower", "round", "sweep", "refine", "naive")
#: A rollout stops this many simulated seconds after the launch even if things still move.
ROLLOUT_LIMIT_S = 15.0
#: A flight point whose acceleration differs from gravity by more than this (units/step²)
#: is a contact (a bounce, a slide, a break-through).
CONTACT_ACCEL = 0.004
#: Contacts closer than this (px) to an earlier one are the same; at most this many are kept.
CONTACT_SEPARATION_PX = 10.0
MAX_CONTACTS = 8
#: Surviving pigs count as damaged by their life lost plus this much per unit moved.
MOVE_DAMAGE_PER_UNIT = 0.5


@dataclass(frozen=True)
class Candidate:
    """A shot to try: ``release`` the absolute release point (screen px, y down), ``tap_ms``
    after the release (0: none), ``kind`` one of :data:`KINDS`, ``target`` the point it was
    aimed at (screen px) or None, ``why`` one line, ``interval_deg`` the rebound planner's
    launch-angle interval it came from (or None)."""

    release: tuple[int, int]
    tap_ms: int
    kind: str
    target: tuple[float, float] | None
    why: str
    interval_deg: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Candidate: expected a kind in {KINDS}, got {self.kind!r}")
        if self.tap_ms < 0:
            raise ValueError(f"Candidate: expected tap_ms >= 0, got {self.tap_ms}")

    @property
    def key(self) -> tuple[int, int, int]:
        """What is sent: the release point and the tap."""
        return (self.release[0], self.release[1], self.tap_ms)


@dataclass(frozen=True)
class Outcome:
    """What one rollout achieved: pigs killed of ``pigs_before``, the points scored by the
    shot (the bird bonus included when it wins), ``near_damage`` the surviving pigs' life lost
    and movement, ``path`` the bird's flight (screen px, every other step), ``contacts`` the
    path points where it touched something (screen px), ``steps`` simulated fixed steps."""

    pigs_before: int
    pigs_killed: int
    score: int
    near_damage: float
    path: tuple[tuple[float, float], ...] = ()
    contacts: tuple[tuple[float, float], ...] = ()
    steps: int = 0

    @property
    def won(self) -> bool:
        return self.pigs_before > 0 and self.pigs_killed >= self.pigs_before

    @property
    def value(self) -> float:
        """One number to rank by: pigs killed, then the score, then damage near pigs."""
        return self.pigs_killed * 100_000.0 + self.score + 2_000.0 * self.near_damage


def fork(world: World) -> World:
    """An independent copy of a settled world.

    The world's batch buffer is scratch space (a fresh one is given to the copy), and pymunk
    gives copied bodies new ids, so the copy's body-id index is rebuilt. Reaches into the
    world's bookkeeping: ``World`` has no copy of its own yet (asked of its owner)."""
    twin = copy.deepcopy(world, {id(world._buffer): pymunk.batch.Buffer()})  # noqa: SLF001
    by_body = twin._by_body  # noqa: SLF001
    by_body.clear()
    for obj in twin._objs.values():  # noqa: SLF001
        obj.bid = obj.body.id
        obj.snapshot = None
        if obj.kind != "platform":
            by_body[obj.bid] = obj
    return twin


#: The perturbed worlds' ranges: launch speed, friction/restitution/density, shift (px), and
#: the flight sizes' spread (v²/g ±).
Ranges = tuple[float, float, float, float]
DEFAULT_RANGES: Ranges = (ROBUST_SPEED, ROBUST_PHYSICS, ROBUST_SHIFT_PX, ROBUST_SIZE)
#: Variant ids from here on are flight sizes (:func:`size_of`), not perturbed worlds.
SIZE_VARIANT = 1000
#: The flight sizes' design, in spreads from the nominal 1: the extremes first, then halfway.
SIZE_DESIGN = (-1.0, 1.0, -0.5, 0.5)


def size_of(j: int, spread: float) -> float:
    """The ``j``-th flight size (v²/g factor) of the design at ``spread``.

    >>> [size_of(j, 0.08) for j in range(4)]
    [0.92, 1.08, 0.96, 1.04]
    """
    return round(1.0 + SIZE_DESIGN[j] * spread, 6)


def variant(seed: int, k: int, ranges: Ranges = DEFAULT_RANGES) -> Perturbation:
    """Variant ``k`` of the worlds of a decision: 0 nominal, 1 ≤ k < :data:`SIZE_VARIANT` the
    seeded perturbed ones, k ≥ :data:`SIZE_VARIANT` the flight sizes."""
    if k == 0:
        return NONE
    if k >= SIZE_VARIANT:
        return sized(size_of(k - SIZE_VARIANT, ranges[3]))
    return robust(seed, k, speed=ranges[0], physics=ranges[1], shift_px=ranges[2])


class Rollouts:
    """The settled worlds of ``sight`` under ``model`` (see the module docstring); ``seed``
    seeds the perturbed variants, ``ranges`` their ranges; ``params`` the nominal physics."""

    def __init__(self, sight: Sight, model: LaunchModel, *, seed: int = 0,
                 params: PhysicsParams | None = None, ranges: Ranges = DEFAULT_RANGES) -> None:
        self.sight = sight
        self.model = model
        self.seed = seed
        self.ranges = ranges
        self.params = params or PhysicsParams()
        self.camera = sight.camera
        self.sling = sight.sling
        self._worlds: dict[int, tuple[World, Perturbation]] = {}
        self.rollouts = 0
        self.steps = 0

    def world(self, k: int) -> tuple[World, Perturbation]:
        """The settled world of variant ``k`` and its perturbation (built once)."""
        if k not in self._worlds:
            pert = variant(self.seed, k, self.ranges)
            if k != 0 and launch_only(pert):  # a flight size: the nominal world, faster
                self._worlds[k] = (self.world(0)[0], pert)
                return self._worlds[k]
            level = apply_level(self.sight.level, pert, self.camera.ppu)
            world = World(level, apply_params(self.params, pert))
            settle(world)
            self._worlds[k] = (world, pert)
        return self._worlds[k]

    def fly(self, cand: Candidate, k: int = 0) -> Outcome:
        """Fly ``cand`` in variant ``k`` to rest (at most :data:`ROLLOUT_LIMIT_S`)."""
        return self.fly_world(cand, k)[0]

    def fly_world(self, cand: Candidate, k: int = 0) -> tuple[Outcome, World | None]:
        """:meth:`fly`, and the world it leaves (None when nothing was launched)."""
        base, pert = self.world(k)
        fx, fy = (int(v) for v in reference_point(self.sling))
        shot = Shot(fx, fy, cand.release[0] - fx, cand.release[1] - fy, 0, cand.tap_ms)
        launch = plan_launch(shot, self.sling, self.camera, self.model,
                             self.sight.level.slingshot)
        self.rollouts += 1
        pigs0 = {o.id: o for o in base.objects() if o.kind == "pig"}
        if launch is None or not base.birds_waiting or base.outcome != "playing":
            return Outcome(len(pigs0), 0, 0, 0.0), None
        world = fork(base)
        score0, t0 = world.score, world._steps  # noqa: SLF001
        launch_bird(world, apply_launch(launch, pert))
        world.run_until_stable(ROLLOUT_LIMIT_S)
        steps = world._steps - t0  # noqa: SLF001
        self.steps += steps
        alive = {o.id: o for o in world.objects() if o.kind == "pig"}
        near = 0.0
        for oid, pig in alive.items():
            before = pigs0.get(oid)
            moved = 0.0 if before is None else math.hypot(pig.center[0] - before.center[0],
                                                          pig.center[1] - before.center[1])
            near += (1.0 - pig.health) + MOVE_DAMAGE_PER_UNIT * min(moved, 2.0)
        path, contacts = self._path(world)
        return Outcome(len(pigs0), len(pigs0) - len(alive), int(world.score - score0), near,
                       path, contacts, steps), world

    def _path(self, world: World) -> tuple[tuple[tuple[float, float], ...],
                                           tuple[tuple[float, float], ...]]:
        pts = np.asarray(world.trajectory, dtype=np.float64).reshape(-1, 2)
        if len(pts) < 3:
            return (), ()
        screen = self.camera.to_screen(pts)
        acc = pts[2:] - 2 * pts[1:-1] + pts[:-2]
        g = -acc[0, 1] if len(acc) else 0.0  # the free flight's own gravity per step²
        off = np.hypot(acc[:, 0], acc[:, 1] + g) > CONTACT_ACCEL
        hits = np.nonzero(off & ~np.concatenate([[False], off[:-1]]))[0] + 1
        path = tuple((round(float(x), 1), round(float(y), 1)) for x, y in screen[::2])
        contacts: list[tuple[float, float]] = []
        for i in hits:  # one mark per place: contacts within a few px are one
            x, y = round(float(screen[i, 0]), 1), round(float(screen[i, 1]), 1)
            if all(math.hypot(x - cx, y - cy) > CONTACT_SEPARATION_PX for cx, cy in contacts):
                contacts.append((x, y))
            if len(contacts) == MAX_CONTACTS:
                break
        return path, tuple(contacts)
