"""In-memory stand-ins for the agent's tests: a scripted game behind a duck-typed client.

No sockets. A level is won by a shot whose ``dx`` is the level's winning ``dx`` (so a fake
decide function encodes its method in ``dx``); each level has ``birds`` birds, and running out
of them is LOST. Screenshots are tiny arrays: pixel (0, 0) channel 0 holds the level number
(0 = a blank screen), so :func:`fake_see` can build a real ``game.scene.Scene`` from them.
:class:`FakeThinker` is a :class:`strategy.policy.Thinker` made of plain functions, so a test
policy is ``Policy(FakeThinker(decide), memory=…)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from game.plan import ShotPlan
from game.scene import Pig, Scene, Sling
from protocol.errors import ConnectionLost, ServerTerminated
from protocol.gamestate import GameState
from protocol.messages import Dialect
from strategy.memory import ShotMemory
from strategy.policy import Policy

REBOUND_DX = -100
DIRECT_DX = -50
SLING = Sling(179, 262, 18, 73)


@dataclass
class FakeClient:
    """A scripted AIBirds game. ``winning_dx[i]`` wins level i+1 (None: unwinnable).

    ``faults`` maps a method name to the call numbers (1-based, counted over the whole run)
    at which it raises ``ConnectionLost``; ``terminate`` = (method, n) raises
    ``ServerTerminated`` at that call and at every call after it. ``blank`` maps a level to
    how many of its first screenshots are blank. ``connect_failures`` makes that many
    ``connect()`` calls fail first.
    """

    winning_dx: list[int | None]
    birds: int = 3
    time_limit_min: int = 0
    faults: dict[str, list[int]] = field(default_factory=dict)
    terminate: tuple[str, int] | None = None
    blank: dict[int, int] = field(default_factory=dict)
    connect_failures: int = 0
    best: list[int] | None = None
    score_per_bird: int = 10_000
    dialect: Dialect = Dialect.AIBIRDS
    #: screen points of each flight, served as the ground truth's Trajectory (sciencebirds)
    trail: list[tuple[float, float]] | None = None

    def __post_init__(self) -> None:
        self.calls: dict[str, int] = {}
        self.log: list[tuple] = []
        self.connected = False
        self.level = 0
        self.state = GameState.LEVEL_SELECTION
        self.birds_left = 0
        self.scores = [0] * len(self.winning_dx)
        self.shots: list[tuple[int, int, int, int, int, int]] = []
        self.screens_in_level = 0
        self.terminated = False

    # --- fault injection -----------------------------------------------------------------
    def _call(self, name: str, *args) -> None:
        self.calls[name] = self.calls.get(name, 0) + 1
        self.log.append((name, *args))
        n = self.calls[name]
        if self.terminated or (self.terminate is not None and self.terminate == (name, n)):
            self.terminated = True
            raise ServerTerminated(f"termination byte 0xff in reply to {name}")
        if name != "connect" and not self.connected:
            raise ConnectionLost(f"{name}: not connected")
        if n in self.faults.get(name, ()):
            self.connected = False
            raise ConnectionLost(f"{name}: connection reset by peer (injected)")

    # --- the client API ------------------------------------------------------------------
    def connect(self) -> None:
        self.calls["connect"] = self.calls.get("connect", 0) + 1
        self.log.append(("connect",))
        if self.calls["connect"] <= self.connect_failures:
            raise ConnectionLost("connection refused (injected)")
        self.connected = True
        # a new connection is a new game, as with GameServer's per-connection backend
        self.level, self.state = 0, GameState.LEVEL_SELECTION

    def close(self) -> None:
        self.connected = False

    def configure(self, team_id: int) -> tuple[int, int, int]:
        self._call("configure", team_id)
        return (1, self.time_limit_min, len(self.winning_dx))

    def _start(self, level: int) -> None:
        self.level, self.state = level, GameState.PLAYING
        self.birds_left = self.birds
        self.screens_in_level = 0

    def load_level(self, level: int) -> bool:
        self._call("load_level", level)
        if not 1 <= level <= len(self.winning_dx):
            return False
        self._start(level)
        return True

    def restart_level(self) -> bool:
        self._call("restart_level")
        if self.level == 0:
            return False
        self._start(self.level)
        return True

    def fully_zoom_out(self) -> bool:
        self._call("fully_zoom_out")
        return True

    def get_game_state(self) -> GameState:
        self._call("get_game_state")
        return self.state

    def do_screenshot(self) -> np.ndarray:
        self._call("do_screenshot")
        img = np.zeros((48, 84, 3), np.uint8)
        self.screens_in_level += 1
        if self.state == GameState.PLAYING and self.screens_in_level > self.blank.get(
            self.level, 0
        ):
            img[0, 0, 0] = self.level
            img[0, 0, 1] = self.birds_left
        return img

    def shoot(self, fx, fy, dx, dy, t1=0, t2=0, fast=False, polar=False) -> bool:
        self._call("shoot", fx, fy, dx, dy, t1, t2)
        if self.state != GameState.PLAYING:
            return False
        self.shots.append((fx, fy, dx, dy, t1, t2))
        self.birds_left -= 1
        if dx == self.winning_dx[self.level - 1]:
            self.state = GameState.WON
            score = self.score_per_bird * (1 + self.birds_left)
            self.scores[self.level - 1] = max(self.scores[self.level - 1], score)
        elif self.birds_left == 0:
            self.state = GameState.LOST
        return True

    def get_my_score(self) -> list[int]:
        self._call("get_my_score")
        return list(self.scores)

    def get_best_scores(self) -> list[int]:
        self._call("get_best_scores")
        return list(self.best) if self.best is not None else list(self.scores)

    def get_current_level(self) -> int:
        self._call("get_current_level")
        return self.level

    def probe_ground_truth(self, timeout_s: float = 3.0) -> bool:
        """The agent's one probe per round: only the Science Birds dialect answers it."""
        self._call("probe_ground_truth")
        return self.dialect.is_science_birds

    def get_ground_truth_without_screenshot(self, noisy: bool = False) -> list[dict]:
        self._call("get_ground_truth_without_screenshot")
        features = [] if self.trail is None else [{
            "type": "Feature", "geometry": {"type": "MultiPoint",
                                            "coordinates": [list(p) for p in self.trail]},
            "properties": {"id": "trajectory", "label": "Trajectory"}}]
        return [{"type": "FeatureCollection", "features": features}]


def fake_see(image: np.ndarray) -> Scene:
    """Vision for :class:`FakeClient` screenshots: a sling and one pig, or a blank screen."""
    level = int(image[0, 0, 0])
    if level == 0:
        return Scene(image.shape[1], image.shape[0], None, "blank screenshot")
    return Scene(image.shape[1], image.shape[0], SLING, "", pigs=(Pig(500.0, 300.0, 8.0),))


def make_plan(method: str, dx: int, tap_ms: int = 0, reason: str = "") -> ShotPlan:
    fx, fy = 188, 273
    return ShotPlan(
        target=(500.0, 300.0),
        target_kind="pig",
        method=method,
        interval_deg=(10.0, 12.5) if method == "rebound" else None,
        launch_angle_deg=11.0,
        focus=(fx, fy),
        release=(fx + dx, fy + 40),
        dx=dx,
        dy=40,
        tap_ms=tap_ms,
        reason=reason or method,
    )


def decide_full(scene, budget_s: float) -> ShotPlan:
    """A fake full strategy: always finds the rebound shot."""
    return make_plan("rebound", REBOUND_DX)


def decide_naive(scene, budget_s: float) -> ShotPlan:
    """A fake naive strategy: always the direct shot."""
    return make_plan("direct", DIRECT_DX)


Decide = Callable[[Scene, float], ShotPlan]


class FakeThinker:
    """A :class:`strategy.policy.Thinker` of plain functions: ``quick(scene, budget)``, the
    ideas by kind (missing kinds give none) and ``explore`` (default: the quick plan)."""

    def __init__(self, quick: Decide, ideas: dict[str, Callable] | None = None,
                 explore: Decide | None = None) -> None:
        self._quick, self._ideas, self._explore = quick, ideas or {}, explore
        self.calls: list[tuple[str, float]] = []

    def quick(self, scene: Scene, budget_s: float) -> ShotPlan:
        self.calls.append(("quick", budget_s))
        return self._quick(scene, budget_s)

    def ideas(self, kind: str, scene: Scene, budget_s: float) -> list[ShotPlan]:
        self.calls.append((kind, budget_s))
        source = self._ideas.get(kind)
        return [] if source is None else list(source(scene, budget_s))

    def explore(self, scene: Scene, budget_s: float) -> ShotPlan:
        self.calls.append(("explore", budget_s))
        return (self._explore or self._quick)(scene, budget_s)


def fake_policy(decide: Decide = decide_full, *, memory: bool = False, deep_budget_s: float = 5.0,
                **thinker) -> Policy:
    """A policy over :class:`FakeThinker` (with a scene memory if ``memory``)."""
    return Policy(FakeThinker(decide, **thinker), memory=ShotMemory() if memory else None,
                  deep_budget_s=deep_budget_s)


class FakeClock:
    """Time that moves only when slept on, or by ``tick`` per reading."""

    def __init__(self, tick: float = 0.0) -> None:
        self.now = 1000.0
        self.tick = tick
        self.slept: list[float] = []

    def __call__(self) -> float:
        self.now += self.tick
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def test_fake_game_rules() -> None:
    """The fake itself: a winning dx wins with the birds left counted; 3 misses lose."""
    c = FakeClient([REBOUND_DX])
    c.connect()
    c.load_level(1)
    assert c.shoot(188, 273, DIRECT_DX, 40) and c.state == GameState.PLAYING
    assert c.shoot(188, 273, REBOUND_DX, 40) and c.state == GameState.WON
    assert c.scores == [20_000]
    c.restart_level()
    for _ in range(3):
        c.shoot(188, 273, DIRECT_DX, 40)
    assert c.state == GameState.LOST
