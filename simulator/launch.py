"""From a protocol shot to the bird's initial state: the AIBirds launch model in world units.

A shot is (focus point, release offset, tap time) in screen px (y down). The simulator makes the
bird fly the parabola the AIBirds trajectory model (``game.launch.aibirds2014``;
../shared/trajectory.md) predicts for the rendered sling box, so an agent that aims with the
real game's model hits where it aims:

* The drag must start on the bird: the focus point must lie within :data:`FOCUS_TOLERANCE_PX`
  of the sling's reference point, else nothing is launched (the game answers 1 all the same).
  The Science Birds 4-int form gives no focus point; the sling's own reference point is used.
* Launch angle θ = atan2(rel.y − ref.y, ref.x − rel.x) (degrees CCW, y up) of the absolute
  release point ``rel``; the flight direction is ``launch_to_actual(θ)`` and the speed
  ``launch_speed(θ)`` (model units: one unit = s = w + h px of the sling box, gravity 1, one time
  unit = 815 ms).
* Pull clamp: a pull ``|rel − ref|`` shorter than the full stretch :data:`FULL_STRETCH` · s
  launches proportionally slower (as a short drag does in the game); longer pulls are clamped.
  The full stretch is the model's own stretch term (0.4 · s, the bird's start behind the
  reference point in the tap-time formula).
* The bird starts at the reference point. The model's tap clock starts at the release, 0.4 · s
  behind it, so the tap fires ``t2 − 0.4/v · 815`` ms after the bird passes the reference point.
* World units: ``ppu`` px per unit (camera), so v_world = v·s/ppu/0.815 units/s and
  g_world = s/ppu/0.815² units/s² (y up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from game.camera import Camera
from game.launch.aibirds2014 import (
    DEFAULT_SCALE_FACTOR,
    STRETCH,
    TIME_UNIT_MS,
    launch_speed,
    launch_to_actual,
    reference_point,
    scene_scale,
)
from protocol.backend import Shot

#: The drag must start this close (px) to the sling's reference point.
FOCUS_TOLERANCE_PX = 40.0
#: A full stretch, in units of the scene scale s (the model's stretch term).
FULL_STRETCH = STRETCH
#: Seconds per model time unit.
TIME_UNIT_S = TIME_UNIT_MS / 1000.0


@dataclass(frozen=True)
class Launch:
    """The bird's initial state for one shot.

    ``origin_px`` the reference point (screen px, y down); ``launch_angle_deg`` the drag
    direction and ``actual_angle_deg`` the flight direction (CCW from +x, y up);
    ``speed_model`` model units per time unit after the pull clamp; ``pull`` the pull as a
    fraction of a full stretch (≤ 1); ``origin`` (x, y) world units, ``velocity`` (vx, vy) units/s
    and ``gravity`` units/s² (positive, pointing down) in the world frame (y up); ``tap_after_s``
    the simulated seconds from the launch to the tap, or None for no tap.
    """

    origin_px: tuple[float, float]
    launch_angle_deg: float
    actual_angle_deg: float
    speed_model: float
    pull: float
    origin: tuple[float, float]
    velocity: tuple[float, float]
    gravity: float
    tap_after_s: float | None

    def __post_init__(self) -> None:
        if not (self.speed_model > 0 and self.gravity > 0 and 0 < self.pull <= 1):
            raise ValueError(
                f"expected speed, gravity > 0 and 0 < pull <= 1, got {self.speed_model}, "
                f"{self.gravity}, {self.pull}"
            )


def focus_ok(shot: Shot, sling: tuple[int, int, int, int]) -> bool:
    """Whether the drag of ``shot`` starts on the bird (its focus point within 40 px of the
    sling's reference point; the 4-int form always does).

    >>> focus_ok(Shot(192, 343, -100, 30), (183, 332, 18, 64))
    True
    >>> focus_ok(Shot(250, 343, -100, 30), (183, 332, 18, 64))
    False
    """
    if shot.fx is None or shot.fy is None:
        return True
    rx, ry = reference_point(sling)
    return math.hypot(shot.fx - rx, shot.fy - ry) <= FOCUS_TOLERANCE_PX


def plan_launch(shot: Shot, sling: tuple[int, int, int, int], camera: Camera,
                scale_factor: float = DEFAULT_SCALE_FACTOR) -> Launch | None:
    """The launch a shot makes from the sling box ``sling`` (screen px), or None when nothing
    is launched (the drag misses the bird, or the release point is the reference point).

    >>> cam = Camera()
    >>> box = (183, 332, 18, 64)
    >>> launch = plan_launch(Shot(192, 343, -820, 0), box, cam)
    >>> round(launch.launch_angle_deg, 3), round(launch.actual_angle_deg, 3), launch.pull
    (0.0, -1.432, 1.0)
    >>> [round(v, 3) for v in launch.velocity], round(launch.gravity, 3)
    ([10.47, -0.262], 4.409)
    >>> round(plan_launch(Shot(192, 343, -16, 0), box, cam).pull, 3)
    0.488
    >>> plan_launch(Shot(300, 343, -820, 0), box, cam) is None
    True
    """
    if not focus_ok(shot, sling):
        return None
    rx, ry = reference_point(sling)
    if shot.fx is None or shot.fy is None:
        relx, rely = float(shot.dx), float(shot.dy)  # the 4-int form: absolute release point
    else:
        relx, rely = float(shot.fx + shot.dx), float(shot.fy + shot.dy)
    pull_px = math.hypot(relx - rx, rely - ry)
    if pull_px < 1.0:
        return None
    s = scene_scale(sling)
    launch_rad = math.atan2(rely - ry, rx - relx)
    actual_rad = launch_to_actual(launch_rad)
    pull = min(1.0, pull_px / (FULL_STRETCH * s))
    speed = launch_speed(launch_rad, scale_factor) * pull
    ppu = camera.ppu
    v_world = speed * s / ppu / TIME_UNIT_S
    g_world = s / ppu / TIME_UNIT_S**2
    origin = camera.to_world([[rx, ry]])[0]
    tap = None
    if shot.t2 > 0:
        # the model's tap clock starts at the release, a stretch (0.4·s) behind the origin
        stretch_s = FULL_STRETCH * pull / speed * TIME_UNIT_S
        tap = max(0.0, shot.t2 / 1000.0 - stretch_s)
    return Launch(
        origin_px=(rx, ry),
        launch_angle_deg=math.degrees(launch_rad),
        actual_angle_deg=math.degrees(actual_rad),
        speed_model=speed,
        pull=pull,
        origin=(float(origin[0]), float(origin[1])),
        velocity=(v_world * math.cos(actual_rad), v_world * math.sin(actual_rad)),
        gravity=g_world,
        tap_after_s=tap,
    )
