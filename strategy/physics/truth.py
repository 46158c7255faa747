"""A simulator world's exact current state as a level: the in-process oracle, and the look-ahead.

:func:`level_now` reads a :class:`simulator.world.World` (after any number of shots) back into
a :class:`simulator.levels.Level` — every surviving block, pig, TNT box and platform at its
current position and rotation, the birds still waiting. The look-ahead uses it on its own
rollout worlds; the in-process benchmark and the tests use it on the server's world
(:func:`oracle_sight`) while the agent's own world comes from what it perceives (ground truth
or vision through :mod:`simulator.reconstruct`). Damage taken by surviving blocks is not
carried over (a level has no health field).

Frames: world units, y up; rotations degrees CCW (as in level files).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TypeVar

from simulator.levels import TNT, Block, Level, Pig
from simulator.world import World
from strategy.physics.sight import Sight

_E = TypeVar("_E", Block, Pig, TNT)


def level_now(world: World) -> Level | None:
    """The state of ``world`` as a level, or None when no bird is left to shoot.

    World object ids follow the level's build order (blocks, pigs, TNT, platforms), so each
    surviving object is its level element moved to where it is now."""
    level = world.level
    if not world.birds_waiting:
        return None
    now = {o.id: o for o in world.objects() if o.kind in ("block", "pig", "tnt", "platform")}
    def moved(el: _E, oid: int) -> _E | None:
        obj = now.get(oid)
        if obj is None:
            return None
        return replace(el, x=float(obj.center[0]), y=float(obj.center[1]),
                       rotation=math.degrees(obj.angle))

    nb, np_ = len(level.blocks), len(level.pigs)
    blocks = [moved(b, i) for i, b in enumerate(level.blocks, start=1)]
    pigs = [moved(p, nb + i) for i, p in enumerate(level.pigs, start=1)]
    tnt = [moved(t, nb + np_ + i) for i, t in enumerate(level.tnt, start=1)]
    return replace(level, birds=tuple(world.birds_waiting),
                   blocks=tuple(b for b in blocks if b is not None),
                   pigs=tuple(p for p in pigs if p is not None),
                   tnt=tuple(t for t in tnt if t is not None))


def oracle_sight(world: World, width: int = 840, height: int = 480,
                 trail_px: tuple[tuple[float, float], ...] = ()) -> Sight | None:
    """The :class:`Sight` of a server's own world (the oracle: benchmarks and tests only)."""
    level = level_now(world)
    if level is None:
        return None
    return Sight(level, width, height, trail_px, source="oracle")
