"""The Chrome game's launch model, as the organisers' 2014 trajectory planner computes it.

Reproduces the official AIBirds planner (fantastdd/AngryBirdsSoftware,
``src/ab/planner/TrajectoryPlanner.java``; ``../shared/trajectory.md``) number for number, its
quirks included, and keeps the small module-level API the strategy and the planner use.

Frames and units
----------------
* **Screen**: pixels, x right, **y down**. Sling boxes are plain tuples ``(x, y, w, h)``.
* **Model**: origin at the reference point, x right, **y up**, one unit = ``s = w + h`` px,
  gravity 1, time unit :data:`TIME_UNIT_MS` ms. A flight is ``Y = a·X² + b·X`` with
  ``a = −1/(2·ux²)``, ``b = uy/ux``.
* **Angles**: degrees counter-clockwise from +x in the y-up frame (``_rad`` suffix: radians).
  The *launch* angle is the drag direction (from the release point through the reference point);
  the *actual* angle is the bird's initial flight direction. They differ by the table ``C``.

The official rules (and quirks) reproduced here
-----------------------------------------------
* Reference point ``(x + 0.5·w, y + 0.65·w)`` truncated to whole pixels (``java.awt.Point``);
  the y offset uses the **width**.
* Forward (a release point → a flight): launch angle θ of the release point, actual angle
  ``launch_to_actual(θ) = θ − C[i−1]`` for θ strictly inside threshold interval i (else
  ``C[12]``), and the table speed is looked up at the **actual** angle: ``v = f·V(actual)``.
* Inverse (a target → release points): with ``v = f·V[6]`` the analytic angles
  ``tan θ = (v² ∓ √(v⁴ − X² − 2·Y·v²)) / X`` are converted with ``actualToLaunch`` (correction
  looked up at the angle itself), then candidate angles θ from that value −0.1 to +0.1 rad, by
  accumulated 0.001 steps, are flown as *actual* angles with ``v = f·V(θ)`` and cos/sin θ; the
  least ``|a·X² + b·X − Y|`` (first minimum, from an initial 1000) wins and is converted to a
  launch angle with ``actualToLaunch`` once more. So the launch angle shot is not always the one
  whose forward flight hits the target (the correction can land in another interval).
* The high solution is kept if its launch angle is below 75° and differs from the low one.
* Release point ``(ref.x − M·cos θ, ref.y + M·sin θ)``, ``M = 10 × sling height``, each
  coordinate truncated toward zero.
* Tap at p %: ``tap_x = (int)((target.x − sling.x)·p/100 + sling.x)``,
  ``d = (tap_x − ref.x + 0.4·s·cos θ_actual) / s``, ``tap = (int)(d / ux · 815)`` ms.
* Calibration (``adjustTrajectory``): least-squares fit of ``y = a·x² + b·x`` to the trail in
  y-down model units, ``ux = √(0.5/a)``, ``uy = b·ux``, ``v = |u|``, and the table speed of the
  release point's **launch** angle: if ``v / V`` is within [0.9, 1.1], above 50° the scale
  factor becomes that ratio, above 25° ``0.6·ratio + 0.4·old``, else it is kept.

Deliberate departures (the official values stay available): a target out of reach gets no
solution (the official planner's NaN arithmetic returns one release point at 0.025 rad; see
:func:`official_launch_angles`), a target not to the right of the reference point none, and a
tap at 0 % is no tap (0 ms; :func:`official_tap_ms` gives the official time the bird passes the
sling).

The worked example of ``trajectory.md`` (sling box 179, 262, 18, 73):

>>> sling = (179, 262, 18, 73)
>>> reference_point(sling), scene_scale(sling)
((188.0, 273.0), 91.0)
>>> model = AIBirds2014()
>>> [(a.label, a.release) for a in model.aim(sling, (560, 330))]
[('low', (-537, 356))]
>>> model.tap_ms(sling, (-537, 356), (560, 330), 60)
787
>>> [release_point(sling, a) for a in (10, 30, 45, 60)]
[(-530, 399), (-444, 638), (-328, 789), (-177, 905)]
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from game.launch.base import (
    Aim,
    Flight,
    LaunchError,
    LaunchModel,
    Point,
    SlingBox,
    check_percent,
    check_sling,
)

__all__ = [
    "AIBirds2014", "Flight", "TrajectoryError", "TrajectoryModel", "actual_angle_for_launch",
    "actual_to_launch", "actual_to_launch_official", "is_flyable", "launch_angle_for_actual",
    "launch_speed", "launch_to_actual", "official_launch_angles", "official_release_points",
    "official_tap_ms",
    "official_trajectory", "planner_physics", "reference_point", "release_angle",
    "release_point", "scene_scale", "speed_for_actual",
]

#: Milliseconds per model time unit (the official planner's 815).
TIME_UNIT_MS = 815
#: The official scale factor before any calibration.
DEFAULT_SCALE_FACTOR = 1.005
#: Launch-angle thresholds (radians), labelled 10°, 15°, …, 70°.
ANGLE_THRESHOLDS_RAD: tuple[float, ...] = (
    0.13, 0.215, 0.296, 0.381, 0.476, 0.567, 0.657, 0.741, 0.832, 0.924, 1.014, 1.106, 1.197,
)
#: Launch speeds V (model units per time unit) per threshold interval, before the scale factor.
SPEEDS: tuple[float, ...] = (
    2.9, 2.88, 2.866, 2.838, 2.810, 2.800, 2.790, 2.773, 2.763, 2.745, 2.74, 2.735, 2.73,
)
#: Launch − actual angle correction (radians) per threshold interval.
ANGLE_CHANGE_RAD: tuple[float, ...] = (
    0.052, 0.057, 0.063, 0.066, 0.056, 0.054, 0.050, 0.053, 0.042, 0.038, 0.034, 0.029, 0.025,
)
#: Index into SPEEDS that the analytic first guess uses (the official planner's V[6]).
MID_SPEED_INDEX = 6
#: Release distance = this × sling height px (a deliberate over-pull; the game clamps it).
RELEASE_PULL = 10
#: The stretch term of the tap-time formula (fraction of the scale).
STRETCH = 0.4
#: Half-width (rad) and step (rad) of the search around the analytic solution.
SEARCH_BOUND_RAD = 0.1
SEARCH_STEP_RAD = 0.001
#: The high solution is kept only below this launch angle.
MAX_HIGH_ANGLE_DEG = 75.0
#: Calibration: ratios outside this band are ignored; above/below these launch angles
#: (degrees) the new factor replaces / blends with the old one.
CALIBRATION_BAND = (0.9, 1.1)
CALIBRATION_REPLACE_ABOVE_DEG = 50.0
CALIBRATION_BLEND_ABOVE_DEG = 25.0

_TH = np.asarray(ANGLE_THRESHOLDS_RAD)
_V = np.asarray(SPEEDS)
_N = len(ANGLE_THRESHOLDS_RAD)

#: The errors of this module are the launch models' (kept under its historical name).
TrajectoryError = LaunchError


# ---------------------------------------------------------------------------- the tables
def _check_sling(sling: Sequence[float]) -> SlingBox:
    return check_sling(sling)


def reference_point(sling: Sequence[float]) -> tuple[float, float]:
    """The focus point (x + 0.5·w, y + 0.65·w) of a sling box, screen px (y down).

    Each coordinate is truncated toward zero to a whole pixel (as the official planner does);
    returned as floats for the frame arithmetic.

    >>> reference_point((179, 262, 18, 73))
    (188.0, 273.0)
    """
    x, y, w, _ = _check_sling(sling)
    return float(int(x + 0.5 * w)), float(int(y + 0.65 * w))


def scene_scale(sling: Sequence[float]) -> float:
    """Pixels per model unit, ``w + h`` of the sling box.

    >>> scene_scale((179, 262, 18, 73))
    91.0
    """
    _, _, w, h = _check_sling(sling)
    return float(w + h)


def launch_speed(angle_rad: float, scale_factor: float = DEFAULT_SCALE_FACTOR) -> float:
    """The table speed at an angle (radians): ``f·V[i−1]`` for the first threshold i above it,
    ``V[0]`` below the first threshold and ``V[12]`` from the last one up (the official
    ``getVelocity``). The official forward model and search look it up at the *actual* angle
    (:func:`speed_for_actual`).

    >>> round(launch_speed(0.5), 4)
    2.824
    """
    a = float(angle_rad)
    if a < ANGLE_THRESHOLDS_RAD[0]:
        return scale_factor * SPEEDS[0]
    for i in range(1, _N):
        if a < ANGLE_THRESHOLDS_RAD[i]:
            return scale_factor * SPEEDS[i - 1]
    return scale_factor * SPEEDS[-1]


def speed_for_actual(actual_angle_rad: float,
                     scale_factor: float = DEFAULT_SCALE_FACTOR) -> float:
    """Model speed of a flight whose initial direction is ``actual_angle_rad``: the table
    speed at that actual angle, as the official planner flies it."""
    return launch_speed(actual_angle_rad, scale_factor)


def _correction(angle_rad: float) -> float:
    """``C[i−1]`` for an angle strictly inside threshold interval i, else ``C[12]`` (the
    official ``launchToActual`` / ``actualToLaunch`` lookup; exact thresholds get ``C[12]``)."""
    for i in range(1, _N):
        if ANGLE_THRESHOLDS_RAD[i - 1] < angle_rad < ANGLE_THRESHOLDS_RAD[i]:
            return ANGLE_CHANGE_RAD[i - 1]
    return ANGLE_CHANGE_RAD[-1]


def launch_to_actual(launch_angle_rad: float) -> float:
    """Initial flight direction (rad) of a launch (drag) angle (rad): ``launch − C[i−1]``.

    i is the threshold interval (T[i−1], T[i]) holding the launch angle; outside every
    interval (up to 0.13 or from 1.197 rad, or on a threshold) ``C[12]`` applies.

    >>> round(launch_to_actual(0.5), 3)
    0.444
    """
    a = float(launch_angle_rad)
    return a - _correction(a)


def actual_to_launch_official(actual_angle_rad: float) -> float:
    """The official ``actualToLaunch``: ``actual + C[i−1]`` with i the interval of the
    *actual* angle itself. Not an inverse of :func:`launch_to_actual` (see
    :func:`actual_to_launch`); the official inverse uses it twice."""
    a = float(actual_angle_rad)
    return a + _correction(a)


def actual_to_launch(actual_angle_rad: float) -> float:
    """The launch angle (rad) whose initial flight direction is ``actual_angle_rad``.

    ``launch = actual + C[i−1]`` with i the threshold interval that holds the *result*, so that
    ``launch_to_actual(actual_to_launch(a)) == a`` wherever the model can fly ``a``. The table
    makes the map piecewise: where two launch intervals give the same direction the lower launch
    angle is returned; a direction in one of the table's gaps (e.g. 0.410–0.420 rad, where C
    drops from 0.066 to 0.056) cannot be flown, and the launch angle of the nearest flyable
    direction is returned.

    >>> round(actual_to_launch(launch_to_actual(0.5)), 12)
    0.5
    """
    a = float(actual_angle_rad)
    lows = (-math.inf, *ANGLE_THRESHOLDS_RAD)
    highs = (*ANGLE_THRESHOLDS_RAD, math.inf)
    changes = (ANGLE_CHANGE_RAD[-1], *ANGLE_CHANGE_RAD[:-1], ANGLE_CHANGE_RAD[-1])
    best: tuple[float, float] | None = None  # (distance, launch)
    for k, (lo, hi, c) in enumerate(zip(lows, highs, changes)):
        launch = a + c
        # the outer ranges include their threshold (C[12] applies there), inner ones are open
        inside = (lo < launch < hi) or (k == 0 and launch == hi) or (k == _N and launch == lo)
        if inside:
            return launch
        clamped = min(max(launch, math.nextafter(lo, math.inf)), math.nextafter(hi, -math.inf))
        dist = abs(clamped - c - a)
        if best is None or dist < best[0]:
            best = (dist, clamped)
    assert best is not None
    return best[1]


def _release_point_rad(sling: Sequence[float], theta: float) -> tuple[int, int]:
    _, _, _, h = _check_sling(sling)
    rx, ry = reference_point(sling)
    mag = float(RELEASE_PULL * h)
    return int(rx - mag * math.cos(theta)), int(ry + mag * math.sin(theta))


def release_point(
    sling: Sequence[float], launch_angle_deg: float, *, nearest: bool = False
) -> tuple[int, int]:
    """Absolute release point (screen px) for a launch angle in degrees.

    ``(ref.x − M·cos θ, ref.y + M·sin θ)`` with ``M = 10 × sling height``, truncated toward
    zero like the official planner's ``(int)`` casts.

    With ``nearest=True`` it is instead the integer point within ±2 px of that point whose
    :func:`release_angle` is closest to ``launch_angle_deg`` *and* lies in the same threshold
    interval (truncation can push an angle just across a threshold, into another speed band: a
    flight up to 20 px off). The agent shoots these; the official naive agent the truncated ones.

    >>> release_point((179, 262, 18, 73), 45.0)
    (-328, 789)
    >>> release_point((179, 262, 18, 73), 10.0, nearest=True)
    (-532, 400)
    """
    theta = math.radians(launch_angle_deg)
    if not nearest:
        return _release_point_rad(sling, theta)
    _, _, _, h = _check_sling(sling)
    rx, ry = reference_point(sling)
    mag = RELEASE_PULL * h
    ex, ey = rx - mag * math.cos(theta), ry + mag * math.sin(theta)
    band = int(np.searchsorted(_TH, theta, side="right"))
    cx, cy = math.floor(ex), math.floor(ey)
    best: tuple[float, tuple[int, int]] | None = None
    for px in range(cx - 2, cx + 3):
        for py in range(cy - 2, cy + 3):
            a = math.atan2(py - ry, rx - px)
            if int(np.searchsorted(_TH, a, side="right")) != band:
                continue
            d = abs(a - theta)
            if best is None or d < best[0]:
                best = (d, (px, py))
    return best[1] if best is not None else (int(ex), int(ey))


def _release_angle_rad(sling: Sequence[float], release_xy: Sequence[float]) -> float:
    rx, ry = reference_point(sling)
    return math.atan2(float(release_xy[1]) - ry, rx - float(release_xy[0]))


def release_angle(sling: Sequence[float], release_xy: Sequence[float]) -> float:
    """Launch angle (degrees) of a release point (screen px): atan2(rel.y − ref.y, ref.x − rel.x).

    >>> round(release_angle((179, 262, 18, 73), (-537, 356)), 2)
    6.53
    """
    return math.degrees(_release_angle_rad(sling, release_xy))


# ----------------------------------------------------------------- the official routines
def _model_target(sling: Sequence[float], target_xy: Sequence[float]) -> tuple[float, float]:
    """Target in model units (X right, Y up) from the reference point."""
    s = scene_scale(sling)
    rx, ry = reference_point(sling)
    return (float(target_xy[0]) - rx) / s, -(float(target_xy[1]) - ry) / s


def _java_div(num: float, den: float) -> float:
    """IEEE division as Java does it (±inf, NaN) where Python would raise."""
    if den != 0.0:
        return num / den
    if num == 0.0 or math.isnan(num):
        return math.nan
    return math.copysign(math.inf, num) * math.copysign(1.0, den)


def _scan(x: float, y: float, centre: float, scale_factor: float) -> float:
    """The official ±0.1 rad search: candidates are flown as actual angles with V(θ)."""
    best, best_error = 0.0, 1000.0
    end = centre + SEARCH_BOUND_RAD
    theta = centre - SEARCH_BOUND_RAD
    while theta <= end:  # NaN centre: no iteration, as in Java
        v = launch_speed(theta, scale_factor)
        ux, uy = v * math.cos(theta), v * math.sin(theta)
        a = _java_div(-0.5, ux * ux)
        error = abs(a * x * x + _java_div(uy, ux) * x - y)
        if error < best_error:
            best, best_error = theta, error
        theta += SEARCH_STEP_RAD  # accumulated, as the official loop does
    return best


def official_launch_angles(sling: Sequence[float], target_xy: Sequence[float],
                           scale_factor: float = DEFAULT_SCALE_FACTOR) -> tuple[float, float]:
    """The official ``estimateLaunchPoint`` angles (low, high) in radians, NaN arithmetic and
    all: an unreachable target gives ``(0.025, 0.025)`` (the search never runs, the best angle
    stays 0 and is converted once). Whether the high one is used: :func:`official_release_points`.
    """
    x, y = _model_target(sling, target_xy)
    v = scale_factor * SPEEDS[MID_SPEED_INDEX]
    v2 = v * v
    disc = v2 * v2 - (x * x + 2 * y * v2)
    root = math.sqrt(disc) if disc >= 0 else math.nan
    t1 = actual_to_launch_official(math.atan(_java_div(v2 - root, x)))
    t2 = actual_to_launch_official(math.atan(_java_div(v2 + root, x)))
    low = actual_to_launch_official(_scan(x, y, t1, scale_factor))
    high = actual_to_launch_official(_scan(x, y, t2, scale_factor))
    return low, high


def official_release_points(sling: Sequence[float], target_xy: Sequence[float],
                            scale_factor: float = DEFAULT_SCALE_FACTOR) -> list[tuple[int, int]]:
    """Exactly what the official planner returns for a target: the low release point, then
    the high one if its launch angle is below 75° and differs from the low one's."""
    low, high = official_launch_angles(sling, target_xy, scale_factor)
    out = [_release_point_rad(sling, low)]
    if high < math.radians(MAX_HIGH_ANGLE_DEG) and high != low:
        out.append(_release_point_rad(sling, high))
    return out


def _flight_params(sling: Sequence[float], release_xy: Sequence[float],
                   scale_factor: float) -> tuple[float, float, float]:
    """(launch rad, actual rad, model speed) of a release point: the official setTrajectory."""
    launch = _release_angle_rad(sling, release_xy)
    actual = launch_to_actual(launch)
    return launch, actual, launch_speed(actual, scale_factor)


def official_tap_ms(sling: Sequence[float], release_xy: Sequence[float],
                    target_xy: Sequence[float], tap_percent: float,
                    scale_factor: float = DEFAULT_SCALE_FACTOR) -> int:
    """The official ``getTapTime`` (ms after release, truncated toward zero), also at 0 %
    (the time the bird passes the sling's left edge)."""
    sx = _check_sling(sling)[0]
    s = scene_scale(sling)
    rx, _ = reference_point(sling)
    tap_x = int((int(target_xy[0]) - sx) * (float(tap_percent) / 100.0) + sx)
    _, actual, v = _flight_params(sling, release_xy, scale_factor)
    ux = v * math.cos(actual)
    d = (tap_x - rx + s * STRETCH * math.cos(actual)) / s
    return int(d / ux * TIME_UNIT_MS)


def official_trajectory(sling: Sequence[float], release_xy: Sequence[float],
                        scale_factor: float = DEFAULT_SCALE_FACTOR,
                        x_max: int = 640) -> list[tuple[int, int]]:
    """The official ``predictTrajectory`` points: for x = 0 … x_max−1 px right of the reference
    point, ``(ref.x + x, ref.y − (int)((a·xn² + b·xn)·s))`` with ``xn = x/s``."""
    s = scene_scale(sling)
    rx, ry = reference_point(sling)
    _, actual, v = _flight_params(sling, release_xy, scale_factor)
    ux, uy = v * math.cos(actual), v * math.sin(actual)
    a, b = -0.5 / (ux * ux), uy / ux
    out = []
    for x in range(x_max):
        xn = x / s
        out.append((int(rx) + x, int(ry) - int((a * xn * xn + b * xn) * s)))
    return out


def _fit_y_down(points: Iterable[Sequence[float]], sling: Sequence[float]) -> tuple[float, float]:
    """The official least-squares fit ``y = a·x² + b·x`` in model units with y **down**."""
    s = scene_scale(sling)
    rx, ry = reference_point(sling)
    sx2 = sx3 = sx4 = syx = syx2 = 0.0
    n = 0
    for p in points:
        x, y = (float(p[0]) - rx) / s, (float(p[1]) - ry) / s
        x2 = x * x
        sx2, sx3, sx4 = sx2 + x2, sx3 + x * x2, sx4 + x2 * x2
        syx, syx2 = syx + y * x, syx2 + y * x2
        n += 1
    if n < 2:
        raise LaunchError(f"expected at least 2 trajectory points (x, y), got {n}")
    det = sx4 * sx2 - sx3 * sx3
    if det == 0.0 or sx2 == 0.0:
        raise LaunchError("expected trajectory points at two or more distinct x ≠ 0")
    a = (syx2 * sx2 - syx * sx3) / det
    return a, (syx - a * sx3) / sx2


def adjusted_scale_factor(speed: float, launch_angle_rad: float, old: float) -> float:
    """The official ``adjustScale``: the new scale factor after a flight of model ``speed``
    at launch angle ``launch_angle_rad`` (table speed looked up at the launch angle)."""
    i = 0
    while i < _N and launch_angle_rad > ANGLE_THRESHOLDS_RAD[i]:
        i += 1
    ratio = speed / SPEEDS[max(i, 1) - 1]
    lo, hi = CALIBRATION_BAND
    if math.isnan(ratio) or not lo <= ratio <= hi:
        return old
    if launch_angle_rad > math.radians(CALIBRATION_REPLACE_ABOVE_DEG):
        return ratio
    if launch_angle_rad > math.radians(CALIBRATION_BLEND_ABOVE_DEG):
        return ratio * 0.6 + old * 0.4
    return old


# ------------------------------------------------------------------------------ the model
@dataclass(frozen=True)
class AIBirds2014(LaunchModel):
    """The 2014 Chrome game's launch model with its (calibratable) speed scale factor.

    The :class:`LaunchModel` methods (``fly``, ``aim``, ``tap_ms``, ``calibrate``) take release
    points; the older methods below them (``flight``, ``solve``, ``tap_time_ms``,
    ``calibrated``…) take launch angles in degrees and stay for the strategy's callers.
    """

    name: ClassVar[str] = "aibirds2014"
    scale_factor: float = DEFAULT_SCALE_FACTOR

    def __post_init__(self) -> None:
        if not (0.5 < self.scale_factor < 2.0):
            raise LaunchError(f"expected a scale factor near 1, got {self.scale_factor}")

    # -- LaunchModel ------------------------------------------------------------------------
    def reference_point(self, sling: Sequence[float]) -> Point:
        return reference_point(sling)

    def release_point(self, sling: Sequence[float], launch_angle_deg: float) -> tuple[int, int]:
        return release_point(sling, launch_angle_deg)

    def fly(self, sling: Sequence[float], release: Sequence[float]) -> Flight:
        """The official flight of a release point: actual angle and table speed at it; the
        bird passes the reference point a stretch (0.4·s along x) after the release."""
        s = scene_scale(sling)
        launch, actual, v = _flight_params(sling, release, self.scale_factor)
        lead_ms = STRETCH * math.cos(actual) / (v * math.cos(actual)) * TIME_UNIT_MS
        return Flight(origin=reference_point(sling), launch_angle_deg=math.degrees(launch),
                      actual_angle_deg=math.degrees(actual), speed_px=v * s, gravity_px=s,
                      time_unit_ms=float(TIME_UNIT_MS), origin_ms=lead_ms)

    def aim(self, sling: Sequence[float], target: Sequence[float]) -> list[Aim]:
        """The official release points for ``target`` (low, then high if kept); [] when out of
        reach or not to the right of the reference point."""
        x, y = _model_target(sling, target)
        v = self.scale_factor * SPEEDS[MID_SPEED_INDEX]
        if x <= 0 or v**4 - x * x - 2 * y * v * v < 0:
            return []
        return [Aim(label, p, release_angle(sling, p)) for label, p in
                zip(("low", "high"), official_release_points(sling, target, self.scale_factor))]

    def tap_ms(self, sling: Sequence[float], release: Sequence[float],
               target: Sequence[float], tap_percent: float) -> int:
        if check_percent(tap_percent) == 0:
            return 0
        return official_tap_ms(sling, release, target, tap_percent, self.scale_factor)

    def calibrate(self, trail: Sequence[Sequence[float]], sling: Sequence[float],
                  release: Sequence[float]) -> AIBirds2014:
        """The official ``adjustTrajectory``: refit the scale factor to an observed trail
        (screen px) of a shot released at ``release``; ``self`` when unchanged."""
        a, b = _fit_y_down(trail, sling)
        return self._adjusted(a, b, _release_angle_rad(sling, release))

    def _adjusted(self, a: float, b: float, launch_rad: float) -> AIBirds2014:
        if not a > 0:   # not a downward parabola (y down): √(0.5/a) is NaN, kept
            return self
        ux = math.sqrt(0.5 / a)
        uy = ux * b
        new = adjusted_scale_factor(math.hypot(ux, uy), launch_rad, self.scale_factor)
        return self if new == self.scale_factor else AIBirds2014(new)

    # -- older API (launch angles in degrees) -------------------------------------------------
    def speed(self, launch_angle_deg: float) -> float:
        """Model speed of a launch angle (degrees): the table speed at its actual angle."""
        return speed_for_actual(launch_to_actual(math.radians(launch_angle_deg)),
                                self.scale_factor)

    def flight(self, sling: Sequence[float], launch_angle_deg: float) -> Flight:
        """The flight (screen px) of a launch angle in degrees (unquantised)."""
        s = scene_scale(sling)
        actual = launch_to_actual(math.radians(launch_angle_deg))
        v = speed_for_actual(actual, self.scale_factor)
        return Flight(origin=reference_point(sling), launch_angle_deg=float(launch_angle_deg),
                      actual_angle_deg=math.degrees(actual), speed_px=v * s, gravity_px=s,
                      time_unit_ms=float(TIME_UNIT_MS), origin_ms=STRETCH / v * TIME_UNIT_MS)

    def flight_from_release(self, sling: Sequence[float], release_xy: Sequence[float]) -> Flight:
        """The flight of a shot released at ``release_xy`` (absolute screen px)."""
        return self.fly(sling, release_xy)

    def solve_rad(self, sling: Sequence[float], target_xy: Sequence[float]) -> list[float]:
        """Launch angles (rad, before the release point's truncation) that the official planner
        picks for the target: low first, then high. Empty when out of reach or not to the right
        of the reference point."""
        if not self.aim(sling, target_xy):
            return []
        low, high = official_launch_angles(sling, target_xy, self.scale_factor)
        if high < math.radians(MAX_HIGH_ANGLE_DEG) and high != low:
            return [low, high]
        return [low]

    def solve(self, sling: Sequence[float], target_xy: Sequence[float]) -> list[float]:
        """Launch angles (degrees) of the release points of :meth:`aim`, low first then high
        (what is actually flown, e.g. 6.53° for the worked example). Empty when out of reach."""
        return [a.launch_angle_deg for a in self.aim(sling, target_xy)]

    def release_points(
        self, sling: Sequence[float], target_xy: Sequence[float]
    ) -> list[tuple[int, int]]:
        """Absolute release points (screen px) of :meth:`aim`."""
        return [a.release for a in self.aim(sling, target_xy)]

    def tap_time_ms(
        self,
        sling: Sequence[float],
        target_xy: Sequence[float],
        launch_angle_deg: float,
        tap_percent: float,
    ) -> int:
        """Tap time (ms after release, never negative) for a tap ``tap_percent`` % of the way
        to the target, for a launch angle in degrees (the official formula of :meth:`tap_ms`);
        ``tap_percent`` 0 (or below) means no tap (0)."""
        if tap_percent <= 0:
            return 0
        sx = _check_sling(sling)[0]
        s = scene_scale(sling)
        rx, _ = reference_point(sling)
        tap_x = int((float(target_xy[0]) - sx) * (min(float(tap_percent), 100.0) / 100.0) + sx)
        actual = launch_to_actual(math.radians(launch_angle_deg))
        ux = speed_for_actual(actual, self.scale_factor) * math.cos(actual)
        d = (tap_x - rx + STRETCH * s * math.cos(actual)) / s
        return max(0, int(d / ux * TIME_UNIT_MS))

    def calibrated(
        self,
        points: Iterable[Sequence[float]],
        sling: Sequence[float] | None = None,
        launch_angle_deg: float | None = None,
    ) -> AIBirds2014:
        """A model whose scale factor is refitted to an observed trajectory (the official rule
        of :meth:`calibrate`).

        ``points``: observed bird positions, screen px (y down) when ``sling`` is given, else
        model units (X right, Y up, from the reference point). The launch angle (degrees) for
        the table lookup is ``launch_angle_deg`` or, if None, the launch angle of the fitted
        initial direction. Fewer than 2 points raise :class:`LaunchError`; a trajectory that is
        not a downward parabola keeps the model.
        """
        pts = [tuple(float(v) for v in tuple(p)[:2]) for p in points]
        if sling is None:  # model units, y up → screen-like px of a unit sling at the origin
            unit = (0, 0, 1, 1)   # reference point (0, 0), scale 2: x, y in units of 1/2
            rx, ry = reference_point(unit)
            pts = [(rx + 2.0 * x, ry - 2.0 * y) for x, y in pts]
            sling = unit
        a, b = _fit_y_down(pts, sling)
        if launch_angle_deg is None:
            launch_rad = actual_to_launch(math.atan(-b))
        else:
            launch_rad = math.radians(launch_angle_deg)
        return self._adjusted(a, b, launch_rad)


#: The historical name of the 2014 model (the strategy's callers use it).
TrajectoryModel = AIBirds2014


def planner_physics(
    sling: Sequence[float],
    actual_angle_deg: float | None = None,
    model: AIBirds2014 | None = None,
) -> tuple[float, float]:
    """``(velocity_px, gravity_px)`` for the rebound planner, so it flies the model's parabola.

    The planner flies ``y = x·tanθ − g·x²/(2v²cos²θ)`` (px, y up, origin at the reference point,
    θ the ACTUAL angle). One model unit is ``s`` px and model gravity is 1, so ``g = s`` and
    ``v = v_model·s`` (time in model units). The model speed is the table speed at the actual
    angle (:func:`speed_for_actual`); for None the mid speed ``V[6]`` the official solver uses
    for its first guess.

    >>> v, g = planner_physics((179, 262, 18, 73))
    >>> round(v, 3), g
    (255.159, 91.0)
    """
    model = model or AIBirds2014()
    s = scene_scale(sling)
    if actual_angle_deg is None:
        v_model = model.scale_factor * SPEEDS[MID_SPEED_INDEX]
    else:
        v_model = speed_for_actual(math.radians(actual_angle_deg), model.scale_factor)
    return v_model * s, s


def launch_angle_for_actual(actual_angle_deg: float) -> float:
    """Launch angle (degrees) that flies the actual direction ``actual_angle_deg`` (degrees)."""
    return math.degrees(actual_to_launch(math.radians(actual_angle_deg)))


def actual_angle_for_launch(launch_angle_deg: float) -> float:
    """Actual flight direction (degrees) of a launch angle (degrees)."""
    return math.degrees(launch_to_actual(math.radians(launch_angle_deg)))


def is_flyable(actual_angle_deg: float, tolerance_deg: float = 1e-6) -> bool:
    """True when some launch angle flies the direction ``actual_angle_deg`` (degrees).

    The correction table leaves gaps (e.g. about 23.5–24.1° and 44.6–45.3° actual) that no launch
    angle produces.

    >>> is_flyable(30.0), is_flyable(45.0)
    (True, False)
    """
    back = actual_angle_for_launch(launch_angle_for_actual(actual_angle_deg))
    return abs(back - actual_angle_deg) <= tolerance_deg
