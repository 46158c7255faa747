"""Numeric flight of a fan of angles, each at the launch model's own speed for it.

The rebound planner's qualitative search flies one speed; the game launches every direction at
its own (the 2014 table's band, Science Birds' speed past the rest point:
:mod:`strategy.launch_physics`). The strategy therefore re-flies candidate angles numerically —
the planner's flight (:func:`planner.refine.fly_fan_profiled`, one fan per speed, the planner's
bounce rule) with the game's model as :class:`strategy.launch_physics.PlannerFlight` gives it
and the bounce measured in the simulator — and keeps the runs of angles that reach the target
(:func:`hit_runs`).
Both the rebound re-check (:mod:`strategy.candidates.rebound`) and the fan search
(:mod:`strategy.candidates.fan`) fly through here.

Angles are **actual** flight directions, degrees CCW from +x with y up; positions screen px
(y down).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from planner.flight import PixelScene
from planner.refine import fly_fan_profiled
from strategy.launch_physics import PlannerFlight

#: Bounce parameters for the rebound planner and the numeric flight (its BOUNCE rule is
#: v' = friction·w − restitution·u: ``friction`` is the tangential speed kept). Measured in the
#: simulator (a red bird, radius 0.225 u, on the ground and on static platforms): the normal speed
#: comes back at 0.41–0.43 (Unity's max(e_bird 0.43, e_surface 0)) and the bird leaves rolling
#: with 2/3 of its tangential speed (0.70 on a shallow fast hit: it slides, √(0.3·0.4) = 0.35).
#: The point-bird planner with 2/3 lets a bird skip too far along the ground (btc_01 missed);
#: 0.6 won 6 of the 9 bundled btc levels with the first planned shot at a 1 s budget (0.4/0.4,
#: the paper's: 5; 0.5 and 0.55: 5; 2/3: 5).
REBOUND_RESTITUTION = 0.43
REBOUND_FRICTION = 0.6


def own_speed_hits(
    pixels: PixelScene,
    flight: PlannerFlight,
    actual_deg: np.ndarray,
    mask: np.ndarray,
) -> np.ndarray:
    """(n,) bool: which directions (actual angles at the flight's origin, degrees) reach
    ``mask`` (the target's pixels) when each is flown from ``flight.origin`` at its own launch
    speed; directions no launch can fly (``flight.flyable``: the 2014 table's gaps) count as
    misses.

    The work is one numeric flight per flyable angle — bounded by the count of angles given.
    """
    angles = np.asarray(actual_deg, dtype=np.float64).ravel()
    hit = np.zeros(angles.size, bool)
    flyable = np.array([flight.flyable(float(a)) for a in angles], bool)
    if not flyable.any():
        return hit
    hit[flyable] = fly_fan_profiled(
        pixels, flight.origin, angles[flyable], flight.velocity, flight.gravity,
        REBOUND_RESTITUTION, REBOUND_FRICTION, mask, speed_ref=flight.speed_ref)
    return hit


class HitRun(NamedTuple):
    """A run of consecutive hits on a lattice of angles (degrees): its interval ``lo``–``hi``
    (each sample standing for ±step/2), its first, centre and last samples (the centre is the
    lower of the two middle ones in an even run) and its sample count ``n``."""

    lo: float
    hi: float
    first: float
    centre: float
    last: float
    n: int


def hit_runs(angles: np.ndarray, hit: np.ndarray, step: float) -> list[HitRun]:
    """The runs of consecutive hits on a sorted lattice of ``step`` degrees, in angle order.

    >>> [(r.lo, r.hi, r.centre, r.n) for r in hit_runs(
    ...     np.array([0.0, 0.5, 1.0, 1.5, 2.0]), np.array([1, 1, 0, 1, 1], bool), 0.5)]
    [(-0.25, 0.75, 0.0, 2), (1.25, 2.25, 1.5, 2)]
    """
    angles = np.asarray(angles, dtype=np.float64)
    flags = np.concatenate(([False], np.asarray(hit, bool), [False]))
    edges = np.flatnonzero(flags[1:] != flags[:-1])  # starts and (exclusive) ends, paired
    out = []
    for k, end in zip(edges[::2].tolist(), edges[1::2].tolist()):
        j = end - 1
        out.append(HitRun(float(angles[k] - step / 2), float(angles[j] + step / 2),
                          float(angles[k]), float(angles[(k + j) // 2]), float(angles[j]),
                          j - k + 1))
    return out
