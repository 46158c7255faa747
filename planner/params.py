"""The tunables of :func:`planner.rebound.plan_rebounds`: one frozen record, one set of defaults.

The defaults (:mod:`planner.defaults`) are the benchmarked model (``cornershot bench btc``,
benchmarks/RESULTS.md) and the defaults of ``cornershot plan`` too, so the same scene gives the
same intervals from the API, the command and the bench. Lengths in image px, angles in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.defaults import BIRD_RADIUS_PX, CORE_DEG, MAX_ANGLES, SPEED_REF


@dataclass(frozen=True)
class SpeedProfile:
    """A launch speed that varies smoothly with the flight direction at the origin (a game whose
    birds do not all pass the planner's origin at one speed, e.g. Science Birds seen from its
    rest point): at direction ``angles_deg[i]`` (degrees CCW from +x, y up, ascending) the bird
    flies at ``factors[i]`` × the planner's ``velocity``; linear in between, constant beyond
    the ends. Factors are rounded to ``resolution`` (so that nearly equal speeds fly in one
    numeric fan; 1e-3 moves a 600 px range by about 1 px).

    >>> SpeedProfile((0.0, 10.0), (1.0, 0.9)).at([5.0, 20.0]).tolist()
    [0.95, 0.9]
    """

    angles_deg: tuple[float, ...]
    factors: tuple[float, ...]
    resolution: float = 1e-3

    def __post_init__(self) -> None:
        a, f = self.angles_deg, self.factors
        if len(a) < 2 or len(a) != len(f):
            raise ValueError(f"SpeedProfile: expected >= 2 angles and as many factors, got "
                             f"{len(a)} and {len(f)}")
        if any(b <= c for c, b in zip(a, a[1:])):
            raise ValueError("SpeedProfile: expected strictly ascending angles")
        if not all(math.isfinite(v) and v > 0 for v in f) or not self.resolution > 0:
            raise ValueError(f"SpeedProfile: expected factors > 0 and a resolution > 0, got "
                             f"{min(f)} and {self.resolution}")

    def at(self, angles_deg: np.ndarray | list[float]) -> np.ndarray:
        """The rounded factors at ``angles_deg`` (an array of the same shape)."""
        x = np.asarray(angles_deg, dtype=np.float64)
        raw = np.interp(x, np.asarray(self.angles_deg), np.asarray(self.factors))
        return np.round(np.round(raw / self.resolution) * self.resolution, 12)


@dataclass(frozen=True)
class SearchParams:
    """Tunables of the qualitative search and of the numeric refinement.

    Work bounds (counted, so the result never depends on machine load): the search stops
    ``patience`` expansions after the last new region of launch angles or at
    ``plan_rebounds(max_expansions=…)``; the refinement flies at most ``max_refine_angles``
    launch angles. ``plan_rebounds(deadline=…)`` is only a safety net on top of these.
    """

    goal_radius: float = 10.0  # px added to e in the goal distance test (README of btc)
    split_branches: bool = True  # keep low and high parabolas apart (paper: hull)
    backpropagate: bool = True  # constraints after a bounce narrow the launch interval
    max_bounces: int = 5
    min_speed_frac: float = 0.04  # a bird slower than this fraction of v0 is spent
    slide_hop: float = 0.5  # in zone edges: a rebound lifting less than this slides
    slide_deg: float = 8.0  # a rebound within this angle of the surface slides
    slide_spread_deg: float = 4.0  # direction spread of a bird leaving a slide
    g_weight: float = 0.0  # f = h + g_weight·(path length): 0 = greedy best-first
    solid_fraction: float = 0.5
    sector_deg: float = 2.0  # launch sectors searched round-robin (0 = one sector)
    batch_quota: int = 96  # states popped per round over all live sectors
    patience: int = 8000  # stop this many expansions after the last new region (0 = never)
    novelty_deg: float = 1.0  # a solution farther than this from all found is a new region
    merge_fans: bool = True  # join adjacent angle intervals of one zone/edge/turn (exact union)
    merge_within_sector: bool = False  # only merge inside a launch sector (keeps them apart)
    round_sectors: int = 0  # sectors served per round by fair share (0 = all: round-robin)
    share_penalty: float = 0.5  # px of priority per expansion a sector has already spent
    # The numeric refinement's model. bird_radius 0 and core_deg 0 = the paper's point bird
    # keeping every hitting angle.
    bird_radius: float = BIRD_RADIUS_PX  # px, the bird disc (obstacles but the ground dilated)
    core_deg: float = CORE_DEG  # keep angles whose ±core_deg neighbours also hit
    # A number: the AIBirds launch-speed table applies, `velocity` being the speed of table
    # speed `speed_ref`; a SpeedProfile: the speed of each direction (another game's launch);
    # None: every angle flies at `velocity` (the paper's constant speed)
    speed_ref: float | SpeedProfile | None = SPEED_REF
    max_refine_angles: int = MAX_ANGLES  # launch angles the refinement flies at most

    def __post_init__(self) -> None:
        if self.max_bounces < 0 or self.goal_radius < 0 or self.min_speed_frac < 0:
            raise ValueError(f"search parameters must be non-negative: {self}")
        if self.patience < 0 or self.batch_quota < 1:
            raise ValueError(f"expected patience >= 0 and batch_quota >= 1, got "
                             f"{self.patience} and {self.batch_quota}")
        if not (self.bird_radius >= 0 and self.core_deg >= 0):
            raise ValueError(f"bird_radius and core_deg must be non-negative, got "
                             f"{self.bird_radius} and {self.core_deg}")
        if isinstance(self.speed_ref, (int, float)) and not self.speed_ref > 0:
            raise ValueError(f"speed_ref must be a positive table speed or None (constant "
                             f"speed), got {self.speed_ref}")
        if self.max_refine_angles < 1:
            raise ValueError(f"max_refine_angles must be >= 1, got {self.max_refine_angles}")
