"""Is a direct shot free? The model's parabola checked against the representation's solid pixels.

A **direct** shot flies the launch model's drag-free parabola (:class:`game.launch.base.Flight`)
from its origin (2014: the reference point; Science Birds: the drag point) to the target. This
module walks that parabola over the representation image ((H, W, 3) uint8, channel 0 the cell
id, screen px, y down) and reports what it crosses before it arrives.

What counts as passable (the bird breaks through it), per bird: each material has an allowance,
in units of the scene scale ``s`` (px per model unit, ~90 px on a zoomed-out Chrome screen), and
crossing ``L`` px of it uses ``L / (allowance · s)`` of the bird's energy; the path is free when the
energy used stays at most 1. Defaults (:data:`PENETRATION`): ice 0.35·s (about two ice blocks),
thin wood 0.10·s (a plank, ~9 px), stone never — blue is better in ice, yellow in wood, black also
gets through a little stone. **Hills, the ground (and everything below the image) and TNT always
block** (TNT stops the bird and explodes; it is a target of its own). Background, the sling, birds
and pigs are free (a pig on the way dies too). Above the image is free air; leaving the image left
or right ends the check as "free" (the game scrolls; nothing is known there).

The bird's radius: the centre line decides what is crossed; two side lines ``clearance_px`` away
(perpendicular to the flight) make the blockers that are never passable for this bird (hill,
ground, TNT, and stone unless the bird breaks stone) block when grazed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from game.cells import BLOCKS, CELL_NAMES, FLIGHT_FREE, Cell
from game.launch.base import Flight

_FREE = (*FLIGHT_FREE, Cell.PIG)
_HARD = (Cell.GROUND, Cell.HILL, Cell.TNT)
#: Obstruction weights per crossed pixel for ranking how exposed a target is (hard = 50).
EXPOSURE_WEIGHTS = {Cell.ICE: 1.0, Cell.WOOD: 2.0, Cell.STONE: 4.0, Cell.TNT: 4.0,
                    Cell.HILL: 50.0, Cell.GROUND: 50.0}


@dataclass(frozen=True)
class Penetration:
    """How much of each material a bird flies through: allowance in units of the scene scale.

    An allowance of 0 means the material always blocks.
    """

    ice: float = 0.35
    wood: float = 0.10
    stone: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ice", "wood", "stone"):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise ValueError(f"expected a finite allowance >= 0 for {name}, got {value}")

    def allowance(self, type_id: int) -> float:
        """Allowance (scale units) for a type id; 0 for anything that is not a breakable block."""
        allowances: dict[int, float] = {Cell.ICE: self.ice, Cell.WOOD: self.wood,
                                        Cell.STONE: self.stone}
        return allowances.get(int(type_id), 0.0)


#: Per bird type (the red bird's values for unknown birds).
PENETRATION: dict[str, Penetration] = {
    "red": Penetration(),
    "blue": Penetration(ice=0.6, wood=0.05),
    "yellow": Penetration(ice=0.35, wood=0.3),
    "black": Penetration(ice=0.5, wood=0.3, stone=0.15),
    "white": Penetration(ice=0.35, wood=0.1),
}


def penetration_for(bird: str | None) -> Penetration:
    """The :class:`Penetration` of a bird type (red for None or unknown).

    >>> penetration_for("yellow").wood
    0.3
    """
    return PENETRATION.get((bird or "red").lower(), PENETRATION["red"])


@dataclass(frozen=True)
class PathCheck:
    """Outcome of :func:`check_direct_path`.

    ``free``: the bird arrives at the target. ``blocked_at``: screen px (x, y) of the first
    blocking pixel, or None. ``blocker``: its type name, or None. ``energy``: breakable material
    used (≤ 1 when free; inf when a hard blocker was met). ``crossed``: px of each type name
    crossed before arriving (or before the check stopped). ``exposure``: weighted obstruction
    along the whole path to the target (see :data:`EXPOSURE_WEIGHTS`), to rank targets;
    ``terrain_px``: hill and ground px on that whole path (> 0: the target is behind terrain).
    """

    free: bool
    blocked_at: tuple[int, int] | None
    blocker: str | None
    energy: float
    crossed: dict[str, int] = field(default_factory=dict)
    exposure: float = 0.0
    terrain_px: int = 0

    def describe(self) -> str:
        """A short human-readable reason, e.g. ``"free (crossed ice 12 px)"``."""
        crossed = ", ".join(f"{k} {v} px" for k, v in sorted(self.crossed.items()))
        if self.free:
            return "free" + (f" (crossed {crossed})" if crossed else "")
        where = f" at {self.blocked_at}" if self.blocked_at else ""
        return f"blocked by {self.blocker}{where}"


def _sample_path(flight: Flight, target_x: float, max_step_px: float = 0.7) -> np.ndarray:
    """(n, 2) float screen points of the flight from its origin to ``target_x``, ≤ ~1 px apart."""
    x0 = flight.origin[0]
    span = target_x - x0
    if span <= 0:
        return np.asarray([flight.origin], dtype=np.float64)
    coarse = np.linspace(x0, target_x, 64)
    slope = np.abs(np.diff(np.asarray(flight.y_at(coarse)))) / max(span / 63, 1e-9)
    step = max_step_px / max(1.0, float(np.max(slope)) if slope.size else 1.0)
    xs = np.arange(x0, target_x + step, step)
    return np.stack([xs, np.asarray(flight.y_at(xs), dtype=np.float64)], axis=1)


def _types_at(types: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Type id at each point (ground below the image, background above) and an in-x-range mask."""
    h, w = types.shape
    px = np.floor(pts[:, 0]).astype(np.int64)
    py = np.floor(pts[:, 1]).astype(np.int64)
    in_x = (px >= 0) & (px < w)
    out = np.full(len(pts), Cell.BACKGROUND, np.int64)
    ok = in_x & (py >= 0) & (py < h)
    out[ok] = types[py[ok], px[ok]]
    out[in_x & (py >= h)] = Cell.GROUND
    return out, in_x


@dataclass(frozen=True)
class _Walk:
    """The sampled flight: points (n, 2) px, the cell type under each, which lie inside the
    image's columns, the unit perpendicular of the flight at each, which samples enter a new
    pixel, and the index where the bird arrives at the target (n: never)."""

    pts: np.ndarray
    centre: np.ndarray
    in_x: np.ndarray
    perp: np.ndarray
    new_cell: np.ndarray
    arrive: int


def _walk(types: np.ndarray, flight: Flight, target: Sequence[float], scale: float,
          arrive_px: float, target_type: int | None) -> _Walk:
    tx, ty = float(target[0]), float(target[1])
    pts = _sample_path(flight, tx)
    dist = np.hypot(pts[:, 0] - tx, pts[:, 1] - ty)
    centre, in_x = _types_at(types, pts)
    near_target = dist <= arrive_px
    if target_type is not None:
        near_target |= (centre == target_type) & (dist <= arrive_px + 0.5 * scale)
    arrive = int(np.argmax(near_target)) if near_target.any() else len(pts)
    d = np.gradient(pts, axis=0)
    norm = np.hypot(d[:, 0], d[:, 1])
    norm[norm == 0] = 1.0
    perp = np.stack([-d[:, 1] / norm, d[:, 0] / norm], axis=1)
    # dedupe consecutive samples in one pixel so crossed lengths are in px
    cells = np.floor(pts).astype(np.int64)
    new_cell = np.ones(len(pts), bool)
    new_cell[1:] = np.any(cells[1:] != cells[:-1], axis=1)
    return _Walk(pts, centre, in_x, perp, new_cell, arrive)


def _side_hard(types: np.ndarray, walk: _Walk, clearance: float, hard_types: tuple[int, ...]
               ) -> np.ndarray:
    """(n,) bool: a never-passable cell on one of the side lines ±``clearance`` px."""
    side_hard = np.zeros(len(walk.pts), bool)
    if clearance > 0:
        for sign in (-1.0, 1.0):
            side, _ = _types_at(types, walk.pts + sign * clearance * walk.perp)
            side_hard |= np.isin(side, hard_types)
    return side_hard


def _energy(walk: _Walk, pen: Penetration, scale: float, side_hard: np.ndarray) -> np.ndarray:
    """(n,) the bird's energy used on breakable blocks up to each sample."""
    allow = np.zeros(len(walk.pts))
    for tid in (Cell.ICE, Cell.WOOD, Cell.STONE):
        allow[walk.centre == tid] = pen.allowance(tid)
    breakable = (np.isin(walk.centre, (Cell.ICE, Cell.WOOD, Cell.STONE)) & (allow > 0)
                 & ~side_hard)
    cost = np.where(breakable & walk.new_cell, 1.0 / np.maximum(allow * scale, 1e-9), 0.0)
    return np.cumsum(cost)


def _obstruction(walk: _Walk) -> tuple[float, int]:
    """Exposure (weighted obstruction along the whole walk to the target, ignoring allowances)
    and the hill and ground px on it."""
    weights = np.zeros(len(walk.pts))
    for tid, wgt in EXPOSURE_WEIGHTS.items():
        weights[(walk.centre == tid) & walk.new_cell] = wgt
    a = walk.arrive
    terrain = np.isin(walk.centre[:a], (Cell.HILL, Cell.GROUND)) & walk.new_cell[:a]
    return float(weights[:a].sum()), int(np.sum(terrain))


def _crossed(walk: _Walk, end: int) -> dict[str, int]:
    """Px of each material and terrain crossed before sample ``end``."""
    crossed: dict[str, int] = {}
    seg = walk.centre[:end][walk.new_cell[:end]]
    for seen in np.unique(seg).tolist():
        if seen in (Cell.ICE, Cell.WOOD, Cell.STONE, Cell.TNT, Cell.HILL, Cell.GROUND):
            crossed[CELL_NAMES[seen]] = int(np.sum(seg == seen))
    return crossed


def _blocker(types: np.ndarray, walk: _Walk, end: int, grazed: bool, clearance: float,
             hard_types: tuple[int, ...]) -> str:
    """The name of what stops the bird at sample ``end`` (on a side line when ``grazed``)."""
    blocker = int(walk.centre[end])
    if grazed and blocker not in hard_types:
        for sign in (-1.0, 1.0):
            side, _ = _types_at(types, walk.pts[end: end + 1] + sign * clearance * walk.perp[end])
            if int(side[0]) in hard_types:
                blocker = int(side[0])
                break
    return CELL_NAMES.get(blocker, str(blocker))


#: Within this many scene scales (+ ``arrive_px``) of the target, side-line contacts are ignored.
SUPPORT_GRACE_SCALE = 0.25


def check_direct_path(
    representation: np.ndarray,
    flight: Flight,
    target: Sequence[float],
    *,
    scale: float,
    arrive_px: float = 6.0,
    penetration: Penetration | None = None,
    clearance_px: float | None = None,
    target_type: int | None = Cell.PIG,
    ignore_box: Sequence[int] | None = None,
) -> PathCheck:
    """Walk ``flight`` (screen px) towards ``target`` (x, y) over ``representation``.

    The walk ends ``arrive_px`` from the target point, or on the first pixel of the target
    object (``target_type``, e.g. 9 for the pig, 18 for TNT) within ``arrive_px + 0.5·scale`` of
    it — the bird hits the target's side before its centre. ``scale`` is the scene scale (px per
    model unit) that the allowances are measured in; ``clearance_px`` defaults to 0.03·scale.
    ``ignore_box`` (x, y, w, h) px: a region treated as free, e.g. the sling box (the bird leaves
    from inside it; a sling arm or its platform misread as terrain must not block the shot).
    """
    rep = np.asarray(representation)
    if rep.ndim != 3 or rep.shape[2] < 1:
        raise ValueError(f"expected an (H, W, 3) representation, got shape {rep.shape}")
    types = rep[..., 0]
    if ignore_box is not None:
        bx, by, bw, bh = (int(v) for v in ignore_box)
        types = types.copy()
        types[max(0, by): max(0, by + bh), max(0, bx): max(0, bx + bw)] = Cell.BACKGROUND
    pen = penetration or Penetration()
    clearance = 0.03 * scale if clearance_px is None else clearance_px
    walk = _walk(types, flight, target, scale, arrive_px, target_type)
    hard_types = tuple(
        t for t in _HARD + tuple(m for m in BLOCKS if pen.allowance(m) <= 0)
        if t != target_type
    )
    side_hard = _side_hard(types, walk, clearance, hard_types)
    # near the target only the centre line counts: a side line grazing the pig's own support
    # as the bird reaches the pig is a direct hit, not an obstacle (v-scene16-1)
    near = np.hypot(walk.pts[:, 0] - float(target[0]), walk.pts[:, 1] - float(target[1]))
    side_hard &= near > arrive_px + SUPPORT_GRACE_SCALE * scale
    # pixels left/right of the image are unknown: the check ends there as free
    off = ~walk.in_x
    stop = walk.arrive
    if off[:stop].any():
        stop = int(np.argmax(off[:stop]))
    hard = np.isin(walk.centre, hard_types) | side_hard
    energy = _energy(walk, pen, scale, side_hard)
    fail = (hard | (energy > 1.0))[:stop]
    exposure, terrain_px = _obstruction(walk)
    end = int(np.argmax(fail)) if fail.any() else stop
    crossed = _crossed(walk, end)
    if fail.any():
        name = _blocker(types, walk, end, bool(side_hard[end]), clearance, hard_types)
        energy_used = math.inf if hard[end] else float(energy[end])
        return PathCheck(False, (int(walk.pts[end, 0]), int(walk.pts[end, 1])), name,
                         energy_used, crossed, exposure, terrain_px)
    used = float(energy[stop - 1]) if stop > 0 else 0.0
    return PathCheck(True, None, None, used, crossed, exposure, terrain_px)
