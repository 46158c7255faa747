"""The AIBirds message table: message ids (MIDs), dialects and the shape of every reply.

A request is one byte, the MID, followed by a fixed-size body (no length prefix); every integer
is a signed 32-bit big-endian int and "byte" fields are one unsigned byte. A reply has no
header: its layout follows from the request (``../shared/protocol.md``).

Two dialects differ in a few layouts:

============================  =========================  ================================
message                       ``aibirds`` (default)       ``sciencebirds``
============================  =========================  ================================
configure (1) request         ``[1][i32 team]``           ``[1][i32 team][u8 mode]``
loadLevel (51) request        ``[51][u8 level]``          ``[51][i32 level]``
getCurrentLevel (14) reply    1 byte                      i32
getMyScore (23) reply         n_levels × i32              ``[i32 n][n × i32]``
getBestScores (13) reply      n_levels × i32              ``[i32 n][n × i32]``
cshoot (31/41) request        6 × i32 (relative)          6 × i32, or 4 × i32 absolute
pshoot (32/42) request        6 × i32                     6 × i32, or 4 × i32 (r, θ×100, t1,
                                                          t2 from the game's focus point)
getState (12) reply           0-7                         0-13 (SAIL-ON adds 8-13)
============================  =========================  ================================

The Science Birds and SAIL-ON additions (2, 15, 38, 53, 61–69) have one layout and are
understood in both dialects. 66 and 67 carry variable-length bodies (counts and lengths
inside them, see :func:`protocol.codec.body_needed`).

>>> MID.DO_SCREENSHOT, int(MID.CSHOOT)
(<MID.DO_SCREENSHOT: 11>, 31)
>>> spec(MID.FULLY_ZOOM_OUT).reply
<Reply.OK: 'ok'>
>>> Dialect("sciencebirds").is_science_birds
True
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

#: The termination byte: the server answers it instead of any reply once time is up.
TERMINATE = 0xFF
#: The 2014 master server's termination byte, recognised where a 1-byte OK/ERR is expected.
TERMINATE_2014 = 0x02
#: 1-byte replies.
OK = 1
ERR = 0
#: Most shots one shoot-sequence request may carry.
MAX_SEQUENCE = 16
#: The level count the original ABServer assumes (its score replies are 21 × i32).
DEFAULT_LEVELS = 21
#: Highest simulation speed (MID 2) accepted: Science Birds documents 0-50, Phy-Q sends 100.
MAX_SIMULATION_SPEED = 100


class Dialect(enum.StrEnum):
    """Which server family's layouts to speak (see the module docstring)."""

    AIBIRDS = "aibirds"
    SCIENCEBIRDS = "sciencebirds"

    @property
    def is_science_birds(self) -> bool:
        return self is Dialect.SCIENCEBIRDS


class PlayingMode(enum.IntEnum):
    """The mode byte of the Science Birds configure request."""

    COMPETITION = 0
    TRAINING = 1


class MID(enum.IntEnum):
    """Message ids, named as in the organisers' clients (``RequestCodes``)."""

    CONFIGURE = 1
    SET_SIMULATION_SPEED = 2
    DO_SCREENSHOT = 11
    GET_STATE = 12
    GET_BEST_SCORES = 13
    GET_CURRENT_LEVEL = 14
    GET_NUMBER_OF_LEVELS = 15
    GET_MY_SCORE = 23
    CSHOOT = 31
    PSHOOT = 32
    SHOOT_SEQ = 33
    FULLY_ZOOM_OUT = 34
    FULLY_ZOOM_IN = 35
    CLICK_IN_CENTRE = 36
    SHOOT_AND_RECORD_GROUND_TRUTH = 38
    CFAST_SHOOT = 41
    PFAST_SHOOT = 42
    SHOOT_SEQ_FAST = 43
    LOAD_LEVEL = 51
    RESTART_LEVEL = 52
    LOAD_NEXT_AVAILABLE_LEVEL = 53
    GET_GROUND_TRUTH_WITH_SCREENSHOT = 61
    GET_GROUND_TRUTH_WITHOUT_SCREENSHOT = 62
    GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT = 63
    GET_NOISY_GROUND_TRUTH_WITHOUT_SCREENSHOT = 64
    GET_CURRENT_LEVEL_SCORE = 65
    REPORT_NOVELTY_LIKELIHOOD = 66
    REPORT_NOVELTY_DESCRIPTION = 67
    READY_FOR_NEW_SET = 68
    GET_NOVELTY_INFO = 69


#: The organisers' name for the same table.
RequestCodes = MID


class Reply(enum.StrEnum):
    """The layout of a reply."""

    OK = "ok"  #: 1 byte, 1 = done, 0 = refused (0x02 = termination on the 2014 server)
    STATE = "state"  #: 1 byte, a GameState
    CONFIGURE = "configure"  #: 3 bytes: round, time limit (min), number of levels
    SCREENSHOT = "screenshot"  #: [i32 w][i32 h][w·h·3 RGB]
    SCORES = "scores"  #: aibirds n_levels × i32; sciencebirds [i32 n][n × i32]
    LEVEL = "level"  #: aibirds 1 byte; sciencebirds i32
    INT = "int"  #: one i32
    SEQUENCE = "sequence"  #: n bytes of 1/0, one per shot of the request
    GROUND_TRUTH = "ground_truth"  #: [i32 len][JSON text]
    GROUND_TRUTH_SCREENSHOT = "ground_truth_screenshot"  #: ground truth then a screenshot
    GROUND_TRUTH_BATCH = "ground_truth_batch"  #: [i32 n] then n × [i32 len][JSON text]
    NEW_SET = "new_set"  #: 19 bytes: 4 × i32 then 3 × u8 (readyForNewSet, see NewSetInfo)


@dataclass(frozen=True)
class MessageSpec:
    """One row of the message table: the MID, its organisers' name and the reply layout."""

    mid: MID
    name: str
    reply: Reply


_TABLE: tuple[MessageSpec, ...] = (
    MessageSpec(MID.CONFIGURE, "configure", Reply.CONFIGURE),
    MessageSpec(MID.SET_SIMULATION_SPEED, "setSimulationSpeed", Reply.OK),
    MessageSpec(MID.DO_SCREENSHOT, "doScreenShot", Reply.SCREENSHOT),
    MessageSpec(MID.GET_STATE, "getState", Reply.STATE),
    MessageSpec(MID.GET_BEST_SCORES, "getBestScores", Reply.SCORES),
    MessageSpec(MID.GET_CURRENT_LEVEL, "getCurrentLevel", Reply.LEVEL),
    MessageSpec(MID.GET_NUMBER_OF_LEVELS, "getNumberOfLevels", Reply.INT),
    MessageSpec(MID.GET_MY_SCORE, "getMyScore", Reply.SCORES),
    MessageSpec(MID.CSHOOT, "cshoot", Reply.OK),
    MessageSpec(MID.PSHOOT, "pshoot", Reply.OK),
    MessageSpec(MID.SHOOT_SEQ, "shootSeq", Reply.SEQUENCE),
    MessageSpec(MID.FULLY_ZOOM_OUT, "fullyZoomOut", Reply.OK),
    MessageSpec(MID.FULLY_ZOOM_IN, "fullyZoomIn", Reply.OK),
    MessageSpec(MID.CLICK_IN_CENTRE, "clickInCentre", Reply.OK),
    MessageSpec(MID.SHOOT_AND_RECORD_GROUND_TRUTH, "shootAndRecordGroundTruth",
                Reply.GROUND_TRUTH_BATCH),
    MessageSpec(MID.CFAST_SHOOT, "cFastshoot", Reply.OK),
    MessageSpec(MID.PFAST_SHOOT, "pFastshoot", Reply.OK),
    MessageSpec(MID.SHOOT_SEQ_FAST, "shootSeqFast", Reply.SEQUENCE),
    MessageSpec(MID.LOAD_LEVEL, "loadLevel", Reply.OK),
    MessageSpec(MID.RESTART_LEVEL, "restartLevel", Reply.OK),
    MessageSpec(MID.LOAD_NEXT_AVAILABLE_LEVEL, "loadNextAvailableLevel", Reply.INT),
    MessageSpec(
        MID.GET_GROUND_TRUTH_WITH_SCREENSHOT, "getGroundTruthWithScreenshot",
        Reply.GROUND_TRUTH_SCREENSHOT,
    ),
    MessageSpec(
        MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT, "getGroundTruthWithoutScreenshot",
        Reply.GROUND_TRUTH,
    ),
    MessageSpec(
        MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT, "getNoisyGroundTruthWithScreenshot",
        Reply.GROUND_TRUTH_SCREENSHOT,
    ),
    MessageSpec(
        MID.GET_NOISY_GROUND_TRUTH_WITHOUT_SCREENSHOT, "getNoisyGroundTruthWithoutScreenshot",
        Reply.GROUND_TRUTH,
    ),
    MessageSpec(MID.GET_CURRENT_LEVEL_SCORE, "getCurrentLevelScore", Reply.INT),
    MessageSpec(MID.REPORT_NOVELTY_LIKELIHOOD, "reportNoveltyLikelihood", Reply.OK),
    MessageSpec(MID.REPORT_NOVELTY_DESCRIPTION, "reportNoveltyDescription", Reply.OK),
    MessageSpec(MID.READY_FOR_NEW_SET, "readyForNewSet", Reply.NEW_SET),
    MessageSpec(MID.GET_NOVELTY_INFO, "getNoveltyInfo", Reply.INT),
)

#: MID -> its row of the table.
MESSAGES: dict[MID, MessageSpec] = {m.mid: m for m in _TABLE}

#: Requests that carry no body.
BODYLESS: frozenset[MID] = frozenset(
    {
        MID.DO_SCREENSHOT, MID.GET_STATE, MID.GET_BEST_SCORES, MID.GET_CURRENT_LEVEL,
        MID.GET_NUMBER_OF_LEVELS, MID.GET_MY_SCORE, MID.FULLY_ZOOM_OUT, MID.FULLY_ZOOM_IN,
        MID.CLICK_IN_CENTRE, MID.RESTART_LEVEL, MID.LOAD_NEXT_AVAILABLE_LEVEL,
        MID.GET_GROUND_TRUTH_WITH_SCREENSHOT, MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT,
        MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT, MID.GET_NOISY_GROUND_TRUTH_WITHOUT_SCREENSHOT,
        MID.GET_CURRENT_LEVEL_SCORE, MID.READY_FOR_NEW_SET, MID.GET_NOVELTY_INFO,
    }
)
#: Single shots: Cartesian (relative dx, dy) and polar (r, theta×100); safe and fast.
CARTESIAN_SHOTS: frozenset[MID] = frozenset({MID.CSHOOT, MID.CFAST_SHOOT})
POLAR_SHOTS: frozenset[MID] = frozenset({MID.PSHOOT, MID.PFAST_SHOOT})
#: Requests with a variable-length body (counts or lengths inside the body).
VARIABLE_BODIES: frozenset[MID] = frozenset(
    {MID.SHOOT_SEQ, MID.SHOOT_SEQ_FAST, MID.REPORT_NOVELTY_LIKELIHOOD,
     MID.REPORT_NOVELTY_DESCRIPTION}
)
FAST_SHOTS: frozenset[MID] = frozenset({MID.CFAST_SHOOT, MID.PFAST_SHOOT, MID.SHOOT_SEQ_FAST})
SEQUENCES: frozenset[MID] = frozenset({MID.SHOOT_SEQ, MID.SHOOT_SEQ_FAST})
#: Inner MIDs allowed for the shots of a shoot sequence.
SEQUENCE_SHOTS: frozenset[MID] = frozenset({MID.CSHOOT, MID.PSHOOT})


def spec(mid: int) -> MessageSpec:
    """The table row of ``mid``; ``KeyError`` names the unknown MID.

    >>> spec(11).name
    'doScreenShot'
    """
    try:
        return MESSAGES[MID(mid)]
    except ValueError:
        raise KeyError(f"unknown message id {mid}") from None


def describe(mid: int) -> str:
    """``"doScreenShot (11)"`` for a known MID, ``"unknown MID 99"`` otherwise.

    >>> describe(11), describe(99)
    ('doScreenShot (11)', 'unknown MID 99')
    """
    try:
        return f"{spec(mid).name} ({int(mid)})"
    except KeyError:
        return f"unknown MID {int(mid)}"
