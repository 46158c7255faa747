"""Clients of the AIBirds protocol, with the organisers' method names.

:class:`GameClient` holds every request method over one ``_call`` (encode the request,
exchange it, decode and validate the reply with :func:`protocol.codec.read_reply`). Two
clients implement the exchange:

- :class:`AgentClient` (here) over TCP, against real servers and :class:`GameServer`;
- :class:`protocol.local.LocalClient` in process, over a :class:`GameBackend`, no socket.

:class:`AgentClient` writes each request in one ``sendall`` and reads the reply with
exact-length ``recv_into`` into a preallocated buffer (a screenshot lands straight in its
numpy array). Each call is bounded in time: ``timeout`` seconds in general, the shorter
``configure_timeout`` for configure and ``reconnect_timeout`` after a re-connection, until a
reply comes (a server that accepts a reconnect but never answers costs seconds, not minutes).
Failures raise the errors of :mod:`protocol.errors`:

- :class:`~protocol.errors.ServerTerminated` — the termination byte (time is up);
- :class:`~protocol.errors.ConnectionLost` — refused, EOF or reset;
- :class:`~protocol.errors.RequestTimeout` — no complete reply in time;
- :class:`~protocol.errors.ReplyMismatch` — a reply no game sends, or bytes beyond it: the
  stream is out of step and the value is not returned;
- :class:`~protocol.errors.ProtocolError` — anything else implausible.

After any of these the connection is closed (the byte stream can no longer be trusted);
``connect()`` opens a new one. Bytes a server sends unasked between two requests are read
and dropped before the next request (logged, counted in :attr:`AgentClient.stray_bytes`).
Calls from several threads are serialised (the protocol allows one request at a time).

Screenshots are (H, W, 3) uint8 RGB arrays, top row first; shots are in screen pixels
(y down). Usage::

    with AgentClient(port=2004) as client:
        round_, minutes, levels = client.configure(28888)
        client.load_level(1)
        image = client.do_screenshot()
        client.shoot(188, 273, -725, 83, 0, 787)
"""

from __future__ import annotations

import json
import logging
import math
import socket
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any, NoReturn

import numpy as np

from protocol import codec
from protocol.codec import (
    MAX_PIXELS,
    AbsoluteShotRequest,
    Command,
    Configure,
    GamePolarShotRequest,
    GroundTruthShot,
    LoadLevel,
    NewSetInfo,
    NoveltyDescription,
    NoveltyLikelihood,
    SetSimulationSpeed,
    ShootSequence,
    ShotRequest,
)
from protocol.errors import (
    ConnectionLost,
    ProtocolError,
    ReplyMismatch,
    RequestTimeout,
    ServerTerminated,
)
from protocol.gamestate import GameState
from protocol.messages import DEFAULT_LEVELS, MID, Dialect, PlayingMode, describe
from protocol.sockets import drain, has_data

log = logging.getLogger(__name__)

#: How long a stream must be quiet before a drain of stray bytes counts as done, seconds.
QUIET_S = 0.05


def _int(value: Any) -> int:
    """Pixels and milliseconds as ints; floats are rounded, not truncated."""
    return int(round(value)) if isinstance(value, float | np.floating) else int(value)


def check_seconds(name: str, value: Any) -> float:
    """``value`` as a finite number of seconds > 0, else a ``ValueError`` naming it.

    >>> check_seconds("timeout", 2)
    2.0
    """
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number of seconds > 0, got {value!r}") from None
    if not (math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"{name} must be a finite number of seconds > 0, got {value!r}")
    return seconds


def _dialect(dialect: str | Dialect) -> Dialect:
    try:
        return Dialect(dialect)
    except ValueError:
        raise ValueError(
            f"dialect must be 'aibirds' or 'sciencebirds', got {dialect!r}"
        ) from None


class GameClient:
    """Every AIBirds / Science Birds / SAIL-ON request, over :meth:`_call` (see the module).

    ``dialect`` is "aibirds" or "sciencebirds" (:mod:`protocol.messages`); ``max_pixels``
    caps a screenshot reply (:data:`protocol.codec.MAX_PIXELS`).
    """

    def __init__(self, dialect: str | Dialect = "aibirds", *,
                 max_pixels: int = MAX_PIXELS) -> None:
        self.dialect = _dialect(dialect)
        if not isinstance(max_pixels, int) or max_pixels < 1:
            raise ValueError(f"max_pixels must be a positive int, got {max_pixels!r}")
        self.max_pixels = max_pixels
        #: From the last configure reply (``None`` before): sizes aibirds score replies.
        self.round: int | None = None
        self.time_limit: int | None = None
        self.n_levels: int | None = None
        #: Set once the server sent its termination byte.
        self.terminated = False
        self._lock = threading.Lock()

    def _call(self, request: codec.Request, **read_args: Any) -> Any:
        """Send ``request`` and return its decoded reply (:func:`codec.read_reply`)."""
        raise NotImplementedError

    def _ok(self, request: codec.Request) -> bool:
        return bool(self._call(request))

    def connect(self) -> GameClient:
        return self

    def close(self) -> None:
        """Close the connection (idempotent)."""

    # the organisers' names
    def connect_to_server(self) -> GameClient:
        return self.connect()

    def disconnect_from_server(self) -> None:
        self.close()

    def __enter__(self) -> GameClient:
        return self.connect()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------------- session
    def configure(self, team_id: int, mode: int = PlayingMode.TRAINING) -> tuple[int, int, int]:
        """Register the team; returns ``(round, time_limit_minutes, n_levels)``.

        ``mode`` (0 competition, 1 training) is sent only in the ``sciencebirds`` dialect.
        A round of 0 means the server rejected the team id.
        """
        mode_ = int(mode) if self.dialect.is_science_birds else None
        round_, limit, levels = self._call(Configure(_int(team_id), mode_))
        self.round, self.time_limit, self.n_levels = round_, limit, levels
        return (round_, limit, levels)

    def set_game_simulation_speed(self, speed: int) -> bool:
        """Science Birds simulation speed (0-50 documented; this server accepts up to 100)."""
        return self._ok(SetSimulationSpeed(_int(speed)))

    # ----------------------------------------------------------------------- observation
    def do_screenshot(self) -> np.ndarray:
        """The screen now: (H, W, 3) uint8 RGB, top row first (never hard-code 840×480)."""
        image = self._call(Command(MID.DO_SCREENSHOT))
        if image.size == 0:
            raise ProtocolError(
                f"doScreenShot (11) reply: expected a screenshot, got an empty"
                f" {image.shape[1]}×{image.shape[0]} image"
            )
        return image

    def get_game_state(self) -> GameState:
        """The game state. In ``aibirds`` a 0x02 (EPISODE_MENU) may be the 2014 server's
        termination byte: a getMyScore probe tells them apart (that server then answers
        one lone 0x02 again) and raises :class:`ServerTerminated` for a time-up."""
        state = self._call(Command(MID.GET_STATE))
        if state is GameState.EPISODE_MENU and not self.dialect.is_science_birds:
            try:
                self._scores(MID.GET_MY_SCORE)
            except ServerTerminated as exc:
                raise ServerTerminated(
                    "getState (12) answered 0x02 and a getMyScore (23) probe got a lone"
                    f" termination byte: time is up ({exc})", exc.byte,
                ) from exc
        return state

    def get_current_level(self) -> int:
        """The level being played, 1-based."""
        return self._call(Command(MID.GET_CURRENT_LEVEL))

    def get_number_of_levels(self) -> int:
        return self._call(Command(MID.GET_NUMBER_OF_LEVELS))

    def _scores(self, mid: MID) -> list[int]:
        n = self.n_levels if self.n_levels is not None else DEFAULT_LEVELS
        return self._call(Command(mid), n_levels=n)

    def get_my_score(self) -> list[int]:
        """This team's best score per level, level 1 first.

        In the ``aibirds`` dialect the reply carries no count: it is read as ``n_levels``
        (from :meth:`configure`; 21 before it) × i32.
        """
        return self._scores(MID.GET_MY_SCORE)

    def get_best_scores(self) -> list[int]:
        """The best score of any team per level (sized like :meth:`get_my_score`)."""
        return self._scores(MID.GET_BEST_SCORES)

    def get_current_level_score(self) -> int:
        """The score shown now (valid in PLAYING, WON, LOST)."""
        return self._call(Command(MID.GET_CURRENT_LEVEL_SCORE))

    def get_all_level_scores(self) -> list[int]:
        return self.get_my_score()

    def get_current_score(self) -> int:
        return self.get_current_level_score()

    @staticmethod
    def _parse_ground_truth(text: str) -> Any:
        if not text.strip():
            raise ProtocolError("ground-truth reply: expected JSON, got empty text")
        try:
            return json.loads(text)
        except json.JSONDecodeError as first:
            try:  # a server with another 5-character suffix, as the organisers' clients assume
                return json.loads(text[:-5])
            except json.JSONDecodeError:
                raise ProtocolError(
                    f"ground-truth reply: expected JSON, got {text[:60]!r}…: {first}"
                ) from None

    def get_ground_truth_with_screenshot(self, noisy: bool = False) -> tuple[np.ndarray, Any]:
        """``(image, ground_truth)``: the screenshot and the parsed SAIL-ON JSON (a list)."""
        mid = (MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT if noisy
               else MID.GET_GROUND_TRUTH_WITH_SCREENSHOT)
        text, image = self._call(Command(mid))
        return image, self._parse_ground_truth(text)

    def get_ground_truth_without_screenshot(self, noisy: bool = False) -> Any:
        """The parsed SAIL-ON ground-truth JSON (a list holding one FeatureCollection)."""
        mid = (MID.GET_NOISY_GROUND_TRUTH_WITHOUT_SCREENSHOT if noisy
               else MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT)
        return self._parse_ground_truth(self._call(Command(mid)))

    def probe_ground_truth(self, timeout_s: float = 3.0) -> bool:
        """Whether the server answers ground truth (MID 62) at all, asked once and waited for
        at most ``timeout_s`` seconds (the Science Birds servers and ours answer; the 2014
        Chrome server does not). A server that does not answer leaves the stream out of step:
        the client is then closed, and the caller connects (and configures) again.
        :class:`ServerTerminated` is raised, as by any call."""
        check_seconds("timeout_s", timeout_s)
        try:
            with self._waiting_at_most(timeout_s):
                self.get_ground_truth_without_screenshot()
        except ServerTerminated:
            raise
        except ProtocolError:
            return False
        return True

    @contextmanager
    def _waiting_at_most(self, timeout_s: float) -> Iterator[None]:
        """While inside, no call waits longer than ``timeout_s`` (an in-process client never
        waits: nothing to do)."""
        yield

    def get_noisy_ground_truth_with_screenshot(self) -> tuple[np.ndarray, Any]:
        return self.get_ground_truth_with_screenshot(noisy=True)

    def get_noisy_ground_truth_without_screenshot(self) -> Any:
        return self.get_ground_truth_without_screenshot(noisy=True)

    # ----------------------------------------------------------------------- actions
    def shoot(self, fx: int, fy: int, dx: int, dy: int, t1: int = 0, t2: int = 0,
              fast: bool = False, polar: bool = False) -> bool:
        """One shot from the focus point ``(fx, fy)`` (screen px, y down).

        Cartesian: ``(dx, dy)`` = release point − focus point. ``polar=True``: ``dx`` is r
        (px) and ``dy`` is θ×100 (hundredths of a degree, as on the wire; prefer Cartesian,
        the 2014 server truncates θ to whole degrees). ``t1`` release time and ``t2`` tap time
        in ms. ``fast`` answers at once; safe shots answer once the scene settles.
        Returns the server's 1/0 (1 need not mean the bird flew).
        """
        if polar:
            mid = MID.PFAST_SHOOT if fast else MID.PSHOOT
        else:
            mid = MID.CFAST_SHOOT if fast else MID.CSHOOT
        ints = (_int(v) for v in (fx, fy, dx, dy, t1, t2))
        return self._ok(ShotRequest(mid, *ints))

    def fast_shoot(self, fx: int, fy: int, dx: int, dy: int, t1: int = 0, t2: int = 0,
                   polar: bool = False) -> bool:
        return self.shoot(fx, fy, dx, dy, t1, t2, fast=True, polar=polar)

    def shoot_absolute(self, x: int, y: int, t1: int = 0, t2: int = 0,
                       fast: bool = False) -> bool:
        """The Science Birds ≥ 0.3.7 cshoot: 4 × i32, the absolute release point (screen px)."""
        mid = MID.CFAST_SHOOT if fast else MID.CSHOOT
        return self._ok(AbsoluteShotRequest(mid, _int(x), _int(y), _int(t1), _int(t2)))

    def shoot_polar(self, r: int, theta_100: int, t1: int = 0, t2: int = 0,
                    fast: bool = False) -> bool:
        """The 4-int pshoot (32/42): r (px) and θ×100 from the game's own focus point."""
        mid = MID.PFAST_SHOOT if fast else MID.PSHOOT
        return self._ok(GamePolarShotRequest(mid, _int(r), _int(theta_100), _int(t1), _int(t2)))

    def shoot_sequence(self, shots: Sequence[Any], fast: bool = False,
                       polar: bool = False) -> list[bool]:
        """Up to 16 shots in one request (33, or 43 when ``fast``): ``Shot`` objects with a
        focus point, or 6-int tuples ``(fx, fy, dx, dy, t1, t2)`` (``(fx, fy, r, θ×100, t1,
        t2)`` when ``polar``). One bool per shot. The 2014 server never answers 43."""
        requests = codec.shot_requests(shots, polar=polar)
        mid = MID.SHOOT_SEQ_FAST if fast else MID.SHOOT_SEQ
        return self._call(ShootSequence(mid, requests), n_shots=len(requests))

    def shoot_and_record_ground_truth(self, x: int, y: int, t1: int, t2: int,
                                      frequency: int = 1) -> list[Any]:
        """SAIL-ON's 38: a safe 4-int absolute shot; the parsed ground truths recorded every
        ``frequency`` frames of its flight (a list of JSON lists)."""
        request = GroundTruthShot(_int(x), _int(y), _int(t1), _int(t2), _int(frequency))
        return [self._parse_ground_truth(t) for t in self._call(request)]

    def fully_zoom_out(self) -> bool:
        return self._ok(Command(MID.FULLY_ZOOM_OUT))

    def fully_zoom_in(self) -> bool:
        return self._ok(Command(MID.FULLY_ZOOM_IN))

    def click_in_centre(self) -> bool:
        return self._ok(Command(MID.CLICK_IN_CENTRE))

    # ----------------------------------------------------------------------- levels
    def load_level(self, level: int = 0) -> bool:
        """Load level ``level`` (1-based; 0 = the current one; ≤ 255 in ``aibirds``)."""
        return self._ok(LoadLevel(_int(level)))

    def restart_level(self) -> bool:
        return self._ok(Command(MID.RESTART_LEVEL))

    def load_next_available_level(self) -> int:
        """Science Birds: load the next level; returns its 1-based number."""
        return self._call(Command(MID.LOAD_NEXT_AVAILABLE_LEVEL))

    # ----------------------------------------------------------------------- SAIL-ON novelty
    def ready_for_new_set(self) -> NewSetInfo:
        """readyForNewSet (68): the 7 fields of the organisers' ``IIIIBBB`` reply."""
        return self._call(Command(MID.READY_FOR_NEW_SET))

    def get_novelty_info(self) -> int:
        """getNoveltyInfo (69): a signed int (negative values are data, not time-up)."""
        return self._call(Command(MID.GET_NOVELTY_INFO))

    def report_novelty_likelihood(self, likelihood: float, non_likelihood: float,
                                  object_ids: Sequence[int] = (), level: int = 0,
                                  description: str = "") -> bool:
        """reportNoveltyLikelihood (66)."""
        return self._ok(NoveltyLikelihood(float(likelihood), float(non_likelihood),
                                          tuple(_int(i) for i in object_ids), _int(level),
                                          description))

    def report_novelty_description(self, text: str) -> bool:
        """reportNoveltyDescription (67)."""
        return self._ok(NoveltyDescription(text))


class _SocketReader:
    """Exact-length reads from a socket against one deadline (a :class:`codec.Reader`)."""

    def __init__(self, sock: socket.socket, deadline: float, timeout: float, what: str) -> None:
        self._sock = sock
        self._deadline = deadline
        self._timeout = timeout
        self._what = what
        self.received = 0

    def read(self, n: int) -> bytes:
        buf = bytearray(n)
        self.readinto(memoryview(buf))
        return bytes(buf)

    def readinto(self, view: memoryview) -> None:
        n = len(view)
        off = 0
        sock = self._sock
        while off < n:
            left = self._deadline - time.monotonic()
            if left <= 0:
                self._timed_out(off, n)
            sock.settimeout(left)
            try:
                k = sock.recv_into(view[off:])
            except TimeoutError:
                self._timed_out(off, n)
            except OSError as exc:
                raise ConnectionLost(
                    f"connection lost during the reply to {self._what} after"
                    f" {self.received + off} bytes: {exc}"
                ) from exc
            if k == 0:
                raise ConnectionLost(
                    f"server closed the connection during the reply to {self._what}:"
                    f" expected {n - off} more bytes after {self.received + off}, got EOF"
                )
            off += k
        self.received += n

    def more(self, timeout: float) -> bool:
        return has_data(self._sock, min(timeout, self._deadline - time.monotonic()))

    def _timed_out(self, off: int, n: int) -> NoReturn:
        raise RequestTimeout(
            f"no complete reply to {self._what} within {self._timeout:g} s: expected"
            f" {n - off} more bytes after {self.received + off}, got none in time"
        )


class AgentClient(GameClient):
    """A TCP connection to an AIBirds / Science Birds server (see the module docstring).

    ``timeout`` bounds every call, in seconds: safe shots take ~15 s and loadLevel ≥ 5 s on
    the real servers, so keep it well above that. ``configure_timeout`` bounds connecting
    and configure (the servers answer at once), ``reconnect_timeout`` every call after a
    re-connection until one reply has come; both are capped by ``timeout``.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 2004, timeout: float = 30.0,
                 dialect: str = "aibirds", *, configure_timeout: float = 10.0,
                 reconnect_timeout: float = 15.0, max_pixels: int = MAX_PIXELS) -> None:
        super().__init__(dialect, max_pixels=max_pixels)
        self.host = host
        self.port = port
        self.timeout = check_seconds("timeout", timeout)
        self.configure_timeout = min(self.timeout,
                                     check_seconds("configure_timeout", configure_timeout))
        self.reconnect_timeout = min(self.timeout,
                                     check_seconds("reconnect_timeout", reconnect_timeout))
        #: Bytes the server sent beyond its replies (dropped before the next request).
        self.stray_bytes = 0
        #: True from a re-connection until its first reply (other than configure's) came.
        self.reconnected = False
        self._cap_s: float | None = None  # probe_ground_truth's shorter wait
        self._connections = 0
        self._sock: socket.socket | None = None

    # ----------------------------------------------------------------------- connection
    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> AgentClient:
        """Open the connection (closing any previous one); returns ``self``."""
        self.close()
        wait = self.configure_timeout
        try:
            sock = socket.create_connection((self.host, self.port), timeout=wait)
        except TimeoutError as exc:
            raise RequestTimeout(
                f"could not connect to {self.host}:{self.port} within {wait:g} s"
            ) from exc
        except OSError as exc:
            raise ConnectionLost(
                f"could not connect to {self.host}:{self.port}: {exc.strerror or exc}"
            ) from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self.terminated = False
        self.reconnected = self._connections > 0
        self._connections += 1
        return self

    def close(self) -> None:
        """Close the connection (idempotent)."""
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.close()
            except OSError:
                pass

    def __enter__(self) -> AgentClient:
        if self._sock is None:
            self.connect()
        return self

    def __repr__(self) -> str:
        state = "connected" if self.connected else "closed"
        return f"AgentClient({self.host!r}, {self.port}, dialect={self.dialect.value!r}, {state})"

    # ----------------------------------------------------------------------- the wire
    def _wait_for(self, mid: MID) -> float:
        if mid is MID.CONFIGURE:
            wait = self.configure_timeout
        else:
            wait = self.reconnect_timeout if self.reconnected else self.timeout
        return wait if self._cap_s is None else min(wait, self._cap_s)

    @contextmanager
    def _waiting_at_most(self, timeout_s: float) -> Iterator[None]:
        saved, self._cap_s = self._cap_s, timeout_s
        try:
            yield
        finally:
            self._cap_s = saved

    def _drop_stray(self, sock: socket.socket, what: str) -> None:
        """Bytes waiting before a request are not the reply to it: drop them (logged)."""
        if not has_data(sock, 0.0):
            return
        head, n, eof = drain(sock, QUIET_S)
        self.stray_bytes += n
        log.warning("dropped %d byte(s) the server sent unasked before %s (%s…): its last"
                    " reply was longer than the protocol's", n, what, head.hex())
        if eof:
            self.close()
            raise ConnectionLost(f"server closed the connection before {what}")

    def _check_end(self, sock: socket.socket, mid: MID, what: str) -> None:
        """Bytes right behind a complete reply mean the stream is out of step."""
        if not has_data(sock, 0.0):
            return
        head, n, _ = drain(sock, QUIET_S)
        self.stray_bytes += n
        if mid is MID.CONFIGURE:  # some servers send the configure reply as 4 bytes
            log.info("dropped %d byte(s) after the configure reply (%s)", n, head.hex())
            return
        raise ReplyMismatch(
            f"{what} reply: {n} more byte(s) came right after it ({head.hex()}…): the stream"
            " is out of step, so the reply is not used"
        )

    def _send(self, sock: socket.socket, data: bytes, what: str, wait: float) -> None:
        try:
            sock.settimeout(wait)
            sock.sendall(data)
        except TimeoutError as exc:
            self.close()
            raise RequestTimeout(f"could not send {what} within {wait:g} s") from exc
        except OSError as exc:
            self.close()
            raise ConnectionLost(f"connection lost while sending {what}: {exc}") from exc

    def _call(self, request: codec.Request, **read_args: Any) -> Any:
        mid = codec.request_mid(request)
        what = describe(mid)
        data = codec.encode_request(request, self.dialect)
        with self._lock:
            sock = self._sock
            if sock is None:
                if self.terminated:
                    raise ServerTerminated(f"cannot send {what}: the server ended the round")
                raise ConnectionLost(f"cannot send {what}: not connected (call connect())")
            self._drop_stray(sock, what)
            wait = self._wait_for(mid)
            deadline = time.monotonic() + wait
            self._send(sock, data, what, wait)
            reader = _SocketReader(sock, deadline, wait, what)
            try:
                value = codec.read_reply(mid, reader, self.dialect, max_pixels=self.max_pixels,
                                         **read_args)
                self._check_end(sock, mid, what)
            except ServerTerminated:
                self.terminated = True
                self.close()
                raise
            except BaseException:  # ProtocolError, or interrupted mid-reply
                self.close()  # the stream is out of step now
                raise
            if mid is not MID.CONFIGURE:
                self.reconnected = False
            return value
