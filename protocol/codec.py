"""Pure encoding and decoding of every AIBirds request and reply, in both dialects.

No sockets here. Requests are small frozen dataclasses; :func:`encode_request` turns one into
the exact bytes to send (MID and body together, for a single ``sendall``), and
:func:`decode_request` / :func:`decode_body` parse them back. Replies are plain Python values
(``bool``, ``int``, ``GameState``, ``list[int]``, ``str``, a screenshot array):
:func:`encode_reply` writes one and :func:`read_reply` reads one from anything with
``read(n) -> bytes`` and ``readinto(memoryview)`` (a socket reader in the client, a
:class:`BytesReader` here), so client and tests share one decoder.

Screenshots are numpy arrays of shape (H, W, 3), dtype uint8, RGB, top row first, in screen
pixels (y down). Shots are in the same screen pixels.

Known vectors (``../shared/protocol.md``):

>>> encode_request(Configure(28888)).hex()
'01000070d8'
>>> decode_reply(MID.CONFIGURE, bytes.fromhex("010015"))
(1, 0, 21)
>>> req = decode_request(bytes.fromhex("1f000000bc00000111fffffd2b000000530000000000000313"))
>>> (req.fx, req.fy, req.a, req.b, req.t1, req.t2)
(188, 273, -725, 83, 0, 787)
>>> len(encode_reply(MID.DO_SCREENSHOT, np.zeros((480, 840, 3), np.uint8)))
1209608
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from protocol.errors import ProtocolError, ServerTerminated
from protocol.gamestate import GameState
from protocol.messages import (
    BODYLESS,
    CARTESIAN_SHOTS,
    DEFAULT_LEVELS,
    MAX_SEQUENCE,
    MESSAGES,
    MID,
    POLAR_SHOTS,
    SEQUENCE_SHOTS,
    SEQUENCES,
    TERMINATE,
    TERMINATE_2014,
    Dialect,
    PlayingMode,
    Reply,
    describe,
)

I32_MIN, I32_MAX = -(2**31), 2**31 - 1
#: Largest screenshot side a decoder accepts (real games send 640 or 840 × 480).
MAX_SIDE = 8192
#: Largest ground-truth text a decoder accepts, bytes.
MAX_TEXT = 64 * 1024 * 1024
#: Largest score list a decoder accepts.
MAX_SCORES = 100_000
#: The organisers' Python clients drop the last 5 characters of the ground truth; the server
#: pads the JSON with these 5 spaces (counted in ``len``) so that both kinds of client parse it.
GT_PAD = " " * 5
#: The highest getState byte accepted (SAIL-ON adds 8-13, which decode as UNKNOWN).
MAX_STATE = 13

_I32 = struct.Struct("!i")
_I32X2 = struct.Struct("!ii")
_I32X4 = struct.Struct("!iiii")
_I32X6 = struct.Struct("!iiiiii")

DialectLike = Dialect | str


def _dialect(d: DialectLike) -> Dialect:
    try:
        return Dialect(d)
    except ValueError:
        raise ValueError(f"dialect must be 'aibirds' or 'sciencebirds', got {d!r}") from None


def _check_i32(name: str, value: int) -> None:
    if not isinstance(value, int | np.integer) or not I32_MIN <= value <= I32_MAX:
        raise ValueError(f"{name} must be a signed 32-bit int, got {value!r}")


def _check_u8(name: str, value: int) -> None:
    if not isinstance(value, int | np.integer) or not 0 <= value <= 255:
        raise ValueError(f"{name} must be a byte 0-255, got {value!r}")


# --------------------------------------------------------------------------- requests
@dataclass(frozen=True)
class Command:
    """A request with no body: screenshot, getState, zoom, scores, ground truth, ..."""

    mid: MID

    def __post_init__(self) -> None:
        if self.mid not in BODYLESS:
            raise ValueError(f"{describe(self.mid)} has a body; it is not a bare command")


@dataclass(frozen=True)
class Configure:
    """configure (1). ``mode`` (0 competition, 1 training) is sent only in ``sciencebirds``."""

    team_id: int
    mode: int | None = None

    def __post_init__(self) -> None:
        _check_i32("team_id", self.team_id)
        if self.mode is not None:
            _check_u8("mode", self.mode)


@dataclass(frozen=True)
class SetSimulationSpeed:
    """setSimulationSpeed (2): the Science Birds simulation speed (0-50)."""

    speed: int

    def __post_init__(self) -> None:
        _check_i32("speed", self.speed)


@dataclass(frozen=True)
class ShotRequest:
    """One 6-int shot: cshoot/cFastshoot (31/41) or pshoot/pFastshoot (32/42).

    Cartesian: ``a, b`` = ``dx, dy``, the release point minus the focus point ``(fx, fy)``.
    Polar: ``a, b`` = ``r`` (px) and θ×100 (θ in degrees; θ = 0 pulls straight left,
    θ > 0 pulls down). Screen pixels, y down; ``t1``/``t2`` in ms.
    """

    mid: MID
    fx: int
    fy: int
    a: int
    b: int
    t1: int = 0
    t2: int = 0

    def __post_init__(self) -> None:
        if self.mid not in CARTESIAN_SHOTS | POLAR_SHOTS:
            raise ValueError(f"a shot's MID must be 31, 32, 41 or 42, got {self.mid}")
        for name in ("fx", "fy", "a", "b", "t1", "t2"):
            _check_i32(name, getattr(self, name))

    @property
    def polar(self) -> bool:
        return self.mid in POLAR_SHOTS

    @property
    def fast(self) -> bool:
        return self.mid in (MID.CFAST_SHOOT, MID.PFAST_SHOOT)

    def ints(self) -> tuple[int, int, int, int, int, int]:
        return (self.fx, self.fy, self.a, self.b, self.t1, self.t2)


@dataclass(frozen=True)
class AbsoluteShotRequest:
    """The Science Birds ≥ 0.3.7 cshoot (31/41): ``[x][y][t1][t2]``, the absolute release point
    in screen pixels (y down); the game supplies its own focus point."""

    mid: MID
    x: int
    y: int
    t1: int = 0
    t2: int = 0

    def __post_init__(self) -> None:
        if self.mid not in CARTESIAN_SHOTS:
            raise ValueError(f"an absolute shot's MID must be 31 or 41, got {self.mid}")
        for name in ("x", "y", "t1", "t2"):
            _check_i32(name, getattr(self, name))


@dataclass(frozen=True)
class ShootSequence:
    """shootSeq / shootSeqFast (33/43): up to 16 shots, each 31 (Cartesian) or 32 (polar)."""

    mid: MID
    shots: tuple[ShotRequest, ...]

    def __post_init__(self) -> None:
        if self.mid not in SEQUENCES:
            raise ValueError(f"a shoot sequence's MID must be 33 or 43, got {self.mid}")
        if len(self.shots) > 255:
            raise ValueError(f"a shoot sequence holds at most 255 shots, got {len(self.shots)}")
        for shot in self.shots:
            if shot.mid not in SEQUENCE_SHOTS:
                raise ValueError(f"a sequence's shots are 31 or 32, got {shot.mid}")


@dataclass(frozen=True)
class LoadLevel:
    """loadLevel (51): 1-based level, 0 = the current one (a byte in ``aibirds``)."""

    level: int

    def __post_init__(self) -> None:
        _check_i32("level", self.level)


Request = (
    Command | Configure | SetSimulationSpeed | ShotRequest | AbsoluteShotRequest
    | ShootSequence | LoadLevel
)


def request_mid(req: Request) -> MID:
    """The MID a request is sent with."""
    if isinstance(req, Configure):
        return MID.CONFIGURE
    if isinstance(req, SetSimulationSpeed):
        return MID.SET_SIMULATION_SPEED
    if isinstance(req, LoadLevel):
        return MID.LOAD_LEVEL
    return req.mid


def encode_request(req: Request, dialect: DialectLike = Dialect.AIBIRDS) -> bytes:
    """The complete request, MID first, ready for one ``sendall``.

    >>> encode_request(LoadLevel(3)).hex(), encode_request(LoadLevel(3), "sciencebirds").hex()
    ('3303', '3300000003')
    >>> encode_request(Configure(28888, 1), "sciencebirds").hex()
    '01000070d801'
    """
    d = _dialect(dialect)
    if isinstance(req, Command):
        return bytes((req.mid,))
    if isinstance(req, Configure):
        if d.is_science_birds:
            mode = PlayingMode.TRAINING if req.mode is None else req.mode
            return bytes((MID.CONFIGURE,)) + _I32.pack(req.team_id) + bytes((mode,))
        return bytes((MID.CONFIGURE,)) + _I32.pack(req.team_id)
    if isinstance(req, SetSimulationSpeed):
        return bytes((MID.SET_SIMULATION_SPEED,)) + _I32.pack(req.speed)
    if isinstance(req, ShotRequest):
        return bytes((req.mid,)) + _I32X6.pack(*req.ints())
    if isinstance(req, AbsoluteShotRequest):
        return bytes((req.mid,)) + _I32X4.pack(req.x, req.y, req.t1, req.t2)
    if isinstance(req, ShootSequence):
        if len(req.shots) > MAX_SEQUENCE:
            raise ValueError(
                f"a shoot sequence holds at most {MAX_SEQUENCE} shots, got {len(req.shots)}"
            )
        parts = [bytes((req.mid, len(req.shots)))]
        parts += [bytes((s.mid,)) + _I32X6.pack(*s.ints()) for s in req.shots]
        return b"".join(parts)
    if isinstance(req, LoadLevel):
        if d.is_science_birds:
            return bytes((MID.LOAD_LEVEL,)) + _I32.pack(req.level)
        if not 0 <= req.level <= 255:
            raise ValueError(
                f"level {req.level} does not fit the aibirds 1-byte level field (0-255);"
                " use dialect='sciencebirds'"
            )
        return bytes((MID.LOAD_LEVEL, req.level))
    raise TypeError(f"not a request: {req!r}")


def body_size(mid: int, dialect: DialectLike = Dialect.AIBIRDS) -> int | None:
    """Bytes after the MID of a fixed-size request, ``None`` for a shoot sequence.

    For a ``sciencebirds`` cshoot (31/41) this is the short absolute form (16); the long
    relative form has 8 more bytes (the server looks for them, see ``protocol/server.py``).
    ``KeyError`` for an unknown MID.

    >>> body_size(MID.CSHOOT), body_size(MID.CSHOOT, "sciencebirds"), body_size(MID.SHOOT_SEQ)
    (24, 16, None)
    """
    d = _dialect(dialect)
    m = MESSAGES[MID(mid)].mid if mid in MESSAGES else None
    if m is None:
        raise KeyError(f"unknown message id {mid}")
    if m in BODYLESS:
        return 0
    if m is MID.CONFIGURE:
        return 5 if d.is_science_birds else 4
    if m is MID.SET_SIMULATION_SPEED:
        return 4
    if m in CARTESIAN_SHOTS:
        return 16 if d.is_science_birds else 24
    if m in POLAR_SHOTS:
        return 24
    if m is MID.LOAD_LEVEL:
        return 4 if d.is_science_birds else 1
    return None  # sequences: [u8 n] then n × 25 bytes


#: Bytes per shot inside a shoot sequence: the inner MID and 6 × i32.
SEQUENCE_ENTRY = 25


def decode_body(mid: int, body: bytes, dialect: DialectLike = Dialect.AIBIRDS) -> Request:
    """Parse a request body (the bytes after the MID). Raises :class:`ProtocolError` when the
    body does not fit the MID (wrong length, unknown MID, bad inner shot MID)."""
    d = _dialect(dialect)
    try:
        m = MID(mid)
    except ValueError:
        raise ProtocolError(f"unknown message id {mid}") from None
    n = len(body)

    def need(sizes: tuple[int, ...]) -> None:
        if n not in sizes:
            want = " or ".join(str(s) for s in sizes)
            raise ProtocolError(f"{describe(m)} request body: expected {want} bytes, got {n}")

    if m in BODYLESS:
        need((0,))
        return Command(m)
    if m is MID.CONFIGURE:
        if d.is_science_birds:
            need((5,))
            return Configure(_I32.unpack_from(body)[0], body[4])
        need((4,))
        return Configure(_I32.unpack(body)[0])
    if m is MID.SET_SIMULATION_SPEED:
        need((4,))
        return SetSimulationSpeed(_I32.unpack(body)[0])
    if m in CARTESIAN_SHOTS and d.is_science_birds and n == 16:
        return AbsoluteShotRequest(m, *_I32X4.unpack(body))
    if m in CARTESIAN_SHOTS | POLAR_SHOTS:
        need((16, 24) if m in CARTESIAN_SHOTS and d.is_science_birds else (24,))
        return ShotRequest(m, *_I32X6.unpack(body))
    if m is MID.LOAD_LEVEL:
        if d.is_science_birds:
            need((4,))
            return LoadLevel(_I32.unpack(body)[0])
        need((1,))
        return LoadLevel(body[0])
    # shoot sequences
    if n < 1 or n != 1 + SEQUENCE_ENTRY * body[0]:
        count = body[0] if n else "?"
        raise ProtocolError(
            f"{describe(m)} request body: expected 1 + 25 × n bytes for n = {count}, got {n}"
        )
    shots = []
    for i in range(body[0]):
        off = 1 + SEQUENCE_ENTRY * i
        inner = body[off]
        if inner not in SEQUENCE_SHOTS:
            raise ProtocolError(
                f"{describe(m)} shot {i + 1}: expected inner MID 31 or 32, got {inner}"
            )
        shots.append(ShotRequest(MID(inner), *_I32X6.unpack_from(body, off + 1)))
    return ShootSequence(m, tuple(shots))


def decode_request(message: bytes, dialect: DialectLike = Dialect.AIBIRDS) -> Request:
    """Parse one complete request (MID and body, nothing more).

    >>> decode_request(bytes.fromhex("01000070d8"))
    Configure(team_id=28888, mode=None)
    """
    if not message:
        raise ProtocolError("request: expected at least the MID byte, got 0 bytes")
    return decode_body(message[0], bytes(message[1:]), dialect)


# --------------------------------------------------------------------------- shots
def polar_to_cartesian(r: int, theta_100: int) -> tuple[int, int]:
    """The release offset ``(dx, dy)`` (screen px, y down) of a polar shot: r in px, θ×100
    in hundredths of a degree; dx = −r·cos θ, dy = r·sin θ, rounded to whole pixels.

    >>> polar_to_cartesian(100, 0), polar_to_cartesian(100, 9000), polar_to_cartesian(100, 4500)
    ((-100, 0), (0, 100), (-71, 71))
    """
    theta = math.radians(theta_100 / 100.0)
    return (round(-r * math.cos(theta)), round(r * math.sin(theta)))


def cartesian_to_polar(dx: int, dy: int) -> tuple[int, int]:
    """The inverse of :func:`polar_to_cartesian`: ``(r, θ×100)`` rounded to ints.

    >>> cartesian_to_polar(-71, 71)
    (100, 4500)
    """
    return (round(math.hypot(dx, dy)), round(math.degrees(math.atan2(dy, -dx)) * 100))


# --------------------------------------------------------------------------- replies
class Reader(Protocol):
    """Where replies are read from: exact-length reads, raising on a short stream."""

    def read(self, n: int) -> bytes: ...

    def readinto(self, view: memoryview) -> None: ...


class BytesReader:
    """A :class:`Reader` over a bytes buffer; a short buffer raises :class:`ProtocolError`."""

    def __init__(self, data: bytes | bytearray | memoryview) -> None:
        self._view = memoryview(data).cast("B")
        self.pos = 0

    @property
    def remaining(self) -> int:
        return len(self._view) - self.pos

    def read(self, n: int) -> bytes:
        if self.remaining < n:
            raise ProtocolError(f"truncated reply: expected {n} more bytes, got {self.remaining}")
        out = self._view[self.pos : self.pos + n].tobytes()
        self.pos += n
        return out

    def readinto(self, view: memoryview) -> None:
        n = len(view)
        if self.remaining < n:
            raise ProtocolError(f"truncated reply: expected {n} more bytes, got {self.remaining}")
        view[:] = self._view[self.pos : self.pos + n]
        self.pos += n


def _check_image(image: np.ndarray) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise ValueError(f"a screenshot must be (H, W, 3) uint8, got {a.shape} {a.dtype}")
    return a


def screenshot_parts(image: np.ndarray) -> tuple[bytes, memoryview]:
    """The screenshot reply as ``(header, pixels)`` without copying the pixels (for a
    scatter-gather send): ``[i32 w][i32 h]`` and a byte view of the RGB rows.

    >>> header, pixels = screenshot_parts(np.zeros((480, 840, 3), np.uint8))
    >>> header.hex(), len(pixels)
    ('00000348000001e0', 1209600)
    """
    a = np.ascontiguousarray(_check_image(image))
    h, w = a.shape[:2]
    pixels = memoryview(a).cast("B") if h * w else memoryview(b"")
    return _I32X2.pack(w, h), pixels


def encode_screenshot(image: np.ndarray) -> bytearray:
    """``[i32 w][i32 h]`` then the RGB bytes, row-major, top row first (one copy of the pixels).

    >>> encode_screenshot(np.zeros((1, 2, 3), np.uint8)).hex()
    '0000000200000001000000000000'
    """
    a = _check_image(image)
    h, w = a.shape[:2]
    buf = bytearray(8 + h * w * 3)
    _I32X2.pack_into(buf, 0, w, h)
    if h * w:
        buf[8:] = memoryview(np.ascontiguousarray(a)).cast("B")
    return buf


def encode_text(text: str) -> bytes:
    """``[i32 len][UTF-8 text + 5 spaces]`` (the ground-truth layout; see :data:`GT_PAD`)."""
    data = (text + GT_PAD).encode("utf-8")
    return _I32.pack(len(data)) + data


def _as_bool(value: Any) -> int:
    return 1 if value else 0


def encode_reply(
    mid: int, value: Any, dialect: DialectLike = Dialect.AIBIRDS
) -> bytes | bytearray:
    """The reply bytes to a request with ``mid``; ``value`` as :func:`read_reply` returns it.

    >>> encode_reply(MID.GET_MY_SCORE, [10, 20]).hex()
    '0000000a00000014'
    >>> encode_reply(MID.GET_MY_SCORE, [10, 20], "sciencebirds").hex()
    '000000020000000a00000014'
    """
    d = _dialect(dialect)
    kind = MESSAGES[MID(mid)].reply
    if kind is Reply.OK:
        return bytes((_as_bool(value),))
    if kind is Reply.STATE:
        _check_u8("state", int(value))
        return bytes((int(value),))
    if kind is Reply.CONFIGURE:
        round_, limit, levels = value
        for name, v in (("round", round_), ("time_limit", limit), ("n_levels", levels)):
            _check_u8(name, v)
        return bytes((round_, limit, levels))
    if kind is Reply.SCREENSHOT:
        return encode_screenshot(value)
    if kind is Reply.SCORES:
        scores = [int(s) for s in value]
        for s in scores:
            _check_i32("score", s)
        body = struct.pack(f"!{len(scores)}i", *scores)
        return _I32.pack(len(scores)) + body if d.is_science_birds else body
    if kind is Reply.LEVEL:
        if d.is_science_birds:
            _check_i32("level", value)
            return _I32.pack(value)
        _check_u8("level", value)
        return bytes((value,))
    if kind is Reply.INT:
        _check_i32(describe(mid), value)
        return _I32.pack(value)
    if kind is Reply.SEQUENCE:
        return bytes(_as_bool(v) for v in value)
    if kind is Reply.GROUND_TRUTH:
        return encode_text(value)
    if kind is Reply.GROUND_TRUTH_SCREENSHOT:
        text, image = value
        return encode_text(text) + encode_screenshot(image)
    raise AssertionError(kind)  # pragma: no cover - the table is complete


def error_reply(mid: int, dialect: DialectLike = Dialect.AIBIRDS, *, n_levels: int = 0,
                n_shots: int = 0) -> bytes | bytearray:
    """The "nothing/refused" reply of the right shape, sent when the backend fails: 0 for
    OK/ERR and numbers, a 0×0 screenshot, empty text, zero scores, UNKNOWN state."""
    kind = MESSAGES[MID(mid)].reply
    empty = np.zeros((0, 0, 3), np.uint8)
    value: Any = {
        Reply.OK: False, Reply.STATE: GameState.UNKNOWN, Reply.CONFIGURE: (0, 0, 0),
        Reply.SCREENSHOT: empty, Reply.SCORES: [0] * n_levels, Reply.LEVEL: 0, Reply.INT: 0,
        Reply.SEQUENCE: [False] * n_shots, Reply.GROUND_TRUTH: "",
        Reply.GROUND_TRUTH_SCREENSHOT: ("", empty),
    }[kind]
    return encode_reply(mid, value, dialect)


def _first_byte(mid: MID, reader: Reader, *, ok_reply: bool) -> int:
    b = reader.read(1)[0]
    if b == TERMINATE:
        raise ServerTerminated(
            f"server sent the termination byte 0xFF in place of the {describe(mid)} reply"
            " (time is up)", TERMINATE,
        )
    if ok_reply and b == TERMINATE_2014:
        raise ServerTerminated(
            f"server sent 0x02 where the 1-byte {describe(mid)} reply (0 or 1) was expected:"
            " the 2014 server's termination byte (time is up)", TERMINATE_2014,
        )
    return b


def _read_i32(mid: MID, reader: Reader, first: int | None = None) -> int:
    if first is None:
        first = _first_byte(mid, reader, ok_reply=False)
    return _I32.unpack(bytes((first,)) + reader.read(3))[0]


def _read_screenshot(mid: MID, reader: Reader, first: int | None = None) -> np.ndarray:
    w = _read_i32(mid, reader, first)
    h = _I32.unpack(reader.read(4))[0]
    if not (0 <= w <= MAX_SIDE and 0 <= h <= MAX_SIDE):
        raise ProtocolError(
            f"{describe(mid)} reply: expected a screenshot size 0..{MAX_SIDE} per side,"
            f" got {w}×{h}"
        )
    image = np.empty((h, w, 3), np.uint8)
    if w and h:
        reader.readinto(memoryview(image).cast("B"))
    return image


def _read_text(mid: MID, reader: Reader, first: int | None = None) -> str:
    n = _read_i32(mid, reader, first)
    if not 0 <= n <= MAX_TEXT:
        raise ProtocolError(
            f"{describe(mid)} reply: expected a text length 0..{MAX_TEXT}, got {n}"
        )
    buf = bytearray(n)
    if n:
        reader.readinto(memoryview(buf))
    try:
        text = buf.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProtocolError(f"{describe(mid)} reply: expected UTF-8 text, got {exc}") from None
    return text[: -len(GT_PAD)] if text.endswith(GT_PAD) else text


def read_reply(mid: int, reader: Reader, dialect: DialectLike = Dialect.AIBIRDS, *,
               n_levels: int = DEFAULT_LEVELS, n_shots: int = 1) -> Any:
    """Read the reply to a request with ``mid`` from ``reader``.

    ``n_levels`` sizes the ``aibirds`` score replies (they carry no count); ``n_shots`` sizes
    a shoot-sequence reply. Raises :class:`ServerTerminated` on 0xFF where the reply starts
    (and on 0x02 where a 1-byte OK/ERR is expected), :class:`ProtocolError` on an
    implausible reply.

    Values: OK → bool; getState → GameState; configure → (round, time_limit, n_levels);
    screenshot → (H, W, 3) uint8; scores → list[int]; levels and counts → int;
    sequence → list[bool]; ground truth → str (its 5-space pad removed); ground truth with
    screenshot → (str, image).
    """
    d = _dialect(dialect)
    m = MID(mid)
    kind = MESSAGES[m].reply
    if kind is Reply.OK:
        b = _first_byte(m, reader, ok_reply=True)
        if b not in (0, 1):
            raise ProtocolError(f"{describe(m)} reply: expected 0 or 1, got 0x{b:02x}")
        return b == 1
    if kind is Reply.SEQUENCE:
        out = []
        for i in range(n_shots):
            b = _first_byte(m, reader, ok_reply=True) if i == 0 else reader.read(1)[0]
            if b not in (0, 1):
                raise ProtocolError(
                    f"{describe(m)} reply byte {i + 1}: expected 0 or 1, got 0x{b:02x}"
                )
            out.append(b == 1)
        return out
    if kind is Reply.STATE:
        b = _first_byte(m, reader, ok_reply=False)
        if b > MAX_STATE:
            raise ProtocolError(f"{describe(m)} reply: expected a game state 0-7, got {b}")
        return GameState(b) if b <= max(GameState) else GameState.UNKNOWN
    if kind is Reply.CONFIGURE:
        b = _first_byte(m, reader, ok_reply=False)
        rest = reader.read(2)
        return (b, rest[0], rest[1])
    if kind is Reply.SCREENSHOT:
        return _read_screenshot(m, reader)
    if kind is Reply.SCORES:
        if d.is_science_birds:
            n = _read_i32(m, reader)
            if not 0 <= n <= MAX_SCORES:
                raise ProtocolError(
                    f"{describe(m)} reply: expected a score count 0..{MAX_SCORES}, got {n}"
                )
            first = None
        else:
            n = n_levels
            first = _first_byte(m, reader, ok_reply=False) if n else None
        if n == 0:
            return []
        data = (bytes((first,)) if first is not None else b"") + reader.read(
            4 * n - (first is not None)
        )
        return list(struct.unpack(f"!{n}i", data))
    if kind is Reply.LEVEL:
        if d.is_science_birds:
            return _read_i32(m, reader)
        return _first_byte(m, reader, ok_reply=False)
    if kind is Reply.INT:
        return _read_i32(m, reader)
    if kind is Reply.GROUND_TRUTH:
        return _read_text(m, reader)
    if kind is Reply.GROUND_TRUTH_SCREENSHOT:
        text = _read_text(m, reader)
        return (text, _read_screenshot(m, reader, reader.read(1)[0]))
    raise AssertionError(kind)  # pragma: no cover


def decode_reply(mid: int, data: bytes, dialect: DialectLike = Dialect.AIBIRDS, *,
                 n_levels: int = DEFAULT_LEVELS, n_shots: int = 1) -> Any:
    """:func:`read_reply` over a complete buffer; trailing bytes are a :class:`ProtocolError`.

    >>> decode_reply(MID.GET_STATE, b"\\x05")
    <GameState.PLAYING: 5>
    """
    reader = BytesReader(data)
    value = read_reply(mid, reader, dialect, n_levels=n_levels, n_shots=n_shots)
    if reader.remaining:
        raise ProtocolError(
            f"{describe(mid)} reply: {reader.remaining} bytes more than the reply's layout"
        )
    return value


def shot_requests(shots: Sequence[Any], polar: bool = False) -> tuple[ShotRequest, ...]:
    """Shots for a sequence from ``Shot`` objects (with a focus point) or 6-int tuples."""
    mid = MID.PSHOOT if polar else MID.CSHOOT
    out = []
    for s in shots:
        if hasattr(s, "dx"):
            if s.fx is None:
                raise ValueError("a shoot sequence needs shots with a focus point (fx, fy)")
            out.append(ShotRequest(mid, s.fx, s.fy, s.dx, s.dy, s.t1, s.t2))
        else:
            out.append(ShotRequest(mid, *(int(v) for v in s)))
    return tuple(out)
