"""The game behind a protocol server: the small interface every backend implements.

A session (``protocol/session.py``, run by the server per connection and by ``LocalClient``)
decodes requests and calls one backend method per request; the backend never sees bytes. One
backend instance serves one connection (the server calls a factory per client, at its first
request), like one game instance per competing agent.

Coordinates are screen pixels of the backend's screenshots, y down.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from protocol.codec import NewSetInfo
from protocol.gamestate import GameState
from protocol.messages import MAX_SIMULATION_SPEED


@dataclass(frozen=True)
class Shot:
    """One shot as the agent asks for it, in screen pixels (y down).

    ``fx, fy`` is the focus point (the sling's reference point), or ``None`` for both when the
    client used the Science Birds 4-int form that gives only the absolute release point (the
    game then supplies its own focus point). ``dx, dy`` is the release point minus the focus
    point. ``t1`` is the release time in ms (0 = now), ``t2`` the tap time in ms after release
    (0 = no tap).

    >>> Shot(188, 273, -725, 83, 0, 787).release
    (-537, 356)
    """

    fx: int | None
    fy: int | None
    dx: int
    dy: int
    t1: int = 0
    t2: int = 0

    def __post_init__(self) -> None:
        if (self.fx is None) != (self.fy is None):
            raise ValueError(f"fx and fy must both be set or both None, got {self.fx}, {self.fy}")
        if self.t2 < 0 or self.t1 < 0:
            raise ValueError(f"times must be >= 0 ms, got t1={self.t1}, t2={self.t2}")

    @property
    def release(self) -> tuple[int, int] | None:
        """The absolute release point, or ``None`` when no focus point was given."""
        if self.fx is None or self.fy is None:
            return None
        return (self.fx + self.dx, self.fy + self.dy)


class GameBackend(abc.ABC):
    """What a protocol server needs from a game: six abstract methods; the others have the
    defaults documented on each (a ``NotImplementedError`` becomes the refusal reply).

    Every method returns promptly except :meth:`shoot` with ``fast=False`` (a *safe* shot),
    which returns once the scene has settled, as the real server does.
    """

    # --- session ---------------------------------------------------------------------
    def configure(self, team_id: int, mode: int | None = None) -> tuple[int, int, int]:
        """Register a team; return ``(round, time_limit_minutes, n_levels)``; round 0 rejects."""
        return (1, 0, self.number_of_levels())

    # --- observation -----------------------------------------------------------------
    @abc.abstractmethod
    def screenshot(self) -> np.ndarray:
        """The current screen, shape (H, W, 3), dtype uint8, RGB, top row first."""

    @abc.abstractmethod
    def state(self) -> GameState:
        """The game state shown now."""

    def ground_truth(self, noisy: bool = False) -> str:
        """The SAIL-ON GeoJSON ground truth as JSON text (see ../shared/science-birds.md §2)."""
        raise NotImplementedError("this backend has no ground truth")

    # --- actions ---------------------------------------------------------------------
    @abc.abstractmethod
    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        """Make one shot; ``True`` when accepted (which, as in the game, need not mean it flew)."""

    def zoom_out(self) -> bool:
        return True

    def zoom_in(self) -> bool:
        return True

    def click_in_centre(self) -> bool:
        return True

    def set_simulation_speed(self, speed: int) -> bool:
        """Accept a simulation speed 0-100 (Science Birds documents 0-50, Phy-Q sends 100)."""
        return 0 <= speed <= MAX_SIMULATION_SPEED

    def focus_point(self) -> tuple[int, int] | None:
        """The sling's focus point in screen px (y down), for the 4-int polar shot (32/42)
        that gives only r and θ; ``None`` when this game does not say (the shot is refused)."""
        return None

    def shoot_and_record_ground_truth(self, shot: Shot, frequency: int) -> list[str]:
        """SAIL-ON's 38: a safe shot, with the ground truth (JSON text) every ``frequency``
        frames of the flight. This default records one frame, once the scene has settled;
        nothing when the shot is refused."""
        return [self.ground_truth(False)] if self.shoot(shot, fast=False) else []

    # --- levels ----------------------------------------------------------------------
    @abc.abstractmethod
    def number_of_levels(self) -> int:
        """How many levels this game has (levels are numbered from 1)."""

    @abc.abstractmethod
    def load_level(self, level: int) -> bool:
        """Load level ``level`` (1-based; 0 = the current one); ``False`` if there is none."""

    @abc.abstractmethod
    def current_level(self) -> int:
        """The level being played, 1-based."""

    def restart_level(self) -> bool:
        return self.load_level(self.current_level())

    def load_next_available_level(self) -> int:
        """Load the level after the current one (wrapping round); return its number."""
        n = self.current_level() % self.number_of_levels() + 1
        self.load_level(n)
        return n

    # --- scores ----------------------------------------------------------------------
    def my_scores(self) -> list[int]:
        """Best score this agent reached per level, level 1 first."""
        return [0] * self.number_of_levels()

    def best_scores(self) -> list[int]:
        """Best score of any agent per level, level 1 first."""
        return self.my_scores()

    def current_level_score(self) -> int:
        return 0

    # --- SAIL-ON novelty evaluation (66-69): accepted and ignored by default ----------
    def ready_for_new_set(self, mode: int) -> NewSetInfo:
        """The readyForNewSet (68) reply: no time or interaction limit, this game's levels,
        unlimited attempts, the configure ``mode``, no novelty information."""
        return NewSetInfo(0, 0, self.number_of_levels(), 0, mode, 0, 0)

    def novelty_info(self) -> int:
        """getNoveltyInfo (69): 0, no novelty announced."""
        return 0

    def report_novelty_likelihood(self, likelihood: float, non_likelihood: float,
                                  object_ids: Sequence[int], level: int,
                                  description: str) -> bool:
        """reportNoveltyLikelihood (66): accepted."""
        return True

    def report_novelty_description(self, text: str) -> bool:
        """reportNoveltyDescription (67): accepted."""
        return True

    def close(self) -> None:  # noqa: B027 - optional hook, not abstract
        """Release resources when the connection ends."""
