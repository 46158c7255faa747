"""Physics parameters of the simulated game, in one frozen :class:`PhysicsParams`.

Units: world units (1 unit = 28 px on an 840-px screen with maxWidth 30), seconds, Unity mass
units, damage in hit points; angles degrees. The defaults follow one lineage coherently: Phy-Q's
Science Birds (PQ, ``../shared/science-birds.md`` §1.3), the game the Phy-Q benchmark and its
published pass rates come from:

* mass = collider area × density (Unity auto-mass): wood 1.5, stone 4, ice 0.75, pigs 2,
  birds Red 6, Blue 4.5, Yellow 6, Black 6, White 4. PQ's colliders are about 0.88 × 0.88 of
  the nominal sizes the simulator collides with, so block masses use
  :attr:`PhysicsParams.collider_area_factor` (0.78) × the nominal area;
* block life per type and material (the PQ table), pig life Small 1, Medium 15, Big 80, TNT 3;
* damage on a new contact ``max(|v_rel| · m_other · 11.22 · 0.5 − defense, 0)`` (the other
  body's mass; a static body counts with the object's own), and from a bird
  ``max(|v_rel| · m_bird · factor · 11.22 − defense, 0)`` with the bird's material factor;
  defense wood 2.5, stone 15, ice 2, pigs 1, TNT 0;
* PQ friction / bounciness (wood 4/0, stone 4/0.1, ice 0.7/0.2, pigs 0.7/0.05, birds as
  listed); Unity mixing (friction √(f1·f2), restitution max(e1, e2) above 1 u/s);
* gravity 9.81 × 0.48 for everything (PQ), no linear drag, angular drag 2 on blocks;
* TNT area 2.5, power 4, damage 100; black bird 3 / 4 / 20; egg 2 / 2 / 200; all falling off
  as ``1 − d/area``;
* everything invulnerable for the first 2 s (``LEVEL_IMMORTAL_TIME``).

Not in any stored source, hence choices: the mass a static body "hits" with (the object's
own), TNT's defense (0), the ground/platform friction (Unity's default material 0.4) and
keeping a settling level invulnerable past 2 s until it first rests (at most 10 s; the
simulator's nominal-size colliders need that). Everything can be overridden:

>>> p = PhysicsParams()
>>> p.material("ice").friction, p.block_life("RectFat", "stone"), p.bird("BirdRed").mass
(0.7, 140.0, 0.55)
>>> p.bird("BirdRed").radius, p.bird("BirdRed").collides_radius
(0.225, 0.17)
>>> round(p.pig("BasicSmall").mass, 3), p.pig("BasicBig").life
(0.279, 80.0)
>>> PhysicsParams(substeps=4).substeps
4
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeVar

__all__ = ["BirdProps", "BlockProps", "MaterialProps", "PhysicsParams", "PigProps"]

_T = TypeVar("_T")


@dataclass(frozen=True)
class MaterialProps:
    """A block material: Unity friction and bounciness, density and defense."""

    friction: float
    restitution: float
    density: float
    defense: float

    def __post_init__(self) -> None:
        if self.friction < 0 or not 0 <= self.restitution <= 1:
            raise ValueError(f"friction must be >= 0 and restitution in [0, 1], got {self}")
        if self.density <= 0 or self.defense < 0:
            raise ValueError(f"density must be > 0 and defense >= 0, got {self}")


@dataclass(frozen=True)
class BlockProps:
    """A block type's life for wood, stone and ice (hit points)."""

    wood: float
    stone: float
    ice: float

    def __post_init__(self) -> None:
        if min(self.wood, self.stone, self.ice) <= 0:
            raise ValueError(f"block lives must be > 0, got {self}")

    def life(self, material: str) -> float:
        """Life of this block type in ``material``."""
        return {"wood": self.wood, "stone": self.stone, "ice": self.ice}[material]


@dataclass(frozen=True)
class BirdProps:
    """A bird: mass, drawn radius (units, the sprite), friction, bounciness, the damage
    factors it deals to wood, stone and ice, and the radius of its collision circle (PQ's
    colliders are smaller than the sprites)."""

    mass: float
    radius: float
    friction: float
    restitution: float
    wood: float
    stone: float
    ice: float
    collider_radius: float = 0.0

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.radius <= 0 or self.collider_radius < 0:
            raise ValueError(f"bird mass and radius must be > 0, got {self}")

    @property
    def collides_radius(self) -> float:
        """The collision radius (the drawn one when none is set)."""
        return self.collider_radius or self.radius

    def factor(self, material: str) -> float:
        """Damage factor against ``material`` ("wood", "stone" or "ice")."""
        return {"wood": self.wood, "stone": self.stone, "ice": self.ice}[material]


@dataclass(frozen=True)
class PigProps:
    """A pig: mass, drawn width and height (units, the sprite the levels are built with),
    life, and the width of its collider. Pigs collide as an octagon with flat bottom, top and
    sides (Unity uses a polygon collider, not a circle, so a pig does not roll away on a
    slightly tilted block) ``collider`` wide and high (0: the drawn size); they are drawn as
    circles of ``radius`` = width / 2."""

    mass: float
    width: float
    height: float
    life: float
    collider: float = 0.0

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.width <= 0 or self.height <= 0 or self.life <= 0:
            raise ValueError(f"pig mass, size and life must be > 0, got {self}")
        if self.collider < 0:
            raise ValueError(f"pig collider size must be >= 0, got {self}")

    @property
    def radius(self) -> float:
        """Drawing radius, units."""
        return self.width / 2


_MATERIALS = (
    ("wood", MaterialProps(4.0, 0.0, 1.5, 2.5)),
    ("stone", MaterialProps(4.0, 0.1, 4.0, 15.0)),
    ("ice", MaterialProps(0.7, 0.2, 0.75, 2.0)),
)
# PQ block lives (wood, stone, ice).
_BLOCKS = (
    ("Circle", BlockProps(200, 600, 125)),
    ("CircleSmall", BlockProps(150, 300, 100)),
    ("RectBig", BlockProps(100, 140, 65)),
    ("RectFat", BlockProps(80, 140, 53)),
    ("RectMedium", BlockProps(70, 120, 47)),
    ("RectSmall", BlockProps(50, 80, 33)),
    ("RectTiny", BlockProps(40, 60, 26)),
    ("SquareHole", BlockProps(120, 160, 70)),
    ("SquareSmall", BlockProps(60, 100, 40)),
    ("SquareTiny", BlockProps(20, 30, 13)),
    ("Triangle", BlockProps(80, 140, 53)),
    ("TriangleHole", BlockProps(70, 140, 48)),
)
# PQ: masses from density × collider (about 0.55, 0.46, 0.48, 0.75, 0.85), friction and
# bounciness of the bird materials, the damage multipliers (wood, stone, ice) and the circle
# collider radii (Red 0.17, Blue 0.12 × 1.5, Yellow 0.16, Black 0.2, White 0.26); drawn at the
# NOV sprite sizes (0.225, 0.15, 0.3, 0.43, 0.47).
_BIRDS = (
    ("BirdRed", BirdProps(0.55, 0.225, 0.3, 0.43, 1.0, 1.0, 1.0, 0.17)),
    ("BirdBlue", BirdProps(0.46, 0.15, 0.3, 0.25, 1.0, 1.0, 4.0, 0.18)),
    ("BirdYellow", BirdProps(0.48, 0.3, 0.4, 0.16, 2.4, 1.0, 1.2, 0.16)),
    ("BirdBlack", BirdProps(0.75, 0.43, 0.3, 0.03, 1.0, 2.5, 1.0, 0.2)),
    ("BirdWhite", BirdProps(0.85, 0.47, 0.3, 0.23, 0.8, 1.0, 0.8, 0.26)),
)
# PQ: circle colliders r = 0.215·0.98, 0.37, 0.465 at density 2 (collided as flat octagons of
# that width); drawn at the DG/generator sizes the levels are built with.
_PIGS = (
    ("BasicSmall", PigProps(2.0 * 3.14159265 * 0.2107**2, 0.47, 0.45, 1.0, 0.4214)),
    ("BasicMedium", PigProps(2.0 * 3.14159265 * 0.37**2, 0.78, 0.76, 15.0, 0.74)),
    ("BasicBig", PigProps(2.0 * 3.14159265 * 0.465**2, 0.99, 0.97, 80.0, 0.93)),
)


@dataclass(frozen=True)
class PhysicsParams:
    """Everything tunable about the simulated physics (see the module docstring for sources).

    Frame: world units, y up; times in simulated seconds; impulses in mass·unit/s.
    """

    dt: float = 0.02                      # the fixed step of Unity's TimeManager
    substeps: int = 2                     # pymunk steps per fixed step, at least
    max_substeps: int = 16                # … and at most (fast bodies: see ccd_travel)
    ccd_travel: float = 0.15              # units a body may move per substep (no tunnelling)
    iterations: int = 20                  # pymunk solver iterations per substep
    collision_slop: float = 0.005         # allowed overlap, units (Box2D linearSlop)
    gravity: float = 9.81                 # Physics2D gravity magnitude, u/s²
    block_gravity_scale: float = 0.48     # blocks, pigs, TNT (PQ prefabs)
    tnt_gravity_scale: float = 0.48
    block_linear_drag: float = 0.0        # Unity linear drag of blocks (PQ: 0)
    block_angular_drag: float = 2.0       # Unity angular drag of blocks (PQ: 2)
    restitution_threshold: float = 1.0    # Physics2D velocityThreshold, u/s
    collider_area_factor: float = 0.78    # PQ collider area / nominal area, for block masses
    damage_scale: float = 11.22           # PQ damage = |v_rel| · m · this · (0.5 or factor)
    contact_damage_share: float = 0.5     # the 0.5 of a non-bird collision
    ground_y: float = -3.5
    ground_friction: float = 0.4          # Unity's default PhysicsMaterial2D
    platform_friction: float = 0.4
    pig_friction: float = 0.7             # PQ pig material
    pig_restitution: float = 0.05
    pig_density: float = 2.0
    pig_defense: float = 1.0
    tnt_friction: float = 0.4
    tnt_size: float = 0.66
    tnt_density: float = 1.5
    tnt_defense: float = 0.0
    tnt_life: float = 3.0
    tnt_explosion: tuple[float, float, float] = (2.5, 4.0, 100.0)    # area, power, damage
    black_explosion: tuple[float, float, float] = (3.0, 4.0, 20.0)
    black_fuse: float = 1.0               # s after the first contact (NOV: 50 fixed steps)
    egg_explosion: tuple[float, float, float] = (2.0, 2.0, 200.0)
    egg_radius: float = 0.22
    egg_mass: float = 0.3                 # guess
    egg_impulse: float = 6.0              # downwards on the egg
    white_push_up: float = 10.0           # upwards on the white bird
    yellow_impulse: float = 4.0           # along the yellow bird's velocity
    blue_children: int = 3
    blue_angle_deg: float = 10.0
    platform_size: float = 0.64
    invulnerable_seconds: float = 2.0     # LEVEL_IMMORTAL_TIME
    invulnerable_until_stable: bool = True  # also until the level has first come to rest,
    invulnerable_max_seconds: float = 10.0  # but no longer than this (or the first launch)
    bird_angular_drag: float = 1.0        # NOV bird prefabs (stops a bird rolling forever)
    bird_die_after: float = 3.0           # s after the first contact, then checked each second
    bird_die_speed: float = 0.05          # u/s
    stable_speed: float = 0.05            # u/s: below it a body counts as resting
    stable_spin: float = 0.5              # rad/s
    stable_time: float = 0.3              # s everything must rest before is_stable()
    sleep_time: float = 0.5               # Physics2D timeToSleep
    out_of_world_below: float = 10.0      # removed when y < ground_y − this
    block_points: int = 500
    pig_points: int = 5000
    bird_bonus: int = 10000
    bird_hit_points: bool = True          # round(damage)·10 when > 10 and the block survives
    materials: tuple[tuple[str, MaterialProps], ...] = field(default=_MATERIALS)
    blocks: tuple[tuple[str, BlockProps], ...] = field(default=_BLOCKS)
    birds: tuple[tuple[str, BirdProps], ...] = field(default=_BIRDS)
    pigs: tuple[tuple[str, PigProps], ...] = field(default=_PIGS)

    def __post_init__(self) -> None:
        if self.dt <= 0 or self.substeps < 1 or self.iterations < 1:
            raise ValueError(
                f"dt must be > 0 and substeps, iterations >= 1, got {self.dt}, "
                f"{self.substeps}, {self.iterations}"
            )
        if self.max_substeps < self.substeps or self.ccd_travel <= 0:
            raise ValueError(f"expected max_substeps >= substeps and ccd_travel > 0, got "
                             f"{self.max_substeps}, {self.ccd_travel}")
        for name, table, wanted in (
            ("materials", self.materials, ("wood", "stone", "ice")),
            ("birds", self.birds, ("BirdRed", "BirdBlue", "BirdYellow", "BirdBlack", "BirdWhite")),
            ("pigs", self.pigs, ("BasicSmall", "BasicMedium", "BasicBig")),
        ):
            missing = set(wanted) - {k for k, _ in table}
            if missing:
                raise ValueError(f"{name} table lacks {sorted(missing)}")

    def material(self, name: str) -> MaterialProps:
        """Properties of material ``name``."""
        return _lookup(self.materials, name, "material")

    def block(self, name: str) -> BlockProps:
        """Lives of block type ``name``."""
        return _lookup(self.blocks, name, "block type")

    def block_life(self, name: str, material: str) -> float:
        """Life of a block of type ``name`` in ``material``."""
        return float(self.block(name).life(material))

    def bird(self, name: str) -> BirdProps:
        """Properties of bird type ``name``."""
        return _lookup(self.birds, name, "bird type")

    def pig(self, name: str) -> PigProps:
        """Properties of pig type ``name``."""
        return _lookup(self.pigs, name, "pig type")


def _lookup(table: tuple[tuple[str, _T], ...], name: str, what: str) -> _T:
    for key, value in table:
        if key == name:
            return value
    raise KeyError(f"unknown {what} {name!r} (known: {', '.join(k for k, _ in table)})")
