"""Perturbed physics and positions: a world that differs from the defaults by a seeded amount.

The real game never matches a model exactly. Two users of one definition:

* the server's ``--perturb P --seed S`` (:func:`served`): each level's physics differs from
  :class:`simulator.params.PhysicsParams` by factors drawn uniformly in [1 − P, 1 + P] — launch
  speed, gravity (the blocks' and the bird's flight), friction, restitution (bounciness),
  density and damage — drawn per level from the seed and never told to the client;
* the strategy's robust choice: flights of another *size* (:func:`sized`: v²/g off by up to
  ±10 %, the launch speed scaled and the world unchanged — what decides most one-bird levels,
  since a served ±5 % on launch speed and gravity makes v²/g up to ±15 % off), and K worlds
  (:func:`robust`) with launch speed ±2 %, friction, restitution and density ±15 % and the
  whole scene moved by up to ±2 px against the sling (what vision or a rebuilt level may be
  off by).

Frames: a :class:`Perturbation`'s ``shift_px`` is screen px with **y up** (x right), turned
into world units (y up) with the level's px per unit; factors are dimensionless.

>>> p = served(0.05, seed=7, level_index=0)
>>> all(0.95 <= f <= 1.05 for f in (p.launch_speed, p.gravity, p.friction, p.restitution,
...                                 p.density, p.damage)), p == served(0.05, 7, 0)
(True, True)
>>> served(0.0, seed=7, level_index=3) == NONE
True
>>> round(apply_params(PhysicsParams(), Perturbation(gravity=1.1)).gravity, 3)
10.791
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace

from simulator.launch import Launch
from simulator.levels import Level
from simulator.params import PhysicsParams

__all__ = ["MAX_SERVED", "NONE", "ROBUST_SIZE", "Perturbation", "PerturbError", "apply_launch",
           "apply_level", "apply_params", "robust", "served", "sized", "launch_only"]

#: The largest ``--perturb`` the server accepts (factors stay positive and sane).
MAX_SERVED = 0.5
#: The robust choice's ranges: launch speed, friction/restitution/density, scene shift (px).
ROBUST_SPEED = 0.02
ROBUST_PHYSICS = 0.15
ROBUST_SHIFT_PX = 2.0
#: The robust choice's flight sizes: v²/g up to ±this (a served ``--perturb 0.05`` on speed
#: and gravity gives v²/g within ±6.5 % one time in 1.5, up to ±15 %).
ROBUST_SIZE = 0.1


class PerturbError(ValueError):
    """A perturbation out of range (the message says what was expected)."""


@dataclass(frozen=True)
class Perturbation:
    """Factors on the defaults (1.0 = unchanged) and a shift of the whole scene against the
    sling (``shift_px``: screen px, x right, y up)."""

    launch_speed: float = 1.0
    gravity: float = 1.0
    friction: float = 1.0
    restitution: float = 1.0
    density: float = 1.0
    damage: float = 1.0
    shift_px: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("launch_speed", "gravity", "friction", "restitution", "density", "damage"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.1 <= value <= 10.0):
                raise PerturbError(f"Perturbation: expected {name} a factor in [0.1, 10], "
                                   f"got {value!r}")
        if not all(math.isfinite(v) for v in self.shift_px):
            raise PerturbError(f"Perturbation: expected a finite shift, got {self.shift_px!r}")

    def describe(self) -> str:
        """One line: every factor that is not 1 and the shift."""
        parts = [f"{k} ×{getattr(self, k):.3f}" for k in
                 ("launch_speed", "gravity", "friction", "restitution", "density", "damage")
                 if getattr(self, k) != 1.0]
        if self.shift_px != (0.0, 0.0):
            parts.append(f"shift ({self.shift_px[0]:+.1f}, {self.shift_px[1]:+.1f}) px")
        return ", ".join(parts) or "none"


#: No perturbation.
NONE = Perturbation()


def _factor(rng: random.Random, p: float) -> float:
    return 1.0 + rng.uniform(-p, p) if p > 0 else 1.0


def served(p: float, seed: int, level_index: int) -> Perturbation:
    """The server's perturbation of level ``level_index`` (0-based) under ``--perturb p
    --seed seed``: every factor uniform in [1 − p, 1 + p], no shift; ``p`` in [0, 0.5]."""
    if not (math.isfinite(p) and 0.0 <= p <= MAX_SERVED):
        raise PerturbError(f"expected a perturbation in [0, {MAX_SERVED}], got {p!r}")
    if p == 0:
        return NONE
    rng = random.Random(f"served/{int(seed)}/{int(level_index)}")
    f = [_factor(rng, p) for _ in range(6)]
    return Perturbation(launch_speed=f[0], gravity=f[1], friction=f[2], restitution=f[3],
                        density=f[4], damage=f[5])


def robust(seed: int, k: int, *, speed: float = ROBUST_SPEED, physics: float = ROBUST_PHYSICS,
           shift_px: float = ROBUST_SHIFT_PX) -> Perturbation:
    """The ``k``-th perturbed world of the robust choice (seeded; gravity and damage kept)."""
    rng = random.Random(f"robust/{int(seed)}/{int(k)}")
    return Perturbation(
        launch_speed=_factor(rng, speed), friction=_factor(rng, physics),
        restitution=_factor(rng, physics), density=_factor(rng, physics),
        shift_px=(rng.uniform(-shift_px, shift_px), rng.uniform(0.0, shift_px)))


def sized(size: float) -> Perturbation:
    """A flight ``size`` times as long (v²/g × ``size``, the same shape): the launch speed ×
    √size, the world itself unchanged — it shares the nominal world's settled state.

    >>> round(sized(1.08).launch_speed ** 2, 6), sized(1.0) == NONE
    (1.08, True)
    """
    if not (math.isfinite(size) and 0.5 <= size <= 2.0):
        raise PerturbError(f"expected a flight size in [0.5, 2], got {size!r}")
    return Perturbation(launch_speed=math.sqrt(size)) if size != 1.0 else NONE


def launch_only(pert: Perturbation) -> bool:
    """Whether ``pert`` changes only the launch (a :func:`sized` flight): its world is the
    nominal one."""
    return replace(pert, launch_speed=1.0) == NONE


def apply_params(params: PhysicsParams, pert: Perturbation) -> PhysicsParams:
    """``params`` with gravity, friction, restitution (≤ 1), density (blocks, TNT, pig masses)
    and damage scaled (birds: friction and restitution)."""
    if pert == NONE:
        return params
    f, e, d = pert.friction, pert.restitution, pert.density
    mats = tuple((name, replace(m, friction=m.friction * f,
                                restitution=min(1.0, m.restitution * e), density=m.density * d))
                 for name, m in params.materials)
    birds = tuple((name, replace(b, friction=b.friction * f,
                                 restitution=min(1.0, b.restitution * e)))
                  for name, b in params.birds)
    pigs = tuple((name, replace(q, mass=q.mass * d)) for name, q in params.pigs)
    return replace(
        params, gravity=params.gravity * pert.gravity, materials=mats, birds=birds, pigs=pigs,
        ground_friction=params.ground_friction * f, platform_friction=params.platform_friction * f,
        pig_friction=params.pig_friction * f, tnt_friction=params.tnt_friction * f,
        pig_restitution=min(1.0, params.pig_restitution * e),
        tnt_density=params.tnt_density * d,
        damage_scale=params.damage_scale * pert.damage)


def apply_level(level: Level, pert: Perturbation, ppu: float) -> Level:
    """``level`` with every block, pig, TNT and platform moved by ``pert.shift_px`` (screen
    px at ``ppu`` px per unit, y up); the slingshot stays."""
    dx, dy = pert.shift_px
    if (dx, dy) == (0.0, 0.0):
        return level
    if not ppu > 0:
        raise PerturbError(f"expected px per unit > 0, got {ppu!r}")
    ux, uy = dx / ppu, dy / ppu
    return replace(
        level,
        blocks=tuple(replace(b, x=b.x + ux, y=b.y + uy) for b in level.blocks),
        pigs=tuple(replace(p, x=p.x + ux, y=p.y + uy) for p in level.pigs),
        tnt=tuple(replace(t, x=t.x + ux, y=t.y + uy) for t in level.tnt),
        platforms=tuple(replace(p, x=p.x + ux, y=p.y + uy) for p in level.platforms))


def apply_launch(launch: Launch, pert: Perturbation) -> Launch:
    """``launch`` with its speed and its flight's gravity scaled."""
    if pert.launch_speed == 1.0 and pert.gravity == 1.0:
        return launch
    k = pert.launch_speed
    return replace(launch, velocity=(launch.velocity[0] * k, launch.velocity[1] * k),
                   gravity=launch.gravity * pert.gravity)
