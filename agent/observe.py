"""What the game shows: screenshots through vision, the sling retries, the waits for the scene.

:class:`Observer` asks the client for screenshots and states (screen pixels, y down):

- :meth:`Observer.observe` — a screenshot with a sling in it: vision finds no sling → zoom out
  and look again (``sling_retries`` times), then reuse the last sling seen, else the attempt
  is over (:class:`AttemptOver`). A failure of vision itself is a scene without a sling
  (the guard logs it; strict mode raises);
- :meth:`Observer.wait_playing` — poll until the level is playing (reloading it from a menu);
- :meth:`Observer.settle` — after a shot, poll until WON/LOST or two screenshots agree, and
  keep that still screenshot for the next look.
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
from protocol.gamestate import GameState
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

    def forget(self) -> None:
        """Drop the kept screenshot (after a load, a reload or a reconnect)."""
        self._pending = None

    def _look(self, level: int) -> tuple[np.ndarray, Scene, float]:
        """One screenshot (the settled one if kept) and what vision makes of it."""
        image = self._pending if self._pending is not None else self.client.do_screenshot()
        self._pending = None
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
