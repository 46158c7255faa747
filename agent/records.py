"""The records of a run under ``--out``: one JSON line per shot, events, images, a summary.

``OUT/shots.jsonl`` holds one :class:`ShotRecord` per line, appended as each shot is made;
``OUT/events.jsonl`` one line per unusual event (reconnect, fallback, termination);
``OUT/summary.json`` the round's result, written when the run ends; screenshots and overlays
sit beside them as ``OUT/shots/NNNNN-lL-screen.png`` and ``…-overlay.png``.

What a crash or a full disk can and cannot do (:mod:`agent.files` has the primitives):

- every line is written whole or not at all, and a torn last line (a SIGKILL mid-write) is cut
  off when the folder is opened again, so it never swallows the next record;
- ``summary.json`` and the images are written under a temporary name and renamed into place;
- shot numbers run 1, 2, 3… over the whole log, across resumed runs, with no gaps and no
  duplicates; a record that cannot be written raises :class:`agent.files.RecordsError` (the
  agent stops the round and says so) and leaves the log as it was;
- one run at a time: the folder is locked while a run writes to it.

Restarting with the same ``--out`` reads the log back (:meth:`ShotLog.records`): shot numbers
continue, the levels already won are known, and the policy is told what was already tried.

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

from agent.files import (
    PART_SUFFIX,
    FolderLock,
    FolderLocked,
    RecordsError,
    append_line,
    repair_tail,
    write_atomic,
)
from game.plan import ShotPlan
from game.scene import Scene

__all__ = ["FolderLocked", "RecordsError", "ShotLog", "ShotRecord", "EventLog", "read_records",
           "summarise_scene"]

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


#: The plan's fields a record holds itself; the rest of ``ShotPlan.to_json()`` is its detail.
_FLAT_PLAN_FIELDS = frozenset({"target", "target_kind", "method", "interval_deg",
                               "launch_angle_deg", "focus", "release", "dx", "dy", "tap_ms",
                               "reason", "decision_s"})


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
    score on the level after the shot (from getMyScore); ``launch_model`` the name of the launch
    model the shot was aimed with; ``plan_detail`` whatever else the plan says
    (:meth:`game.plan.ShotPlan.to_json` minus the fields above: the bird, what was tried, …);
    ``flight`` the observed flight against the model where the server showed it
    (:class:`agent.launch_model.FlightCheck`: points, RMS error px before and after
    calibrating), else None.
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
    launch_model: str | None = None
    plan_detail: dict[str, Any] = field(default_factory=dict)
    flight: dict[str, Any] | None = None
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
           state_after: str, score: int, fallbacks: tuple[str, ...], choice: str,
           launch_model: str | None = None) -> ShotRecord:
        """The record of ``plan`` shot on ``scene`` (images are added later)."""
        detail = {k: v for k, v in plan.to_json().items() if k not in _FLAT_PLAN_FIELDS}
        return cls(
            shot=shot, level=level, attempt=attempt, shot_in_attempt=shot_in_attempt,
            scene=summarise_scene(scene), method=plan.method, target=plan.target,
            target_kind=plan.target_kind, interval_deg=plan.interval_deg,
            launch_angle_deg=plan.launch_angle_deg, focus=plan.focus, release=plan.release,
            dx=plan.dx, dy=plan.dy, tap_ms=plan.tap_ms, reason=plan.reason,
            vision_s=round(vision_s, 4), decision_s=round(decision_s, 4), accepted=accepted,
            state_after=state_after, score=int(score), fallbacks=fallbacks, choice=choice,
            launch_model=launch_model, plan_detail=detail,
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


def read_jsonl(path: Path) -> Iterator[dict[str, Any]]:
    """The JSON objects of a log, one per line, oldest first; a line that is not JSON (a torn
    write an older version left mid-file) is skipped with a warning."""
    if not path.exists():
        return
    with path.open(encoding="utf-8", errors="replace") as fh:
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


def read_records(folder: str | Path) -> list[dict[str, Any]]:
    """Every shot record of a records folder, oldest first (no lock: for readers)."""
    return list(read_jsonl(Path(folder) / SHOTS_FILE))


class ShotLog:
    """The records folder of one run: appends shot records and events, writes images and the
    summary, reads an earlier run's records back. Only one run at a time may hold a folder.

    Opening it locks the folder (:class:`agent.files.FolderLock`: :class:`FolderLocked` if
    another run has it), cuts a torn last line off each log (:func:`agent.files.repair_tail`:
    the number of bytes cut is in :attr:`repaired`) and removes half-written images of a
    killed run. Shot numbers continue from the highest in the log; :meth:`append` refuses any
    other number, so the log has no gaps and no duplicates. The first record of a run removes
    an earlier run's ``summary.json`` (it no longer describes the log; the run writes its own
    at the end), so a summary, where there is one, always agrees with the log. Every write is
    whole or absent (:mod:`agent.files`); a failed record write raises :class:`RecordsError`.
    :meth:`close` releases the folder.

    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> slog = ShotLog(d)
    >>> slog.next_shot_number()
    1
    >>> _ = slog.event("reconnect", attempt=1)
    >>> [e["event"] for e in slog.events()]
    ['reconnect']
    >>> slog.close()
    """

    def __init__(self, folder: str | Path, *, save_images: bool = True) -> None:
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            if save_images:
                (self.folder / IMAGES_DIR).mkdir(exist_ok=True)
        except OSError as exc:
            raise RecordsError(f"cannot create the records folder {self.folder}: "
                               f"{exc.strerror or exc}") from exc
        self._lock: FolderLock | None = FolderLock(self.folder)
        self.save_images = save_images
        self.shots_path = self.folder / SHOTS_FILE
        self.events_path = self.folder / EVENTS_FILE
        self.summary_path = self.folder / SUMMARY_FILE
        try:
            self.repaired = {p.name: repair_tail(p) for p in (self.shots_path, self.events_path)}
            for part in (self.folder / IMAGES_DIR).glob("*" + PART_SUFFIX):
                part.unlink(missing_ok=True)  # an image a killed run was writing
        except BaseException:
            self.close()
            raise
        self._last = max((int(r["shot"]) for r in self.records()
                          if isinstance(r.get("shot"), int)), default=0)
        self._appended = False

    # --- reading --------------------------------------------------------------------------
    def records(self) -> Iterator[dict[str, Any]]:
        """Every shot record in the log, oldest first, as dicts."""
        return read_jsonl(self.shots_path)

    def events(self) -> Iterator[dict[str, Any]]:
        return read_jsonl(self.events_path)

    def next_shot_number(self) -> int:
        return self._last + 1

    # --- writing --------------------------------------------------------------------------
    @staticmethod
    def _line(obj: Mapping[str, Any]) -> str:
        return json.dumps(jsonable(dict(obj)), separators=(",", ":"))

    def append(self, record: ShotRecord) -> None:
        """Append ``record`` (numbered :meth:`next_shot_number`, else ``ValueError``); raises
        :class:`RecordsError` when it cannot be written (the log is then unchanged)."""
        if record.shot != self.next_shot_number():
            raise ValueError(f"expected shot number {self.next_shot_number()} next in "
                             f"{self.shots_path}, got {record.shot}")
        if not self._appended:  # an earlier run's summary no longer describes the log
            self.summary_path.unlink(missing_ok=True)
            self._appended = True
        append_line(self.shots_path, self._line(record.to_json()))
        self._last = record.shot

    def event(self, name: str, **fields: Any) -> dict[str, Any]:
        """Log one event line (``{"event": name, "time": …, **fields}``) and return it;
        :class:`RecordsError` when it cannot be written."""
        obj = {
            "event": name,
            "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            **fields,
        }
        append_line(self.events_path, self._line(obj))
        return obj

    def image_path(self, shot: int, level: int, kind: str) -> Path:
        """Where shot ``shot``'s ``kind`` image ("screen" or "overlay") goes."""
        return self.folder / IMAGES_DIR / f"{shot:05d}-l{level}-{kind}.png"

    def save_png(self, image: np.ndarray, path: Path) -> str | None:
        """Write an (H, W, 3) uint8 RGB image as PNG (atomically); return its path relative to
        the folder, or ``None`` when images are off or it failed.

        Images are a convenience: a failure is logged and gives ``None``; a full disk also
        turns images off for the rest of the run (the records themselves come first).
        """
        if not self.save_images:
            return None
        try:
            pic = Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8))
            write_atomic(path, lambda fh: pic.save(fh, format="PNG", compress_level=1))
        except (ValueError, TypeError) as exc:  # an odd array
            log.warning("could not write %s: %s", path, exc)
            return None
        except RecordsError as exc:
            log.warning("%s", exc)
            if exc.disk_full:
                self.save_images = False
                log.error("the disk is full: no more images in %s this run", self.folder)
            return None
        return path.relative_to(self.folder).as_posix()

    def write_summary(self, summary: Mapping[str, Any]) -> None:
        """``OUT/summary.json``, atomically. If it cannot be written, the stale summary of an
        earlier run is removed (it would disagree with the log) and :class:`RecordsError`
        raised."""
        text = json.dumps(jsonable(dict(summary)), indent=1) + "\n"
        try:
            write_atomic(self.summary_path, lambda fh: fh.write(text.encode("utf-8")))
        except RecordsError:
            self.summary_path.unlink(missing_ok=True)
            raise

    def close(self) -> None:
        """Release the folder (idempotent)."""
        lock, self._lock = self._lock, None
        if lock is not None:
            lock.release()


class EventLog:
    """One clear log line (logger ``agent.events``) and one ``events.jsonl`` line per event
    (without a shot log: only the log line). Called as ``events(name, message, severity,
    **fields)``. An event line that cannot be written is logged, not raised: the shot records
    are what must not be lost, and their next write reports a full disk itself."""

    def __init__(self, shot_log: ShotLog | None) -> None:
        self.shot_log = shot_log

    def __call__(self, name: str, message: str, severity: int = logging.WARNING,
                 **fields: Any) -> None:
        logging.getLogger("agent.events").log(severity, "%s", message)
        if self.shot_log is not None:
            try:
                self.shot_log.event(name, message=message, **fields)
            except RecordsError as exc:
                log.error("could not write the event log: %s", exc)
