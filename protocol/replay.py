"""``ReplayBackend``: recorded screenshots served as a game, for offline replays.

The PNG files in a folder, sorted by file name, are levels 1..N. ``loadLevel(n)`` selects the
n-th (0 = the current one); the state is always PLAYING; every shot is accepted (reply 1) and
appended as one JSON line to the shot log; all scores are zero. Images are served as they are,
converted to RGB (screen pixels, (H, W, 3) uint8).

The shot log is ``<DIR name>.shots.jsonl`` in the working directory (or in the folder given
as ``out``), or the path given: never inside DIR nor beside it, so the folder of screenshots
and its parent stay untouched (they may be read-only shared data). A shot log inside DIR is
refused. When the log cannot be written (a read-only place) shots are logged through
:mod:`logging` instead, with one warning. A line::

    {"time": 1765634400.5, "level": 2, "screenshot": "b.png", "fx": 188, "fy": 273,
     "dx": -725, "dy": 83, "t1": 0, "t2": 787, "fast": false, "release": [-537, 356]}

``fx``/``fy`` (and ``release``) are ``null`` for a Science Birds absolute shot, whose
``dx``/``dy`` then hold the absolute release point.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from protocol.backend import GameBackend, Shot
from protocol.gamestate import GameState

log = logging.getLogger(__name__)

# One lock for all replay backends: each connection has its own backend, all append to a file.
_LOG_LOCK = threading.Lock()


def default_shot_log(directory: str | Path, out: str | Path | None = None) -> Path:
    """``<DIR name>.shots.jsonl`` in ``out`` (default: the working directory).

    >>> default_shot_log("/data/run1", "/tmp").as_posix()
    '/tmp/run1.shots.jsonl'
    >>> default_shot_log("/data/run1").name
    'run1.shots.jsonl'
    """
    d = Path(directory).resolve()
    return Path(out if out is not None else Path.cwd()) / f"{d.name}.shots.jsonl"


class ReplayBackend(GameBackend):
    """The PNGs in ``directory`` as levels 1..N; shots logged to ``shot_log`` (default
    :func:`default_shot_log`; see the module)."""

    def __init__(self, directory: str | Path, shot_log: str | Path | None = None) -> None:
        self.directory = Path(directory)
        if not self.directory.is_dir():
            raise ValueError(f"replay folder: expected a directory, got {str(self.directory)!r}")
        self.paths = sorted(p for p in self.directory.iterdir()
                            if p.is_file() and p.suffix.lower() == ".png")
        if not self.paths:
            raise ValueError(
                f"replay folder {str(self.directory)!r}: expected PNG files, found none"
            )
        self.shot_log = Path(shot_log) if shot_log is not None else default_shot_log(directory)
        if self.shot_log.resolve().is_relative_to(self.directory.resolve()):
            raise ValueError(f"shot log {str(self.shot_log)!r}: expected a file outside the "
                             f"replay folder {str(self.directory)!r} (its input is never "
                             "written to)")
        self.level = 1
        self._image: np.ndarray | None = None
        self._log_broken = False

    # ----------------------------------------------------------------------- observation
    def screenshot(self) -> np.ndarray:
        if self._image is None:
            path = self.paths[self.level - 1]
            try:
                with Image.open(path) as im:
                    self._image = np.ascontiguousarray(np.asarray(im.convert("RGB")))
            except (OSError, UnidentifiedImageError) as exc:
                raise ValueError(f"cannot read screenshot {path}: {exc}") from exc
        return self._image

    def state(self) -> GameState:
        return GameState.PLAYING

    # ----------------------------------------------------------------------- actions
    def shoot(self, shot: Shot, fast: bool = False) -> bool:
        record = {
            "time": round(time.time(), 3), "level": self.level,
            "screenshot": self.paths[self.level - 1].name,
            "fx": shot.fx, "fy": shot.fy, "dx": shot.dx, "dy": shot.dy,
            "t1": shot.t1, "t2": shot.t2, "fast": fast,
            "release": list(shot.release) if shot.release is not None else None,
        }
        line = json.dumps(record)
        if not self._log_broken:
            try:
                with _LOG_LOCK, self.shot_log.open("a", encoding="utf-8") as f:
                    f.write(line + "\n")
                return True
            except OSError as exc:
                self._log_broken = True
                log.warning("cannot write the shot log %s (%s); logging shots here instead",
                            self.shot_log, exc)
        log.info("shot %s", line)
        return True

    # ----------------------------------------------------------------------- levels
    def number_of_levels(self) -> int:
        return len(self.paths)

    def load_level(self, level: int) -> bool:
        if level == 0:
            return True
        if not 1 <= level <= len(self.paths):
            return False
        if level != self.level:
            self.level = level
            self._image = None
        return True

    def current_level(self) -> int:
        return self.level
