"""``GameServer``: the game's side of the AIBirds protocol, over any :class:`GameBackend`.

One thread accepts connections; each connection gets its own thread and its own
:class:`~protocol.session.GameSession` — one game per agent, as in the competition, built
lazily at the first request that needs it (a connection that only connects costs no game).
The server binds 127.0.0.1 by default with ``SO_REUSEADDR`` (a restart does not hit
TIME_WAIT).

It cannot be knocked over by its clients:

- at most ``max_clients`` connections are served at once; the others are accepted and closed
  at once (the client sees EOF), with one log line per burst, not per connection;
- ``accept()`` failing for want of file descriptors (EMFILE, ENFILE, ENOBUFS, ENOMEM) costs
  the waiting client its connection (a reserve descriptor is freed to accept and close it)
  and a short, growing pause — never the server;
- a connection idle for ``idle_timeout`` seconds between requests is closed;
- an unknown MID gets the 1-byte ERR and the connection goes on, but unknown bytes are
  logged once per connection (then counted), and ``max_junk`` of them in a row close it;
- a truncated request (EOF or ``io_timeout`` inside a body) or a client hang-up closes that
  connection only, with one log line; a request the backend cannot serve gets the refusal
  of the reply's shape (see :mod:`protocol.session`).

On the wire (``../shared/protocol.md``): in the ``sciencebirds`` dialect a shot may be the
4-int form (Science Birds ≥ 0.3.7) or the 6-int one: after 16 body bytes the server waits up
to ``shot_grace_s`` for 8 more (clients send a request in one write, so they come together);
the same holds for the optional fifth int of a 38 and the extras clients append to a 66.
With ``time_limit_min`` set, the clock starts when the server starts serving; after the
limit every request is answered with the single termination byte 0xFF, and ``drop_after_s``
(180 s, as in the competition) later all clients are dropped and the server stops.

Example::

    with GameServer(lambda: ReplayBackend("shots/"), port=0) as server:
        host, port = server.address
        ...
"""

from __future__ import annotations

import errno
import logging
import os
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from protocol import codec
from protocol.backend import GameBackend
from protocol.codec import ANY_TAIL, MAX_NOVELTY_TAIL
from protocol.messages import MESSAGES, MID, Dialect, describe
from protocol.session import BackendUnavailable, GameSession, ReplyParts
from protocol.sockets import has_data

log = logging.getLogger(__name__)

#: ``accept()`` errors that mean "out of descriptors or memory", not "this client failed".
RESOURCE_ERRORS = frozenset({errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM})
#: The pause after such an error grows from the first value to the second, seconds.
BACKOFF_S = (0.05, 1.0)
#: At most one log line per this many seconds for refusals and descriptor shortages.
LOG_EVERY_S = 10.0

def _send(sock: socket.socket, reply: ReplyParts) -> None:
    """Send a whole reply; parts go out with ``sendmsg`` (partial sends resumed)."""
    if not isinstance(reply, tuple):
        sock.sendall(reply)
        return
    views = [memoryview(p).cast("B") for p in reply if len(p)]
    while views:
        sent = sock.sendmsg(views)
        while sent and views:
            if sent >= len(views[0]):
                sent -= len(views.pop(0))
            else:
                views[0] = views[0][sent:]
                sent = 0


class _Truncated(Exception):
    """A request body that did not arrive (EOF or timeout); the connection is closed."""


class _Throttle:
    """Lets one log line through every ``every_s`` seconds and counts the ones held back."""

    def __init__(self, every_s: float = LOG_EVERY_S) -> None:
        self.every_s = every_s
        self._last = -float("inf")
        self._held = 0
        self._lock = threading.Lock()

    def ready(self) -> tuple[bool, int]:
        """``(log now?, lines held back since the last one)``."""
        with self._lock:
            now = time.monotonic()
            if now - self._last >= self.every_s:
                held, self._held, self._last = self._held, 0, now
                return True, held
            self._held += 1
            return False, 0


def _check_port(port: int) -> int:
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port must be 0-65535 (0 = any free port), got {port!r}")
    return port


def _positive(name: str, value: float | None, *, allow_none: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if value is None or not value > 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return float(value)


class GameServer:
    """A threaded AIBirds protocol server (see the module docstring).

    ``backend_factory()`` is called once per connection, at its first request. ``port=0``
    picks a free port (see :attr:`address`). The socket is bound when the server is made;
    :meth:`start` serves in a background thread, :meth:`serve_forever` in the calling one.

    ``time_limit_min`` (minutes, fractions allowed) also fills the time-limit byte of the
    configure reply (rounded up); ``round_id`` is the round byte sent to accepted teams.
    ``max_clients`` caps the connections served at once; ``idle_timeout`` (seconds, None =
    never) closes a connection silent between requests; ``max_junk`` unknown bytes in a row
    close a connection.
    """

    def __init__(
        self,
        backend_factory: Callable[[], GameBackend],
        host: str = "127.0.0.1",
        port: int = 2004,
        time_limit_min: float | None = None,
        round_id: int = 1,
        dialect: str = "aibirds",
        *,
        drop_after_s: float = 180.0,
        io_timeout: float = 30.0,
        shot_grace_s: float = 0.05,
        backlog: int = 32,
        max_clients: int = 64,
        idle_timeout: float | None = 900.0,
        max_junk: int = 4096,
    ) -> None:
        if not 1 <= round_id <= 254:
            raise ValueError(f"round_id must be 1-254, got {round_id}")
        if time_limit_min is not None and not time_limit_min > 0:
            raise ValueError(f"time_limit_min must be > 0 minutes, got {time_limit_min}")
        if not isinstance(max_clients, int) or max_clients < 1:
            raise ValueError(f"max_clients must be an int >= 1, got {max_clients!r}")
        if not isinstance(max_junk, int) or max_junk < 1:
            raise ValueError(f"max_junk must be an int >= 1, got {max_junk!r}")
        self.backend_factory = backend_factory
        self.time_limit_min = time_limit_min
        self.round_id = round_id
        try:
            self.dialect = Dialect(dialect)
        except ValueError:
            raise ValueError(
                f"dialect must be 'aibirds' or 'sciencebirds', got {dialect!r}"
            ) from None
        self.drop_after_s = drop_after_s
        self.io_timeout = _positive("io_timeout", io_timeout)
        self.shot_grace_s = shot_grace_s
        self.max_clients = max_clients
        self.idle_timeout = _positive("idle_timeout", idle_timeout, allow_none=True)
        self.max_junk = max_junk
        self._listener = self._bind(host, _check_port(port), backlog)
        self._address: tuple[str, int] = self._listener.getsockname()[:2]
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._conns: dict[socket.socket, threading.Thread] = {}
        self._thread: threading.Thread | None = None
        self._started_at: float | None = None
        self._reserve: int | None = None
        self._refusals = _Throttle()
        self._shortages = _Throttle()
        self.connections_served = 0
        #: Connections closed at once because ``max_clients`` were being served, and
        #: connections lost to a descriptor shortage.
        self.connections_refused = 0
        self.connections_dropped = 0

    @staticmethod
    def _bind(host: str, port: int, backlog: int) -> socket.socket:
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            listener.bind((host, port))
            listener.listen(backlog)
        except OSError:
            listener.close()
            raise
        listener.settimeout(0.2)  # the accept loop looks at the stop flag this often
        return listener

    # ----------------------------------------------------------------------- lifecycle
    @property
    def address(self) -> tuple[str, int]:
        """``(host, port)`` actually bound."""
        return self._address

    @property
    def active_connections(self) -> int:
        with self._lock:
            return len(self._conns)

    def start(self) -> GameServer:
        """Serve in a background (daemon) thread; returns ``self``."""
        if self._thread is None:
            self._thread = threading.Thread(
                target=self.serve_forever, name=f"GameServer:{self._address[1]}", daemon=True
            )
            self._thread.start()
        return self

    def serve_forever(self) -> None:
        """Accept connections until :meth:`stop` (or the end of a timed round)."""
        if self._started_at is None:
            self._started_at = time.monotonic()
        self._take_reserve()
        log.info("serving on %s:%d (%s dialect, at most %d clients)", *self._address,
                 self.dialect.value, self.max_clients)
        backoff = BACKOFF_S[0]
        try:
            while not self._stop.is_set():
                if self._past_drop_deadline():
                    log.warning("time limit + %.0f s passed: dropping all clients",
                                self.drop_after_s)
                    break
                try:
                    sock, peer = self._listener.accept()
                except TimeoutError:
                    continue
                except OSError as exc:
                    if self._stop.is_set():
                        break
                    self._accept_failed(exc, backoff)
                    backoff = min(BACKOFF_S[1], 2 * backoff)
                    continue
                backoff = BACKOFF_S[0]
                self._admit(sock, peer)
        finally:
            self._stop.set()
            self._close_all()
            self._release_reserve()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop accepting, drop every client and wait for the threads to end."""
        self._stop.set()
        try:
            self._listener.shutdown(socket.SHUT_RDWR)  # wakes a blocked accept() on Linux
        except OSError:
            pass
        self._close_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout)
        with self._lock:
            threads = list(self._conns.values())
        for t in threads:
            t.join(timeout)

    def __enter__(self) -> GameServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _close_all(self) -> None:
        with self._lock:
            socks = list(self._conns)
        for s in socks:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        try:
            self._listener.close()
        except OSError:
            pass

    # ----------------------------------------------------------------------- admission
    def _take_reserve(self) -> None:
        """Hold one spare descriptor, freed at EMFILE to accept and close a waiting client."""
        if self._reserve is None:
            try:
                self._reserve = os.open(os.devnull, os.O_RDONLY)
            except OSError:
                self._reserve = None

    def _release_reserve(self) -> None:
        if self._reserve is not None:
            os.close(self._reserve)
            self._reserve = None

    def _accept_failed(self, exc: OSError, pause: float) -> None:
        """``accept()`` failed: shed the waiting clients if descriptors ran out, then pause."""
        shortage = exc.errno in RESOURCE_ERRORS
        shed = self._shed_waiting() if shortage else 0
        go, held = self._shortages.ready()
        if go:
            what = "out of file descriptors" if shortage else "accept() failed"
            more = f" ({held} more such events not logged)" if held else ""
            log.warning("%s (%s) with %d clients connected: closed %d waiting client(s),"
                        " pausing %.2f s%s", what, exc.strerror or exc, self.active_connections,
                        shed, pause, more)
        self._stop.wait(pause)

    def _shed_waiting(self, limit: int = 4096) -> int:
        """Accept and close the clients waiting in the backlog, with the reserve descriptor
        freed for it: they see EOF at once instead of hanging in a queue nobody serves."""
        if self._reserve is None:
            return 0
        self._release_reserve()
        shed = 0
        self._listener.setblocking(False)
        try:
            while shed < limit:
                try:
                    sock, _ = self._listener.accept()
                except OSError:  # none waiting (EAGAIN), or still no descriptor
                    break
                sock.close()
                shed += 1
        finally:
            self._listener.settimeout(0.2)
            self._take_reserve()
        self.connections_dropped += shed
        return shed

    def _admit(self, sock: socket.socket, peer: Any) -> None:
        with self._lock:
            full = len(self._conns) >= self.max_clients
        if full:
            self.connections_refused += 1
            try:
                sock.close()
            except OSError:
                pass
            go, held = self._refusals.ready()
            if go:
                log.warning("refused %s:%s: %d clients are connected (--max-clients)%s",
                            peer[0], peer[1], self.max_clients,
                            f"; {held} more refused since the last such line" if held else "")
            return
        self._spawn(sock, peer)

    # ----------------------------------------------------------------------- the clock
    def time_up(self) -> bool:
        """True once the round's time limit has passed (termination replies from then on)."""
        if self.time_limit_min is None or self._started_at is None:
            return False
        return time.monotonic() - self._started_at >= self.time_limit_min * 60.0

    def _past_drop_deadline(self) -> bool:
        if self.time_limit_min is None or self._started_at is None:
            return False
        elapsed = time.monotonic() - self._started_at
        return elapsed >= self.time_limit_min * 60.0 + self.drop_after_s

    # ----------------------------------------------------------------------- connections
    def _spawn(self, sock: socket.socket, peer: Any) -> None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        t = threading.Thread(
            target=self._serve_connection, args=(sock, peer),
            name=f"GameServer-conn:{peer[1]}", daemon=True,
        )
        with self._lock:
            self._conns[sock] = t
            self.connections_served += 1
        t.start()

    def _recv_exact(self, sock: socket.socket, n: int, what: str, have: int) -> bytes:
        buf = bytearray(n)
        view = memoryview(buf)
        off = 0
        while off < n:
            try:
                k = sock.recv_into(view[off:])
            except TimeoutError:
                raise _Truncated(
                    f"truncated {what} request: expected {have + n} body bytes, got"
                    f" {have + off} in {self.io_timeout:g} s"
                ) from None
            if k == 0:
                raise _Truncated(
                    f"truncated {what} request: expected {have + n} body bytes, got"
                    f" {have + off} then EOF"
                )
            off += k
        return bytes(buf)

    def _read_body(self, sock: socket.socket, mid: MID) -> bytes:
        """The request's body: its mandatory part (counts inside it followed), then an
        optional tail that arrived with it (see the module docstring)."""
        what = describe(mid)
        body = b""
        try:
            while need := codec.body_needed(mid, body, self.dialect):
                body += self._recv_exact(sock, need, what, len(body))
        except codec.ProtocolError as exc:  # a count that cannot be: the end is lost
            raise _Truncated(f"malformed {what} request: {exc}") from None
        tail = codec.optional_tail(mid, self.dialect)
        if tail and has_data(sock, self.shot_grace_s):
            if tail == ANY_TAIL:
                body += self._take_available(sock, MAX_NOVELTY_TAIL)
            else:
                body += self._recv_exact(sock, tail, what, len(body))
        return body

    def _take_available(self, sock: socket.socket, limit: int) -> bytes:
        """What arrives within ``shot_grace_s`` of each piece, up to ``limit`` bytes."""
        out = bytearray()
        while len(out) < limit and has_data(sock, self.shot_grace_s):
            chunk = sock.recv(limit - len(out))
            if not chunk:
                break
            out += chunk
        return bytes(out)

    def _serve_connection(self, sock: socket.socket, peer: Any) -> None:
        name = f"{peer[0]}:{peer[1]}"
        session = GameSession(self.backend_factory, self.dialect, round_id=self.round_id,
                              time_limit_min=self.time_limit_min, time_up=self.time_up,
                              name=name)
        junk = _Junk(name, self.max_junk)
        try:
            log.info("client %s connected", name)
            self._requests(sock, name, session, junk)
        except _Truncated as exc:
            log.warning("client %s: %s; closing the connection", name, exc)
        except BackendUnavailable as exc:
            log.error("client %s: %s; closing the connection", name, exc)
        except OSError as exc:
            if not self._stop.is_set():
                log.warning("client %s: connection lost (%s); closing it", name, exc)
        except Exception as exc:  # a bug here must cost one connection, never the server
            log.exception("client %s: unexpected error %r; closing the connection", name, exc)
        finally:
            junk.summary()
            try:
                sock.close()
            except OSError:
                pass
            session.close()
            # Last: stop() joins the threads it finds here, so a connection leaves only once
            # its backend is closed (else stop() could return before backend.close()).
            with self._lock:
                self._conns.pop(sock, None)

    def _requests(self, sock: socket.socket, name: str, session: GameSession,
                  junk: _Junk) -> None:
        """Serve requests on one connection until EOF, idleness, junk or stop."""
        while not self._stop.is_set():
            sock.settimeout(self.idle_timeout)  # None: an agent may think as long as it likes
            try:
                first = sock.recv(1)
            except TimeoutError:
                log.info("client %s: idle for %g s; closing the connection", name,
                         self.idle_timeout)
                return
            if not first:
                log.info("client %s disconnected", name)
                return
            sock.settimeout(self.io_timeout)
            mid_byte = first[0]
            if mid_byte not in MESSAGES:
                _send(sock, session.handle(mid_byte, b""))  # ERR (or 0xFF after time-up)
                if junk.add(mid_byte):
                    return
                continue
            junk.reset()
            mid = MID(mid_byte)
            body = self._read_body(sock, mid)  # read even after time-up: the stream stays whole
            _send(sock, session.handle(mid, body))


class _Junk:
    """Unknown MIDs of one connection: the first is logged, the rest counted; ``limit`` in a
    row end the connection."""

    def __init__(self, name: str, limit: int) -> None:
        self.name = name
        self.limit = limit
        self.total = 0
        self.in_a_row = 0

    def add(self, byte: int) -> bool:
        """Count one unknown byte; True when the connection should close."""
        self.total += 1
        self.in_a_row += 1
        if self.total == 1:
            log.info("client %s: %s, answering ERR (further unknown bytes are counted, not"
                     " logged)", self.name, describe(byte))
        if self.in_a_row >= self.limit:
            log.warning("client %s: %d unknown bytes in a row: not an AIBirds client; closing"
                        " the connection", self.name, self.in_a_row)
            return True
        return False

    def reset(self) -> None:
        self.in_a_row = 0

    def summary(self) -> None:
        if self.total > 1:
            log.info("client %s: %d unknown bytes were answered ERR in all", self.name,
                     self.total)
