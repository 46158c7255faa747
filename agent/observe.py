"""What the game shows: screenshots through vision, the sling retries, the waits for the scene.

:class:`Observer` asks the client for screenshots and states (screen pixels, y down):

- :meth:`Observer.observe` — a screenshot with a sling in it: vision finds no sling → zoom out
  and look again (``sling_retries`` times), then reuse the last sling seen, else the attempt
  is over (:class:`AttemptOver`). A failure of vision itself is a scene without a sling
  (the guard logs it; strict mode raises);
- :meth:`Observer.wait_playing` — poll until the level is playing (reloading it from a menu);
- :meth:`Observer.settle` — after a shot, poll until WON/LOST or two screenshots agree, and
  keep that still screenshot for the next look.

:class:`SeenWorld` is the agent's world source for the physics policy
(:data:`strategy.physics.sight.WorldSource`): the scene as a simulator level, rebuilt by
:mod:`simulator.reconstruct` from the server's ground truth (messages 61–64) where the server
answers it, else from vision's scene — never from a level file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from agent.config import PlayConfig
from agent.connection import GameClient
from agent.guard import Guard
from agent.records import EventLog
from game.scene import Scene, Sling
from protocol.errors import ConnectionLost, ProtocolError, ReplyMismatch, ServerTerminated
from protocol.gamestate import GameState
from simulator.reconstruct import ReconstructError, level_from_ground_truth, level_from_scene
from strategy.physics.sight import Sight, SightError
from vision.pipeline import analyse

See = Callable[[np.ndarray], Scene]


class AttemptOver(Exception):
    """The attempt ended without a WON/LOST state (no sling, skip, budget, stuck)."""


@dataclass(frozen=True)
class Observation:
    """A screenshot, what vision made of it, how long vision took, and the fallbacks taken
    to get a scene with a sling."""

    image: np.ndarray
    scene: Scene
    vision_s: float
    fallbacks: tuple[str, ...] = ()


def still(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether two screenshots show a still scene (same shape, mean |a − b| ≤ tol).

    >>> a = np.zeros((8, 8, 3), np.uint8)
    >>> still(a, a + 1, 0.5), still(a, a, 0.5)
    (False, True)
    """
    if a.shape != b.shape:
        return False
    step = 4  # every 4th pixel each way: movement is never that fine
    da = a[::step, ::step].astype(np.int16)
    db = b[::step, ::step].astype(np.int16)
    return float(np.abs(da - db).mean()) <= tol


class Observer:
    """See the module docstring. ``see`` is vision (default ``vision.pipeline.analyse``)."""

    def __init__(self, client: GameClient, config: PlayConfig, events: EventLog, guard: Guard,
                 *, see: See | None = None, clock: Callable[[], float],
                 sleep: Callable[[float], None]) -> None:
        self.client = client
        self.config = config
        self.events = events
        self.guard = guard
        self.see: See = see or analyse
        self.clock = clock
        self.sleep = sleep
        self.last_sling: Sling | None = None
        self._pending: np.ndarray | None = None  # a settled screenshot to reuse
        #: The screenshot vision looked at last (the world source rebuilds blocks from it).
        self.last_image: np.ndarray | None = None

    def forget(self) -> None:
        """Drop the kept screenshot (after a load, a reload or a reconnect)."""
        self._pending = None

    def _look(self, level: int) -> tuple[np.ndarray, Scene, float]:
        """One screenshot (the settled one if kept) and what vision makes of it."""
        image = self._pending if self._pending is not None else self.client.do_screenshot()
        self._pending = None
        self.last_image = image
        h, w = image.shape[:2] if isinstance(image, np.ndarray) and image.ndim >= 2 else (0, 0)
        t = self.clock()
        scene = self.guard.run(
            "vision", lambda: self.see(image),
            lambda error: Scene(w, h, None, f"vision failed: {error}"),
            instead="a scene without a sling", level=level)
        return image, scene, self.clock() - t

    def observe(self, level: int) -> Observation:
        """A screenshot with a sling in it (see the module docstring)."""
        fallbacks: list[str] = []
        image, scene, vision_s = self._look(level)
        tries = 0
        while scene.sling is None and tries < self.config.sling_retries:
            tries += 1
            why = scene.reason or "no sling"
            self.events("no_sling", f"level {level}: no sling ({why}); zooming out and looking "
                        f"again ({tries}/{self.config.sling_retries})", level=level, reason=why)
            fallbacks.append(f"no sling ({why}): zoom out")
            self.client.fully_zoom_out()
            state = GameState(self.client.get_game_state())
            if state != GameState.PLAYING:
                raise AttemptOver(f"level {level}: no sling and the game shows {state.name}")
            image, scene, vision_s = self._look(level)
        if scene.sling is None:
            why = scene.reason or "no sling"
            if self.last_sling is None:
                raise AttemptOver(f"level {level}: still no sling ({why}); skipping the level")
            scene = replace(scene, sling=self.last_sling, reason="")
            self.events("reused_sling", f"level {level}: still no sling ({why}); shooting from "
                        f"the last sling seen {self.last_sling.box}", level=level)
            fallbacks.append("reused last sling")
        else:
            self.last_sling = scene.sling
        return Observation(image, scene, vision_s, tuple(fallbacks))

    def wait_playing(self, level: int) -> GameState:
        """Poll the state until PLAYING, WON or LOST (reloading the level once from a menu);
        give up after ``load_timeout_s`` and return what is shown."""
        deadline = self.clock() + self.config.load_timeout_s
        reloaded = False
        while True:
            state = GameState(self.client.get_game_state())
            if state in (GameState.PLAYING, GameState.WON, GameState.LOST):
                return state
            if state in (GameState.MAIN_MENU, GameState.EPISODE_MENU, GameState.LEVEL_SELECTION):
                if not reloaded:
                    self.events("menu", f"{state.name} shown during level {level}; loading it "
                                "again", level=level)
                    self.client.load_level(level)
                    self._pending = None
                    reloaded = True
            if self.clock() >= deadline:
                return state
            self.sleep(self.config.settle_poll_s)

    def settle(self, level: int) -> GameState:
        """Poll after a shot until WON/LOST or two screenshots agree; keep the last one."""
        deadline = self.clock() + self.config.settle_timeout_s
        prev: np.ndarray | None = None
        while True:
            state = GameState(self.client.get_game_state())
            if state in (GameState.WON, GameState.LOST):
                return state
            if state == GameState.PLAYING:
                image = self.client.do_screenshot()
                if prev is not None and still(prev, image, self.config.settle_diff):
                    self._pending = image
                    return state
                prev = image
            if self.clock() >= deadline:
                self.events("unsettled", f"level {level}: the scene did not settle in "
                            f"{self.config.settle_timeout_s:.0f} s; going on", level=level)
                self._pending = None
                return state
            self.sleep(self.config.settle_poll_s)


#: Ground truth that fails this many times in a row is not asked for again this game.
TRUTH_FAILURES = 2


def trail_of(gt: object) -> tuple[tuple[float, float], ...]:
    """The last flight's points (screen px, y down) of a ground truth's ``Trajectory``.

    >>> trail_of([{"features": [{"properties": {"label": "Trajectory"},
    ...            "geometry": {"type": "MultiPoint", "coordinates": [[1, 2], [3, 4]]}}]}])
    ((1.0, 2.0), (3.0, 4.0))
    """
    colls = gt if isinstance(gt, list) else [gt]
    for coll in colls:
        for f in (coll.get("features") or []) if isinstance(coll, dict) else []:
            if isinstance(f, dict) and (f.get("properties") or {}).get("label") == "Trajectory":
                try:
                    return tuple((float(x), float(y)) for x, y in f["geometry"]["coordinates"])
                except (KeyError, TypeError, ValueError):
                    return ()
    return ()


class SeenWorld:
    """The agent's world source (module docstring): ``client`` the game connection,
    ``truth`` whether to ask it for ground truth (the Science Birds servers and ours answer;
    the 2014 Chrome server does not: say False there), ``vision`` whether to rebuild the
    scene from vision where there is no ground truth; ``events`` the event log."""

    def __init__(self, client: GameClient, *, truth: bool = True, vision: bool = True,
                 events: EventLog | None = None,
                 image_of: Callable[[], np.ndarray | None] | None = None) -> None:
        self.client = client
        self.truth = truth
        self.vision = vision
        self.events = events
        #: The screenshot the scene was seen in (its block outlines split touching blocks:
        #: :func:`simulator.reconstruct.level_from_scene` is far better with it).
        self.image_of = image_of or (lambda: None)
        self._failures = 0

    def _note(self, event: str, message: str) -> None:
        if self.events is not None:
            self.events(event, message)

    def __call__(self, scene: Scene) -> Sight | None:
        if self.truth:
            sight = self._from_truth(scene)
            if sight is not None:
                return sight
        if not self.vision or scene.sling is None:
            return None
        try:
            image = self.image_of()
            if image is not None and image.shape[:2] != (scene.height, scene.width):
                image = None  # not the screenshot of this scene
            return Sight(level_from_scene(scene, image), scene.width, scene.height,
                         source="vision")
        except (ReconstructError, SightError, ValueError) as exc:
            self._note("no_world", f"the scene could not be rebuilt from vision ({exc})")
            return None

    def _from_truth(self, scene: Scene) -> Sight | None:
        try:
            gt = self.client.get_ground_truth_without_screenshot()
            level = level_from_ground_truth(gt, scene.width, scene.height)
            sight = Sight(level, scene.width, scene.height, trail_of(gt), source="truth")
        except (ConnectionLost, ServerTerminated, ReplyMismatch):
            raise   # the connection's business (the agent reconnects or stops)
        except (ProtocolError, ReconstructError, SightError, ValueError) as exc:
            self._failures += 1
            if self._failures >= TRUTH_FAILURES:
                self.truth = False
                self._note("no_truth", f"ground truth failed {self._failures} times ({exc}); "
                           "rebuilding the scene from vision from now on")
            else:
                self._note("no_truth", f"ground truth failed ({exc}); vision this time")
            return None
        self._failures = 0
        return sight
