"""What every launch model speaks: the :class:`LaunchModel` interface, its :class:`Flight` and
its :class:`Aim`.

A launch model turns a shot (a release point on the screen) into a flight (forward) and a target
into release points and tap times (inverse), for one game. Two games, two models:
:mod:`game.launch.aibirds2014` (the Chrome game as the organisers' 2014 trajectory planner sees
it) and :mod:`game.launch.sciencebirds` (the Unity game's own launch code).

Frames and units
----------------
* **Screen**: pixels, x right, **y down**. A sling box is a tuple ``(x, y, w, h)`` (top-left
  corner, width, height), as vision and the ground truth report it.
* **Angles**: degrees counter-clockwise from +x in the y-up frame (``_rad``: radians). The
  *launch* angle is the drag direction (from the release point through the game's reference
  point); the *actual* angle is the bird's initial flight direction.
* **Time**: milliseconds after the release (when the mouse button goes up), the clock the
  protocol's tap time ``t2`` runs on.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

SlingBox = tuple[int, int, int, int]
Point = tuple[float, float]


class LaunchError(ValueError):
    """Bad input to a launch model (a degenerate sling box, too few trail points, a tap
    percentage outside 0–100…); the message says what was expected and what came."""


def check_sling(sling: Sequence[float]) -> SlingBox:
    """The sling box as four ints, or :class:`LaunchError` for anything else.

    >>> check_sling((179.0, 262, 18, 73))
    (179, 262, 18, 73)
    """
    try:
        x, y, w, h = (int(v) for v in sling)
    except (TypeError, ValueError) as exc:
        raise LaunchError(f"expected a sling box (x, y, w, h), got {sling!r}") from exc
    if w <= 0 or h <= 0:
        raise LaunchError(f"expected a sling box with w, h > 0, got {tuple(sling)!r}")
    return x, y, w, h


def check_percent(tap_percent: float) -> float:
    """A tap percentage in [0, 100] (0: no tap), else :class:`LaunchError`."""
    p = float(tap_percent)
    if not 0.0 <= p <= 100.0:
        raise LaunchError(f"expected a tap percentage in 0-100, got {tap_percent!r}")
    return p


@dataclass(frozen=True)
class Flight:
    """A drag-free parabola in screen pixels: what a launch model predicts for one shot.

    ``origin`` (screen px, y down) is where the parabola is anchored: the bird passes it
    ``origin_ms`` milliseconds after the release (the 2014 model: its reference point, a stretch
    after the release; Science Birds: the pulled-back bird itself, at the release, 0 ms).
    ``launch_angle_deg`` / ``actual_angle_deg`` as in the module docstring; ``speed_px`` px per
    time unit and ``gravity_px`` px per time unit² (pointing down the screen), one time unit =
    ``time_unit_ms`` ms (815 for the 2014 model, 1000 for Science Birds).

    >>> f = Flight((100.0, 300.0), 45.0, 45.0, 200.0, 100.0, time_unit_ms=1000.0)
    >>> round(f.y_at(300.0), 3), [round(v, 3) for v in f.apex()]
    (200.0, [300.0, 200.0])
    """

    origin: Point
    launch_angle_deg: float
    actual_angle_deg: float
    speed_px: float
    gravity_px: float
    time_unit_ms: float = 815.0
    origin_ms: float = 0.0

    def __post_init__(self) -> None:
        if not (self.speed_px > 0 and self.gravity_px > 0 and self.time_unit_ms > 0):
            raise LaunchError(
                f"expected speed, gravity and time unit > 0, got {self.speed_px}, "
                f"{self.gravity_px}, {self.time_unit_ms}"
            )

    @property
    def velocity_px_s(self) -> tuple[float, float]:
        """Initial velocity (vx, vy_up) in px/s, y up."""
        t = math.radians(self.actual_angle_deg)
        k = self.speed_px * 1000.0 / self.time_unit_ms
        return k * math.cos(t), k * math.sin(t)

    @property
    def gravity_px_s2(self) -> float:
        """Gravity in px/s² (positive, pointing down the screen)."""
        return self.gravity_px * (1000.0 / self.time_unit_ms) ** 2

    def y_at(self, x: np.ndarray | float) -> np.ndarray | float:
        """Screen y (px, y down) of the flight above screen x (px)."""
        t = math.radians(self.actual_angle_deg)
        dx = np.asarray(x, dtype=np.float64) - self.origin[0]
        ux = self.speed_px * math.cos(t)
        up = dx * math.tan(t) - self.gravity_px * dx * dx / (2.0 * ux * ux)
        out = self.origin[1] - up
        return float(out) if np.ndim(out) == 0 else out

    def position(self, t_ms: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Screen position (x, y) px at ``t_ms`` ms after the release."""
        t = (np.asarray(t_ms, dtype=np.float64) - self.origin_ms) / self.time_unit_ms
        a = math.radians(self.actual_angle_deg)
        x = self.origin[0] + self.speed_px * math.cos(a) * t
        y = self.origin[1] - (self.speed_px * math.sin(a) * t - 0.5 * self.gravity_px * t * t)
        return x, y

    def time_at_x(self, x: float) -> float:
        """Milliseconds after the release at which the bird is above screen x (px)."""
        ux = self.speed_px * math.cos(math.radians(self.actual_angle_deg))
        return self.origin_ms + (float(x) - self.origin[0]) / ux * self.time_unit_ms

    def apex(self) -> Point:
        """The highest point (x, y) px; the origin itself for a downward launch."""
        a = math.radians(self.actual_angle_deg)
        if a <= 0:
            return self.origin
        ux, uy = self.speed_px * math.cos(a), self.speed_px * math.sin(a)
        t = uy / self.gravity_px
        return (self.origin[0] + ux * t, self.origin[1] - 0.5 * uy * t)


@dataclass(frozen=True)
class Aim:
    """One solution of a model's inverse: ``label`` "low" or "high", ``release`` the absolute
    release point (screen px, y down, whole pixels as shot) and ``launch_angle_deg`` its angle
    (degrees CCW, y up) from the model's reference point."""

    label: str
    release: tuple[int, int]
    launch_angle_deg: float

    def __post_init__(self) -> None:
        if self.label not in ("low", "high"):
            raise LaunchError(f"expected the label 'low' or 'high', got {self.label!r}")


class LaunchModel(abc.ABC):
    """A game's launch model; implementations are frozen dataclasses (their calibrated
    parameters are fields, so :meth:`calibrate` returns a new model).

    Every method takes the sling box in screen px (y down); points are screen px.
    """

    #: The registry name (:data:`game.launch.MODEL_NAMES`).
    name: ClassVar[str]

    @abc.abstractmethod
    def reference_point(self, sling: Sequence[float]) -> Point:
        """The game's reference point for a sling box: the point a drag is measured from."""

    @abc.abstractmethod
    def release_point(self, sling: Sequence[float], launch_angle_deg: float) -> tuple[int, int]:
        """The whole-pixel release point this model's planner uses for a launch angle."""

    def release_angle(self, sling: Sequence[float], release: Sequence[float]) -> float:
        """Launch angle (degrees) of a release point: atan2(rel.y − ref.y, ref.x − rel.x)."""
        rx, ry = self.reference_point(sling)
        return math.degrees(math.atan2(float(release[1]) - ry, rx - float(release[0])))

    @abc.abstractmethod
    def fly(self, sling: Sequence[float], release: Sequence[float]) -> Flight:
        """Forward: the flight a release point makes."""

    @abc.abstractmethod
    def aim(self, sling: Sequence[float], target: Sequence[float]) -> list[Aim]:
        """Inverse: release points that hit ``target``, the low one first; [] if out of reach."""

    @abc.abstractmethod
    def tap_ms(self, sling: Sequence[float], release: Sequence[float],
               target: Sequence[float], tap_percent: float) -> int:
        """Tap time (ms after release) for a tap ``tap_percent`` % of the way from the sling to
        the target (0: no tap, 0 ms); percentages outside 0–100 raise :class:`LaunchError`."""

    def tap_ms_at_x(self, sling: Sequence[float], release: Sequence[float], x: float) -> int:
        """Tap time (ms after release, truncated) at which the bird is above screen x."""
        return int(self.fly(sling, release).time_at_x(x))

    @abc.abstractmethod
    def calibrate(self, trail: Sequence[Sequence[float]], sling: Sequence[float],
                  release: Sequence[float]) -> LaunchModel:
        """A model refitted to an observed trail (screen points of one flight of ``release``);
        ``self`` when the trail does not support a change."""

    def trail_error(self, trail: Sequence[Sequence[float]], sling: Sequence[float],
                    release: Sequence[float]) -> float:
        """RMS vertical distance (px) of the trail's points from this model's flight."""
        pts = np.asarray([tuple(p)[:2] for p in trail], dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            raise LaunchError("expected at least one trail point (x, y), got none")
        flight = self.fly(sling, release)
        dy = np.asarray(flight.y_at(pts[:, 0])) - pts[:, 1]
        return float(np.sqrt(np.mean(dy * dy)))
