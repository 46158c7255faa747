"""Small socket helpers shared by the client and the server: waiting for bytes, draining.

``poll`` where the platform has it (``select.select`` fails on descriptors above 1023, which a
server with many connections reaches), ``select`` elsewhere.
"""

from __future__ import annotations

import select
import socket
import time

#: Most bytes :func:`drain` discards in one go, and how long it may take in all.
DRAIN_LIMIT = 1024 * 1024
DRAIN_MAX_S = 2.0


def readable(sock: socket.socket, timeout: float) -> bool:
    """Whether ``sock`` has a byte (or EOF) to read within ``timeout`` seconds (≥ 0)."""
    timeout = max(0.0, timeout)
    if hasattr(select, "poll"):
        poller = select.poll()
        poller.register(sock, select.POLLIN | select.POLLPRI)
        return bool(poller.poll(timeout * 1000.0))
    ready, _, _ = select.select([sock], [], [], timeout)
    return bool(ready)


def has_data(sock: socket.socket, timeout: float) -> bool:
    """Whether a byte of data (not EOF, not an error) arrives within ``timeout`` seconds."""
    if not readable(sock, timeout):
        return False
    try:
        return bool(sock.recv(1, socket.MSG_PEEK | socket.MSG_DONTWAIT))
    except (BlockingIOError, InterruptedError):
        return False
    except OSError:
        return False


def drain(sock: socket.socket, quiet_s: float, limit: int = DRAIN_LIMIT) -> tuple[bytes, int, bool]:
    """Read and discard what ``sock`` sends until it is quiet for ``quiet_s`` seconds.

    Bounded by ``limit`` bytes and :data:`DRAIN_MAX_S` seconds. Returns ``(head, count, eof)``:
    the first 16 bytes discarded, how many in all, and whether the peer closed the stream.
    """
    head = bytearray()
    count = 0
    end = time.monotonic() + DRAIN_MAX_S
    while count < limit and time.monotonic() < end:
        if not readable(sock, quiet_s):
            return bytes(head), count, False
        try:
            chunk = sock.recv(min(65536, limit - count), socket.MSG_DONTWAIT)
        except (BlockingIOError, InterruptedError):
            continue
        except OSError:
            return bytes(head), count, True
        if not chunk:
            return bytes(head), count, True
        if len(head) < 16:
            head += chunk[: 16 - len(head)]
        count += len(chunk)
    return bytes(head), count, False
