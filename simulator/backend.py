"""The simulated game behind the AIBirds protocol: a :class:`protocol.backend.GameBackend`.

``SimulatorBackend(levels, width=840, height=480, launch_model=None)`` plays a list of
:class:`simulator.levels.Level` in :class:`simulator.world.World` physics, shows
:func:`simulator.render.render` screenshots (fully zoomed out) and answers every original
AIBirds message and the Science Birds ones (2 speed, 15, 53, 61–65 with the GeoJSON ground
truth of :mod:`simulator.groundtruth`).

* Shots follow :mod:`simulator.launch` under the chosen launch model (``launch_model``: a name
  of :data:`game.launch.MODEL_NAMES` or a :class:`game.launch.LaunchModel`; default
  :data:`simulator.launch.DEFAULT_LAUNCH_MODEL`). A drag that starts more than 40 px from the
  bird launches nothing but still answers True, as the game does. ``t1`` ms of simulated time
  pass before the release.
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

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from game.camera import Camera, sling_box
from game.launch.aibirds2014 import reference_point
from game.launch.base import LaunchModel
from game.launch.sciencebirds import ScienceBirds
from protocol.backend import GameBackend, Shot
from protocol.gamestate import GameState
from simulator.groundtruth import Labels, ground_truth_json
from simulator.launch import Launch, plan_launch, resolve_model
from simulator.levels import Level, load_levels
from simulator.params import PhysicsParams
from simulator.perturb import Perturbation, apply_launch, apply_params, served
from simulator.render import render
from simulator.view import SceneView, camera_for, view_of
from simulator.world import World, WorldError

log = logging.getLogger(__name__)

#: Simulated seconds a level is given to settle after loading / a shot to come to rest.
SETTLE_LIMIT_S = 20.0
SHOT_LIMIT_S = 30.0
#: The longest release delay (t1) honoured, simulated seconds.
MAX_DELAY_S = 10.0


class SimulatorError(RuntimeError):
    """The simulator backend was asked for something impossible (no levels at all)."""


class SimulatorBackend(GameBackend):
    """A simulated Science Birds game over ``levels`` (see the module docstring).

    ``levels``: :class:`simulator.levels.Level` objects or paths (read with
    :func:`simulator.levels.load_levels`); ``width`` × ``height`` the screenshot size;
    ``params`` optional :class:`simulator.params.PhysicsParams`; ``noise_seed`` seeds the
    noisy ground truth (deterministic per backend); ``launch_model`` the launch model birds fly
    with (a name or a model object); ``labels`` the ground truth's labels ("plain", or "dev"
    as Science Birds' --dev mode writes them, :mod:`simulator.groundtruth`).
    """

    def __init__(self, levels: Sequence[Level | str | Path], width: int = 840, height: int = 480,
                 params: PhysicsParams | None = None, noise_seed: int = 0,
                 launch_model: str | LaunchModel | None = None, labels: Labels = "plain",
                 perturb: float = 0.0, seed: int = 0):
        items: list[Level] = []
        for x in levels:
            items.extend([x] if isinstance(x, Level) else load_levels(x))
        if not items:
            raise SimulatorError("expected at least one level, got none")
        if width < 16 or height < 16:
            raise SimulatorError(f"expected a screenshot size of at least 16×16, got "
                                 f"{width}×{height}")
        self.levels = items
        self.width, self.height = int(width), int(height)
        self.params = params if params is not None else PhysicsParams()
        self.launch_model = resolve_model(launch_model)
        if isinstance(self.launch_model, ScienceBirds):   # fly at the world's own fixed step
            self.launch_model = replace(self.launch_model, dt=self.params.dt)
        self.speed = 1
        self._zoomed_in = False        # the protocol's 34/35: fully out (the default) or in
        self.labels: Labels = labels  # ground-truth labels: "plain" or "dev" (groundtruth.py)
        # --perturb: each level's physics off by up to ±perturb, drawn from the seed (perturb.py)
        self.perturb, self.perturb_seed = float(perturb), int(seed)
        served(self.perturb, self.perturb_seed, 0)  # validates the range
        self._rng = np.random.default_rng(noise_seed)
        self._best = [0] * len(items)
        self._index = 0
        self._world = self._new_world(0)
        self._pending = False          # a fast shot still to be simulated
        self._shots = 0
        self.last_launch: Launch | None = None

    # ------------------------------------------------------------------ helpers
    @property
    def world(self) -> World:
        """The current :class:`simulator.world.World`, run to rest if a fast shot is pending."""
        self._settle()
        return self._world

    @property
    def level(self) -> Level:
        """The level being played."""
        return self.levels[self._index]

    def camera(self) -> Camera:
        """The current level's camera at this backend's screen size: fully zoomed out
        (maxWidth), or zoomed in to minWidth after :meth:`zoom_in`."""
        cam = camera_for(self.level, self.width, self.height)
        if self._zoomed_in:
            return cam.zoomed(self.level.camera.min_width, self.level.camera.max_width)
        return cam

    def view(self) -> SceneView:
        """What the camera shows now (:class:`simulator.view.SceneView`)."""
        return view_of(self.world, self.width, self.height, camera=self.camera())

    def zoom_in(self) -> bool:
        """Zoom in to the level's minWidth (the screenshots, the ground truth and the shots'
        pixels all follow)."""
        self._zoomed_in = True
        return True

    def zoom_out(self) -> bool:
        """Zoom fully out (maxWidth), as on load."""
        self._zoomed_in = False
        return True

    def sling_box(self) -> tuple[int, int, int, int]:
        """The rendered sling box (x, y, w, h), screen px."""
        return sling_box(self.camera(), self.level.slingshot)

    def focus_point(self) -> tuple[int, int] | None:
        """The sling's reference point (screen px), the focus of polar shots."""
        rx, ry = reference_point(self.sling_box())
        return int(rx), int(ry)

    def trail_px(self) -> list[tuple[float, float]]:
        """The last launched bird's recorded flight (one point per fixed step) in screen px."""
        pts = np.asarray(self.world.trajectory, dtype=np.float64).reshape(-1, 2)
        return [(float(x), float(y)) for x, y in self.camera().to_screen(pts)]

    def _new_world(self, index: int) -> World:
        world = World(self.levels[index], apply_params(self.params, self.perturbation(index)))
        settle(world)
        return world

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
        image = render(self.world, self.width, self.height, camera=self.camera())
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
        return ground_truth_json(self.view(), self._rng if noisy else None, self.labels)

    # ------------------------------------------------------------------ actions
    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        """Make one shot; False when the level is not being played (won, lost, no bird)."""
        self._settle()
        world = self._world
        if world.outcome != "playing" or not world.birds_waiting:
            return False
        if not world.is_stable():
            world.run_until_stable(SHOT_LIMIT_S)
        launch = plan_launch(shot, self.sling_box(), self.camera(), self.launch_model,
                             self.level.slingshot)
        if launch is None:
            rx, ry = reference_point(self.sling_box())
            log.warning("shot not taken, nothing launched: %s (the bird rests at (%.0f, %.0f): "
                        "a drag starts within 40 px of it and has a length)", shot, rx, ry)
            return True
        self._launch(launch)
        self._shots += 1
        if fast:
            self._pending = True
        else:
            world.run_until_stable(SHOT_LIMIT_S)
            self._record()
        return True

    def perturbation(self, index: int) -> Perturbation:
        """The (secret) perturbation of level ``index`` (0-based): ``perturb.served``."""
        return served(self.perturb, self.perturb_seed, index)

    def _launch(self, launch: Launch) -> None:
        launch = apply_launch(launch, self.perturbation(self._index))
        self.last_launch = launch
        if launch.delay_s > 0:   # t1: the drag is held this long before the release
            self._world.step(int(round(min(launch.delay_s, MAX_DELAY_S) / self.params.dt)))
        try:
            launch_bird(self._world, launch)
        except WorldError as exc:  # a world refusing the launch is logged, not a crash
            log.warning("the world refused the launch: %s", exc)

    def play_release(self, release: Sequence[int], tap_ms: int = 0,
                     frame_every_s: float | None = None,
                     on_frame: Callable[[np.ndarray], None] | None = None) -> dict:
        """Shoot the absolute release point ``release`` (screen px) from the sling's reference
        point with tap ``tap_ms``; run to rest, calling ``on_frame`` with a screenshot every
        ``frame_every_s`` simulated seconds. Returns the outcome as a dict."""
        self._settle()
        fx, fy = (int(v) for v in reference_point(self.sling_box()))
        rx, ry = int(release[0]), int(release[1])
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
                if step_every and on_frame is not None:
                    on_frame(render(world, self.width, self.height, camera=self.camera()))
                if world.is_stable():
                    break
            self._record()
        return self._outcome(ok, (rx, ry), int(tap_ms), before)

    def play_angle(self, launch_angle_deg: float, tap_ms: int = 0,
                   frame_every_s: float | None = None,
                   on_frame: Callable[[np.ndarray], None] | None = None) -> dict:
        """:meth:`play_release` with the launch model's release point for ``launch_angle_deg``
        (degrees, the drag direction)."""
        release = self.launch_model.release_point(self.sling_box(), launch_angle_deg)
        out = self.play_release(release, tap_ms, frame_every_s, on_frame)
        out["launch_angle_deg"] = launch_angle_deg
        return out

    def _outcome(self, ok: bool, release: tuple[int, int], tap_ms: int,
                 before: tuple[int, int, float]) -> dict:
        world, launch = self._world, self.last_launch
        return {
            "launch_model": self.launch_model.name,
            "launch_angle_deg": None if launch is None else round(launch.launch_angle_deg, 4),
            "tap_ms": tap_ms,
            "release": [release[0], release[1]],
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
        if not super().set_simulation_speed(speed):
            return False
        self.speed = int(speed)  # results never depend on it: simulated time only
        return True

    # ------------------------------------------------------------------- levels
    def number_of_levels(self) -> int:
        return len(self.levels)

    def current_level(self) -> int:
        return self._index + 1

    def load_level(self, level: int) -> bool:
        if level == 0:
            level = self._index + 1
        if not 1 <= level <= len(self.levels):
            return False
        self._index = level - 1
        self._world = self._new_world(self._index)
        self._zoomed_in = False   # Science Birds zooms fully out on load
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


def launch_bird(world: World, launch: Launch) -> None:
    """Launch the world's next bird as ``launch`` says, from its exact start point.

    The scene has been run to rest (or to the shot limit) before: a scene that never comes to
    rest is launched into all the same, as the game does.
    """
    world.launch(launch.velocity, launch.gravity, launch.tap_after_s, require_stable=False,
                 origin=launch.origin)


def settle(world: World) -> float:
    """Run a freshly loaded world past its invulnerable start (nothing takes damage during
    the first ``params.invulnerable_seconds``, 2 s) and until it rests, as the game has done by
    the time an agent can shoot; returns the simulated seconds run."""
    start = world.time
    grace = world.params.invulnerable_seconds + 0.1
    steps = int(math.ceil(max(0.0, grace - world.time) / world.params.dt))
    if steps:
        world.step(steps)
    world.run_until_stable(SETTLE_LIMIT_S)
    return world.time - start


def launch_angle_of(shot: Shot, box: tuple[int, int, int, int]) -> float:
    """The launch angle (degrees CCW, y up) a shot's release point makes with the sling's
    reference point."""
    rx, ry = reference_point(box)
    relx, rely = shot.release if shot.release is not None else (shot.dx, shot.dy)
    return math.degrees(math.atan2(rely - ry, rx - relx))
