"""The world the policy simulates: what the agent perceives, as a simulator level.

A :class:`Sight` is the current scene (after the shots so far) as a
:class:`simulator.levels.Level` — world units, y up, the level's own camera — with the screen
size it is seen at and the last shot's observed trail. Where it comes from is a
:data:`WorldSource`: the agent's is the server's ground truth rebuilt by
:mod:`simulator.reconstruct` where the server offers it, else vision's scene rebuilt the same
way; the in-process benchmark's is the simulator's own state (:mod:`strategy.physics.truth`).
The policy never reads a level file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from game.camera import Camera, sling_box
from game.scene import Scene
from simulator.levels import Level
from simulator.view import camera_for


class SightError(ValueError):
    """A sight that cannot be simulated (the message says what was expected)."""


@dataclass(frozen=True)
class Sight:
    """``level`` the scene now (world units, y up; its birds the queue, the one on the sling
    first); ``width`` × ``height`` the screenshot size (px); ``trail_px`` the last launched
    bird's observed flight (screen px, y down), or () when not known; ``source`` one word:
    where the sight came from ("truth", "vision", "oracle")."""

    level: Level
    width: int = 840
    height: int = 480
    trail_px: tuple[tuple[float, float], ...] = ()
    source: str = "oracle"

    def __post_init__(self) -> None:
        if self.width < 16 or self.height < 16:
            raise SightError(f"Sight: expected a screen of at least 16×16 px, got "
                             f"{self.width}×{self.height}")
        if not self.level.birds:
            raise SightError("Sight: expected a level with a bird to shoot, got none")

    @property
    def camera(self) -> Camera:
        """The level's zoomed-out camera at this screen size."""
        return camera_for(self.level, self.width, self.height)

    @property
    def sling(self) -> tuple[int, int, int, int]:
        """The sling box (x, y, w, h) screen px, as the game draws it."""
        return sling_box(self.camera, self.level.slingshot)

    @property
    def bird(self) -> str:
        """The bird on the sling ("BirdRed", …)."""
        return self.level.birds[0]


#: Where a policy gets the world of a scene: None when it cannot be had (no ground truth, no
#: reconstruction) — the policy then decides by its rules.
WorldSource = Callable[[Scene], "Sight | None"]
