"""The Science Birds (Unity) launch model: the game's own launch code, in world units and px.

What the game does (``../shared/science-birds.md`` §1.3, NOV/PQ ``ABBird.cs``, ``HUD.cs``,
``AIBirdsConnection.cs``): the drag starts on the bird resting at ``sling + (−0.15, 0.8)``
(the *rest point*, world units, y up), goes to the world point of the release pixel, and is
clamped to :data:`DRAG_RADIUS` (1 unit) around the rest point; on release the bird leaves from
where it was dragged to with velocity ``(rest − drag)/radius · 10`` u/s (so 10 u/s, opposite
the drag, for any release at least 1 unit away) and its own gravity ``9.81 · 0.48 = 4.709``
u/s². The tap fires ``t2`` ms after the release on the simulation clock.

One more fact of the game's physics: Unity (Box2D) integrates semi-implicitly at its 0.02 s
fixed step (velocity first, then position), so after n steps the bird is at
``p0 + v0·t + ½·g·t² + ½·g·dt·t`` (t = n·dt): exactly the parabola of the velocity
``v0 + ½·g·dt`` (vy lowered by 0.047 u/s), which is what :func:`launch_state` returns as the
flight's velocity (about 2 px lower at the apex of a long flight than the textbook parabola).

Screen mapping (§1.4): ``ppu = W / maxWidth`` px per unit, y down. A model knows the screen
only through the sling box: its reference point is the rest point at ``(x + 0.5·w,
y + 0.65·w)`` of the box (not truncated) and ``ppu = (w + h) / scale_units``, the defaults being
the simulator's sling box (18 × 64 px at 28 px/unit); :meth:`ScienceBirds.calibrate` refits
``scale_units`` from an observed flight (the analogue of the 2014 scale factor), and
``px_per_unit`` fixes ppu where it is known (screen width / the level's camera maxWidth).

The organisers' Science Birds planner (Phy-Q ``Utils/trajectory_planner.py``, §4), which the
Phy-Q agents aim with, is :func:`organisers_release_points` and :func:`organisers_tap_ms`: a
textbook parabola from its own reference point ``(x + 0.45·w, y + 0.35·w)`` at 9.5/2.7 sling
scales per second, release 5 × sling height away. It is not the game's physics.

>>> m = ScienceBirds(px_per_unit=28.0)
>>> sling = (183, 332, 18, 64)
>>> m.reference_point(sling)
(192.0, 343.7)
>>> f = m.fly(sling, (-500, 344))
>>> round(f.launch_angle_deg, 3), round(f.speed_px / 28, 3), round(f.gravity_px / 28, 4)
(0.025, 10.0, 4.7088)
>>> [round(v, 2) for v in f.origin]
[164.0, 343.71]
>>> [(a.label, a.release) for a in m.aim(sling, (600, 300))]
[('low', (-342, 700)), ('high', (-81, 925))]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from game.launch.base import (
    Aim,
    Flight,
    LaunchError,
    LaunchModel,
    Point,
    check_percent,
    check_sling,
)

__all__ = [
    "BIRD_GRAVITY", "DRAG_RADIUS", "FIXED_DT", "LAUNCH_SPEED", "ScienceBirds", "launch_state",
    "organisers_release_points", "organisers_tap_ms",
]

#: ``ABConstants.BIRD_MAX_LANUCH_SPEED``: u/s at a full drag.
LAUNCH_SPEED = 10.0
#: Physics2D gravity × the bird's ``_launchGravity`` 0.48, u/s².
BIRD_GRAVITY = 9.81 * 0.48
#: ``ABBird._dragRadius``: the drag is clamped to this many units around the rest point.
DRAG_RADIUS = 1.0
#: Unity's fixed step (s).
FIXED_DT = 0.02
#: The simulator's sling box: w + h = 82 px at 28 px/unit, in world units.
SIM_SLING_SCALE_UNITS = 82.0 / 28.0
#: The rest point within the sling box, as fractions of the box width from its top-left.
REST_OFFSET_W: tuple[float, float] = (0.5, 0.65)
#: Release points of :meth:`ScienceBirds.aim` lie this many sling heights from the rest point
#: (far beyond the drag radius: the game clamps it; far also keeps whole-pixel rounding small).
RELEASE_PULL = 10
#: Calibration ignores fits that move ``scale_units`` by more than this factor either way.
CALIBRATION_BAND = (0.85, 1.15)
#: The inverse scans launch angles on this grid (degrees) before refining each root.
_SCAN_DEG = np.arange(-85.0, 89.75, 0.25)

# The organisers' planner's constants (Phy-Q ``SimpleTrajectoryPlanner``).
ORG_X_OFFSET, ORG_Y_OFFSET = 0.45, 0.35
ORG_SCALE = 2.7
ORG_VELOCITY = 9.5 / ORG_SCALE
ORG_RELEASE_PULL = 5
ORG_TIME_UNIT_MS = 815


def launch_state(rest: Sequence[float], drag: Sequence[float], *, speed: float = LAUNCH_SPEED,
                 gravity: float = BIRD_GRAVITY, radius: float = DRAG_RADIUS,
                 dt: float = FIXED_DT) -> tuple[Point, Point]:
    """The bird's start point and flight velocity for a drag to ``drag``, world units (y up).

    ``rest`` is the bird's rest point, ``drag`` the world point of the release pixel. Returns
    ``(start, velocity)``: the clamped drag point and ``(rest − start)/radius · speed`` with
    vy lowered by ``½·g·dt`` (the semi-implicit step; see the module docstring), u/s. A drag of
    zero length raises :class:`LaunchError`.

    >>> launch_state((0.0, 0.0), (-3.0, -4.0), dt=0.0)
    ((-0.6, -0.8), (6.0, 8.0))
    """
    dx, dy = float(drag[0]) - float(rest[0]), float(drag[1]) - float(rest[1])
    d = math.hypot(dx, dy)
    if not d > 1e-9:
        raise LaunchError(f"expected a release point away from the bird, got {tuple(drag)!r}")
    if d > radius:
        dx, dy = dx / d * radius, dy / d * radius
    start = (float(rest[0]) + dx, float(rest[1]) + dy)
    return start, (-dx / radius * speed, -dy / radius * speed - 0.5 * gravity * dt)


@dataclass(frozen=True)
class ScienceBirds(LaunchModel):
    """The Science Birds launch model (see the module docstring for frames and sources).

    ``speed`` u/s at a full drag, ``gravity`` u/s², ``radius`` the drag clamp (units), ``dt``
    the fixed step the flight is integrated with (0: the textbook parabola); ``scale_units`` the
    sling box's w + h in world units (ppu = (w + h) / scale_units) unless ``px_per_unit`` is set.
    """

    name: ClassVar[str] = "sciencebirds"
    speed: float = LAUNCH_SPEED
    gravity: float = BIRD_GRAVITY
    radius: float = DRAG_RADIUS
    dt: float = FIXED_DT
    scale_units: float = SIM_SLING_SCALE_UNITS
    px_per_unit: float | None = None

    def __post_init__(self) -> None:
        for key in ("speed", "gravity", "radius", "scale_units"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise LaunchError(f"expected {key} > 0, got {value!r}")
        if not (math.isfinite(self.dt) and self.dt >= 0):
            raise LaunchError(f"expected dt >= 0, got {self.dt!r}")
        if self.px_per_unit is not None and not (
                math.isfinite(self.px_per_unit) and self.px_per_unit > 0):
            raise LaunchError(f"expected px_per_unit > 0, got {self.px_per_unit!r}")

    # -- the screen frame -------------------------------------------------------------------
    def ppu(self, sling: Sequence[float]) -> float:
        """Pixels per world unit for a sling box."""
        if self.px_per_unit is not None:
            return self.px_per_unit
        _, _, w, h = check_sling(sling)
        return (w + h) / self.scale_units

    def reference_point(self, sling: Sequence[float]) -> Point:
        """The bird's rest point (screen px, y down, not rounded)."""
        x, y, w, _ = check_sling(sling)
        return x + REST_OFFSET_W[0] * w, y + REST_OFFSET_W[1] * w

    def release_point(self, sling: Sequence[float], launch_angle_deg: float) -> tuple[int, int]:
        """The whole-pixel release point ``RELEASE_PULL`` sling heights behind the rest point,
        rounded to the nearest pixel."""
        _, _, _, h = check_sling(sling)
        rx, ry = self.reference_point(sling)
        t = math.radians(launch_angle_deg)
        m = RELEASE_PULL * h
        return int(round(rx - m * math.cos(t))), int(round(ry + m * math.sin(t)))

    # -- forward ----------------------------------------------------------------------------
    def fly(self, sling: Sequence[float], release: Sequence[float]) -> Flight:
        """The flight of a release point: from the clamped drag point, at the game's speed."""
        rest = self.reference_point(sling)
        return self.fly_from(rest, self.ppu(sling), release)

    def fly_from(self, rest_px: Sequence[float], ppu: float,
                 release: Sequence[float]) -> Flight:
        """The flight for an exactly known rest point (screen px) and ppu (px per unit)."""
        rest = (float(rest_px[0]), float(rest_px[1]))
        drag = ((float(release[0]) - rest[0]) / ppu, -(float(release[1]) - rest[1]) / ppu)
        (sx, sy), (vx, vy) = launch_state((0.0, 0.0), drag, speed=self.speed,
                                          gravity=self.gravity, radius=self.radius, dt=self.dt)
        launch = math.degrees(math.atan2(-sy, -sx))
        return Flight(origin=(rest[0] + sx * ppu, rest[1] - sy * ppu), launch_angle_deg=launch,
                      actual_angle_deg=math.degrees(math.atan2(vy, vx)),
                      speed_px=math.hypot(vx, vy) * ppu, gravity_px=self.gravity * ppu,
                      time_unit_ms=1000.0, origin_ms=0.0)

    # -- inverse ----------------------------------------------------------------------------
    def _miss(self, theta: np.ndarray, tx: float, ty: float) -> np.ndarray:
        """World-unit height of the flight above the target at its x (NaN where it never gets
        there), per launch angle (rad); target relative to the rest point, full drags."""
        c, s = np.cos(theta), np.sin(theta)
        sx, sy = -self.radius * c, -self.radius * s
        vx, vy = self.speed * c, self.speed * s - 0.5 * self.gravity * self.dt
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (tx - sx) / vx
            y = sy + vy * t - 0.5 * self.gravity * t * t
        return np.where((vx > 1e-9) & (t > 0), y - ty, np.nan)

    def _miss_at(self, theta: float, tx: float, ty: float) -> float:
        """:meth:`_miss` for one angle, in plain floats (the bisection's inner loop)."""
        c, s = math.cos(theta), math.sin(theta)
        vx = self.speed * c
        t = (tx + self.radius * c) / vx
        return (-self.radius * s + (self.speed * s - 0.5 * self.gravity * self.dt) * t
                - 0.5 * self.gravity * t * t - ty)

    def angles_to(self, target_world: Sequence[float]) -> list[float]:
        """Launch angles (degrees, ascending) whose full-drag flight passes the target, world
        units relative to the rest point (y up)."""
        tx, ty = float(target_world[0]), float(target_world[1])
        theta = np.radians(_SCAN_DEG)
        miss = self._miss(theta, tx, ty)
        roots = []
        for i in range(len(theta) - 1):
            a, b = miss[i], miss[i + 1]
            if not (np.isfinite(a) and np.isfinite(b)) or (a > 0) == (b > 0):
                continue
            lo, hi = float(theta[i]), float(theta[i + 1])
            for _ in range(50):   # bisection to ~4e-18 rad
                mid = 0.5 * (lo + hi)
                if (self._miss_at(mid, tx, ty) > 0) == (a > 0):
                    lo = mid
                else:
                    hi = mid
            roots.append(math.degrees(0.5 * (lo + hi)))
        return roots

    def aim(self, sling: Sequence[float], target: Sequence[float]) -> list[Aim]:
        """Release points whose flights pass ``target`` (px): the lowest and the highest
        launch angle that do; [] when out of reach."""
        rest = self.reference_point(sling)
        ppu = self.ppu(sling)
        world = ((float(target[0]) - rest[0]) / ppu, -(float(target[1]) - rest[1]) / ppu)
        roots = self.angles_to(world)
        if not roots:
            return []
        picks = [("low", roots[0])] + ([("high", roots[-1])] if len(roots) > 1 else [])
        out = []
        for label, angle in picks:
            rel = self._best_release(sling, angle, target)
            out.append(Aim(label, rel, self.release_angle(sling, rel)))
        return out

    def _best_release(self, sling: Sequence[float], angle_deg: float,
                      target: Sequence[float]) -> tuple[int, int]:
        """The whole-pixel release point within ±2 px of the exact one for ``angle_deg`` whose
        flight passes closest to the target (rounding matters most for steep shots)."""
        cx, cy = self.release_point(sling, angle_deg)
        best: tuple[float, tuple[int, int]] | None = None
        for px in range(cx - 2, cx + 3):
            for py in range(cy - 2, cy + 3):
                try:
                    miss = abs(float(self.fly(sling, (px, py)).y_at(float(target[0])))
                               - float(target[1]))
                except LaunchError:
                    continue
                if best is None or miss < best[0]:
                    best = (miss, (px, py))
        return best[1] if best is not None else (cx, cy)

    def tap_ms(self, sling: Sequence[float], release: Sequence[float],
               target: Sequence[float], tap_percent: float) -> int:
        """Simulation-clock ms after release at which the bird is ``tap_percent`` % of the way
        from the sling's left edge to the target (0: no tap)."""
        p = check_percent(tap_percent)
        if p == 0:
            return 0
        x = check_sling(sling)[0]
        tap_x = x + (float(target[0]) - x) * p / 100.0
        return max(0, int(self.fly(sling, release).time_at_x(tap_x)))

    # -- calibration ------------------------------------------------------------------------
    def calibrate(self, trail: Sequence[Sequence[float]], sling: Sequence[float],
                  release: Sequence[float]) -> ScienceBirds:
        """Refit the px scale to an observed trail (screen px) of a shot released at
        ``release``: the trail's curvature ``c2`` (``y = c0 + c1·x + c2·x²``, y down) is
        ``g / (2·v²·cos²θ·ppu)``, so ``ppu = g / (2·v²·cos²θ·c2)`` with the model's own speed,
        gravity and the launch direction of the release point. The new ``scale_units`` is kept
        when within :data:`CALIBRATION_BAND` of the old; ``px_per_unit`` is then cleared."""
        pts = np.asarray([tuple(p)[:2] for p in trail], dtype=np.float64).reshape(-1, 2)
        if len(pts) < 3 or np.ptp(pts[:, 0]) <= 0:
            raise LaunchError(f"expected at least 3 trail points at distinct x, got {len(pts)}")
        c2 = float(np.polyfit(pts[:, 0], pts[:, 1], 2)[0])
        if not c2 > 0:
            return self
        vx = self.speed * math.cos(math.radians(self.release_angle(sling, release)))
        ppu = self.gravity / (2.0 * vx * vx * c2)
        _, _, w, h = check_sling(sling)
        new = (w + h) / ppu
        lo, hi = CALIBRATION_BAND
        if not lo <= new / self.scale_units <= hi:
            return self
        return replace(self, scale_units=new, px_per_unit=None)


# ----------------------------------------------------------- the organisers' planner
def _org_reference(sling: Sequence[float]) -> tuple[int, int]:
    x, y, w, _ = check_sling(sling)
    return int(x + ORG_X_OFFSET * w), int(y + ORG_Y_OFFSET * w)


def organisers_release_points(sling: Sequence[float],
                              target: Sequence[float]) -> list[tuple[int, int]]:
    """The organisers' Science Birds planner (``estimate_launch_point``): the low then the
    high release point for ``target`` (px), [] when it finds none. Its rules: reference point
    ``(int)(x + 0.45·w), (int)(y + 0.35·w)``, g = 0.48·9.81/2.7·s and v = 9.5/2.7·s px (s = w + h)
    per second, the two angles from the textbook formula for cos θ, plus the ad-hoc terms
    ``d·0.0001`` (low) and ``d·0.00005`` (high) with d the target distance in px, and the release
    point 5 sling heights away, truncated."""
    _, _, _, h = check_sling(sling)
    s = float(sling[2] + sling[3])
    rx, ry = _org_reference(sling)
    x, y = float(target[0]) - rx, -(float(target[1]) - ry)
    g = 0.48 * 9.81 / ORG_SCALE * s
    v = ORG_VELOCITY * s
    disc = v**4 - g * g * x * x - 2 * y * g * v * v
    if disc < 0 or (x == 0 and y == 0):
        return []
    base = x * x * v * v - x * x * y * g
    den = 2 * v * v * (x * x + y * y)
    dist = math.hypot(x, y)
    out = []
    for sign, patch in ((1.0, 0.0001), (-1.0, 0.00005)):
        c = (base + sign * x * x * math.sqrt(disc)) / den
        if not 0.0 <= c <= 1.0:
            continue
        theta = math.acos(math.sqrt(c)) + dist * patch
        m = ORG_RELEASE_PULL * h
        out.append((int(rx - m * math.cos(theta)), int(ry + m * math.sin(theta))))
    return out


def organisers_tap_ms(sling: Sequence[float], release: Sequence[float],
                      target: Sequence[float], tap_percent: float) -> int:
    """The organisers' ``get_tap_time`` (0 % → 0): the tap point at p % of the way from the
    sling box's left edge, timed with their parabola and their 815 ms time unit."""
    if tap_percent == 0:
        return 0
    x = check_sling(sling)[0]
    s = float(sling[2] + sling[3])
    rx, ry = _org_reference(sling)
    tap_x = int((float(target[0]) - x) * (float(tap_percent) / 100.0) + x)
    theta = math.atan2(float(release[1]) - ry, rx - float(release[0]))
    ux = ORG_VELOCITY * math.cos(theta)
    d = (tap_x - rx + s * 0.4 * math.cos(theta)) / s
    if ux == 0:
        raise LaunchError(f"expected a release point that flies forward, got {tuple(release)}")
    return int(d / ux * ORG_TIME_UNIT_MS)
