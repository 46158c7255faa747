"""The shot log: one JSON line per shot under ``--out``, and reading it back to resume.

``OUT/shots.jsonl`` holds one :class:`ShotRecord` per line, appended and flushed as each shot
is made, so a run that is killed loses at most the shot in flight; ``OUT/events.jsonl`` holds
one line per unusual event (reconnect, fallback, termination). Screenshots and overlays sit
beside them as ``OUT/shots/NNNNN-lL-screen.png`` and ``…-overlay.png``. Restarting with the
same ``--out`` reads the log back (:meth:`ShotLog.records`): shot numbers continue and the
levels already won are known. A torn last line (a kill mid-write) is skipped with a warning.

Coordinates in a record are screen pixels (y down); angles degrees CCW from +x, y up.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

SHOTS_FILE = "shots.jsonl"
EVENTS_FILE = "events.jsonl"
IMAGES_DIR = "shots"


def _jsonable(value: Any) -> Any:
    """Tuples to lists, numpy scalars to Python numbers, recursively."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def summarise_scene(scene: Any) -> dict[str, Any]:
    """A small JSON summary of a vision ``Scene`` (duck-typed; missing parts are left out).

    Holds the sling box, the counts of pigs / blocks / TNT, pig centres, birds by type, the
    bird on the sling and vision's ``reason`` ("" when the sling was found).
    """
    out: dict[str, Any] = {}
    sling = getattr(scene, "sling", None)
    out["sling"] = None if sling is None else list(getattr(sling, "box", sling))
    out["reason"] = getattr(scene, "reason", "")
    pigs = list(getattr(scene, "pigs", ()) or ())
    out["pigs"] = [[getattr(p, "x", 0), getattr(p, "y", 0)] for p in pigs]
    birds: dict[str, int] = {}
    for b in getattr(scene, "birds", ()) or ():
        kind = str(getattr(b, "type", "?"))
        birds[kind] = birds.get(kind, 0) + 1
    out["birds"] = birds
    try:
        out["bird_on_sling"] = getattr(scene, "bird_on_sling", None)
    except Exception:  # a scene without a sling may not know; the summary must not fail
        out["bird_on_sling"] = None
    out["blocks"] = len(getattr(scene, "blocks", ()) or ())
    out["tnt"] = len(getattr(scene, "tnt", ()) or ())
    return _jsonable(out)


@dataclass(frozen=True)
class ShotRecord:
    """One shot as logged: what was seen, what was chosen, what came of it.

    ``shot`` is the 1-based number of the shot over the whole log (continued on resume);
    ``attempt`` the 1-based attempt at the level in this run; ``screenshot``/``overlay`` paths
    relative to the log's folder (``None`` when images are off); ``plan`` fields follow
    ``strategy.rules.ShotPlan``; ``fallbacks`` names every fallback taken for this shot;
    ``choice`` how the plan was chosen (quick, cached, deep, remembered, fan, explore: see
    :mod:`strategy.memory`);
    ``state_after`` the game state name once the scene settled (``TERMINATED`` or
    ``CONNECTION_LOST`` when the round or the connection ended before it could be read, the shot
    perhaps made); ``score`` the agent's best
    score on the level after the shot (from getMyScore).
    """

    shot: int
    level: int
    attempt: int
    shot_in_attempt: int
    scene: dict[str, Any]
    method: str
    target: tuple[float, float] | None
    target_kind: str | None
    interval_deg: tuple[float, float] | None
    launch_angle_deg: float | None
    focus: tuple[int, int]
    release: tuple[int, int] | None
    dx: int
    dy: int
    tap_ms: int
    reason: str
    vision_s: float
    decision_s: float
    accepted: bool
    state_after: str
    score: int
    screenshot: str | None = None
    overlay: str | None = None
    fallbacks: tuple[str, ...] = ()
    choice: str = "quick"
    time: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))

    def __post_init__(self) -> None:
        if self.shot < 1 or self.level < 1 or self.attempt < 1 or self.shot_in_attempt < 1:
            raise ValueError(
                "shot, level, attempt and shot_in_attempt are 1-based, got "
                f"{self.shot}, {self.level}, {self.attempt}, {self.shot_in_attempt}"
            )
        if self.tap_ms < 0:
            raise ValueError(f"tap_ms must be >= 0, got {self.tap_ms}")

    def to_json(self) -> dict[str, Any]:
        return _jsonable(asdict(self))


class ShotLog:
    """Appends shot records and events under ``folder``; reads an earlier run's records back.

    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> slog = ShotLog(d)
    >>> slog.next_shot_number()
    1
    >>> _ = slog.event("reconnect", attempt=1)
    >>> [e["event"] for e in slog.events()]
    ['reconnect']
    """

    def __init__(self, folder: str | Path, *, save_images: bool = True) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.save_images = save_images
        if save_images:
            (self.folder / IMAGES_DIR).mkdir(exist_ok=True)
        self.shots_path = self.folder / SHOTS_FILE
        self.events_path = self.folder / EVENTS_FILE
        self._count = sum(1 for _ in self.records())

    # --- reading --------------------------------------------------------------------------
    @staticmethod
    def _read(path: Path) -> Iterator[dict[str, Any]]:
        if not path.exists():
            return
        with path.open(encoding="utf-8") as fh:
            for lineno, line in enumerate(fh, start=1):
                line = line.strip()
                if not line:
                    continue
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    log.warning("%s line %d is not JSON (a torn write?); skipped", path, lineno)
                    continue
                if isinstance(rec, dict):
                    yield rec

    def records(self) -> Iterator[dict[str, Any]]:
        """Every shot record in the log, oldest first, as dicts."""
        return self._read(self.shots_path)

    def events(self) -> Iterator[dict[str, Any]]:
        return self._read(self.events_path)

    def next_shot_number(self) -> int:
        return self._count + 1

    # --- writing --------------------------------------------------------------------------
    @staticmethod
    def _append(path: Path, obj: Mapping[str, Any]) -> None:
        with path.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(_jsonable(dict(obj)), separators=(",", ":")) + "\n")
            fh.flush()

    def append(self, record: ShotRecord) -> None:
        self._append(self.shots_path, record.to_json())
        self._count = max(self._count, record.shot)

    def event(self, name: str, **fields: Any) -> dict[str, Any]:
        """Log one event line (``{"event": name, "time": …, **fields}``) and return it."""
        obj = {
            "event": name,
            "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            **fields,
        }
        self._append(self.events_path, obj)
        return obj

    def image_path(self, shot: int, level: int, kind: str) -> Path:
        """Where shot ``shot``'s ``kind`` image ("screen" or "overlay") goes."""
        return self.folder / IMAGES_DIR / f"{shot:05d}-l{level}-{kind}.png"

    def save_png(self, image: np.ndarray, path: Path) -> str | None:
        """Write an (H, W, 3) uint8 RGB image as PNG; return its path relative to the folder.

        A failure (full disk, odd array) is logged and gives ``None``: the log goes on.
        """
        if not self.save_images:
            return None
        try:
            from PIL import Image

            Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8)).save(
                path, compress_level=1
            )
        except Exception as exc:  # images are a convenience: never stop the round for one
            log.warning("could not write %s: %s", path, exc)
            return None
        return path.relative_to(self.folder).as_posix()
