"""``StaticBackend``: an in-memory game with a fixed screenshot, for tests and benchmarks.

It plays by the rules of :class:`~protocol.backend.GameBackend` without any physics: every
level shows the same image (screen pixels, (H, W, 3) uint8 RGB), the state is PLAYING, shots
are accepted and recorded in :attr:`shots` as ``(Shot, fast)``, a shot scores
``score_per_shot`` points, the ground truth is a minimal SAIL-ON GeoJSON with the ground
line, ``focus`` is the focus point 4-int polar shots start from (None: refused), and novelty
reports (66, 67) are kept in :attr:`novelty_reports`.

>>> b = StaticBackend(n_levels=3)
>>> b.screenshot().shape, b.load_level(2), b.current_level(), b.load_level(4)
((480, 840, 3), True, 2, False)
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np

from protocol.backend import GameBackend, Shot
from protocol.gamestate import GameState


class StaticBackend(GameBackend):
    """A game whose every level shows ``image`` (default: a grey 840×480 gradient)."""

    def __init__(self, image: np.ndarray | None = None, n_levels: int = 3,
                 score_per_shot: int = 100, focus: tuple[int, int] | None = None) -> None:
        if image is None:
            image = np.zeros((480, 840, 3), np.uint8)
            image[:] = np.linspace(40, 220, 840, dtype=np.uint8)[None, :, None]
        image = np.ascontiguousarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image must be (H, W, 3) uint8, got {image.shape} {image.dtype}")
        if n_levels < 1:
            raise ValueError(f"n_levels must be >= 1, got {n_levels}")
        self.image = image
        self.n_levels = n_levels
        self.score_per_shot = score_per_shot
        self.level = 1
        self.speed = 1
        self.zoom = 0  #: -1 fully out, +1 fully in
        self.shots: list[tuple[Shot, bool]] = []
        self.scores = [0] * n_levels
        self.level_score = 0
        self.closed = False
        self.team_id: int | None = None
        self.mode: int | None = None
        self.focus = focus
        #: SAIL-ON reports received (66 as a tuple of its fields, 67 as its text).
        self.novelty_reports: list[object] = []

    def configure(self, team_id: int, mode: int | None = None) -> tuple[int, int, int]:
        self.team_id, self.mode = team_id, mode
        return (1, 0, self.n_levels)

    def screenshot(self) -> np.ndarray:
        return self.image

    def state(self) -> GameState:
        return GameState.PLAYING

    def ground_truth(self, noisy: bool = False) -> str:
        h = self.image.shape[0]
        ground = {"type": "Feature", "geometry": {},
                  "properties": {"id": "0", "label": "Ground", "yindex": h - 50, "colormap": []}}
        return json.dumps([{"type": "FeatureCollection", "features": [ground]}])

    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        self.shots.append((shot, fast))
        self.level_score += self.score_per_shot
        i = self.level - 1
        self.scores[i] = max(self.scores[i], self.level_score)
        return True

    def focus_point(self) -> tuple[int, int] | None:
        return self.focus

    def report_novelty_likelihood(self, likelihood: float, non_likelihood: float,
                                  object_ids: Sequence[int], level: int,
                                  description: str) -> bool:
        self.novelty_reports.append(
            (likelihood, non_likelihood, tuple(object_ids), level, description))
        return True

    def report_novelty_description(self, text: str) -> bool:
        self.novelty_reports.append(text)
        return True

    def zoom_out(self) -> bool:
        self.zoom = -1
        return True

    def zoom_in(self) -> bool:
        self.zoom = 1
        return True

    def set_simulation_speed(self, speed: int) -> bool:
        if not super().set_simulation_speed(speed):
            return False
        self.speed = speed
        return True

    def number_of_levels(self) -> int:
        return self.n_levels

    def load_level(self, level: int) -> bool:
        if level == 0:
            level = self.level
        if not 1 <= level <= self.n_levels:
            return False
        self.level = level
        self.level_score = 0
        return True

    def current_level(self) -> int:
        return self.level

    def my_scores(self) -> list[int]:
        return list(self.scores)

    def current_level_score(self) -> int:
        return self.level_score

    def close(self) -> None:
        self.closed = True
