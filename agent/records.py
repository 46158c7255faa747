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
from PIL import Image

from game.plan import ShotPlan
from game.scene import Scene

log = logging.getLogger(__name__)

SHOTS_FILE = "shots.jsonl"
EVENTS_FILE = "events.jsonl"
IMAGES_DIR = "shots"
SUMMARY_FILE = "summary.json"


def jsonable(value: Any) -> Any:
    """Tuples to lists, numpy scalars to Python numbers, recursively."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def summarise_scene(scene: Scene) -> dict[str, Any]:
    """A small JSON summary of a vision ``Scene``: the sling box, the pig centres, the birds
    by type, the bird on the sling, the counts of blocks and TNT, and vision's ``reason`` ("" when
    the sling was found)."""
    birds: dict[str, int] = {}
    for b in scene.birds:
        birds[b.type] = birds.get(b.type, 0) + 1
    return jsonable({
        "sling": None if scene.sling is None else list(scene.sling.box),
        "reason": scene.reason,
        "pigs": [[p.x, p.y] for p in scene.pigs],
        "birds": birds,
        "bird_on_sling": scene.bird_on_sling,
        "blocks": len(scene.blocks),
        "tnt": len(scene.tnt),
    })


@dataclass(frozen=True)
class ShotRecord:
    """One shot as logged: what was seen, what was chosen, what came of it.

    ``shot`` is the 1-based number of the shot over the whole log (continued on resume);
    ``attempt`` the 1-based attempt at the level in this run; ``screenshot``/``overlay`` paths
    relative to the log's folder (``None`` when images are off); the plan's fields follow
    :class:`game.plan.ShotPlan`; ``fallbacks`` names every fallback taken for this shot;
    ``choice`` how the plan was chosen (:data:`strategy.policy.CHOICES`: quick, cached, deep,
    remembered, arc, fan, sweep, explore, fallback);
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

    @classmethod
    def of(cls, shot: int, level: int, attempt: int, shot_in_attempt: int, scene: Scene,
           plan: ShotPlan, *, vision_s: float, decision_s: float, accepted: bool,
           state_after: str, score: int, fallbacks: tuple[str, ...], choice: str) -> ShotRecord:
        """The record of ``plan`` shot on ``scene`` (images are added later)."""
        return cls(
            shot=shot, level=level, attempt=attempt, shot_in_attempt=shot_in_attempt,
            scene=summarise_scene(scene), method=plan.method, target=plan.target,
            target_kind=plan.target_kind, interval_deg=plan.interval_deg,
            launch_angle_deg=plan.launch_angle_deg, focus=plan.focus, release=plan.release,
            dx=plan.dx, dy=plan.dy, tap_ms=plan.tap_ms, reason=plan.reason,
            vision_s=round(vision_s, 4), decision_s=round(decision_s, 4), accepted=accepted,
            state_after=state_after, score=int(score), fallbacks=fallbacks, choice=choice,
        )

    def label(self) -> str:
        """The overlay's caption: level, attempt, shot, method, interval, tap, outcome."""
        iv = "" if self.interval_deg is None else (
            f" [{self.interval_deg[0]:.1f}°, {self.interval_deg[1]:.1f}°]")
        return (f"level {self.level} attempt {self.attempt} shot {self.shot_in_attempt}: "
                f"{self.method}{iv} tap {self.tap_ms} ms -> {self.state_after} "
                f"(think {self.vision_s + self.decision_s:.2f} s)")

    def to_json(self) -> dict[str, Any]:
        return jsonable(asdict(self))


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
            fh.write(json.dumps(jsonable(dict(obj)), separators=(",", ":")) + "\n")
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
            Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8)).save(
                path, compress_level=1
            )
        except (OSError, ValueError, TypeError) as exc:  # images are a convenience
            log.warning("could not write %s: %s", path, exc)
            return None
        return path.relative_to(self.folder).as_posix()

    def write_summary(self, summary: Mapping[str, Any]) -> None:
        """``OUT/summary.json`` (a failure is logged: the round's result is returned anyway)."""
        path = self.folder / SUMMARY_FILE
        try:
            path.write_text(json.dumps(jsonable(dict(summary)), indent=1) + "\n",
                            encoding="utf-8")
        except OSError as exc:
            log.error("could not write %s: %s", path, exc)


class EventLog:
    """One clear log line (logger ``agent.events``) and one ``events.jsonl`` line per event
    (without a shot log: only the log line). Called as ``events(name, message, severity,
    **fields)``."""

    def __init__(self, shot_log: ShotLog | None) -> None:
        self.shot_log = shot_log

    def __call__(self, name: str, message: str, severity: int = logging.WARNING,
                 **fields: Any) -> None:
        logging.getLogger("agent.events").log(severity, "%s", message)
        if self.shot_log is not None:
            try:
                self.shot_log.event(name, message=message, **fields)
            except OSError as exc:
                log.error("could not write the event log: %s", exc)
