"""The results of a run: one :class:`Row` per task, streamed to ``DIR/results.csv``, and the
run's record ``DIR/run.json``.

``results.csv`` is appended one line per finished task, flushed and synced at once, so a run
killed at any moment keeps every task it finished; a torn last line (a kill mid-write) is cut
off when the run is resumed and that task runs again. A task appears once per time it ran
(``--retry-failed`` adds a second row for a failed task); the last row of a key counts.
``results.parquet`` is written beside it at the end when pyarrow is installed; the CSV is
always there.

``run.json`` holds what a run needs to be repeated: the package version, Python and platform,
the settings, levels (name, path, SHA-256 prefix), strategies and seeds, and one entry per
session (each start of the command on this folder: its command line, executor, tasks run).
A folder is resumed only with the same settings.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import os
import platform
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from importlib.util import find_spec
from pathlib import Path
from typing import IO, Any

from cornershot import package_version
from cornershot.eval.tasks import EvalError, Settings, Task

log = logging.getLogger(__name__)

RESULTS_CSV = "results.csv"
RESULTS_PARQUET = "results.parquet"
RUN_JSON = "run.json"


@dataclass(frozen=True)
class Row:
    """How one task went. ``won`` the level was won within ``attempts`` attempts; ``score``
    the best score reached on it; ``shots`` all shots made; ``decision_*_s`` the median and
    worst decision time (vision + planning) per shot, None without shots; ``seconds`` the
    task's wall time; ``error`` "" or why the task failed (then ``won`` is False)."""

    level: str
    group: str
    strategy: str
    seed: int
    won: bool
    score: int
    shots: int
    attempts: int
    decision_median_s: float | None
    decision_max_s: float | None
    seconds: float
    error: str
    level_sha: str

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.level, self.level_sha, self.strategy, self.seed)

    @property
    def failed(self) -> bool:
        return bool(self.error)

    def outcome(self) -> tuple[Any, ...]:
        """Every field but the measured times: equal for two runs of the same command."""
        return tuple(getattr(self, f) for f in FIELDS if f not in TIMING_FIELDS)

    def to_csv(self) -> dict[str, str]:
        out = {}
        for name, value in asdict(self).items():
            if isinstance(value, bool):
                out[name] = "1" if value else "0"
            elif value is None:
                out[name] = ""
            else:
                out[name] = str(value)
        return out

    @classmethod
    def from_csv(cls, raw: dict[str, str]) -> Row:
        """A row from its CSV fields; ``ValueError`` saying which field is bad."""
        def num(name: str, kind: type) -> Any:
            text = raw[name]
            try:
                value = kind(text)
            except (TypeError, ValueError):
                raise ValueError(f"{name}: expected a number, got {text!r}") from None
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"{name}: expected a finite number, got {text!r}")
            return value

        def opt(name: str) -> float | None:
            return None if raw[name] == "" else num(name, float)

        if raw.get("won") not in ("0", "1"):
            raise ValueError(f"won: expected 0 or 1, got {raw.get('won')!r}")
        return cls(raw["level"], raw["group"], raw["strategy"], num("seed", int),
                   raw["won"] == "1", num("score", int), num("shots", int), num("attempts", int),
                   opt("decision_median_s"), opt("decision_max_s"), num("seconds", float),
                   raw["error"], raw["level_sha"])

    @classmethod
    def failure(cls, task: Task, error: str, seconds: float = 0.0) -> Row:
        """The row of a task that could not be played or did not finish."""
        return cls(task.level, task.group, task.strategy, task.seed, False, 0, 0, 0, None, None,
                   round(seconds, 3), error, task.sha)


FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Row))
TIMING_FIELDS = frozenset({"decision_median_s", "decision_max_s", "seconds"})


def latest(rows: Iterable[Row]) -> dict[tuple[str, str, str, int], Row]:
    """The last row of each key (a retried task's newest result)."""
    out: dict[tuple[str, str, str, int], Row] = {}
    for row in rows:
        out[row.key] = row
    return out


class ResultStore:
    """``DIR/results.csv``: read what a folder holds, append rows as tasks finish."""

    def __init__(self, out: str | Path) -> None:
        self.dir = Path(out)
        self.path = self.dir / RESULTS_CSV
        self._file: IO[str] | None = None
        self._writer: csv.DictWriter | None = None

    def read(self) -> list[Row]:
        """Every readable row (a torn last line is cut off the file, a bad line skipped, each
        with one warning). Raises :class:`EvalError` for a file with other columns."""
        if not self.path.exists():
            return []
        self._cut_torn_tail()
        text = self.path.read_text(encoding="utf-8")
        reader = csv.DictReader(io.StringIO(text))
        if reader.fieldnames is not None and tuple(reader.fieldnames) != FIELDS:
            raise EvalError(f"{self.path}: columns {reader.fieldnames} are not those of "
                            f"cornershot eval ({', '.join(FIELDS)}); use another --out")
        rows = []
        for n, raw in enumerate(reader, start=2):
            try:
                if None in raw or any(v is None for v in raw.values()):
                    raise ValueError(f"expected {len(FIELDS)} fields")
                rows.append(Row.from_csv(raw))
            except ValueError as exc:
                log.warning("%s:%d: skipped a bad row (%s); its task runs again", self.path, n,
                            exc)
        return rows

    def _cut_torn_tail(self) -> None:
        data = self.path.read_bytes()
        if not data or data.endswith(b"\n"):
            return
        keep = data.rfind(b"\n") + 1
        log.warning("%s: cut a torn last line (%d bytes) left by an interrupted run",
                    self.path, len(data) - keep)
        with self.path.open("r+b") as f:
            f.truncate(keep)

    def open(self) -> None:
        """Open for appending (writing the header into a new or empty file)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._file = self.path.open("a", encoding="utf-8", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=FIELDS, lineterminator="\n")
        if new:
            self._writer.writeheader()
            self._sync()

    def append(self, row: Row) -> None:
        """Write one row and put it on disk before returning (``OSError`` if that fails)."""
        if self._writer is None:
            raise RuntimeError("ResultStore.append before open()")
        self._writer.writerow(row.to_csv())
        self._sync()

    def _sync(self) -> None:
        assert self._file is not None
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = self._writer = None

    def write_parquet(self, rows: Sequence[Row]) -> Path | None:
        """``DIR/results.parquet`` with ``rows`` when pyarrow is installed, else None."""
        if find_spec("pyarrow") is None:
            return None
        # optional dependency (a large wheel): imported only when it is there
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = self.dir / RESULTS_PARQUET
        pq.write_table(pa.Table.from_pylist([asdict(r) for r in rows]), path)
        return path


def run_record(settings: Settings, tasks: Sequence[Task], strategies: Sequence[str],
               seeds: Sequence[int]) -> dict[str, Any]:
    """What ``run.json`` says about a run (without its sessions)."""
    levels: dict[str, dict[str, str]] = {}
    for t in tasks:
        levels.setdefault(t.level, {"name": t.level, "path": t.path, "sha256": t.sha,
                                    "group": t.group})
    return {
        "cornershot": package_version(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "settings": settings.to_json(),
        "strategies": list(strategies),
        "seeds": list(seeds),
        "levels": list(levels.values()),
    }


def start_session(out: Path, record: dict[str, Any], session: dict[str, Any]) -> list[dict]:
    """Check ``DIR/run.json`` against ``record`` (same settings, else :class:`EvalError`), then
    write the record with ``session`` appended; returns the sessions so far."""
    path = out / RUN_JSON
    sessions: list[dict] = []
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(old, dict):
                raise ValueError("not a JSON object")
        except (OSError, ValueError) as exc:
            raise EvalError(f"{path}: unreadable ({exc}); use another --out") from None
        theirs = _settings_of(old)
        if theirs != record["settings"]:
            mine = record["settings"]
            diff = ", ".join(f"{k} {mine.get(k)!r} here, {theirs.get(k)!r} there"
                             for k in sorted(set(mine) | set(theirs))
                             if mine.get(k) != theirs.get(k))
            raise EvalError(f"{out} holds a run with other settings ({diff}); resume it with "
                            "the same settings or use another --out")
        sessions = list(old.get("sessions") or [])
        record = {**record, **_union(old, record)}
    sessions.append(session)
    write_json(path, {**record, "sessions": sessions})
    return sessions


def _settings_of(old: dict[str, Any]) -> dict[str, Any]:
    """An older run's settings, with the defaults of settings added since (so a folder made
    before a new option existed resumes as if it had its default)."""
    raw = old.get("settings")
    if not isinstance(raw, dict):
        return {}
    try:
        return Settings.from_json(raw).to_json()
    except (EvalError, TypeError, ValueError):
        return raw


def _union(old: dict[str, Any], new: dict[str, Any]) -> dict[str, Any]:
    """The levels, strategies and seeds of every session (a resumed run may add some)."""
    levels = {lv["name"]: lv for lv in old.get("levels") or [] if isinstance(lv, dict)}
    levels.update({lv["name"]: lv for lv in new["levels"]})
    return {
        "levels": list(levels.values()),
        "strategies": list(dict.fromkeys([*(old.get("strategies") or []), *new["strategies"]])),
        "seeds": list(dict.fromkeys([*(old.get("seeds") or []), *new["seeds"]])),
    }


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` to ``path`` atomically (a kill leaves the old file or the new one)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def now_iso() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")
