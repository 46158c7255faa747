"""Physics parameters of the simulated game, in one frozen :class:`PhysicsParams`.

Units: world units (1 unit = 28 px on an 840-px screen with maxWidth 30), seconds, masses in
Unity's units; angles degrees. The default values follow one lineage coherently: the
Science Birds framework as in the SAIL-ON novelty source (NOV) and Lucas Ferreira's original
(LF), which the AIBirds 0.3.8 build resembles (science-birds.md §1.3):

* prefab masses (NOV ``m_Mass``) scaled per material (wood ×0.05, stone ×1, ice ×0.188);
* block life from the prefab (``_life``) scaled per material (wood ×0.75, stone ×1.25, ice ×0.4);
* damage on first contact = |relative velocity|, times the bird's material factor for a bird;
* NOV friction / bounciness (wood 5.333/0, stone 5.333/0.1, ice 0.933/0.2); Unity mixing
  (friction √(f1·f2), restitution max(e1, e2) above 1 u/s approach speed);
* gravity 9.81 with gravity scale 0.5 for blocks and pigs, 1 for TNT; linear drag 1 on blocks;
* TNT: life 3, explosion area 3, power 4 (impulse), damage 6, falling off as 1/d (NOV).

Not in any stored source, hence guesses: medium/big pig masses and lives, the egg's mass and
the ground/platform friction (Unity's default material). Everything can be overridden:

>>> p = PhysicsParams()
>>> p.material("ice").friction, p.block("RectFat").mass, p.bird("BirdRed").radius
(0.933, 2.0, 0.225)
>>> p.pig("BasicSmall").radius
0.235
>>> PhysicsParams(substeps=4).substeps
4
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["BirdProps", "BlockProps", "MaterialProps", "PhysicsParams", "PigProps"]


@dataclass(frozen=True)
class MaterialProps:
    """A block material: Unity friction and bounciness, and the NOV mass and life factors."""

    friction: float
    restitution: float
    mass_scale: float
    life_scale: float

    def __post_init__(self) -> None:
        if self.friction < 0 or not 0 <= self.restitution <= 1:
            raise ValueError(f"friction must be >= 0 and restitution in [0, 1], got {self}")
        if self.mass_scale <= 0 or self.life_scale <= 0:
            raise ValueError(f"mass_scale and life_scale must be > 0, got {self}")


@dataclass(frozen=True)
class BlockProps:
    """A block type's prefab mass (before the material factor) and life (before the factor)."""

    mass: float
    life: float

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.life <= 0:
            raise ValueError(f"block mass and life must be > 0, got {self}")


@dataclass(frozen=True)
class BirdProps:
    """A bird: mass, collision-circle radius (units), friction, bounciness and the damage
    factors it deals to wood, stone and ice."""

    mass: float
    radius: float
    friction: float
    restitution: float
    wood: float
    stone: float
    ice: float

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.radius <= 0:
            raise ValueError(f"bird mass and radius must be > 0, got {self}")

    def factor(self, material: str) -> float:
        """Damage factor against ``material`` ("wood", "stone" or "ice")."""
        return {"wood": self.wood, "stone": self.stone, "ice": self.ice}[material]


@dataclass(frozen=True)
class PigProps:
    """A pig: mass, width and height of its collider (units) and life. Pigs collide as an
    octagon with flat bottom, top and sides (Unity uses a polygon collider, not a circle, so a
    pig does not roll away on a slightly tilted block); they are drawn as circles of
    ``radius`` = width / 2."""

    mass: float
    width: float
    height: float
    life: float

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.width <= 0 or self.height <= 0 or self.life <= 0:
            raise ValueError(f"pig mass, size and life must be > 0, got {self}")

    @property
    def radius(self) -> float:
        """Drawing radius, units."""
        return self.width / 2


_MATERIALS = (
    ("wood", MaterialProps(5.333, 0.0, 0.05, 0.75)),
    ("stone", MaterialProps(5.333, 0.1, 1.0, 1.25)),
    ("ice", MaterialProps(0.933, 0.2, 0.188, 0.4)),
)
# NOV prefab masses and lives (``m_Mass``, ``_life``).
_BLOCKS = (
    ("Circle", BlockProps(3.0, 25.0)),
    ("CircleSmall", BlockProps(2.25, 11.0)),
    ("RectBig", BlockProps(2.5, 12.0)),
    ("RectFat", BlockProps(2.0, 10.0)),
    ("RectMedium", BlockProps(2.0, 10.0)),
    ("RectSmall", BlockProps(1.0, 5.0)),
    ("RectTiny", BlockProps(0.75, 2.5)),
    ("SquareHole", BlockProps(3.0, 15.0)),
    ("SquareSmall", BlockProps(1.0, 5.0)),
    ("SquareTiny", BlockProps(0.75, 2.5)),
    ("Triangle", BlockProps(2.0, 10.0)),
    ("TriangleHole", BlockProps(1.5, 7.5)),
)
# Masses, CircleCollider2D radii and damage factors from the NOV prefabs; friction and
# bounciness from PQ (the only source).
_BIRDS = (
    ("BirdRed", BirdProps(1.0, 0.225, 0.3, 0.43, 0.5, 0.3, 1.5)),
    ("BirdBlue", BirdProps(0.3737, 0.15, 0.3, 0.25, 0.5, 0.1, 2.0)),
    ("BirdYellow", BirdProps(0.886, 0.3, 0.4, 0.16, 2.0, 0.5, 0.4)),
    ("BirdBlack", BirdProps(1.384, 0.43, 0.3, 0.03, 1.0, 0.2, 1.0)),
    ("BirdWhite", BirdProps(1.1, 0.47, 0.3, 0.23, 0.5, 0.5, 0.5)),
)
# NOV: BasicSmall mass 1, life 1; sizes are the DG/generator ones the levels are built with;
# medium/big masses and lives are guesses.
_PIGS = (
    ("BasicSmall", PigProps(1.0, 0.47, 0.45, 1.0)),
    ("BasicMedium", PigProps(2.0, 0.78, 0.76, 3.0)),
    ("BasicBig", PigProps(3.0, 0.99, 0.97, 6.0)),
)


@dataclass(frozen=True)
class PhysicsParams:
    """Everything tunable about the simulated physics (see the module docstring for sources).

    Frame: world units, y up; times in simulated seconds; impulses in mass·unit/s.
    """

    dt: float = 0.02                      # the fixed step of Unity's TimeManager
    substeps: int = 2                     # pymunk steps per fixed step (no CCD in pymunk)
    iterations: int = 20                  # pymunk solver iterations per substep
    collision_slop: float = 0.005         # allowed overlap, units (Box2D linearSlop)
    gravity: float = 9.81                 # Physics2D gravity magnitude, u/s²
    block_gravity_scale: float = 0.5      # blocks and pigs (LF/NOV prefabs)
    tnt_gravity_scale: float = 1.0        # NOV TNT prefab
    block_linear_drag: float = 1.0        # Unity linear drag of blocks (pigs, TNT, birds: 0)
    restitution_threshold: float = 1.0    # Physics2D velocityThreshold, u/s
    ground_y: float = -3.5
    ground_friction: float = 0.4          # Unity's default PhysicsMaterial2D
    platform_friction: float = 0.4
    pig_friction: float = 0.7             # PQ pig material
    pig_restitution: float = 0.05
    tnt_friction: float = 0.4
    tnt_size: float = 0.66
    tnt_mass: float = 1.0
    tnt_life: float = 3.0
    tnt_explosion: tuple[float, float, float] = (3.0, 4.0, 6.0)    # area, power, damage
    black_explosion: tuple[float, float, float] = (3.0, 4.0, 6.0)
    black_fuse: float = 1.0               # s after the first contact (NOV: 50 fixed steps)
    egg_explosion: tuple[float, float, float] = (2.0, 3.0, 6.0)
    egg_radius: float = 0.22
    egg_mass: float = 1.0                 # guess
    egg_impulse: float = 6.0              # downwards on the egg
    white_push_up: float = 10.0           # upwards on the white bird
    yellow_impulse: float = 4.0           # along the yellow bird's velocity
    blue_children: int = 3
    blue_angle_deg: float = 10.0
    explosion_min_distance: float = 0.5   # 1/d falloff clamped to at most 1/this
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
    bird_hit_points: bool = True          # NOV: round(damage·10)·10 when > 10 and it survives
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
        """Prefab mass and life of block type ``name``."""
        return _lookup(self.blocks, name, "block type")

    def bird(self, name: str) -> BirdProps:
        """Properties of bird type ``name``."""
        return _lookup(self.birds, name, "bird type")

    def pig(self, name: str) -> PigProps:
        """Properties of pig type ``name``."""
        return _lookup(self.pigs, name, "pig type")


def _lookup(table, name, what):
    for key, value in table:
        if key == name:
            return value
    raise KeyError(f"unknown {what} {name!r} (known: {', '.join(k for k, _ in table)})")
