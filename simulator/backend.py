"""The simulated game behind the AIBirds protocol: a :class:`protocol.backend.GameBackend`.

``SimulatorBackend(levels, width=840, height=480)`` plays a list of
:class:`simulator.levels.Level` in :class:`simulator.world.World` physics, shows
:func:`simulator.render.render` screenshots (always fully zoomed out) and answers every
original AIBirds message and the Science Birds ones (2 speed, 15, 53, 61–65 with the GeoJSON
ground truth of :mod:`simulator.groundtruth`).

* Shots follow :mod:`simulator.launch` (the AIBirds trajectory model on the rendered sling
  box; a drag that starts more than 40 px from the bird launches nothing but still answers
  True, as the game does).
* A safe shot returns once the world is stable (simulated time: the wall clock is never read);
  a fast shot returns at once and the world is run to stability lazily, at the next request.
  Identical results at any simulation speed (the speed setting is accepted and recorded only).
* WON when no pig is left, LOST when no bird is left and pigs remain; the level's score is
  the world's (pig 5000, block 500, bird hits, 10 000 per unused bird once won). ``my_scores``
  keeps each level's best.
* Screens: while the level is won or lost the screenshot is the level dimmed (the game's end
  panel), so vision reports no usable scene.

Coordinates are screen pixels, y down.
"""

from __future__ import annotations

import inspect
import logging
import math
from collections.abc import Callable, Sequence

import numpy as np

from game.camera import Camera
from protocol.backend import GameBackend, Shot
from protocol.gamestate import GameState
from simulator.launch import Launch, plan_launch
from simulator.view import SceneView, camera_for, view_of

log = logging.getLogger(__name__)

#: Simulated seconds a level is given to settle after loading / a shot to come to rest.
SETTLE_LIMIT_S = 20.0
SHOT_LIMIT_S = 30.0


class SimulatorError(RuntimeError):
    """The simulator backend was asked for something impossible (no levels at all)."""


class SimulatorBackend(GameBackend):
    """A simulated Science Birds game over ``levels`` (see the module docstring).

    ``levels``: :class:`simulator.levels.Level` objects (or paths, read with
    :func:`simulator.levels.load_levels`); ``width`` × ``height`` the screenshot size;
    ``params`` optional :class:`simulator.params.PhysicsParams`; ``noise_seed`` seeds the
    noisy ground truth (deterministic per backend).
    """

    def __init__(self, levels: Sequence, width: int = 840, height: int = 480,
                 params: object | None = None, noise_seed: int = 0):
        from simulator.levels import Level, load_levels

        items = list(levels)
        if items and not all(isinstance(x, Level) for x in items):
            items = [x if isinstance(x, Level) else load_levels(x)[0] for x in items]
        if not items:
            raise SimulatorError("expected at least one level, got none")
        if width < 16 or height < 16:
            raise SimulatorError(f"expected a screenshot size of at least 16×16, got "
                                 f"{width}×{height}")
        self.levels = items
        self.width, self.height = int(width), int(height)
        self.params = params
        self.speed = 1
        self._rng = np.random.default_rng(noise_seed)
        self._best = [0] * len(items)
        self._index = 0
        self._world = None
        self._pending = False          # a fast shot still to be simulated
        self._shots = 0
        self.last_launch: Launch | None = None
        self.load_level(1)

    # ------------------------------------------------------------------ helpers
    @property
    def world(self):
        """The current :class:`simulator.world.World`, run to rest if a fast shot is pending."""
        self._settle()
        return self._world

    def camera(self) -> Camera:
        """The zoomed-out camera of the current level at this backend's screen size."""
        return camera_for(self.levels[self._index], self.width, self.height)

    def view(self) -> SceneView:
        """What the camera shows now (:class:`simulator.view.SceneView`)."""
        return view_of(self.world, self.width, self.height)

    def sling_box(self) -> tuple[int, int, int, int]:
        """The rendered sling box (x, y, w, h), screen px."""
        from game.camera import sling_box

        return sling_box(self.camera(), self.levels[self._index].slingshot)

    def _settle(self) -> None:
        if self._pending:
            self._pending = False
            self._world.run_until_stable(SHOT_LIMIT_S)
            self._record()

    def _record(self) -> None:
        w = self._world
        if w.outcome == "won":
            self._best[self._index] = max(self._best[self._index], int(w.score))

    # -------------------------------------------------------------- observation
    def screenshot(self) -> np.ndarray:
        from simulator.render import render

        image = render(self.world, self.width, self.height)
        if self.state() in (GameState.WON, GameState.LOST):
            image = (image.astype(np.uint16) * 2 // 5).astype(np.uint8)
        return image

    def state(self) -> GameState:
        outcome = self.world.outcome
        if outcome == "won":
            return GameState.WON
        if outcome == "lost":
            return GameState.LOST
        return GameState.PLAYING

    def ground_truth(self, noisy: bool = False) -> str:
        from simulator.groundtruth import ground_truth_json

        return ground_truth_json(self.view(), self._rng if noisy else None)

    # ------------------------------------------------------------------ actions
    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        """Make one shot; False when the level is not being played (won, lost, no bird)."""
        self._settle()
        world = self._world
        if world.outcome != "playing" or not world.birds_waiting:
            return False
        if not world.is_stable():
            world.run_until_stable(SHOT_LIMIT_S)
        launch = plan_launch(shot, self.sling_box(), self.camera())
        if launch is None:
            log.info("shot %s: the drag does not start on the bird; nothing launched", shot)
            return True
        self._launch(launch)
        self._shots += 1
        if fast:
            self._pending = True
        else:
            world.run_until_stable(SHOT_LIMIT_S)
            self._record()
        return True

    def _launch(self, launch: Launch) -> None:
        from simulator.world import WorldError

        self.last_launch = launch
        try:
            launch_bird(self._world, launch)
        except WorldError as exc:  # a world refusing the launch is logged, not a crash
            log.warning("the world refused the launch: %s", exc)

    def play_angle(self, launch_angle_deg: float, tap_ms: int = 0,
                   frame_every_s: float | None = None,
                   on_frame: Callable[[np.ndarray], None] | None = None) -> dict:
        """Shoot with the AIBirds model's release point for ``launch_angle_deg`` (degrees, the
        drag direction) and tap ``tap_ms``; run to rest, calling ``on_frame`` with a screenshot
        every ``frame_every_s`` simulated seconds. Returns the outcome as a dict."""
        from game.launch.aibirds2014 import reference_point, release_point
        from simulator.render import render

        self._settle()
        box = self.sling_box()
        fx, fy = (int(v) for v in reference_point(box))
        rx, ry = release_point(box, launch_angle_deg)
        world = self._world
        before = (world.pigs_left, world.score, world.time)
        ok = self.shoot(Shot(fx, fy, rx - fx, ry - fy, 0, int(tap_ms)), fast=True)
        self._pending = False
        if ok and self.last_launch is not None:
            step_every = None
            if frame_every_s and on_frame is not None:
                step_every = max(1, int(round(frame_every_s / world.params.dt)))
            start = world.time
            while world.time - start < SHOT_LIMIT_S:
                world.step(step_every or 1)
                if step_every:
                    on_frame(render(world, self.width, self.height))
                if world.is_stable():
                    break
            self._record()
        launch = self.last_launch
        return {
            "launch_angle_deg": launch_angle_deg,
            "tap_ms": int(tap_ms),
            "release": [rx, ry],
            "launched": bool(ok and launch is not None),
            "actual_angle_deg": None if launch is None else round(launch.actual_angle_deg, 4),
            "velocity": None if launch is None else [round(v, 4) for v in launch.velocity],
            "gravity": None if launch is None else round(launch.gravity, 4),
            "state": self.state().name,
            "pigs_before": before[0],
            "pigs_left": world.pigs_left,
            "score": int(world.score),
            "shot_score": int(world.score) - int(before[1]),
            "sim_seconds": round(world.time - before[2], 3),
            "events": [[e.time, e.what, e.kind, e.type, e.points] for e in world.last_events],
        }

    def set_simulation_speed(self, speed: int) -> bool:
        if not 0 <= speed <= 50:
            return False
        self.speed = int(speed)  # results never depend on it: simulated time only
        return True

    # ------------------------------------------------------------------- levels
    def number_of_levels(self) -> int:
        return len(self.levels)

    def current_level(self) -> int:
        return self._index + 1

    def load_level(self, level: int) -> bool:
        from simulator.world import World

        if level == 0:
            level = self._index + 1
        if not 1 <= level <= len(self.levels):
            return False
        self._index = level - 1
        world = World(self.levels[self._index]) if self.params is None else World(
            self.levels[self._index], self.params)
        settle(world)
        self._world = world
        self._pending = False
        self.last_launch = None
        return True

    def load_next_available_level(self) -> int:
        """The next level not yet won after the current one (wrapping round), else the next."""
        n = len(self.levels)
        for k in range(1, n + 1):
            cand = (self._index + k) % n
            if self._best[cand] == 0:
                self.load_level(cand + 1)
                return cand + 1
        nxt = (self._index + 1) % n + 1
        self.load_level(nxt)
        return nxt

    # ------------------------------------------------------------------- scores
    def my_scores(self) -> list[int]:
        self._settle()
        return list(self._best)

    def current_level_score(self) -> int:
        return int(self.world.score)

    def close(self) -> None:
        """Nothing to release: the world lives in this process."""


def launch_bird(world, launch: Launch) -> None:
    """Launch the world's next bird as ``launch`` says, from the exact reference point.

    The scene has been run to rest (or to the shot limit) before: a scene that never comes to
    rest is launched into all the same, as the game does.
    """
    params = inspect.signature(world.launch).parameters
    extra: dict = {}
    if "origin" in params:
        extra["origin"] = launch.origin
    if "require_stable" in params:
        extra["require_stable"] = False
    world.launch(launch.velocity, launch.gravity, launch.tap_after_s, **extra)


def settle(world) -> float:
    """Run a freshly loaded world past its invulnerable start (nothing takes damage during
    the first ``params.invulnerable_seconds``, 2 s) and until it rests, as the game has done by
    the time an agent can shoot; returns the simulated seconds run."""
    start = world.time
    grace = float(getattr(world.params, "invulnerable_seconds", 2.0)) + 0.1
    steps = int(math.ceil(max(0.0, grace - world.time) / world.params.dt))
    if steps:
        world.step(steps)
    world.run_until_stable(SETTLE_LIMIT_S)
    return world.time - start


def launch_angle_of(shot: Shot, box: tuple[int, int, int, int]) -> float:
    """The launch angle (degrees CCW, y up) a shot's release point makes with the sling's
    reference point."""
    from game.launch.aibirds2014 import reference_point

    rx, ry = reference_point(box)
    relx, rely = shot.release if shot.release is not None else (shot.dx, shot.dy)
    return math.degrees(math.atan2(rely - ry, rx - relx))
