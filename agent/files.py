"""Files that cannot be torn: whole lines, atomic replacements, one writer per folder.

The records folder (:mod:`agent.records`) is written through these three primitives:

- :func:`append_line` adds one line to a log and either the whole line lands or none of it: a
  failed or interrupted write (a full disk, Ctrl-C, SIGTERM) is cut back to where the line
  started before the error goes on;
- :func:`repair_tail` cuts a torn last line (a SIGKILL mid-write, a power cut) off a log before
  anything is appended, so the next record starts on a fresh line and is never glued to it;
- :func:`write_atomic` writes a file under a temporary name beside it and renames it into place:
  readers see the old file or the new one, never half of one.

:class:`FolderLock` holds an exclusive ``fcntl.flock`` on ``DIR/.lock`` for as long as a run
writes there; a second run on the same folder gets :class:`FolderLocked`, whose message names
the holder (pid, host, start time) as the holder wrote it into the lock file.

A write that fails raises :class:`RecordsError` — deliberately not an ``OSError``: the agent
treats an ``OSError`` as a dropped connection, but a full disk is not one, and it must stop the
round loudly instead of being retried.
"""

from __future__ import annotations

import errno
import fcntl
import json
import logging
import os
import socket
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

log = logging.getLogger(__name__)

LOCK_FILE = ".lock"
#: Suffix of a file being written by :func:`write_atomic` (left over only by a kill).
PART_SUFFIX = ".part"


class RecordsError(RuntimeError):
    """A record could not be written (disk full, permissions): the message names the file and
    the system's reason; ``disk_full`` when the reason is ENOSPC or EDQUOT."""

    def __init__(self, message: str, *, disk_full: bool = False) -> None:
        super().__init__(message)
        self.disk_full = disk_full


class FolderLocked(RuntimeError):
    """Another run writes to the records folder (the message says which)."""


def _failure(path: Path, what: str, exc: OSError) -> RecordsError:
    full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
    why = "the disk is full" if full else (exc.strerror or str(exc))
    return RecordsError(f"cannot {what} {path}: {why}", disk_full=full)


def _cut_back(fh: IO[bytes], size: int) -> None:
    """Truncate ``fh`` to ``size`` bytes (undo a partial write); a device cannot be cut."""
    try:
        fh.truncate(size)
    except OSError as exc:  # e.g. /dev/full, or the disk failing outright: logged, not hidden
        log.debug("could not cut %s back to %d bytes: %s", fh.name, size, exc)


def append_line(path: Path, line: str) -> None:
    """Append ``line`` (no newline in it) and a newline to ``path``: all of it or nothing.

    Raises :class:`RecordsError` when the write fails; whatever part of the line reached the
    file is cut off first, so the file still ends with a whole line.

    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "log.jsonl"
    >>> append_line(p, '{"a":1}'); append_line(p, '{"a":2}')
    >>> p.read_text()
    '{"a":1}\\n{"a":2}\\n'
    """
    if "\n" in line:
        raise ValueError(f"expected one line without a newline, got {line[:60]!r}")
    data = (line + "\n").encode("utf-8")
    try:
        with path.open("ab") as fh:
            start = fh.tell()
            try:
                fh.write(data)
                fh.flush()
            except BaseException:  # a full disk, or a signal mid-write: no torn line is left
                _cut_back(fh, start)
                raise
    except OSError as exc:
        raise _failure(path, "append to", exc) from exc


def repair_tail(path: Path) -> int:
    """Cut a torn last line (bytes after the last newline) off ``path``; the bytes cut.

    The torn bytes are a record that was being written when the writer died: they cannot be
    parsed, and anything appended after them would be glued onto them. They are logged.

    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "log.jsonl"
    >>> _ = p.write_bytes(b'{"a":1}\\n{"a":')
    >>> repair_tail(p), p.read_bytes()
    (5, b'{"a":1}\\n')
    """
    if not path.exists():
        return 0
    try:
        with path.open("r+b") as fh:
            size = fh.seek(0, os.SEEK_END)
            keep = _last_line_end(fh, size)
            if keep == size:
                return 0
            fh.seek(keep)
            torn = fh.read(min(size - keep, 200))
            fh.truncate(keep)
    except OSError as exc:
        raise _failure(path, "repair", exc) from exc
    log.warning("%s ended in a torn line (%d bytes, a write cut short: %r); removed it",
                path, size - keep, torn[:80])
    return size - keep


def _last_line_end(fh: IO[bytes], size: int) -> int:
    """The offset just after the file's last newline (0 if there is none)."""
    pos = size
    while pos > 0:
        step = min(4096, pos)
        fh.seek(pos - step)
        chunk = fh.read(step)
        cut = chunk.rfind(b"\n")
        if cut >= 0:
            return pos - step + cut + 1
        pos -= step
    return 0


def write_atomic(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """Write ``path`` by calling ``write(fh)`` on a temporary file beside it, then rename it
    into place (readers see the old file or the new one). Raises :class:`RecordsError`; the
    temporary file is removed on any failure.

    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "summary.json"
    >>> write_atomic(p, lambda fh: fh.write(b"{}\\n"))
    >>> p.read_text(), sorted(x.name for x in p.parent.iterdir())
    ('{}\\n', ['summary.json'])
    """
    part = path.with_name(path.name + PART_SUFFIX)
    try:
        try:
            with part.open("wb") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())  # the data is on disk before the name points at it
            os.replace(part, path)
        except BaseException:
            part.unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise _failure(path, "write", exc) from exc


class FolderLock:
    """An exclusive lock on ``folder`` (``flock`` on ``folder/.lock``) held until
    :meth:`release`; raises :class:`FolderLocked` naming the holder when another process (or
    another open :class:`FolderLock` in this one) has it.

    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> first = FolderLock(d)
    >>> try:
    ...     FolderLock(d)
    ... except FolderLocked as exc:
    ...     print(str(exc).split(" (")[0])
    records folder ... is in use by pid ...
    >>> first.release(); FolderLock(d).release()
    """

    def __init__(self, folder: Path) -> None:
        self.path = folder / LOCK_FILE
        self._fd: int | None = None
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise _failure(self.path, "open the lock", exc) from exc
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_holder(fd)
            os.close(fd)
            raise FolderLocked(f"records folder {folder} is in use by {holder} (its lock "
                               f"{self.path} is held); give this run another --out") from None
        except OSError as exc:  # a file system without flock: go on, but say so
            log.warning("cannot lock %s (%s); make sure no other run writes there", folder, exc)
        self._fd = fd
        stamp = {"pid": os.getpid(), "host": socket.gethostname(),
                 "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(stamp) + "\n").encode(), 0)
        except OSError as exc:  # the lock holds without the note of who holds it
            log.warning("could not write who holds %s: %s", self.path, exc)

    def release(self) -> None:
        """Let go of the lock (idempotent). The lock file stays: removing it would race a
        run that is opening it."""
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)  # closing the descriptor releases the flock


def _read_holder(fd: int) -> str:
    """Who holds the lock, from what it wrote into the lock file."""
    try:
        raw = os.pread(fd, 400, 0).decode("utf-8", "replace")
        info = json.loads(raw)
        return f"pid {info['pid']} on {info['host']} since {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "another run (its lock file names no holder)"
