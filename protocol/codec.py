"""Pure encoding and decoding of every AIBirds request and reply, in both dialects.

No sockets here. Requests are small frozen dataclasses; :func:`encode_request` turns one into
the exact bytes to send (MID and body together, for a single ``sendall``);
:func:`body_needed` tells a server how many more body bytes to read (a request carries no
length prefix, and 33/43/66/67 carry counts inside their bodies); :func:`decode_request` /
:func:`decode_body` parse them back. Replies are plain Python values (``bool``, ``int``,
``GameState``, ``list[int]``, ``str``, a screenshot array, :class:`NewSetInfo`):
:func:`encode_reply` writes one and :func:`read_reply` reads one from anything with
``read(n)``, ``readinto(view)`` and ``more(timeout)`` (a socket reader in the client, a
:class:`BytesReader` here), so every client and the tests share one decoder.

Every reply is validated: a value no game sends (a state byte the dialect does not have, a
score over :data:`MAX_SCORE`, a screenshot over :data:`MAX_PIXELS`) raises
:class:`~protocol.errors.ReplyMismatch` — the stream is out of step and nothing read may be
used.

**Termination.** Once time is up a server answers every request with one byte: 0xFF (the
PDF, v1.32 and Science Birds) or 0x02 (the 2014 master server). The byte can only be told
apart from data where a reply *starts*, so only a reply whose first expected byte is 0xFF
means termination — and where the reply is longer than one byte, only when nothing follows
that byte within :data:`TERMINATION_GRACE_S` (a negative i32 such as −1 = ``ff ff ff ff``
arrives whole, a termination byte alone). 0x02 means termination where a 1-byte OK/ERR is
due, and (``aibirds``) where a configure or score reply starts and nothing follows it.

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
>>> decode_reply(MID.GET_NOVELTY_INFO, bytes.fromhex("ffffffff"))  # −1, not time-up
-1
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np

from protocol.errors import ProtocolError, ReplyMismatch, ServerTerminated
from protocol.gamestate import MAX_STATE_AIBIRDS, MAX_STATE_SCIENCEBIRDS, GameState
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
#: Most screenshot pixels a decoder accepts by default (2048 × 2048: a 12 MB array; the
#: games send 0.3-0.4 Mpx). Clients take ``max_pixels`` to change it.
MAX_PIXELS = 2048 * 2048
#: Largest ground-truth text a decoder accepts, bytes; a batch (38) at most this in total × 4.
MAX_TEXT = 64 * 1024 * 1024
MAX_BATCH_TEXT = 4 * MAX_TEXT
#: Most ground truths one shootAndRecordGroundTruth (38) reply may carry.
MAX_BATCH = 100_000
#: Largest score list a decoder accepts.
MAX_SCORES = 100_000
#: Highest plausible score of one level (real levels score well under 10^6): a higher value
#: is a misread stream (a byte off, four bytes read as one score).
MAX_SCORE = 10_000_000
#: Highest plausible level number or level count.
MAX_LEVELS = 1_000_000
#: Longest text in a request (66, 67) and most object ids in a 66, the server accepts.
MAX_REQUEST_TEXT = 1024 * 1024
MAX_NOVELTY_IDS = 100_000
#: Bytes that may trail a reportNoveltyLikelihood (66) request: clients append their own
#: extras (SAIL-ON 0.6.6 ``[i32 m][m × f32]``, others a second length); kept, not parsed.
MAX_NOVELTY_TAIL = 64 * 1024
#: The organisers' Python clients drop the last 5 characters of the ground truth; the server
#: pads the JSON with these 5 spaces (counted in ``len``) so that both kinds of client parse it.
GT_PAD = " " * 5
#: How long a reader waits, after a 0xFF (or 0x02) that starts a multi-byte reply, for the
#: rest of the reply before taking the byte as the termination byte.
TERMINATION_GRACE_S = 0.5
#: :func:`optional_tail` for 66: whatever further bytes came with the request.
ANY_TAIL = -1

_I32 = struct.Struct("!i")
_I32X2 = struct.Struct("!ii")
_I32X4 = struct.Struct("!iiii")
_I32X5 = struct.Struct("!iiiii")
_I32X6 = struct.Struct("!iiiiii")
_F32X2_I32 = struct.Struct("!ffi")
_NEW_SET = struct.Struct("!iiiiBBB")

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


def _check_ints(obj: object, names: Sequence[str]) -> None:
    for name in names:
        _check_i32(name, getattr(obj, name))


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
    """setSimulationSpeed (2): the Science Birds simulation speed (0-100 accepted here)."""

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
        _check_ints(self, ("fx", "fy", "a", "b", "t1", "t2"))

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
        _check_ints(self, ("x", "y", "t1", "t2"))


@dataclass(frozen=True)
class GamePolarShotRequest:
    """The 4-int pshoot (32/42) of the Science Birds clients: ``[r][θ×100][t1][t2]`` from the
    game's own focus point (r in px, θ as in :class:`ShotRequest`). No public source states
    the layout; this server reads it like the 6-int polar shot without its focus point."""

    mid: MID
    r: int
    theta_100: int
    t1: int = 0
    t2: int = 0

    def __post_init__(self) -> None:
        if self.mid not in POLAR_SHOTS:
            raise ValueError(f"a 4-int polar shot's MID must be 32 or 42, got {self.mid}")
        _check_ints(self, ("r", "theta_100", "t1", "t2"))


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


@dataclass(frozen=True)
class GroundTruthShot:
    """shootAndRecordGroundTruth (38, SAIL-ON): ``[x][y][t1][t2][frequency]`` (+ one optional
    i32 some clients add, kept in ``extra``): a safe 4-int absolute shot (as
    :class:`AbsoluteShotRequest`) that records the ground truth every ``frequency`` frames."""

    x: int
    y: int
    t1: int = 0
    t2: int = 0
    frequency: int = 1
    extra: int | None = None

    def __post_init__(self) -> None:
        _check_ints(self, ("x", "y", "t1", "t2", "frequency"))
        if self.extra is not None:
            _check_i32("extra", self.extra)


@dataclass(frozen=True)
class NoveltyLikelihood:
    """reportNoveltyLikelihood (66, SAIL-ON): ``[f32 p][f32 not p][i32 n][n × i32 ids]
    [i32 level][i32 len][UTF-8 description]``, then whatever the client appends (``extra``,
    kept raw, at most :data:`MAX_NOVELTY_TAIL` bytes)."""

    likelihood: float
    non_likelihood: float
    object_ids: tuple[int, ...] = ()
    level: int = 0
    description: str = ""
    extra: bytes = b""

    def __post_init__(self) -> None:
        for i in self.object_ids:
            _check_i32("object id", i)
        _check_i32("level", self.level)
        if len(self.extra) > MAX_NOVELTY_TAIL:
            raise ValueError(f"extra: at most {MAX_NOVELTY_TAIL} bytes, got {len(self.extra)}")


@dataclass(frozen=True)
class NoveltyDescription:
    """reportNoveltyDescription (67, SAIL-ON): ``[i32 len][UTF-8 text]``."""

    text: str


Request = (
    Command | Configure | SetSimulationSpeed | ShotRequest | AbsoluteShotRequest
    | GamePolarShotRequest | ShootSequence | LoadLevel | GroundTruthShot | NoveltyLikelihood
    | NoveltyDescription
)

_REQUEST_MIDS: dict[type, MID] = {
    Configure: MID.CONFIGURE, SetSimulationSpeed: MID.SET_SIMULATION_SPEED,
    LoadLevel: MID.LOAD_LEVEL, GroundTruthShot: MID.SHOOT_AND_RECORD_GROUND_TRUTH,
    NoveltyLikelihood: MID.REPORT_NOVELTY_LIKELIHOOD,
    NoveltyDescription: MID.REPORT_NOVELTY_DESCRIPTION,
}


def request_mid(req: Request) -> MID:
    """The MID a request is sent with."""
    mid = _REQUEST_MIDS.get(type(req))
    if mid is not None:
        return mid
    return req.mid  # type: ignore[union-attr]  # the request types that carry their MID


def _text_bytes(text: str) -> bytes:
    data = text.encode("utf-8")
    if len(data) > MAX_REQUEST_TEXT:
        raise ValueError(f"text: at most {MAX_REQUEST_TEXT} bytes, got {len(data)}")
    return data


def _encode_body(req: Request, d: Dialect) -> bytes:
    if isinstance(req, Command):
        return b""
    if isinstance(req, Configure):
        if d.is_science_birds:
            mode = PlayingMode.TRAINING if req.mode is None else req.mode
            return _I32.pack(req.team_id) + bytes((mode,))
        return _I32.pack(req.team_id)
    if isinstance(req, SetSimulationSpeed):
        return _I32.pack(req.speed)
    if isinstance(req, ShotRequest):
        return _I32X6.pack(*req.ints())
    if isinstance(req, AbsoluteShotRequest | GamePolarShotRequest):
        if not d.is_science_birds:  # an aibirds server reads 24 body bytes and would wait
            raise ValueError(f"the 4-int {describe(req.mid)} exists only in the sciencebirds"
                             " dialect; use the 6-int shot")
        if isinstance(req, AbsoluteShotRequest):
            return _I32X4.pack(req.x, req.y, req.t1, req.t2)
        return _I32X4.pack(req.r, req.theta_100, req.t1, req.t2)
    if isinstance(req, ShootSequence):
        if len(req.shots) > MAX_SEQUENCE:
            raise ValueError(
                f"a shoot sequence holds at most {MAX_SEQUENCE} shots, got {len(req.shots)}"
            )
        parts = [bytes((len(req.shots),))]
        parts += [bytes((s.mid,)) + _I32X6.pack(*s.ints()) for s in req.shots]
        return b"".join(parts)
    if isinstance(req, LoadLevel):
        if d.is_science_birds:
            return _I32.pack(req.level)
        if not 0 <= req.level <= 255:
            raise ValueError(
                f"level {req.level} does not fit the aibirds 1-byte level field (0-255);"
                " use dialect='sciencebirds'"
            )
        return bytes((req.level,))
    return _encode_sailon_body(req)


def _encode_sailon_body(req: Request) -> bytes:
    if isinstance(req, GroundTruthShot):
        body = _I32X5.pack(req.x, req.y, req.t1, req.t2, req.frequency)
        return body + (b"" if req.extra is None else _I32.pack(req.extra))
    if isinstance(req, NoveltyLikelihood):
        ids = req.object_ids
        text = _text_bytes(req.description)
        return (_F32X2_I32.pack(req.likelihood, req.non_likelihood, len(ids))
                + struct.pack(f"!{len(ids)}i", *ids) + _I32X2.pack(req.level, len(text))
                + text + req.extra)
    if isinstance(req, NoveltyDescription):
        text = _text_bytes(req.text)
        return _I32.pack(len(text)) + text
    raise TypeError(f"not a request: {req!r}")


def encode_request(req: Request, dialect: DialectLike = Dialect.AIBIRDS) -> bytes:
    """The complete request, MID first, ready for one ``sendall``.

    >>> encode_request(LoadLevel(3)).hex(), encode_request(LoadLevel(3), "sciencebirds").hex()
    ('3303', '3300000003')
    >>> encode_request(Configure(28888, 1), "sciencebirds").hex()
    '01000070d801'
    """
    d = _dialect(dialect)
    return bytes((request_mid(req),)) + _encode_body(req, d)


# --------------------------------------------------------------------------- framing
def body_size(mid: int, dialect: DialectLike = Dialect.AIBIRDS) -> int | None:
    """Bytes after the MID of a fixed-size request, ``None`` for a variable one (33/43/66/67).

    For a ``sciencebirds`` shot (31/32/41/42) this is the short 4-int form (16); the 6-int
    form has 8 more bytes (:func:`optional_tail`). ``KeyError`` for an unknown MID.

    >>> body_size(MID.CSHOOT), body_size(MID.CSHOOT, "sciencebirds"), body_size(MID.SHOOT_SEQ)
    (24, 16, None)
    """
    d = _dialect(dialect)
    if mid not in MESSAGES:
        raise KeyError(f"unknown message id {mid}")
    m = MID(mid)
    if m in BODYLESS:
        return 0
    if m is MID.CONFIGURE:
        return 5 if d.is_science_birds else 4
    if m is MID.SET_SIMULATION_SPEED:
        return 4
    if m in CARTESIAN_SHOTS | POLAR_SHOTS:
        return 16 if d.is_science_birds else 24
    if m is MID.LOAD_LEVEL:
        return 4 if d.is_science_birds else 1
    if m is MID.SHOOT_AND_RECORD_GROUND_TRUTH:
        return 20
    return None  # sequences: [u8 n] then n × 25 bytes; 66 and 67: lengths inside


def optional_tail(mid: int, dialect: DialectLike = Dialect.AIBIRDS) -> int:
    """Bytes that may follow a complete mandatory body, sent in the same write: 8 for the
    6-int form of a ``sciencebirds`` shot, 4 for the extra i32 of a 38, :data:`ANY_TAIL` for
    a 66 (its clients append different extras), else 0.

    >>> optional_tail(MID.CSHOOT, "sciencebirds"), optional_tail(MID.CSHOOT)
    (8, 0)
    """
    d = _dialect(dialect)
    if mid in CARTESIAN_SHOTS | POLAR_SHOTS and d.is_science_birds:
        return 8
    if mid == MID.SHOOT_AND_RECORD_GROUND_TRUTH:
        return 4
    if mid == MID.REPORT_NOVELTY_LIKELIHOOD:
        return ANY_TAIL
    return 0


def _count(prefix: bytes, at: int, what: str, limit: int) -> int:
    n = _I32.unpack_from(prefix, at)[0]
    if not 0 <= n <= limit:
        raise ProtocolError(f"{what}: expected 0..{limit}, got {n}")
    return n


def body_needed(mid: int, prefix: bytes, dialect: DialectLike = Dialect.AIBIRDS) -> int:
    """How many more body bytes a server must read after ``prefix`` (the body bytes it has
    so far) to complete the mandatory body of a request with ``mid``; 0 when complete.

    Raises :class:`ProtocolError` when a count or length inside the body is implausible (the
    request's end cannot be found: close the connection), ``KeyError`` for an unknown MID.

    >>> body_needed(MID.SHOOT_SEQ, b""), body_needed(MID.SHOOT_SEQ, b"\\x02")
    (1, 50)
    >>> body_needed(MID.REPORT_NOVELTY_DESCRIPTION, bytes.fromhex("00000003"))
    3
    """
    size = body_size(mid, dialect)
    n = len(prefix)
    if size is not None:
        return max(0, size - n)
    m = MID(mid)
    what = f"{describe(m)} request"
    if m in SEQUENCES:
        return 1 - n if n < 1 else max(0, 1 + SEQUENCE_ENTRY * prefix[0] - n)
    if m is MID.REPORT_NOVELTY_DESCRIPTION:
        if n < 4:
            return 4 - n
        return max(0, 4 + _count(prefix, 0, f"{what} text length", MAX_REQUEST_TEXT) - n)
    # 66: [f32][f32][i32 n][n × i32][i32 level][i32 len][len bytes]
    if n < 12:
        return 12 - n
    ids = _count(prefix, 8, f"{what} object id count", MAX_NOVELTY_IDS)
    head = 12 + 4 * ids + 8
    if n < head:
        return head - n
    return max(0, head + _count(prefix, head - 4, f"{what} text length", MAX_REQUEST_TEXT) - n)


#: Bytes per shot inside a shoot sequence: the inner MID and 6 × i32.
SEQUENCE_ENTRY = 25


def _need(m: MID, n: int, sizes: tuple[int, ...]) -> None:
    if n not in sizes:
        want = " or ".join(str(s) for s in sizes)
        raise ProtocolError(f"{describe(m)} request body: expected {want} bytes, got {n}")


def _decode_shot(m: MID, body: bytes, d: Dialect) -> Request:
    n = len(body)
    if d.is_science_birds:
        _need(m, n, (16, 24))
        if n == 16:
            if m in CARTESIAN_SHOTS:
                return AbsoluteShotRequest(m, *_I32X4.unpack(body))
            return GamePolarShotRequest(m, *_I32X4.unpack(body))
    _need(m, n, (24,))
    return ShotRequest(m, *_I32X6.unpack(body))


def _decode_sequence(m: MID, body: bytes) -> ShootSequence:
    n = len(body)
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


def _utf8(m: MID, data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProtocolError(f"{describe(m)} request: expected UTF-8 text, got {exc}") from None


def _mandatory_length(m: MID, body: bytes, d: Dialect) -> int:
    """The length of the mandatory part of a complete variable body (66, 67)."""
    have = 0
    while k := body_needed(m, body[:have], d):
        if have + k > len(body):
            raise ProtocolError(f"{describe(m)} request body: expected at least {have + k}"
                                f" bytes, got {len(body)}")
        have += k
    return have


def _decode_sailon(m: MID, body: bytes, d: Dialect) -> Request:
    n = len(body)
    if m is MID.SHOOT_AND_RECORD_GROUND_TRUTH:
        _need(m, n, (20, 24))
        x, y, t1, t2, frequency = _I32X5.unpack_from(body)
        extra = _I32.unpack_from(body, 20)[0] if n == 24 else None
        return GroundTruthShot(x, y, t1, t2, frequency, extra)
    mandatory = _mandatory_length(m, body, d)
    if m is MID.REPORT_NOVELTY_DESCRIPTION:
        _need(m, n, (mandatory,))
        return NoveltyDescription(_utf8(m, body[4:]))
    p, notp, k = _F32X2_I32.unpack_from(body)
    ids = struct.unpack_from(f"!{k}i", body, 12)
    level, length = _I32X2.unpack_from(body, 12 + 4 * k)
    start = 12 + 4 * k + 8
    extra = body[mandatory:]
    if len(extra) > MAX_NOVELTY_TAIL:
        raise ProtocolError(f"{describe(m)} request: {len(extra)} trailing bytes, expected at"
                            f" most {MAX_NOVELTY_TAIL}")
    return NoveltyLikelihood(p, notp, tuple(ids), level, _utf8(m, body[start:mandatory]),
                             bytes(extra))


def decode_body(mid: int, body: bytes, dialect: DialectLike = Dialect.AIBIRDS) -> Request:
    """Parse a request body (the bytes after the MID, optional tail included). Raises
    :class:`ProtocolError` when the body does not fit the MID (wrong length, unknown MID, bad
    inner shot MID, text that is not UTF-8)."""
    d = _dialect(dialect)
    try:
        m = MID(mid)
    except ValueError:
        raise ProtocolError(f"unknown message id {mid}") from None
    n = len(body)
    if m in BODYLESS:
        _need(m, n, (0,))
        return Command(m)
    if m is MID.CONFIGURE:
        if d.is_science_birds:
            _need(m, n, (5,))
            return Configure(_I32.unpack_from(body)[0], body[4])
        _need(m, n, (4,))
        return Configure(_I32.unpack(body)[0])
    if m is MID.SET_SIMULATION_SPEED:
        _need(m, n, (4,))
        return SetSimulationSpeed(_I32.unpack(body)[0])
    if m in CARTESIAN_SHOTS | POLAR_SHOTS:
        return _decode_shot(m, body, d)
    if m is MID.LOAD_LEVEL:
        if d.is_science_birds:
            _need(m, n, (4,))
            return LoadLevel(_I32.unpack(body)[0])
        _need(m, n, (1,))
        return LoadLevel(body[0])
    if m in SEQUENCES:
        return _decode_sequence(m, body)
    return _decode_sailon(m, bytes(body), d)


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


# --------------------------------------------------------------------------- replies
class NewSetInfo(NamedTuple):
    """The readyForNewSet (68) reply, in the order of the organisers' ``IIIIBBB``.

    ``time_limit`` and ``interaction_limit`` are 0 when there is none; ``mode`` is the
    configure mode (0 competition, 1 training); ``sequence_or_set`` and
    ``allow_novelty_info`` are SAIL-ON evaluation flags (0 here).
    """

    time_limit: int = 0
    interaction_limit: int = 0
    n_levels: int = 0
    attempts_per_level: int = 0
    mode: int = PlayingMode.TRAINING
    sequence_or_set: int = 0
    allow_novelty_info: int = 0


class Reader(Protocol):
    """Where replies are read from: exact-length reads, raising on a short stream, and
    ``more(timeout)``: whether another byte arrives within ``timeout`` seconds."""

    def read(self, n: int) -> bytes: ...

    def readinto(self, view: memoryview) -> None: ...

    def more(self, timeout: float) -> bool: ...


Buffer = bytes | bytearray | memoryview


class BytesReader:
    """A :class:`Reader` over one buffer or several in a row (a reply's parts, read without
    joining them); a short buffer raises :class:`ProtocolError`."""

    def __init__(self, *parts: Buffer) -> None:
        self._parts = [memoryview(p).cast("B") for p in parts if len(p)]
        self._total = sum(len(p) for p in self._parts)
        self._index = 0  # the part being read, and the offset in it
        self._offset = 0
        self.pos = 0

    @property
    def remaining(self) -> int:
        return self._total - self.pos

    def _check(self, n: int) -> None:
        if self.remaining < n:
            raise ProtocolError(f"truncated reply: expected {n} more bytes, got {self.remaining}")

    def readinto(self, view: memoryview) -> None:
        n = len(view)
        self._check(n)
        done = 0
        while done < n:
            part = self._parts[self._index]
            k = min(n - done, len(part) - self._offset)
            view[done : done + k] = part[self._offset : self._offset + k]
            done += k
            self._offset += k
            if self._offset == len(part):
                self._index, self._offset = self._index + 1, 0
        self.pos += n

    def read(self, n: int) -> bytes:
        buf = bytearray(n)
        self.readinto(memoryview(buf))
        return bytes(buf)

    def more(self, timeout: float) -> bool:
        return self.remaining > 0


def _check_image(image: np.ndarray) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise ValueError(f"a screenshot must be (H, W, 3) uint8, got {a.shape} {a.dtype}")
    return a


def _bytes_of(a: np.ndarray) -> memoryview:
    return memoryview(a).cast("B")  # type: ignore[arg-type]  # numpy arrays are buffers


def screenshot_parts(image: np.ndarray) -> tuple[bytes, memoryview]:
    """The screenshot reply as ``(header, pixels)`` without copying the pixels (for a
    scatter-gather send): ``[i32 w][i32 h]`` and a byte view of the RGB rows.

    >>> header, pixels = screenshot_parts(np.zeros((480, 840, 3), np.uint8))
    >>> header.hex(), len(pixels)
    ('00000348000001e0', 1209600)
    """
    a = np.ascontiguousarray(_check_image(image))
    h, w = a.shape[:2]
    pixels = _bytes_of(a) if h * w else memoryview(b"")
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
        buf[8:] = _bytes_of(np.ascontiguousarray(a))
    return buf


def encode_text(text: str) -> bytes:
    """``[i32 len][UTF-8 text + 5 spaces]`` (the ground-truth layout; see :data:`GT_PAD`)."""
    data = (text + GT_PAD).encode("utf-8")
    return _I32.pack(len(data)) + data


def _as_bool(value: Any) -> int:
    return 1 if value else 0


def _encode_scores(value: Any, d: Dialect) -> bytes:
    scores = [int(s) for s in value]
    for s in scores:
        _check_i32("score", s)
    body = struct.pack(f"!{len(scores)}i", *scores)
    return _I32.pack(len(scores)) + body if d.is_science_birds else body


def _encode_configure(value: Any) -> bytes:
    round_, limit, levels = value
    for name, v in (("round", round_), ("time_limit", limit), ("n_levels", levels)):
        _check_u8(name, v)
    return bytes((round_, limit, levels))


def _encode_level(value: Any, d: Dialect) -> bytes:
    if d.is_science_birds:
        _check_i32("level", value)
        return _I32.pack(value)
    _check_u8("level", value)
    return bytes((value,))


def _encode_new_set(value: Any) -> bytes:
    info = NewSetInfo(*value)
    for name in ("time_limit", "interaction_limit", "n_levels", "attempts_per_level"):
        _check_i32(name, getattr(info, name))
    for name in ("mode", "sequence_or_set", "allow_novelty_info"):
        _check_u8(name, getattr(info, name))
    return _NEW_SET.pack(*info)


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
        return _encode_configure(value)
    if kind is Reply.SCREENSHOT:
        return encode_screenshot(value)
    if kind is Reply.SCORES:
        return _encode_scores(value, d)
    if kind is Reply.LEVEL:
        return _encode_level(value, d)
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
    if kind is Reply.GROUND_TRUTH_BATCH:
        texts = list(value)
        return _I32.pack(len(texts)) + b"".join(encode_text(t) for t in texts)
    if kind is Reply.NEW_SET:
        return _encode_new_set(value)
    raise AssertionError(kind)  # pragma: no cover - the table is complete


def error_reply(mid: int, dialect: DialectLike = Dialect.AIBIRDS, *, n_levels: int = 0,
                n_shots: int = 0) -> bytes | bytearray:
    """The "nothing/refused" reply of the right shape, sent when the backend fails: 0 for
    OK/ERR and numbers, a 0×0 screenshot, empty text, zero scores, UNKNOWN state, no ground
    truths, an all-zero new-set reply."""
    kind = MESSAGES[MID(mid)].reply
    empty = np.zeros((0, 0, 3), np.uint8)
    value: Any = {
        Reply.OK: False, Reply.STATE: GameState.UNKNOWN, Reply.CONFIGURE: (0, 0, 0),
        Reply.SCREENSHOT: empty, Reply.SCORES: [0] * n_levels, Reply.LEVEL: 0, Reply.INT: 0,
        Reply.SEQUENCE: [False] * n_shots, Reply.GROUND_TRUTH: "",
        Reply.GROUND_TRUTH_SCREENSHOT: ("", empty), Reply.GROUND_TRUTH_BATCH: [],
        Reply.NEW_SET: NewSetInfo(0, 0, 0, 0, 0, 0, 0),
    }[kind]
    return encode_reply(mid, value, dialect)


# --------------------------------------------------------------------------- reading replies
@dataclass(frozen=True)
class _Ask:
    """What a reply reader knows about the request it answers."""

    mid: MID
    dialect: Dialect
    n_levels: int
    n_shots: int
    max_pixels: int

    @property
    def what(self) -> str:
        return describe(self.mid)

    def mismatch(self, message: str) -> ReplyMismatch:
        return ReplyMismatch(f"{self.what} reply: {message}")


def _terminated(ask: _Ask, byte: int, where: str) -> ServerTerminated:
    name = "0xFF" if byte == TERMINATE else "0x02"
    whose = "" if byte == TERMINATE else " (the 2014 server's termination byte)"
    return ServerTerminated(
        f"server sent {name} {where} the {ask.what} reply{whose}: time is up", byte
    )


def _first(ask: _Ask, reader: Reader, *, single: bool, by_2014: bool = False) -> int:
    """The first byte of a reply, after the termination rules of the module docstring.

    ``single``: the reply is this one byte (no grace: 0xFF is no value there). ``by_2014``:
    0x02 alone is the 2014 server's termination byte here (configure, aibirds scores)."""
    b = reader.read(1)[0]
    if b == TERMINATE and (single or not reader.more(TERMINATION_GRACE_S)):
        raise _terminated(ask, b, "in place of")
    if b == TERMINATE_2014 and by_2014 and not reader.more(TERMINATION_GRACE_S):
        raise _terminated(ask, b, "alone where it expected")
    return b


def _i32(ask: _Ask, reader: Reader, first: int | None, lo: int, hi: int, name: str) -> int:
    """One i32 (``first`` = its first byte if already read), checked to lie in [lo, hi]."""
    head = bytes((first,)) if first is not None else b""
    value: int = _I32.unpack(head + reader.read(4 - len(head)))[0]
    if not lo <= value <= hi:
        raise ask.mismatch(f"expected {name} {lo}..{hi}, got {value}")
    return value


def _read_ok(ask: _Ask, reader: Reader) -> bool:
    b = _first(ask, reader, single=True)
    if b == TERMINATE_2014:
        raise _terminated(ask, b, "where it expected 0 or 1 as")
    if b not in (0, 1):
        raise ask.mismatch(f"expected 0 or 1, got 0x{b:02x}")
    return b == 1


def _read_sequence(ask: _Ask, reader: Reader) -> list[bool]:
    out = []
    for i in range(ask.n_shots):
        if i == 0:  # the first byte is where termination bytes come
            out.append(_read_ok(ask, reader))
            continue
        b = reader.read(1)[0]
        if b not in (0, 1):
            raise ask.mismatch(f"byte {i + 1}: expected 0 or 1, got 0x{b:02x}")
        out.append(b == 1)
    return out


def _read_state(ask: _Ask, reader: Reader) -> GameState:
    b = _first(ask, reader, single=True)
    top = MAX_STATE_SCIENCEBIRDS if ask.dialect.is_science_birds else MAX_STATE_AIBIRDS
    if b > top:
        raise ask.mismatch(f"expected a game state 0-{int(top)} ({ask.dialect.value}), got {b}")
    return GameState(b)


def _read_configure(ask: _Ask, reader: Reader) -> tuple[int, int, int]:
    b = _first(ask, reader, single=False, by_2014=not ask.dialect.is_science_birds)
    rest = reader.read(2)
    return (b, rest[0], rest[1])


def _read_pixels(ask: _Ask, reader: Reader, w: int) -> np.ndarray:
    h = _I32.unpack(reader.read(4))[0]
    if not (0 <= w <= MAX_SIDE and 0 <= h <= MAX_SIDE):
        raise ask.mismatch(f"expected a screenshot size 0..{MAX_SIDE} per side, got {w}×{h}")
    if w * h > ask.max_pixels:
        raise ask.mismatch(f"expected a screenshot of at most {ask.max_pixels} pixels, got"
                           f" {w}×{h} = {w * h}")
    image = np.empty((h, w, 3), np.uint8)
    if w and h:
        reader.readinto(_bytes_of(image))
    return image


def _read_screenshot(ask: _Ask, reader: Reader) -> np.ndarray:
    first = _first(ask, reader, single=False)
    return _read_pixels(ask, reader, _i32(ask, reader, first, I32_MIN, I32_MAX, "a width"))


def _read_text_body(ask: _Ask, reader: Reader, n: int) -> str:
    buf = bytearray(n)
    if n:
        reader.readinto(memoryview(buf))
    try:
        text = buf.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ask.mismatch(f"expected UTF-8 text, got {exc}") from None
    return text[: -len(GT_PAD)] if text.endswith(GT_PAD) else text


def _read_text(ask: _Ask, reader: Reader) -> str:
    first = _first(ask, reader, single=False)
    return _read_text_body(ask, reader, _i32(ask, reader, first, 0, MAX_TEXT, "a text length"))


def _read_gt_screenshot(ask: _Ask, reader: Reader) -> tuple[str, np.ndarray]:
    text = _read_text(ask, reader)
    w = _i32(ask, reader, None, I32_MIN, I32_MAX, "a width")
    return (text, _read_pixels(ask, reader, w))


def _read_gt_batch(ask: _Ask, reader: Reader) -> list[str]:
    first = _first(ask, reader, single=False)
    n = _i32(ask, reader, first, 0, MAX_BATCH, "a ground-truth count")
    out: list[str] = []
    total = 0
    for _ in range(n):
        size = _i32(ask, reader, None, 0, MAX_TEXT, "a text length")
        total += size
        if total > MAX_BATCH_TEXT:
            raise ask.mismatch(f"expected at most {MAX_BATCH_TEXT} bytes of ground truth in"
                               f" all, got more after {len(out)} of {n}")
        out.append(_read_text_body(ask, reader, size))
    return out


def _read_scores(ask: _Ask, reader: Reader) -> list[int]:
    if ask.dialect.is_science_birds:
        first = _first(ask, reader, single=False)
        n = _i32(ask, reader, first, 0, MAX_SCORES, "a score count")
        first_score = None
    else:
        n = ask.n_levels
        first_score = _first(ask, reader, single=False, by_2014=True) if n else None
    scores = [_i32(ask, reader, first_score if i == 0 else None, 0, MAX_SCORE, "a score")
              for i in range(n)]
    return scores


def _read_level(ask: _Ask, reader: Reader) -> int:
    if ask.dialect.is_science_birds:
        first = _first(ask, reader, single=False)
        return _i32(ask, reader, first, 0, MAX_LEVELS, "a level")
    return _first(ask, reader, single=True)


#: The range of each i32 reply (MID 15, 53, 65, 69).
_INT_RANGES: dict[MID, tuple[int, int, str]] = {
    MID.GET_NUMBER_OF_LEVELS: (0, MAX_LEVELS, "a level count"),
    MID.LOAD_NEXT_AVAILABLE_LEVEL: (0, MAX_LEVELS, "a level"),
    MID.GET_CURRENT_LEVEL_SCORE: (0, MAX_SCORE, "a score"),
    MID.GET_NOVELTY_INFO: (I32_MIN, I32_MAX, "an int"),
}


def _read_int(ask: _Ask, reader: Reader) -> int:
    lo, hi, name = _INT_RANGES[ask.mid]
    return _i32(ask, reader, _first(ask, reader, single=False), lo, hi, name)


def _read_new_set(ask: _Ask, reader: Reader) -> NewSetInfo:
    first = _first(ask, reader, single=False)
    ints = [_i32(ask, reader, first if i == 0 else None, 0, I32_MAX, "a count")
            for i in range(4)]
    return NewSetInfo(*ints, *reader.read(3))


_READERS: dict[Reply, Callable[[_Ask, Reader], Any]] = {
    Reply.OK: _read_ok, Reply.SEQUENCE: _read_sequence, Reply.STATE: _read_state,
    Reply.CONFIGURE: _read_configure, Reply.SCREENSHOT: _read_screenshot,
    Reply.SCORES: _read_scores, Reply.LEVEL: _read_level, Reply.INT: _read_int,
    Reply.GROUND_TRUTH: _read_text, Reply.GROUND_TRUTH_SCREENSHOT: _read_gt_screenshot,
    Reply.GROUND_TRUTH_BATCH: _read_gt_batch, Reply.NEW_SET: _read_new_set,
}


def read_reply(mid: int, reader: Reader, dialect: DialectLike = Dialect.AIBIRDS, *,
               n_levels: int = DEFAULT_LEVELS, n_shots: int = 1,
               max_pixels: int = MAX_PIXELS) -> Any:
    """Read the reply to a request with ``mid`` from ``reader``.

    ``n_levels`` sizes the ``aibirds`` score replies (they carry no count); ``n_shots`` sizes
    a shoot-sequence reply; ``max_pixels`` caps a screenshot. Raises
    :class:`ServerTerminated` for the termination byte (module docstring),
    :class:`ReplyMismatch` for a reply no game sends.

    Values: OK → bool; getState → GameState; configure → (round, time_limit, n_levels);
    screenshot → (H, W, 3) uint8; scores → list[int]; levels and counts → int;
    sequence → list[bool]; ground truth → str (its 5-space pad removed); ground truth with
    screenshot → (str, image); 38 → list[str]; 68 → :class:`NewSetInfo`.
    """
    m = MID(mid)
    ask = _Ask(m, _dialect(dialect), n_levels, n_shots, max_pixels)
    return _READERS[MESSAGES[m].reply](ask, reader)


def decode_reply(mid: int, data: bytes, dialect: DialectLike = Dialect.AIBIRDS, *,
                 n_levels: int = DEFAULT_LEVELS, n_shots: int = 1,
                 max_pixels: int = MAX_PIXELS) -> Any:
    """:func:`read_reply` over a complete buffer; trailing bytes are a :class:`ReplyMismatch`.

    >>> decode_reply(MID.GET_STATE, b"\\x05")
    <GameState.PLAYING: 5>
    """
    reader = BytesReader(data)
    value = read_reply(mid, reader, dialect, n_levels=n_levels, n_shots=n_shots,
                       max_pixels=max_pixels)
    if reader.remaining:
        raise ReplyMismatch(
            f"{describe(mid)} reply: {reader.remaining} bytes more than the reply's layout"
        )
    return value
