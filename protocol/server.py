"""``GameServer``: the game's side of the AIBirds protocol, over any :class:`GameBackend`.

One thread accepts connections; each connection gets its own thread and its own backend from
``backend_factory()`` (one game per agent, as in the competition). The server binds
127.0.0.1 by default with ``SO_REUSEADDR`` (a restart does not hit TIME_WAIT).

Behaviour on the wire (``../shared/protocol.md``):

- an unknown MID gets the 1-byte ERR (0) and the connection goes on;
- a truncated request (EOF or ``io_timeout`` inside a body) or a client hang-up closes that
  connection only, with one log line;
- a request the backend cannot serve (it raises, or the request is malformed) gets the
  "refused" reply of the right shape (0, a 0×0 screenshot, empty text, zero scores) and a
  log line;
- polar shots (32/42 and in sequences) are converted to Cartesian before the backend sees them:
  dx = −r·cos θ, dy = r·sin θ with θ = theta×100 / 100 degrees;
- in the ``sciencebirds`` dialect a cshoot may be the 4-int absolute form (Science Birds
  ≥ 0.3.7) or the 6-int relative one: after 16 body bytes the server waits up to
  ``shot_grace_s`` for 8 more (clients send a request in one write, so they come together);
  the backend then gets ``Shot(None, None, x, y, t1, t2)`` — no focus point, ``dx, dy``
  holding the absolute release point;
- with ``time_limit_min`` set, the clock starts when the server starts serving; after the
  limit every request is answered with the single termination byte 0xFF, and
  ``drop_after_s`` (180 s, as in the competition) later all clients are dropped and the
  server stops.

Example::

    with GameServer(lambda: ReplayBackend("shots/"), port=0) as server:
        host, port = server.address
        ...
"""

from __future__ import annotations

import logging
import math
import select
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from protocol import codec
from protocol.backend import GameBackend, Shot
from protocol.codec import (
    AbsoluteShotRequest,
    Command,
    Configure,
    LoadLevel,
    SetSimulationSpeed,
    ShootSequence,
    ShotRequest,
)
from protocol.errors import ProtocolError
from protocol.messages import (
    CARTESIAN_SHOTS,
    ERR,
    FAST_SHOTS,
    MAX_SEQUENCE,
    MESSAGES,
    MID,
    SEQUENCES,
    TERMINATE,
    Dialect,
    describe,
)

log = logging.getLogger(__name__)


#: A reply: bytes, or parts for one scatter-gather send (a screenshot's pixels are not copied).
Reply = bytes | bytearray | tuple[bytes | memoryview, ...]


def _send(sock: socket.socket, reply: Reply) -> None:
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


class GameServer:
    """A threaded AIBirds protocol server.

    ``backend_factory()`` is called once per connection. ``port=0`` picks a free port (see
    :attr:`address`). The socket is bound when the server is made; :meth:`start` serves in a
    background thread, :meth:`serve_forever` in the calling one.

    ``time_limit_min`` (minutes, fractions allowed) also fills the time-limit byte of the
    configure reply (rounded up); ``round_id`` is the round byte sent to accepted teams.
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
    ) -> None:
        if not 1 <= round_id <= 254:
            raise ValueError(f"round_id must be 1-254, got {round_id}")
        if time_limit_min is not None and not time_limit_min > 0:
            raise ValueError(f"time_limit_min must be > 0 minutes, got {time_limit_min}")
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
        self.io_timeout = io_timeout
        self.shot_grace_s = shot_grace_s
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listener.bind((host, port))
            self._listener.listen(backlog)
        except OSError:
            self._listener.close()
            raise
        self._listener.settimeout(0.2)  # the accept loop looks at the stop flag this often
        self._address: tuple[str, int] = self._listener.getsockname()[:2]
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._conns: dict[socket.socket, threading.Thread] = {}
        self._thread: threading.Thread | None = None
        self._started_at: float | None = None
        self.connections_served = 0

    # ----------------------------------------------------------------------- lifecycle
    @property
    def address(self) -> tuple[str, int]:
        """``(host, port)`` actually bound."""
        return self._address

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
        log.info("serving on %s:%d (%s dialect)", *self._address, self.dialect.value)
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
                except OSError:
                    if self._stop.is_set():
                        break
                    raise
                self._spawn(sock, peer)
        finally:
            self._stop.set()
            self._close_all()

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

    def _recv_exact(self, sock: socket.socket, n: int, what: str) -> bytes:
        buf = bytearray(n)
        view = memoryview(buf)
        off = 0
        while off < n:
            try:
                k = sock.recv_into(view[off:])
            except TimeoutError:
                raise _Truncated(
                    f"truncated {what} request: expected {n} body bytes, got {off} in"
                    f" {self.io_timeout:g} s"
                ) from None
            if k == 0:
                raise _Truncated(
                    f"truncated {what} request: expected {n} body bytes, got {off} then EOF"
                )
            off += k
        return bytes(buf)

    def _read_body(self, sock: socket.socket, mid: MID) -> bytes:
        what = describe(mid)
        if mid in SEQUENCES:
            head = self._recv_exact(sock, 1, what)
            return head + self._recv_exact(sock, codec.SEQUENCE_ENTRY * head[0], what)
        size = codec.body_size(mid, self.dialect)
        assert size is not None
        body = self._recv_exact(sock, size, what) if size else b""
        if mid in CARTESIAN_SHOTS and self.dialect.is_science_birds:
            # 4-int absolute or 6-int relative form: the longer one's 8 bytes come with it.
            ready, _, _ = select.select([sock], [], [], self.shot_grace_s)
            if ready and sock.recv(1, socket.MSG_PEEK):
                body += self._recv_exact(sock, 8, what)
        return body

    def _serve_connection(self, sock: socket.socket, peer: Any) -> None:
        name = f"{peer[0]}:{peer[1]}"
        backend: GameBackend | None = None
        try:
            try:
                backend = self.backend_factory()
            except Exception as exc:  # a broken factory must not take the server down
                log.error("client %s: the backend factory failed (%r); closing", name, exc)
                return
            log.info("client %s connected", name)
            while not self._stop.is_set():
                sock.settimeout(None)  # an agent may think for as long as it likes
                first = sock.recv(1)
                if not first:
                    log.info("client %s disconnected", name)
                    return
                sock.settimeout(self.io_timeout)
                mid_byte = first[0]
                if mid_byte not in MESSAGES:
                    log.info("client %s: %s, answering ERR", name, describe(mid_byte))
                    sock.sendall(bytes((TERMINATE if self.time_up() else ERR,)))
                    continue
                mid = MID(mid_byte)
                body = self._read_body(sock, mid)
                if self.time_up():
                    sock.sendall(bytes((TERMINATE,)))
                    continue
                _send(sock, self._reply(backend, mid, body, name))
        except _Truncated as exc:
            log.warning("client %s: %s; closing the connection", name, exc)
        except OSError as exc:
            if not self._stop.is_set():
                log.warning("client %s: connection lost (%s); closing it", name, exc)
        except Exception as exc:  # a bug here must cost one connection, never the server
            log.exception("client %s: unexpected error %r; closing the connection", name, exc)
        finally:
            try:
                sock.close()
            except OSError:
                pass
            if backend is not None:
                try:
                    backend.close()
                except Exception as exc:
                    log.warning("client %s: backend.close() failed: %r", name, exc)
            # Last: stop() joins the threads it finds here, so a connection leaves only once
            # its backend is closed (else stop() could return before backend.close()).
            with self._lock:
                self._conns.pop(sock, None)

    # ----------------------------------------------------------------------- dispatch
    def _n_levels(self, backend: GameBackend) -> int:
        try:
            return max(0, min(255, int(backend.number_of_levels())))
        except Exception:
            return 0

    def _reply(self, backend: GameBackend, mid: MID, body: bytes, name: str) -> Reply:
        """The reply bytes to one request; the backend's failures become refusals."""
        n_shots = body[0] if mid in SEQUENCES and body else 0
        try:
            request = codec.decode_body(mid, body, self.dialect)
            return self._dispatch(backend, request)
        except (ProtocolError, ValueError, NotImplementedError) as exc:
            log.warning("client %s: %s refused: %s", name, describe(mid), exc)
        except Exception as exc:
            log.exception("client %s: backend failed on %s: %r", name, describe(mid), exc)
        return codec.error_reply(
            mid, self.dialect, n_levels=self._n_levels(backend), n_shots=n_shots
        )

    def _shot(self, s: ShotRequest) -> Shot:
        if s.polar:
            dx, dy = codec.polar_to_cartesian(s.a, s.b)
        else:
            dx, dy = s.a, s.b
        return Shot(s.fx, s.fy, dx, dy, s.t1, s.t2)

    def _scores(self, backend: GameBackend, scores: list[int]) -> list[int]:
        if self.dialect.is_science_birds:
            return [int(s) for s in scores]
        n = self._n_levels(backend)  # aibirds: exactly the count the configure reply gave
        return ([int(s) for s in scores] + [0] * n)[:n]

    def _dispatch(self, backend: GameBackend, req: codec.Request) -> Reply:
        d = self.dialect
        if isinstance(req, Configure):
            round_, limit, levels = backend.configure(req.team_id, req.mode)
            if self.time_limit_min is not None:
                limit = math.ceil(self.time_limit_min)
            reply = (self.round_id if round_ else 0, max(0, min(255, int(limit))),
                     max(0, min(255, int(levels))))
            return codec.encode_reply(MID.CONFIGURE, reply, d)
        if isinstance(req, ShotRequest):
            ok = backend.shoot(self._shot(req), fast=req.mid in FAST_SHOTS)
            return codec.encode_reply(req.mid, ok, d)
        if isinstance(req, AbsoluteShotRequest):
            shot = Shot(None, None, req.x, req.y, req.t1, req.t2)
            return codec.encode_reply(req.mid, backend.shoot(shot, fast=req.mid in FAST_SHOTS), d)
        if isinstance(req, ShootSequence):
            if len(req.shots) > MAX_SEQUENCE:
                raise ValueError(f"at most {MAX_SEQUENCE} shots per sequence, got {len(req.shots)}")
            fast = req.mid in FAST_SHOTS
            results = [bool(backend.shoot(self._shot(s), fast=fast)) for s in req.shots]
            return codec.encode_reply(req.mid, results, d)
        if isinstance(req, LoadLevel):
            return codec.encode_reply(MID.LOAD_LEVEL, backend.load_level(req.level), d)
        if isinstance(req, SetSimulationSpeed):
            ok = backend.set_simulation_speed(req.speed)
            return codec.encode_reply(MID.SET_SIMULATION_SPEED, ok, d)
        assert isinstance(req, Command)
        m = req.mid
        if m is MID.DO_SCREENSHOT:
            return codec.screenshot_parts(backend.screenshot())
        if m in (MID.GET_GROUND_TRUTH_WITH_SCREENSHOT, MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT):
            text = backend.ground_truth(m is MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT)
            return (codec.encode_text(text), *codec.screenshot_parts(backend.screenshot()))
        handlers: dict[MID, Callable[[], Any]] = {
            MID.GET_STATE: backend.state,
            MID.GET_BEST_SCORES: lambda: self._scores(backend, backend.best_scores()),
            MID.GET_MY_SCORE: lambda: self._scores(backend, backend.my_scores()),
            MID.GET_CURRENT_LEVEL: backend.current_level,
            MID.GET_NUMBER_OF_LEVELS: backend.number_of_levels,
            MID.FULLY_ZOOM_OUT: backend.zoom_out,
            MID.FULLY_ZOOM_IN: backend.zoom_in,
            MID.CLICK_IN_CENTRE: backend.click_in_centre,
            MID.RESTART_LEVEL: backend.restart_level,
            MID.LOAD_NEXT_AVAILABLE_LEVEL: backend.load_next_available_level,
            MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT: lambda: backend.ground_truth(False),
            MID.GET_NOISY_GROUND_TRUTH_WITHOUT_SCREENSHOT: lambda: backend.ground_truth(True),
            MID.GET_CURRENT_LEVEL_SCORE: backend.current_level_score,
        }
        return codec.encode_reply(m, handlers[m](), d)
