"""Verify a level by brute force: shoot every launch angle of a range and record what kills.

For each launch angle (degrees CCW from +x, y up: the drag direction, turned into a release
point by the chosen launch model's ``release_point``) a fresh world is loaded and settled as the
backend does, one bird is launched, and the world runs until the level is won or the scene
rests. A kill is *direct* when the first pig dies no later than two steps after the bird first
leaves its free parabola (the recorded flight is compared with the exact free flight of the
integrator, ``p0 + v0·t + g·t²/2`` at the fixed-step times), i.e. nothing was touched before the
pig: a behind-the-corner level must have kills and no direct ones.

>>> from simulator.levels import parse_level
>>> level = parse_level('''<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
... <Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
... <Pig type="BasicSmall" x="3" y="-3.265" /></GameObjects></Level>''')
>>> r = shoot_angle(level, 6.1, model="aibirds2014")
>>> r.won, r.direct
(True, True)
>>> merge_ranges([1.0, 1.1, 1.2, 2.0], 0.1)
[(1.0, 1.2), (2.0, 2.0)]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np

from game.camera import sling_box
from game.launch.aibirds2014 import reference_point
from game.launch.base import LaunchModel
from game.launch.sciencebirds import ScienceBirds
from protocol.backend import Shot
from simulator.backend import launch_bird, settle
from simulator.launch import plan_launch, resolve_model
from simulator.levels import Level
from simulator.params import PhysicsParams
from simulator.view import camera_for
from simulator.world import World

#: A kill this soon (s) after the first deviation from the free parabola still counts direct.
DIRECT_SLACK_S = 0.041
#: Deviation (world units) from the free parabola that means a contact.
CONTACT_TOLERANCE = 1e-3


@dataclass(frozen=True)
class AngleResult:
    """One shot of a sweep: ``angle`` degrees; ``won`` the level; ``kills`` pigs killed;
    ``first_kill_s`` / ``contact_s`` seconds after launch (None / inf when none); ``direct``
    the first kill came before any contact; ``score`` the world's score after the shot."""

    angle: float
    won: bool
    kills: int
    first_kill_s: float | None
    contact_s: float
    direct: bool
    score: int


def shoot_angle(level: Level, angle_deg: float, tap_ms: int = 0, width: int = 840,
                height: int = 480, limit_s: float = 12.0,
                model: str | LaunchModel | None = None,
                params: PhysicsParams | None = None) -> AngleResult:
    """Load ``level`` fresh, settle it and shoot its first bird at ``angle_deg`` with the
    launch model ``model`` (default: the simulator's)."""
    chosen = resolve_model(model)
    world = World(level, params)
    if isinstance(chosen, ScienceBirds):
        chosen = replace(chosen, dt=world.params.dt)
    settle(world)
    cam = camera_for(level, width, height)
    box = sling_box(cam, level.slingshot)
    fx, fy = (int(v) for v in reference_point(box))
    rx, ry = chosen.release_point(box, angle_deg)
    launch = plan_launch(Shot(fx, fy, rx - fx, ry - fy, 0, tap_ms), box, cam, chosen,
                         level.slingshot)
    if launch is None:
        raise ValueError(f"angle {angle_deg}: the model's release point launched nothing")
    launch_bird(world, launch)
    t0 = world.time
    while world.time - t0 < limit_s:
        world.step(1)
        if world.outcome == "won" or world.is_stable():
            break
    traj = np.asarray(world.trajectory, dtype=np.float64).reshape(-1, 2)
    dt = world.params.dt
    n = np.arange(len(traj))
    p0 = np.asarray(traj[0]) if len(traj) else np.zeros(2)
    v0 = np.asarray(launch.velocity)
    free = p0 + np.outer(n * dt, v0) + np.outer(dt * dt * n * n / 2, [0.0, -launch.gravity])
    off = np.nonzero(np.hypot(*(traj - free).T) > CONTACT_TOLERANCE)[0]
    contact = float(off[0] * dt) if len(off) else math.inf
    kills = [e.time - t0 for e in world.last_events if e.what == "killed"]
    first = min(kills) if kills else None
    return AngleResult(
        angle=float(angle_deg), won=world.outcome == "won", kills=len(kills),
        first_kill_s=None if first is None else round(first, 4), contact_s=contact,
        direct=first is not None and first <= contact + DIRECT_SLACK_S, score=int(world.score),
    )


def merge_ranges(angles: Iterable[float], step: float) -> list[tuple[float, float]]:
    """Merge sorted angles spaced ``step`` apart into (lo, hi) ranges."""
    out: list[list[float]] = []
    for a in sorted(angles):
        if out and a - out[-1][1] <= step * 1.5:
            out[-1][1] = a
        else:
            out.append([a, a])
    return [(round(lo, 3), round(hi, 3)) for lo, hi in out]


def sweep(level: Level, lo: float, hi: float, step: float = 0.1,
          bird: str | None = "BirdRed", model: str | LaunchModel | None = None,
          width: int = 840, height: int = 480,
          on_shot: Callable[[AngleResult], None] | None = None) -> dict:
    """Shoot every angle lo, lo+step, … hi; ``bird`` replaces the level's birds (None keeps
    them); ``on_shot`` is called after each shot (a progress bar). Returns {"won": ranges,
    "direct": ranges, "shots": n, "results": [AngleResult]}."""
    if step <= 0 or hi < lo:
        raise ValueError(f"expected lo <= hi and step > 0, got {lo}, {hi}, {step}")
    if bird is not None:
        level = replace(level, birds=(bird,) * len(level.birds))
    n = int(round((hi - lo) / step)) + 1
    results = []
    for i in range(n):
        results.append(shoot_angle(level, round(lo + i * step, 6), width=width, height=height,
                                   model=model))
        if on_shot is not None:
            on_shot(results[-1])
    return {
        "won": merge_ranges([r.angle for r in results if r.won], step),
        "direct": merge_ranges([r.angle for r in results if r.direct], step),
        "shots": n,
        "results": results,
    }
