"""The rebuilt level: objects in world units assembled into a :class:`~simulator.levels.Level`
that rests, and the result types of :mod:`simulator.reconstruct`.

Frame: world units, y up; ground surface at Y = −3.5; rotations degrees CCW.

:func:`level_of` takes what a rebuild found (blocks, pigs, TNT, platforms, the queue of birds,
the camera and sling) and lets every body that stands upright down onto its support
(:mod:`simulator.reconstruct_support`: positions seen to a pixel would otherwise make bodies
drop or be pushed apart when the world starts), then builds the level. Its width is the
smallest number of 17.5-unit tiles (at least two, as in every level seen) whose world holds
the whole view, so nothing on the screen is removed as out of the world.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from game.camera import Camera
from simulator import levels as lv
from simulator.geometry import circle_radius, local_outline, rotate_exact
from simulator.params import PhysicsParams
from simulator.reconstruct_support import Body, Support, rest_on_supports

__all__ = ["BIRD_NAMES", "Reconstruction", "ReconstructError", "level_of",
           "rest_bodies"]

#: A bird's colour (vision's and the ground truth's word) → the level's bird type.
BIRD_NAMES: dict[str, str] = {"red": "BirdRed", "yellow": "BirdYellow", "blue": "BirdBlue",
                              "black": "BirdBlack", "white": "BirdWhite"}
#: Bodies are let down onto supports from at most this far (px); a support must overlap a
#: body by at least a pixel.
SUPPORT_TOL_PX = 3.0
_DEFAULT_PARAMS = PhysicsParams()


class ReconstructError(ValueError):
    """What was seen cannot be placed in a world (no sling, wrong size, unreadable ground
    truth); the message says what was expected and what came."""


@dataclass(frozen=True)
class Reconstruction:
    """A rebuilt level with what was inferred on the way: ``camera`` the screen ↔ world mapping
    (:class:`game.camera.Camera`), ``slingshot`` the level's Slingshot element (units),
    ``snapped`` whether camera and sling are the round values that reproduce the
    measurements, ``notes`` one line per thing left out or assumed, ``unexplained_px`` the
    block pixels no block explains."""

    level: lv.Level
    camera: Camera
    notes: tuple[str, ...] = ()
    unexplained_px: int = 0
    snapped: bool = True


def _quarter(rotation: float) -> bool:
    """True when ``rotation`` (degrees) is within 1° of a quarter turn."""
    q = rotation / 90.0
    return abs(q - round(q)) * 90.0 <= 1.0


def _extent(outline: Sequence[tuple[float, float]], rotation: float, sx: float = 1.0,
            sy: float = 1.0) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of a local outline scaled then turned (units, about 0)."""
    pts = np.asarray(rotate_exact(tuple((x * sx, y * sy) for x, y in outline), rotation))
    return (float(pts[:, 0].min()), float(pts[:, 0].max()), float(pts[:, 1].min()),
            float(pts[:, 1].max()))


def _box(w: float, h: float) -> tuple[tuple[float, float], ...]:
    return ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))


def _body(x: float, y: float, e: tuple[float, float, float, float], upright: bool) -> Body:
    return Body(x + e[0], x + e[1], y, -e[2], e[3], upright)


def _supports(platforms: Sequence[lv.Platform], p: PhysicsParams) -> list[Support]:
    """The ground and the tops of the upright platforms."""
    out = [Support(-math.inf, math.inf, p.ground_y)]
    for pl in platforms:
        if _quarter(pl.rotation):
            e = _extent(_box(p.platform_size, p.platform_size), pl.rotation, pl.scale_x,
                        pl.scale_y)
            out.append(Support(pl.x + e[0], pl.x + e[1], pl.y + e[3]))
    return out


def rest_bodies(blocks: Sequence[lv.Block], pigs: Sequence[lv.Pig], tnt: Sequence[lv.TNT],
                platforms: Sequence[lv.Platform], ppu: float, params: PhysicsParams | None = None,
                tol_px: float = SUPPORT_TOL_PX) -> tuple[list[lv.Block], list[lv.Pig],
                                                         list[lv.TNT]]:
    """The bodies, each upright one let down onto its support (module docstring); ``ppu``
    turns the tolerances into units (``tol_px`` the largest move, one pixel of overlap)."""
    p = params or _DEFAULT_PARAMS
    bodies: list[Body] = []
    for b in blocks:
        r = circle_radius(b.type)
        e = (-r, r, -r, r) if r is not None else _extent(local_outline(b.type), b.rotation)
        bodies.append(_body(b.x, b.y, e, r is not None or _quarter(b.rotation)))
    for pig in pigs:
        props = p.pig(pig.type)
        bodies.append(_body(pig.x, pig.y, (-props.width / 2, props.width / 2,
                                           -props.height / 2, props.height / 2), True))
    half = p.tnt_size / 2
    bodies.extend(_body(t.x, t.y, (-half, half, -half, half), True) for t in tnt)
    moves = rest_on_supports(bodies, _supports(platforms, p), tol_px / ppu, 1.0 / ppu)
    nb, npg = len(blocks), len(pigs)
    out_b = [replace(b, x=b.x + dx, y=b.y + dy) for b, (dx, dy) in zip(blocks, moves[:nb])]
    out_p = [replace(q, x=q.x + dx, y=q.y + dy)
             for q, (dx, dy) in zip(pigs, moves[nb:nb + npg])]
    out_t = [replace(t, x=t.x + dx, y=t.y + dy) for t, (dx, dy) in zip(tnt, moves[nb + npg:])]
    return out_b, out_p, out_t


def level_of(camera: Camera, slingshot: tuple[float, float], birds: Sequence[str],
             blocks: Sequence[lv.Block], pigs: Sequence[lv.Pig], tnt: Sequence[lv.TNT],
             platforms: Sequence[lv.Platform], source: str,
             params: PhysicsParams | None = None, rest: bool = True,
             tol_px: float = SUPPORT_TOL_PX) -> lv.Level:
    """A :class:`~simulator.levels.Level` for ``camera`` (its view width and y) holding the
    given objects (world units); ``rest`` lets upright bodies down onto their supports from
    at most ``tol_px``.

    >>> level = level_of(Camera(), (-8.0, -2.5), ["BirdRed"], [],
    ...                  [lv.Pig("BasicSmall", 2.0, -3.2)], [], [], "<test>")
    >>> level.width, level.camera.max_width, round(level.pigs[0].y, 3)
    (2, 30.0, -3.275)
    """
    b, pg, t = list(blocks), list(pigs), list(tnt)
    if rest:
        b, pg, t = rest_bodies(b, pg, t, platforms, camera.ppu, params, tol_px)
    width = max(2, math.ceil(camera.max_width / lv.SCREEN_WIDTH_UNITS - 1e-9))
    cam = lv.Camera(0.0, camera.y, camera.max_width, camera.max_width)
    return lv.Level(width=width, camera=cam, birds=tuple(birds), slingshot=slingshot,
                    blocks=tuple(b), pigs=tuple(pg), tnt=tuple(t), platforms=tuple(platforms),
                    source=source)
