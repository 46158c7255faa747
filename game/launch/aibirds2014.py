"""The AIBirds launch model: sling box → reference point, scale, speed, release point, tap time.

This is the model the official AIBirds trajectory planner assumes for the Chrome game
(``../shared/trajectory.md``), reproduced number for number, plus the bridge to the rebound
planner (:func:`planner_physics`) so that the planner, the shot and the simulator's launch all
fly the same parabola.

Frames and units
----------------
* **Screen**: pixels, x right, **y down**. Sling boxes are plain tuples ``(x, y, w, h)``.
* **Model**: origin at the reference point, x right, **y up**, one unit = ``s = w + h`` px,
  gravity 1, time unit :data:`TIME_UNIT_MS` ms. A flight is ``Y = a·X² + b·X`` with
  ``a = −1/(2·ux²)``, ``b = uy/ux``.
* **Angles**: degrees counter-clockwise from +x in the y-up frame (``_rad`` suffix: radians).
  The *launch* angle is the drag direction (from the release point through the reference point);
  the *actual* angle is the bird's initial flight direction. They differ by the table ``C``.

The reference point is truncated to whole pixels, as the official planner's ``java.awt.Point``
does; with the float value the worked example's 10° release point would be off by one pixel.

The worked example of ``trajectory.md`` (sling box 179, 262, 18, 73):

>>> sling = (179, 262, 18, 73)
>>> reference_point(sling), scene_scale(sling)
((188.0, 273.0), 91.0)
>>> model = TrajectoryModel()
>>> [round(a, 2) for a in model.solve(sling, (560, 330))]
[6.53]
>>> release = release_point(sling, model.solve(sling, (560, 330))[0])
>>> release[0] - 188, release[1] - 273
(-725, 83)
>>> model.tap_time_ms(sling, (560, 330), release_angle(sling, release), 60)
787
>>> [release_point(sling, a) for a in (10, 30, 45, 60)]
[(-530, 399), (-444, 638), (-328, 789), (-177, 905)]
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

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

_TH = np.asarray(ANGLE_THRESHOLDS_RAD)
_V = np.asarray(SPEEDS)
_C = np.asarray(ANGLE_CHANGE_RAD)

SlingBox = tuple[int, int, int, int]
Point = tuple[float, float]


class TrajectoryError(ValueError):
    """Bad input to the launch model (a degenerate sling box, too few trajectory points…)."""


def _check_sling(sling: Sequence[float]) -> tuple[int, int, int, int]:
    try:
        x, y, w, h = (int(v) for v in sling)
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f"expected a sling box (x, y, w, h), got {sling!r}") from exc
    if w <= 0 or h <= 0:
        raise TrajectoryError(f"expected a sling box with w, h > 0, got {tuple(sling)!r}")
    return x, y, w, h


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


def _interval_index(launch_rad: np.ndarray) -> np.ndarray:
    """Per launch angle, i − 1 for the first threshold i above it, clipped to 0 … 12."""
    i = np.searchsorted(_TH, launch_rad, side="right")  # first threshold strictly above
    return np.clip(i - 1, 0, len(_V) - 1)


def launch_speed(launch_angle_rad: float, scale_factor: float = DEFAULT_SCALE_FACTOR) -> float:
    """Launch speed (model units per time unit) for a launch angle in radians.

    ``scale_factor · V[i−1]`` for the first threshold i above the angle; ``V[0]`` below the
    first threshold and ``V[12]`` above the last.

    >>> round(launch_speed(0.5), 4)
    2.824
    """
    return float(scale_factor * _V[_interval_index(np.asarray(launch_angle_rad))])


def _launch_to_actual(launch_rad: np.ndarray) -> np.ndarray:
    launch_rad = np.asarray(launch_rad, dtype=np.float64)
    i = np.searchsorted(_TH, launch_rad, side="right")
    inside = (i >= 1) & (i <= len(_TH) - 1)
    change = np.where(inside, _C[np.clip(i - 1, 0, len(_C) - 1)], _C[-1])
    return launch_rad - change


def launch_to_actual(launch_angle_rad: float) -> float:
    """Initial flight direction (rad) of a launch (drag) angle (rad): ``launch − C[i−1]``.

    i is the threshold interval [T[i−1], T[i]) holding the launch angle; outside every
    interval (below 0.13 or from 1.197 rad up) ``C[12]`` applies.

    >>> round(launch_to_actual(0.5), 3)
    0.444
    """
    return float(_launch_to_actual(np.asarray(launch_angle_rad)))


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
    for lo, hi, c in zip(lows, highs, changes):
        launch = a + c
        if lo <= launch < hi:
            return launch
        # Nearest flyable direction of this interval (its launch range [lo, hi)).
        clamped = min(max(launch, lo), math.nextafter(hi, -math.inf))
        dist = abs(clamped - c - a)
        if best is None or dist < best[0]:
            best = (dist, clamped)
    assert best is not None
    return best[1]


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
    _, _, _, h = _check_sling(sling)
    rx, ry = reference_point(sling)
    theta = math.radians(launch_angle_deg)
    mag = RELEASE_PULL * h
    ex, ey = rx - mag * math.cos(theta), ry + mag * math.sin(theta)
    if not nearest:
        return int(ex), int(ey)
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


def release_angle(sling: Sequence[float], release_xy: Sequence[float]) -> float:
    """Launch angle (degrees) of a release point (screen px): atan2(rel.y − ref.y, ref.x − rel.x).

    >>> round(release_angle((179, 262, 18, 73), (-537, 356)), 2)
    6.53
    """
    rx, ry = reference_point(sling)
    return math.degrees(math.atan2(float(release_xy[1]) - ry, rx - float(release_xy[0])))


@dataclass(frozen=True)
class Flight:
    """The model's drag-free parabola of one launch, in screen pixels.

    ``origin`` the reference point (screen px, y down); ``launch_angle_deg`` and
    ``actual_angle_deg`` (CCW from +x, y up); ``speed_px`` px per model time unit;
    ``gravity_px`` px per time unit² (= the scene scale). ``velocity_px_s`` / ``gravity_px_s2``
    give the same in seconds (time unit = :data:`TIME_UNIT_MS` ms).
    """

    origin: Point
    launch_angle_deg: float
    actual_angle_deg: float
    speed_px: float
    gravity_px: float

    def __post_init__(self) -> None:
        if not (self.speed_px > 0 and self.gravity_px > 0):
            raise TrajectoryError(
                f"expected speed and gravity > 0, got {self.speed_px}, {self.gravity_px}"
            )

    @property
    def velocity_px_s(self) -> tuple[float, float]:
        """Initial velocity (vx, vy_up) in px/s, y up."""
        t = math.radians(self.actual_angle_deg)
        k = self.speed_px * 1000.0 / TIME_UNIT_MS
        return k * math.cos(t), k * math.sin(t)

    @property
    def gravity_px_s2(self) -> float:
        """Gravity in px/s² (positive, pointing down the screen)."""
        return self.gravity_px * (1000.0 / TIME_UNIT_MS) ** 2

    def y_at(self, x: np.ndarray | float) -> np.ndarray | float:
        """Screen y (px, y down) of the flight above screen x (px); x > origin.x for rightward."""
        t = math.radians(self.actual_angle_deg)
        dx = np.asarray(x, dtype=np.float64) - self.origin[0]
        ux = self.speed_px * math.cos(t)
        up = dx * math.tan(t) - self.gravity_px * dx * dx / (2.0 * ux * ux)
        out = self.origin[1] - up
        return float(out) if np.ndim(out) == 0 else out

    def position(self, t_ms: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Screen position (x, y) px at time ``t_ms`` after the launch."""
        t = np.asarray(t_ms, dtype=np.float64) / TIME_UNIT_MS
        a = math.radians(self.actual_angle_deg)
        x = self.origin[0] + self.speed_px * math.cos(a) * t
        y = self.origin[1] - (self.speed_px * math.sin(a) * t - 0.5 * self.gravity_px * t * t)
        return x, y


@dataclass(frozen=True)
class TrajectoryModel:
    """The launch model with its (calibratable) speed scale factor.

    All methods take sling boxes and targets in screen px (y down) and angles in degrees.
    """

    scale_factor: float = DEFAULT_SCALE_FACTOR

    def __post_init__(self) -> None:
        if not (0.5 < self.scale_factor < 2.0):
            raise TrajectoryError(f"expected a scale factor near 1, got {self.scale_factor}")

    # -- speed and flight -------------------------------------------------------------------
    def speed(self, launch_angle_deg: float) -> float:
        """Model launch speed for a launch angle (degrees)."""
        return launch_speed(math.radians(launch_angle_deg), self.scale_factor)

    def flight(self, sling: Sequence[float], launch_angle_deg: float) -> Flight:
        """The flight (screen px) of a launch angle in degrees."""
        s = scene_scale(sling)
        actual = math.degrees(launch_to_actual(math.radians(launch_angle_deg)))
        return Flight(
            origin=reference_point(sling),
            launch_angle_deg=float(launch_angle_deg),
            actual_angle_deg=actual,
            speed_px=self.speed(launch_angle_deg) * s,
            gravity_px=s,
        )

    def flight_from_release(self, sling: Sequence[float], release_xy: Sequence[float]) -> Flight:
        """The flight of a shot released at ``release_xy`` (absolute screen px)."""
        return self.flight(sling, release_angle(sling, release_xy))

    # -- solving ----------------------------------------------------------------------------
    def _best_launch_rad(self, x: float, y: float, actual_guess_rad: float) -> float:
        """Scan ±0.1 rad (0.001 steps) of launch angles around the guess; least |error| in Y."""
        start = actual_to_launch_official(actual_guess_rad) - SEARCH_BOUND_RAD
        n = int(round(2 * SEARCH_BOUND_RAD / SEARCH_STEP_RAD)) + 1
        theta = start + SEARCH_STEP_RAD * np.arange(n)
        v = self.scale_factor * _V[_interval_index(theta)]
        actual = _launch_to_actual(theta)
        ux = v * np.cos(actual)
        uy = v * np.sin(actual)
        err = np.abs(-0.5 / (ux * ux) * x * x + uy / ux * x - y)
        return float(theta[int(np.argmin(err))])  # first minimum, as the official `<` test

    def solve_rad(self, sling: Sequence[float], target_xy: Sequence[float]) -> list[float]:
        """Launch angles (rad, unquantised) that hit the target: low first, then high.

        Empty when the target is out of reach or not to the right of the reference point.
        """
        s = scene_scale(sling)
        rx, ry = reference_point(sling)
        x = (float(target_xy[0]) - rx) / s
        y = -(float(target_xy[1]) - ry) / s
        if x <= 0:
            return []
        v = self.scale_factor * SPEEDS[MID_SPEED_INDEX]
        disc = v**4 - x * x - 2 * y * v * v
        if disc < 0:
            return []
        low = self._best_launch_rad(x, y, math.atan((v * v - math.sqrt(disc)) / x))
        high = self._best_launch_rad(x, y, math.atan((v * v + math.sqrt(disc)) / x))
        out = [low]
        if math.degrees(high) < MAX_HIGH_ANGLE_DEG and release_point(
            sling, math.degrees(high)
        ) != release_point(sling, math.degrees(low)):
            out.append(high)
        return out

    def solve(self, sling: Sequence[float], target_xy: Sequence[float]) -> list[float]:
        """Launch angles (degrees) that hit ``target_xy`` (screen px), low first then high.

        Each angle is that of the integer release point the shot uses (what is actually flown),
        e.g. 6.53° for the worked example. Empty when out of reach.
        """
        return [
            release_angle(sling, release_point(sling, math.degrees(t)))
            for t in self.solve_rad(sling, target_xy)
        ]

    def release_points(
        self, sling: Sequence[float], target_xy: Sequence[float]
    ) -> list[tuple[int, int]]:
        """Absolute release points (screen px) for the solutions of :meth:`solve`."""
        return [release_point(sling, math.degrees(t)) for t in self.solve_rad(sling, target_xy)]

    # -- tap --------------------------------------------------------------------------------
    def tap_time_ms(
        self,
        sling: Sequence[float],
        target_xy: Sequence[float],
        launch_angle_deg: float,
        tap_percent: float,
    ) -> int:
        """Tap time (ms after release) for a tap ``tap_percent`` % of the way to the target.

        ``tap_x = ⌊sling.x + (target.x − sling.x)·p/100⌋``;
        ``d = (tap_x − ref.x + 0.4·s·cos θ_actual) / s``; ``tap = ⌊d / ux · 815⌋`` (never
        negative). ``tap_percent`` 0 means no tap (0).
        """
        if tap_percent <= 0:
            return 0
        sx = _check_sling(sling)[0]
        s = scene_scale(sling)
        rx, _ = reference_point(sling)
        tap_x = int(sx + (float(target_xy[0]) - sx) * tap_percent / 100.0)
        actual = launch_to_actual(math.radians(launch_angle_deg))
        ux = self.speed(launch_angle_deg) * math.cos(actual)
        d = (tap_x - rx + STRETCH * s * math.cos(actual)) / s
        return max(0, math.floor(d / ux * TIME_UNIT_MS))

    # -- calibration ------------------------------------------------------------------------
    def calibrated(
        self,
        points: Iterable[Sequence[float]],
        sling: Sequence[float] | None = None,
        launch_angle_deg: float | None = None,
    ) -> TrajectoryModel:
        """A model whose scale factor is refitted to an observed trajectory.

        ``points``: observed bird positions, screen px (y down) when ``sling`` is given, else
        model units (X right, Y up, from the reference point). Fits ``Y = a·X² + b·X`` by least
        squares; ``ux = √(−0.5/a)``, ``uy = b·ux``, ``v = |u|``. The launch angle (for the table
        speed ``V[i−1]`` and the angle band) is ``launch_angle_deg`` or, if None, the launch
        angle of the fitted direction atan(b). If ``v / V[i−1]`` is within [0.9, 1.1]: above
        50° the scale factor becomes that ratio, from 25° to 50° ``0.6·ratio + 0.4·old``,
        otherwise it is kept. A trajectory that is not a downward parabola keeps the model.

        >>> m = TrajectoryModel(1.02)
        >>> f = m.flight((179, 262, 18, 73), 55.0)
        >>> xs = [250.0, 300.0, 350.0, 400.0]
        >>> pts = [(x, f.y_at(x)) for x in xs]
        >>> round(TrajectoryModel().calibrated(pts, (179, 262, 18, 73), 55.0).scale_factor, 6)
        1.02
        """
        arr = np.asarray([tuple(p)[:2] for p in points], dtype=np.float64)
        if arr.ndim != 2 or arr.shape[0] < 2:
            raise TrajectoryError(f"expected at least 2 trajectory points (x, y), got {arr.shape}")
        if sling is not None:
            s = scene_scale(sling)
            rx, ry = reference_point(sling)
            xs, ys = (arr[:, 0] - rx) / s, -(arr[:, 1] - ry) / s
        else:
            xs, ys = arr[:, 0], arr[:, 1]
        design = np.stack([xs * xs, xs], axis=1)
        if np.linalg.matrix_rank(design) < 2:
            raise TrajectoryError("expected trajectory points at two or more distinct x ≠ 0")
        (a, b), *_ = np.linalg.lstsq(design, ys, rcond=None)
        if not a < 0:
            return self
        ux = math.sqrt(-0.5 / a)
        uy = b * ux
        v = math.hypot(ux, uy)
        if launch_angle_deg is None:
            launch_angle_deg = math.degrees(actual_to_launch(math.atan(b)))
        ratio = v / float(_V[_interval_index(np.asarray(math.radians(launch_angle_deg)))])
        if not 0.9 <= ratio <= 1.1:
            return self
        if launch_angle_deg > 50:
            return TrajectoryModel(ratio)
        if launch_angle_deg > 25:
            return TrajectoryModel(0.6 * ratio + 0.4 * self.scale_factor)
        return self


def actual_to_launch_official(actual_angle_rad: float) -> float:
    """The official planner's first guess: ``actual + C[i−1]`` with i the interval of ``actual``.

    Not an inverse of :func:`launch_to_actual` (it looks the correction up at the actual angle);
    only used as the centre of the ±0.1 rad search, as the official planner does.
    """
    a = float(actual_angle_rad)
    for i in range(1, len(ANGLE_THRESHOLDS_RAD)):
        if ANGLE_THRESHOLDS_RAD[i - 1] < a < ANGLE_THRESHOLDS_RAD[i]:
            return a + ANGLE_CHANGE_RAD[i - 1]
    return a + ANGLE_CHANGE_RAD[-1]


def planner_physics(
    sling: Sequence[float],
    actual_angle_deg: float | None = None,
    model: TrajectoryModel | None = None,
) -> tuple[float, float]:
    """``(velocity_px, gravity_px)`` for the rebound planner, so it flies the model's parabola.

    The planner flies ``y = x·tanθ − g·x²/(2v²cos²θ)`` (px, y up, origin at the reference point,
    θ the ACTUAL angle). One model unit is ``s`` px and model gravity is 1, so ``g = s`` and
    ``v = v_model·s`` (time in model units). The model speed depends on the launch angle: for
    ``actual_angle_deg`` it is the speed of :func:`actual_to_launch` of it; for None the mid
    speed ``V[6]`` the official solver uses for its first guess.

    >>> v, g = planner_physics((179, 262, 18, 73))
    >>> round(v, 3), g
    (255.159, 91.0)
    """
    model = model or TrajectoryModel()
    s = scene_scale(sling)
    if actual_angle_deg is None:
        v_model = model.scale_factor * SPEEDS[MID_SPEED_INDEX]
    else:
        v_model = launch_speed(actual_to_launch(math.radians(actual_angle_deg)), model.scale_factor)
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
