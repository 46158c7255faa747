"""``AgentClient``: the agent's side of the AIBirds protocol, with the organisers' method names.

Each call writes its request in one ``sendall``, reads the reply with exact-length
``recv_into`` into a preallocated buffer (a screenshot lands straight in its numpy array),
and is bounded by ``timeout`` seconds in total. Failures raise the errors of
:mod:`protocol.errors`:

- :class:`~protocol.errors.ServerTerminated` — the termination byte (time is up);
- :class:`~protocol.errors.ConnectionLost` — refused, EOF or reset;
- :class:`~protocol.errors.RequestTimeout` — no complete reply in time;
- :class:`~protocol.errors.ProtocolError` — an implausible reply.

After any of these the connection is closed (the byte stream can no longer be trusted);
``connect()`` opens a new one. Calls from several threads are serialised by a lock (the
protocol allows one request at a time).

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
import socket
import threading
import time
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np

from protocol import codec
from protocol.codec import (
    AbsoluteShotRequest,
    Command,
    Configure,
    LoadLevel,
    SetSimulationSpeed,
    ShootSequence,
    ShotRequest,
)
from protocol.errors import ConnectionLost, ProtocolError, RequestTimeout, ServerTerminated
from protocol.gamestate import GameState
from protocol.messages import DEFAULT_LEVELS, MID, Dialect, PlayingMode, describe


def _int(value: Any) -> int:
    """Pixels and milliseconds as ints; floats are rounded, not truncated."""
    return int(round(value)) if isinstance(value, float | np.floating) else int(value)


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

    def _timed_out(self, off: int, n: int) -> NoReturn:
        raise RequestTimeout(
            f"no complete reply to {self._what} within {self._timeout:g} s: expected"
            f" {n - off} more bytes after {self.received + off}, got none in time"
        )


class AgentClient:
    """A connection to an AIBirds / Science Birds server (``dialect`` "aibirds" or
    "sciencebirds", see :mod:`protocol.messages`).

    ``timeout`` bounds every call, in seconds: safe shots take ~15 s and loadLevel ≥ 5 s on
    the real servers, so keep it well above that.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 2004, timeout: float = 30.0,
                 dialect: str = "aibirds") -> None:
        if not timeout > 0:
            raise ValueError(f"timeout must be > 0 s, got {timeout!r}")
        self.host = host
        self.port = port
        self.timeout = float(timeout)
        try:
            self.dialect = Dialect(dialect)
        except ValueError:
            raise ValueError(
                f"dialect must be 'aibirds' or 'sciencebirds', got {dialect!r}"
            ) from None
        #: From the last configure reply (``None`` before): sizes aibirds score replies.
        self.round: int | None = None
        self.time_limit: int | None = None
        self.n_levels: int | None = None
        #: Set once the server sent its termination byte.
        self.terminated = False
        self._sock: socket.socket | None = None
        self._lock = threading.Lock()

    # ----------------------------------------------------------------------- connection
    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> AgentClient:
        """Open the connection (closing any previous one); returns ``self``."""
        self.close()
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
        except TimeoutError as exc:
            raise RequestTimeout(
                f"could not connect to {self.host}:{self.port} within {self.timeout:g} s"
            ) from exc
        except OSError as exc:
            raise ConnectionLost(
                f"could not connect to {self.host}:{self.port}: {exc.strerror or exc}"
            ) from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self.terminated = False
        return self

    def close(self) -> None:
        """Close the connection (idempotent)."""
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.close()
            except OSError:
                pass

    # the organisers' names
    connect_to_server = connect
    disconnect_from_server = close

    def __enter__(self) -> AgentClient:
        if self._sock is None:
            self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "connected" if self.connected else "closed"
        return f"AgentClient({self.host!r}, {self.port}, dialect={self.dialect.value!r}, {state})"

    # ----------------------------------------------------------------------- the wire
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
            deadline = time.monotonic() + self.timeout
            try:
                sock.settimeout(self.timeout)
                sock.sendall(data)
            except TimeoutError as exc:
                self.close()
                raise RequestTimeout(
                    f"could not send {what} within {self.timeout:g} s"
                ) from exc
            except OSError as exc:
                self.close()
                raise ConnectionLost(f"connection lost while sending {what}: {exc}") from exc
            reader = _SocketReader(sock, deadline, self.timeout, what)
            try:
                return codec.read_reply(mid, reader, self.dialect, **read_args)
            except ServerTerminated:
                self.terminated = True
                self.close()
                raise
            except BaseException:  # ProtocolError, or interrupted mid-reply
                self.close()  # the stream is out of step now
                raise

    def _ok(self, request: codec.Request) -> bool:
        return bool(self._call(request))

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
        """Science Birds simulation speed, 0-50 (allowed at any time)."""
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
        return self._call(Command(MID.GET_STATE))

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

    get_all_level_scores = get_my_score
    get_current_score = get_current_level_score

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

    def shoot_sequence(self, shots: Sequence[Any], fast: bool = False,
                       polar: bool = False) -> list[bool]:
        """Up to 16 shots in one request (33, or 43 when ``fast``): ``Shot`` objects with a
        focus point, or 6-int tuples ``(fx, fy, dx, dy, t1, t2)`` (``(fx, fy, r, θ×100, t1,
        t2)`` when ``polar``). One bool per shot. The 2014 server never answers 43."""
        requests = codec.shot_requests(shots, polar=polar)
        mid = MID.SHOOT_SEQ_FAST if fast else MID.SHOOT_SEQ
        return self._call(ShootSequence(mid, requests), n_shots=len(requests))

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
