"""A Gymnasium environment over the simulator: ``Cornershot/AngryBirds-v0`` (extra ``env``).

One episode is one level, from its first bird to WON or LOST; one step is one shot.

* **action** ``Box([-90, 0], [90, 5000], float32)``: the launch angle in degrees (CCW from
  +x, y up: the drag direction of the simulator's launch model, as ``cornershot sim --shot``
  takes it) and the tap time in ms after the release (0: no tap).
* **observation** ``observation="image"`` (default): the 840×480 screenshot as the agent gets
  it, ``Box(0, 255, (H, W, 3), uint8)`` RGB, top row first. ``observation="symbolic"``: the
  simulator's own scene (its ground truth, not vision's reading) as a ``Dict``:

  - ``objects`` ``Box((MAX_OBJECTS, 5), float32)``: one row per body, ``[kind, x, y, w, h]``
    — ``kind`` 1 + the index in :data:`KINDS` (wood, ice, stone, platform, tnt, pig, the
    birds, egg), 0 for an unused row; ``x, y`` the centre and ``w, h`` the axis-aligned size,
    screen px (y down), clipped to ±:data:`COORD_BOUND`; bodies beyond
    :data:`MAX_OBJECTS` are left out (one warning);
  - ``sling`` ``Box((4,), float32)``: the sling box x, y, w, h in screen px;
  - ``birds`` ``MultiDiscrete([6] * MAX_BIRDS)``: the birds still to shoot, the one on the
    sling first — 1 red, 2 yellow, 3 blue, 4 black, 5 white, 0 none.
* **reward** the score the shot gained (the game's: 5 000 a pig, block damage, 10 000 per
  unused bird when the level is won).
* **terminated** once the level is won or lost; never **truncated** (birds run out).
* **info** ``level`` (1-based index in the list), ``level_name``, ``pigs_left``,
  ``birds_left``, ``score`` (the level's so far), ``state`` (PLAYING, WON, LOST).

``reset(seed=…)`` picks the level at random from the list with the environment's seeded
generator, or ``options={"level": k}`` picks level ``k`` (1-based). The simulator is
deterministic: the same seed and actions give the same episode. ``render_mode="rgb_array"``:
:meth:`render` returns the current screenshot.

::

    import gymnasium as gym
    import cornershot.env  # registers Cornershot/AngryBirds-v0

    env = gym.make("Cornershot/AngryBirds-v0", levels="../shared/levels/phyq")
    obs, info = env.reset(seed=0)
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # an optional extra: say how to get it
    raise ImportError("cornershot.env needs Gymnasium: pip install 'cornershot[env]'") from exc

from game.launch.base import LaunchModel
from protocol.gamestate import GameState
from simulator.backend import SimulatorBackend
from simulator.levels import Level, bundled_level_paths, load_levels
from simulator.view import KINDS, SceneView

log = logging.getLogger(__name__)

ENV_ID = "Cornershot/AngryBirds-v0"
#: Rows of the symbolic observation's ``objects`` and slots of its ``birds``.
MAX_OBJECTS = 256
MAX_BIRDS = 16
#: Symbolic coordinates are clipped to ±this many screen px.
COORD_BOUND = 10_000.0
#: The action's bounds: launch angle (degrees) and tap time (ms).
ANGLE_RANGE = (-90.0, 90.0)
MAX_TAP_MS = 5000.0
#: The bird kinds of the ``birds`` observation, 1-based.
BIRDS: tuple[str, ...] = ("red", "yellow", "blue", "black", "white")

LevelSource = str | Path | Level | Sequence[str | Path | Level] | None


def _levels(source: LevelSource) -> list[Level]:
    if source is None:
        return load_levels(bundled_level_paths())
    items = [source] if isinstance(source, str | Path | Level) else list(source)
    out: list[Level] = []
    for item in items:
        out.extend([item] if isinstance(item, Level) else load_levels(item))
    if not out:
        raise ValueError("AngryBirdsEnv: expected at least one level, got none")
    return out


class AngryBirdsEnv(gymnasium.Env):
    """The environment of the module docstring. ``levels``: a level file or folder, a list of
    them or of :class:`simulator.levels.Level` (None: the bundled levels); ``observation``
    "image" or "symbolic"; ``width``/``height`` the screenshot size; ``launch_model`` the
    simulator's (a name or a model; None: its default)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, levels: LevelSource = None, *, observation: str = "image",
                 render_mode: str | None = None, width: int = 840, height: int = 480,
                 launch_model: str | LaunchModel | None = None) -> None:
        if observation not in ("image", "symbolic"):
            raise ValueError(f"observation: expected 'image' or 'symbolic', got {observation!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.observation = observation
        self.game = SimulatorBackend(_levels(levels), width=width, height=height,
                                     launch_model=launch_model)
        self.action_space = spaces.Box(np.array([ANGLE_RANGE[0], 0.0], dtype=np.float32),
                                       np.array([ANGLE_RANGE[1], MAX_TAP_MS], dtype=np.float32),
                                       dtype=np.float32)
        self.observation_space = self._space(width, height)
        self._warned = False

    def _space(self, width: int, height: int) -> spaces.Space:
        if self.observation == "image":
            return spaces.Box(0, 255, (height, width, 3), np.uint8)
        return spaces.Dict({
            "objects": spaces.Box(-COORD_BOUND, COORD_BOUND, (MAX_OBJECTS, 5), np.float32),
            "sling": spaces.Box(-COORD_BOUND, COORD_BOUND, (4,), np.float32),
            "birds": spaces.MultiDiscrete([len(BIRDS) + 1] * MAX_BIRDS),
        })

    # --- the Gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        n = self.game.number_of_levels()
        level = (options or {}).get("level")
        if level is None:
            level = int(self.np_random.integers(n)) + 1
        if not (isinstance(level, int | np.integer) and 1 <= level <= n):
            raise ValueError(f"options['level']: expected a level 1-{n}, got {level!r}")
        self.game.load_level(int(level))
        return self._observe(), self._info()

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        act = np.asarray(action, dtype=np.float64).reshape(-1)
        if act.shape != (2,) or not np.all(np.isfinite(act)):
            raise ValueError(f"action: expected (launch angle deg, tap ms), got {action!r}")
        angle = float(np.clip(act[0], *ANGLE_RANGE))
        tap_ms = int(round(float(np.clip(act[1], 0.0, MAX_TAP_MS))))
        reward = 0.0
        if self.game.state() == GameState.PLAYING:
            out = self.game.play_angle(angle, tap_ms)
            reward = float(out["shot_score"])
        terminated = self.game.state() in (GameState.WON, GameState.LOST)
        return self._observe(), reward, terminated, False, self._info()

    def render(self) -> np.ndarray | None:
        return self.game.screenshot() if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        self.game.close()

    # --- observations -----------------------------------------------------------------------
    def _info(self) -> dict[str, Any]:
        world = self.game.world
        return {"level": self.game.current_level(), "level_name": self.game.level.name,
                "pigs_left": int(world.pigs_left), "birds_left": len(world.birds_waiting),
                "score": int(world.score), "state": self.game.state().name}

    def _observe(self) -> Any:
        if self.observation == "image":
            return self.game.screenshot()
        return self._symbolic(self.game.view())

    def _symbolic(self, view: SceneView) -> dict[str, np.ndarray]:
        cam = view.camera
        rows = []
        for sprite in view.sprites:
            if sprite.circle is not None:
                cx, cy, r = sprite.circle
                (x, y), = cam.to_screen([[cx, cy]])
                w = h = 2 * r * cam.ppu
            else:
                assert sprite.polygon is not None  # a sprite is a circle or a polygon
                pts = cam.to_screen(sprite.polygon)
                lo, hi = pts.min(axis=0), pts.max(axis=0)
                (x, y), (w, h) = (lo + hi) / 2, hi - lo
            rows.append((KINDS.index(sprite.kind) + 1, x, y, w, h))
        if len(rows) > MAX_OBJECTS and not self._warned:
            log.warning("%d bodies in the scene: the symbolic observation keeps the first %d",
                        len(rows), MAX_OBJECTS)
            self._warned = True
        objects = np.zeros((MAX_OBJECTS, 5), np.float32)
        if rows:
            kept = np.asarray(rows[:MAX_OBJECTS], np.float64)
            objects[:len(kept)] = np.clip(kept, -COORD_BOUND, COORD_BOUND)
        sling = np.zeros(4, np.float32) if view.sling_box is None else np.clip(
            np.asarray(view.sling_box, np.float32), -COORD_BOUND, COORD_BOUND)
        queue = ([view.bird_on_sling] if view.bird_on_sling else []) + list(view.waiting_birds)
        birds = np.zeros(MAX_BIRDS, np.int64)
        for i, (kind, _r) in enumerate(queue[:MAX_BIRDS]):
            birds[i] = BIRDS.index(kind) + 1
        return {"objects": objects, "sling": sling, "birds": birds}

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="cornershot.env:AngryBirdsEnv")
