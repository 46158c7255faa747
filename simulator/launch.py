"""From a protocol shot to the bird's initial state, under a chosen launch model.

A shot is (focus point, release offset, tap time) in screen px (y down). The simulator launches
the bird the way the chosen game would (:mod:`game.launch`), so an agent aiming with that
game's model hits where it aims:

* ``sciencebirds`` — the game's own code (:mod:`game.launch.sciencebirds`): the drag runs from
  the bird's rest point (the level's ``Slingshot + (−0.15, 0.8)``, exact world units) to the
  world point of the release pixel, clamped to 1 unit; the bird leaves from the clamped drag
  point at 10 u/s opposite the drag under 4.709 u/s², integrated like Unity's 0.02 s step.
* ``aibirds2014`` — the organisers' 2014 model on the rendered sling box
  (:mod:`game.launch.aibirds2014`): launch angle θ of the release point from the box's
  reference point, flight direction ``launch_to_actual(θ)``, speed the table speed at that
  actual angle (model units: one unit = s = w + h px, gravity 1, one time unit = 815 ms, so
  ``v_world = v·s/ppu/0.815`` u/s and ``g_world = s/ppu/0.815²`` u/s²). The bird starts at the
  reference point, which the model's tap clock reaches a stretch (0.4·s) after the release. A
  pull shorter than a full stretch (0.4·s) launches proportionally slower.

For both: the drag must start on the bird — the focus point within :data:`FOCUS_TOLERANCE_PX`
of the sling's reference point — else nothing is launched (the game answers 1 all the same);
the Science Birds 4-int form gives no focus point (the game supplies the bird's own). The tap
fires ``t2`` ms after the release on the simulated clock; ``t1`` ms pass before the release.

:data:`DEFAULT_LAUNCH_MODEL` is the simulator's default model: ``sciencebirds``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from game.camera import BIRD_REST_OFFSET, Camera
from game.launch import MODEL_NAMES, get_model
from game.launch.aibirds2014 import STRETCH, AIBirds2014, reference_point, scene_scale
from game.launch.base import LaunchError, LaunchModel
from game.launch.sciencebirds import ScienceBirds, launch_state
from protocol.backend import Shot

#: The launch model the simulator flies birds with unless told otherwise: Science Birds', the
#: game the simulator is (issue 11); "aibirds2014" (``--launch-model aibirds2014``) flies the
#: 2014 Chrome game's model instead.
DEFAULT_LAUNCH_MODEL = "sciencebirds"
#: The drag must start this close (px) to the sling's reference point.
FOCUS_TOLERANCE_PX = 40.0
#: A full stretch of the 2014 model, in units of the scene scale s (its stretch term).
FULL_STRETCH = STRETCH


@dataclass(frozen=True)
class Launch:
    """The bird's initial state for one shot.

    ``model`` the launch model's name; ``origin_px`` where the bird starts (screen px, y down);
    ``launch_angle_deg`` the drag direction and ``actual_angle_deg`` the flight direction (CCW
    from +x, y up); ``pull`` the pull as a fraction of a full one (≤ 1); ``origin`` (x, y) world
    units, ``velocity`` (vx, vy) units/s and ``gravity`` units/s² (positive, pointing down) in
    the world frame (y up); ``tap_after_s`` the simulated seconds from the launch to the tap, or
    None for no tap; ``delay_s`` the simulated seconds from the shot to the release (t1).
    """

    model: str
    origin_px: tuple[float, float]
    launch_angle_deg: float
    actual_angle_deg: float
    pull: float
    origin: tuple[float, float]
    velocity: tuple[float, float]
    gravity: float
    tap_after_s: float | None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in MODEL_NAMES:
            raise ValueError(f"expected a model in {MODEL_NAMES}, got {self.model!r}")
        speed = math.hypot(*self.velocity)
        if not (speed > 0 and self.gravity > 0 and 0 < self.pull <= 1 and self.delay_s >= 0):
            raise ValueError(
                f"expected speed, gravity > 0, 0 < pull <= 1 and delay >= 0, got {speed}, "
                f"{self.gravity}, {self.pull}, {self.delay_s}"
            )

    @property
    def speed(self) -> float:
        """Launch speed, world units per second."""
        return math.hypot(*self.velocity)


def resolve_model(model: str | LaunchModel | None) -> LaunchModel:
    """A launch model from a name, a model, or None (:data:`DEFAULT_LAUNCH_MODEL`)."""
    if model is None:
        return get_model(DEFAULT_LAUNCH_MODEL)
    if isinstance(model, LaunchModel):
        return model
    return get_model(str(model))


def focus_ok(shot: Shot, sling: Sequence[int]) -> bool:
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


def release_of(shot: Shot, sling: Sequence[int]) -> tuple[float, float]:
    """The absolute release point (screen px) of a shot; the 4-int form gives it directly."""
    if shot.fx is None or shot.fy is None:
        return float(shot.dx), float(shot.dy)
    return float(shot.fx + shot.dx), float(shot.fy + shot.dy)


def plan_launch(shot: Shot, sling: Sequence[int], camera: Camera,
                model: str | LaunchModel | None = None,
                slingshot: Sequence[float] | None = None) -> Launch | None:
    """The launch a shot makes from the sling box ``sling`` (screen px), or None when nothing
    is launched (the drag misses the bird, or the release point is the reference point).

    ``slingshot`` is the level's Slingshot position (world units), from which the Science Birds
    model takes the bird's exact rest point (default: the world point of the box's reference
    point).

    >>> cam = Camera()
    >>> box = (183, 332, 18, 64)
    >>> launch = plan_launch(Shot(192, 343, -820, 0), box, cam, "aibirds2014")
    >>> round(launch.launch_angle_deg, 3), round(launch.actual_angle_deg, 3), launch.pull
    (0.0, -1.432, 1.0)
    >>> [round(v, 3) for v in launch.velocity], round(launch.gravity, 3)
    ([10.47, -0.262], 4.409)
    >>> round(plan_launch(Shot(192, 343, -16, 0), box, cam, "aibirds2014").pull, 3)
    0.488
    >>> sb = plan_launch(Shot(192, 343, -820, 0), box, cam, "sciencebirds", (-8.0, -2.5))
    >>> [round(v, 3) for v in sb.velocity], round(sb.gravity, 4), [round(v, 3) for v in sb.origin]
    ([10.0, -0.054], 4.7088, [-9.15, -1.699])
    >>> plan_launch(Shot(300, 343, -820, 0), box, cam) is None
    True
    """
    if not focus_ok(shot, sling):
        return None
    chosen = resolve_model(model)
    release = release_of(shot, sling)
    delay = shot.t1 / 1000.0
    try:
        if isinstance(chosen, ScienceBirds):
            return _science_birds(chosen, shot, sling, camera, release, slingshot, delay)
        if isinstance(chosen, AIBirds2014):
            return _aibirds2014(chosen, shot, sling, camera, release, delay)
    except LaunchError:
        return None   # a zero-length drag: nothing is launched
    raise LaunchError(f"the simulator cannot fly the launch model {chosen.name!r}")


def _science_birds(model: ScienceBirds, shot: Shot, sling: Sequence[int], camera: Camera,
                   release: tuple[float, float], slingshot: Sequence[float] | None,
                   delay: float) -> Launch:
    if slingshot is None:
        rest = tuple(camera.to_world([model.reference_point(sling)])[0])
    else:
        rest = (float(slingshot[0]) + BIRD_REST_OFFSET[0],
                float(slingshot[1]) + BIRD_REST_OFFSET[1])
    drag = camera.to_world([release])[0]
    start, velocity = launch_state(rest, drag, speed=model.speed, gravity=model.gravity,
                                   radius=model.radius, dt=model.dt)
    pull = min(1.0, math.hypot(start[0] - rest[0], start[1] - rest[1]) / model.radius)
    origin_px = camera.to_screen([start])[0]
    return Launch(
        model=model.name, origin_px=(float(origin_px[0]), float(origin_px[1])),
        launch_angle_deg=math.degrees(math.atan2(rest[1] - start[1], rest[0] - start[0])),
        actual_angle_deg=math.degrees(math.atan2(velocity[1], velocity[0])), pull=pull,
        origin=start, velocity=velocity, gravity=model.gravity,
        tap_after_s=shot.t2 / 1000.0 if shot.t2 > 0 else None, delay_s=delay)


def _aibirds2014(model: AIBirds2014, shot: Shot, sling: Sequence[int], camera: Camera,
                 release: tuple[float, float], delay: float) -> Launch:
    rx, ry = reference_point(sling)
    pull_px = math.hypot(release[0] - rx, release[1] - ry)
    if pull_px < 1.0:
        raise LaunchError("the release point is the reference point")
    s = scene_scale(sling)
    flight = model.fly(sling, release)
    pull = min(1.0, pull_px / (FULL_STRETCH * s))
    ppu = camera.ppu
    vx, vy = flight.velocity_px_s
    origin = camera.to_world([[rx, ry]])[0]
    tap = None
    if shot.t2 > 0:
        # the model's tap clock starts at the release, a stretch (0.4·s) behind the origin
        tap = max(0.0, (shot.t2 - flight.origin_ms) / 1000.0)
    return Launch(
        model=model.name, origin_px=(rx, ry), launch_angle_deg=flight.launch_angle_deg,
        actual_angle_deg=flight.actual_angle_deg, pull=pull,
        origin=(float(origin[0]), float(origin[1])),
        velocity=(vx * pull / ppu, vy * pull / ppu), gravity=flight.gravity_px_s2 / ppu,
        tap_after_s=tap, delay_s=delay)
