"""Numeric refinement of qualitative launch intervals (the stage after the search).

The qualitative search (:mod:`planner.search`) over-approximates: its intervals say where
rebound paths exist, not exactly which angles work. Here a dense fan of launch angles (a lattice
of ``step_deg``, anchored at 0° so the samples never depend on the scene's position) is flown
numerically (:func:`planner.flight.fly_fan`, the same bounce model on the pixel grid) over every
qualitative interval widened by ``margin_deg``; the angles that really reach the target are kept,
and a neighbourhood whose hits touch its border is widened until they stop (so an interval the
search cut too short is recovered). The work is counted: at most ``max_angles`` launch angles
are flown (nearest to the candidates' centres first), so the result never depends on the
machine's load; a ``deadline`` is only a safety net. Angles: degrees CCW from +x, y up;
positions image px.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from game.launch.aibirds2014 import actual_to_launch, launch_speed
from planner.defaults import CORE_DEG, MAX_ANGLES, SPEED_REF
from planner.flight import PixelScene, dilate_disc, fly_fan
from planner.params import SpeedProfile

#: how far around a qualitative interval the fan is flown, and how far it grows per round (deg)
MARGIN_DEG = 2.0



def robust_core(hit: np.ndarray, k: int) -> np.ndarray:
    """(n,) bool: samples of a lattice whose ``k`` neighbours on each side also hit (the ends
    of the lattice never qualify when ``k`` > 0).

    >>> robust_core(np.array([0, 1, 1, 1, 1, 0, 1], bool), 1).astype(int).tolist()
    [0, 0, 1, 1, 0, 0, 0]
    """
    hit = np.asarray(hit, bool)
    out = hit.copy()
    for j in range(1, k + 1):
        if j >= hit.size:
            return np.zeros_like(hit)
        out[j:] &= hit[:-j]
        out[:-j] &= hit[j:]
        out[:j] = False
        out[-j:] = False
    return out


def target_mask(scene: PixelScene, target: tuple[float, float], target_type: int,
                dilate_px: int = 2) -> np.ndarray:
    """(H+pad, W) bool: the pixels of the object of ``target_type`` at (or nearest to, within
    12 px) the target point (a disc of radius 5 px if there is no such object), grown by the
    scene's ``bird_radius`` (a disc: the bird's centre is there when the bird disc touches the
    target) or, for a point bird, by a ``dilate_px`` square."""
    h, w = scene.types.shape
    tx, ty = int(round(target[0])), int(round(target[1]))
    same = (scene.types == target_type).astype(np.uint8)
    n, labels = cv2.connectedComponents(same, connectivity=8)
    mask = np.zeros((h, w), bool)
    y0, y1 = max(ty - 12, 0), min(ty + 13, h)
    x0, x1 = max(tx - 12, 0), min(tx + 13, w)
    win = labels[y0:y1, x0:x1]
    if n > 1 and (win > 0).any():
        yy, xx = np.nonzero(win)
        d = (yy + y0 - ty) ** 2 + (xx + x0 - tx) ** 2
        k = int(np.argmin(d))
        mask = labels == win[yy[k], xx[k]]
    else:
        yy, xx = np.ogrid[:h, :w]
        mask = (xx - tx) ** 2 + (yy - ty) ** 2 <= 25
    if scene.bird_radius > 0:
        mask = dilate_disc(mask, scene.bird_radius)
    elif dilate_px > 0:
        k = 2 * dilate_px + 1
        mask = cv2.dilate(mask.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
    return mask


def runs_to_intervals(angles: np.ndarray, hit: np.ndarray, step: float,
                      gap_deg: float) -> list[tuple[float, float]]:
    """Intervals covered by the hitting samples of a sorted lattice (each sample stands for
    ±step/2), merging runs at most ``gap_deg`` apart.

    >>> runs_to_intervals(np.array([0.0, 0.1, 0.2, 0.3, 0.4]),
    ...                   np.array([True, True, False, True, False]), 0.1, 0.0)
    [(-0.05, 0.15), (0.25, 0.35)]
    """
    out: list[list[float]] = []
    for a, h in zip(angles.tolist(), hit.tolist()):
        if not h:
            continue
        lo, hi = a - step / 2, a + step / 2
        if out and lo <= out[-1][1] + gap_deg + 1e-9:
            out[-1][1] = hi
        else:
            out.append([lo, hi])
    return [(round(a, 6), round(b, 6)) for a, b in out]


def speed_factors(angles_deg: np.ndarray, speed_ref: float | SpeedProfile | None
                  ) -> np.ndarray:
    """Per-angle launch-speed multipliers, shape like ``angles_deg`` (float64).

    ``speed_ref=None``: every angle flies at the given velocity (the paper's model, 1.0).
    A :class:`planner.params.SpeedProfile`: its (rounded) factor at each angle. A number:
    the AIBirds launch-speed table of ``game.launch.aibirds2014`` applies: a flight
    whose *actual* angle is θ (degrees CCW from +x, y up) is launched at the drag angle
    ``actual_to_launch(θ)`` with table speed V(θ), and the given velocity is the speed of a
    launch whose table speed is ``speed_ref`` — so the multiplier is V(θ) / speed_ref.

    >>> speed_factors(np.array([0.0, 60.0]), None).tolist()
    [1.0, 1.0]
    >>> [round(f, 4) for f in speed_factors(np.array([0.0, 60.0]), 2.9).tolist()]
    [1.0, 0.9448]
    """
    angles = np.asarray(angles_deg, dtype=np.float64)
    if speed_ref is None:
        return np.ones_like(angles)
    if isinstance(speed_ref, SpeedProfile):
        return speed_ref.at(angles)
    flat = [launch_speed(actual_to_launch(np.deg2rad(a)), 1.0) / speed_ref
            for a in angles.ravel().tolist()]
    return np.asarray(flat, dtype=np.float64).reshape(angles.shape)


def fly_fan_profiled(scene: PixelScene, origin: tuple[float, float], angles_deg: np.ndarray,
                     velocity: float, gravity: float, restitution: float, friction: float,
                     mask: np.ndarray, *, speed_ref: float | SpeedProfile | None
                     ) -> np.ndarray:
    """Hit flags (bool, one per angle) of :func:`planner.flight.fly_fan`, each angle flown at
    ``velocity · speed_factors(angle, speed_ref)`` — one fan per speed band (the table speed
    is piecewise constant, a profile's is rounded)."""
    angles = np.asarray(angles_deg, dtype=np.float64).ravel()
    factors = np.round(speed_factors(angles, speed_ref), 6)
    hit = np.zeros(angles.size, bool)
    for f in np.unique(factors):
        sel = factors == f
        hit[sel] = fly_fan(scene, origin, angles[sel], velocity * float(f), gravity,
                           restitution, friction, mask).hit
    return hit


@dataclass(frozen=True)
class Refinement:
    """What :func:`refine_intervals` found: the hitting launch intervals (deg, sorted, runs at
    most ``gap_deg`` apart joined), the number of launch angles flown, whether ``max_angles``
    left some unflown (``capped``) and whether the ``deadline`` stopped it."""

    intervals: tuple[tuple[float, float], ...]
    angles: int
    capped: bool = False
    deadline_hit: bool = False


def refine_intervals(
    representation: np.ndarray,
    origin: tuple[float, float],
    target: tuple[float, float],
    velocity: float,
    gravity: float,
    restitution: float,
    friction: float,
    target_type: int,
    candidates: Sequence[tuple[float, float]],
    *,
    step_deg: float = 0.05,
    margin_deg: float = MARGIN_DEG,
    gap_deg: float = 0.15,
    max_grow: int = 6,
    max_angles: int = MAX_ANGLES,
    deadline: float | None = None,
    scene: PixelScene | None = None,
    core_deg: float = CORE_DEG,
    speed_ref: float | SpeedProfile | None = SPEED_REF,
) -> Refinement:
    """Launch intervals inside (widened) ``candidates`` whose numeric flight hits the target.

    The lattice of ``step_deg`` around each candidate (± ``margin_deg``) is flown, then grown
    by ``margin_deg`` where a hit touches what was flown, up to ``max_grow`` times; at most
    ``max_angles`` angles in all (the nearest to a candidate, then to its centre, first).
    Only the robust core of each run of hits is kept: an angle whose neighbours ``core_deg``
    away on both sides (on the lattice) hit as well; ``core_deg=0`` keeps every hit.
    ``speed_ref``: the launch speed depends on the angle (see :func:`speed_factors`)."""
    if not max_angles >= 1:
        raise ValueError(f"max_angles must be >= 1, got {max_angles}")
    scene = scene or PixelScene.from_representation(representation)
    mask = target_mask(scene, target, target_type)
    inv = 1.0 / step_deg
    lat = (math.ceil(-89.0 * inv), math.floor(89.0 * inv))
    todo: set[int] = set()
    for lo, hi in candidates:
        a = max(math.floor((lo - margin_deg) * inv), lat[0])
        b = min(math.ceil((hi + margin_deg) * inv), lat[1])
        todo.update(range(a, b + 1))
    done: dict[int, bool] = {}
    capped = deadline_hit = False
    for _ in range(max_grow + 1):
        ks = sorted(k for k in todo if k not in done)
        if len(ks) > max_angles - len(done):
            capped = True
            ks = _nearest_first(ks, candidates, step_deg, max_angles - len(done))
        if not ks:
            break
        hit = fly_fan_profiled(scene, origin, np.array(ks, np.int64) * step_deg, velocity,
                               gravity, restitution, friction, mask, speed_ref=speed_ref)
        done.update(zip(ks, hit.tolist()))
        todo = _grown(done, int(round(margin_deg * inv)), lat)
        if deadline is not None and time.monotonic() > deadline:
            deadline_hit = True
            break
    ks_arr = np.array(sorted(done), np.int64)
    hits = np.array([done[k] for k in ks_arr.tolist()], bool)
    hits = _core_of_flown(ks_arr, hits, int(round(core_deg * inv)))
    return Refinement(tuple(runs_to_intervals(ks_arr * step_deg, hits, step_deg, gap_deg)),
                      len(done), capped, deadline_hit)


def _grown(done: dict[int, bool], grow: int, lat: tuple[int, int]) -> set[int]:
    """Lattice indices to fly next: ``grow`` beyond every hit that borders an unflown index."""
    todo: set[int] = set()
    for k, h in done.items():
        if not h:
            continue
        for nb in (k - 1, k + 1):
            if nb not in done and lat[0] <= nb <= lat[1]:
                rng = range(nb, nb + grow) if nb > k else range(nb - grow + 1, nb + 1)
                todo.update(j for j in rng if lat[0] <= j <= lat[1])
    return todo


def _nearest_first(ks: list[int], candidates: Sequence[tuple[float, float]], step_deg: float,
                   room: int) -> list[int]:
    """The ``room`` lattice indices of ``ks`` nearest to a candidate interval (then to that
    candidate's centre, then the lower angle), sorted: a deterministic cut of the work."""
    def rank(k: int) -> tuple[float, float, int]:
        a = k * step_deg
        best = (math.inf, math.inf)
        for lo, hi in candidates:
            best = min(best, (max(lo - a, a - hi, 0.0), abs(a - 0.5 * (lo + hi))))
        return (*best, k)

    return sorted(sorted(ks, key=rank)[:max(room, 0)])


def _core_of_flown(ks: np.ndarray, hits: np.ndarray, kc: int) -> np.ndarray:
    """The robust core (``kc`` lattice neighbours each side) of every contiguous block of
    flown indices ``ks`` (sorted); neighbours must be flown lattice points."""
    if kc <= 0:
        return hits
    contiguous = np.zeros(ks.size, bool)
    contiguous[1:] = np.diff(ks) == 1
    runs = np.cumsum(~contiguous)  # id of each contiguous flown block
    core = np.zeros_like(hits)
    for rid in np.unique(runs):
        sel = runs == rid
        core[sel] = robust_core(hits[sel], kc)
    return core
