"""The game's launch model as the rebound planner and the strategy's numeric flights fly it.

The planner (:func:`planner.rebound.plan_rebounds`, :func:`planner.refine.fly_fan_profiled`)
flies every shot from **one origin** (screen px, y down): ``y = x·tanθ − g·x²/(2v²cos²θ)`` (px,
y up from the origin), θ the flight direction *at the origin* ("actual" angle, degrees CCW from
+x, y up), v the speed of that direction by ``SearchParams.speed_ref``. :func:`planner_flight`
makes a :class:`game.launch.LaunchModel` speak that, for one sling box — the one place the
strategy derives the planner's physics from the game's model:

* **aibirds2014** (exact, the table): the origin is the model's reference point, where each
  flight starts; v, g from :func:`game.launch.aibirds2014.planner_physics` (one model unit is
  s = w + h px; v the mid speed V[6]); the speed of a direction is the table speed **at that
  direction** (:func:`game.launch.aibirds2014.speed_for_actual`, as the official planner
  flies it) — a step profile (:func:`table_profile`), not the planner's built-in table
  (``speed_ref`` a number looks V up at the launch angle, off by one band for a fifth of the
  directions, ~0.7 % in speed); the launch angle of a direction by ``actualToLaunch``, and the
  table's gaps (:func:`game.launch.aibirds2014.is_flyable`).
* **any other model** (Science Birds): sampled from the model's own flights
  (:meth:`LaunchModel.fly` of a release point at every 0.25° of launch angle, −85…85°). The
  origin is the model's reference point (Science Birds: the bird's rest point); each flight is
  taken where it passes the origin's x: its direction and speed there are the planner's θ and
  v(θ) (a :class:`planner.params.SpeedProfile`), its height there the origin's offset (the mean
  is added to the origin; Science Birds: 0.79 px below the rest point at every angle). Science
  Birds launches at a constant 10 u/s from the drag point 1 u *behind* the rest point, so by
  the rest point gravity has bent every flight down by 0.52 u/s: a direction 2.5° (at 0°) to
  0.3° (at 85°) below the launch angle and a speed 9.5–10.5 u/s (−5 % at 85°, +5 % at −80°).
  Time unit: seconds (v px/s, g px/s²; the planner needs only v²/g).

:meth:`PlannerFlight.release` is the whole-pixel release point the strategy shoots for a launch
angle (2014: the point in the same speed band nearest the angle; others: the model's own).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from game.launch.aibirds2014 import (
    ANGLE_THRESHOLDS_RAD,
    MID_SPEED_INDEX,
    SPEEDS,
    AIBirds2014,
    actual_angle_for_launch,
    is_flyable,
    launch_angle_for_actual,
    planner_physics,
    reference_point,
    release_point,
)
from game.launch.base import Aim, LaunchError, LaunchModel, SlingBox, check_sling
from planner.params import SearchParams, SpeedProfile

#: Launch angles (degrees) a sampled model's flights are taken at.
SAMPLE_LO_DEG, SAMPLE_HI_DEG, SAMPLE_STEP_DEG = -85.0, 85.0, 0.25
#: The sampled profile's factor 1 is the median speed over these launch angles (degrees): the
#: qualitative search flies one speed, that of a typical shot.
TYPICAL_DEG = (-20.0, 75.0)
#: A sampled model's release points for the samples lie this many sling heights away.
SAMPLE_PULL = 10


@dataclass(frozen=True)
class PlannerFlight:
    """The planner's physics of ``model`` for the sling box ``sling`` (see the module doc).

    ``origin`` screen px (y down); ``velocity`` px and ``gravity`` px per time unit (²) of the
    direction whose speed factor is 1; ``speed_ref`` the planner's speed profile
    (``SearchParams.speed_ref``); ``launch_deg`` / ``actual_deg`` a sampled model's launch
    angles and the directions they fly at the origin (empty for the 2014 table).
    """

    model: LaunchModel
    sling: SlingBox
    origin: tuple[float, float]
    velocity: float
    gravity: float
    speed_ref: float | SpeedProfile | None
    launch_deg: tuple[float, ...] = field(default=(), repr=False)
    actual_deg: tuple[float, ...] = field(default=(), repr=False)

    @property
    def uses_2014_table(self) -> bool:
        """Whether the angles follow the 2014 model's table (else a sampled model's)."""
        return not self.launch_deg

    def params(self, **overrides: Any) -> SearchParams:
        """The planner's :class:`SearchParams` with this model's speed profile."""
        return SearchParams(speed_ref=self.speed_ref, **overrides)

    def to_launch(self, actual_deg: float) -> float:
        """The launch angle (degrees) that flies the direction ``actual_deg`` at the origin."""
        if self.uses_2014_table:
            return launch_angle_for_actual(actual_deg)
        return float(np.interp(actual_deg, self.actual_deg, self.launch_deg))

    def to_actual(self, launch_deg: float) -> float:
        """The direction (degrees) a launch angle flies at the origin."""
        if self.uses_2014_table:
            return actual_angle_for_launch(launch_deg)
        return float(np.interp(launch_deg, self.launch_deg, self.actual_deg))

    def flyable(self, actual_deg: float) -> bool:
        """Whether some launch angle flies the direction ``actual_deg`` (the 2014 table has
        gaps; a sampled model flies every direction within its samples)."""
        if self.uses_2014_table:
            return is_flyable(actual_deg)
        return self.actual_deg[0] <= actual_deg <= self.actual_deg[-1]

    def release(self, launch_deg: float) -> tuple[int, int]:
        """The whole-pixel release point (screen px) the strategy shoots for ``launch_deg``."""
        return shot_release(self.model, self.sling, launch_deg)


def shot_release(model: LaunchModel, sling: Sequence[float], launch_deg: float
                 ) -> tuple[int, int]:
    """The whole-pixel release point (screen px, y down) the strategy shoots for a launch angle
    (degrees): 2014, the point in the same speed band nearest the angle
    (:func:`game.launch.aibirds2014.release_point` ``nearest=True``: truncating can cross into
    another band); other models, their own :meth:`LaunchModel.release_point`.

    >>> from game.launch import get_model
    >>> box = (179, 262, 18, 73)
    >>> shot_release(get_model("aibirds2014"), box, 45.0)
    (-330, 791)
    >>> shot_release(get_model("sciencebirds"), box, 45.0)
    (-328, 790)
    """
    if isinstance(model, AIBirds2014):
        return release_point(sling, launch_deg, nearest=True)
    rel = model.release_point(sling, launch_deg)
    return int(rel[0]), int(rel[1])


def planner_flight(model: LaunchModel, sling: Sequence[float]) -> PlannerFlight:
    """The planner's physics of ``model`` for ``sling`` (x, y, w, h) px (module docstring).

    >>> from game.launch import get_model
    >>> pf = planner_flight(get_model("aibirds2014"), (179, 262, 18, 73))
    >>> pf.origin, round(pf.velocity, 3), pf.gravity, pf.speed_ref == table_profile()
    ((188.0, 273.0), 255.159, 91.0, True)
    >>> sb = planner_flight(get_model("sciencebirds"), (183, 332, 18, 64))
    >>> [round(v, 2) for v in sb.origin], round(sb.to_actual(0.0), 2), round(sb.to_launch(0.0), 2)
    ([192.0, 344.49], -2.97, 2.97)
    """
    return _planner_flight(model, check_sling(sling))


@functools.lru_cache(maxsize=64)
def _planner_flight(model: LaunchModel, sling: SlingBox) -> PlannerFlight:
    if isinstance(model, AIBirds2014):
        v, g = planner_physics(sling, None, model)
        rx, ry = reference_point(sling)
        return PlannerFlight(model, sling, (float(rx), float(ry)), v, g, table_profile())
    return _sampled(model, sling)


#: The width (degrees) of a step of :func:`table_profile`.
_STEP_EPS_DEG = 1e-7


@functools.lru_cache(maxsize=1)
def table_profile() -> SpeedProfile:
    """The 2014 table speed of each flight direction relative to the mid speed V[6]: V[0] up
    to the second threshold, then V[i−1] from threshold i (actual angles, as
    :func:`game.launch.aibirds2014.speed_for_actual`); steps ``_STEP_EPS_DEG`` wide.

    >>> p = table_profile()
    >>> [round(float(f), 4) for f in p.at([0.0, 30.0, 60.0, 80.0])]
    [1.0394, 1.0072, 0.9821, 0.9785]
    """
    ref = SPEEDS[MID_SPEED_INDEX]
    angles, factors = [-90.0], [SPEEDS[0] / ref]
    for i in range(1, len(ANGLE_THRESHOLDS_RAD)):
        edge = math.degrees(ANGLE_THRESHOLDS_RAD[i])
        angles += [edge - _STEP_EPS_DEG, edge]
        factors += [SPEEDS[i - 1] / ref, SPEEDS[i] / ref]
    angles.append(90.0)
    factors.append(SPEEDS[-1] / ref)
    return SpeedProfile(tuple(angles), tuple(factors), resolution=1e-9)


def _sampled(model: LaunchModel, sling: SlingBox) -> PlannerFlight:
    """A model's flights taken where they pass its reference point's x (module docstring)."""
    rx, ry = model.reference_point(sling)
    pull = SAMPLE_PULL * sling[3]
    launch = np.round(np.arange(SAMPLE_LO_DEG, SAMPLE_HI_DEG + 1e-9, SAMPLE_STEP_DEG), 6)
    actual, speed, offset = [], [], []
    gravity = 0.0
    for a in launch.tolist():
        t = math.radians(a)
        flight = model.fly(sling, (rx - pull * math.cos(t), ry + pull * math.sin(t)))
        vx, vy = flight.velocity_px_s
        gravity = flight.gravity_px_s2
        tau = (rx - flight.origin[0]) / vx   # seconds from the flight's origin to x = rx
        vy_there = vy - gravity * tau
        actual.append(math.degrees(math.atan2(vy_there, vx)))
        speed.append(math.hypot(vx, vy_there))
        offset.append(float(flight.y_at(rx)) - ry)
    if any(b <= c for c, b in zip(actual, actual[1:])):
        raise LaunchError(f"expected the {model.name} model's flight direction to grow with "
                          f"the launch angle, got a fold")
    typical = (launch >= TYPICAL_DEG[0]) & (launch <= TYPICAL_DEG[1])
    v_ref = float(np.median(np.asarray(speed)[typical]))
    profile = SpeedProfile(tuple(actual), tuple(s / v_ref for s in speed))
    origin = (float(rx), float(ry) + float(np.mean(offset)))
    return PlannerFlight(model, sling, origin, v_ref, gravity, profile,
                         tuple(launch.tolist()), tuple(actual))


def aimed_releases(model: LaunchModel, sling: Sequence[float], target: Sequence[float]
                   ) -> list[Aim]:
    """The model's low and high arcs at ``target`` (screen px) as the strategy shoots them:
    2014, the official planner's launch angles, each at the release point in the same speed
    band nearest it (not the official truncation, which can cross into another band); other
    models, their own :meth:`LaunchModel.aim`. [] when out of reach.

    >>> from game.launch import get_model
    >>> [(a.label, a.release) for a in aimed_releases(get_model("aibirds2014"),
    ...                                               (179, 262, 18, 73), (560, 330))]
    [('low', (-536, 356))]
    """
    if isinstance(model, AIBirds2014):
        out = []
        for label, rad in zip(("low", "high"), model.solve_rad(sling, target)):
            rel = release_point(sling, math.degrees(rad), nearest=True)
            out.append(Aim(label, rel, model.release_angle(sling, rel)))
        return out
    return model.aim(sling, target)
