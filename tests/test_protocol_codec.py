"""The codec: known byte vectors from the real servers, and encode/decode round trips."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from protocol import codec
from protocol.codec import (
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
    decode_reply,
    decode_request,
    encode_reply,
    encode_request,
)
from protocol.errors import ProtocolError, ReplyMismatch, ServerTerminated
from protocol.gamestate import MAX_STATE_AIBIRDS, GameState
from protocol.messages import BODYLESS, MESSAGES, MID, Reply

NAIVE_CSHOOT = "1f000000bc00000111fffffd2b000000530000000000000313"


# ----------------------------------------------------------------------------- known vectors
def test_configure_vector_request_and_reply() -> None:
    assert encode_request(Configure(28888)).hex() == "01000070d8"
    assert decode_request(bytes.fromhex("01000070d8")) == Configure(28888)
    assert decode_reply(MID.CONFIGURE, bytes.fromhex("010015")) == (1, 0, 21)
    assert encode_reply(MID.CONFIGURE, (1, 0, 21)).hex() == "010015"


def test_configure_sciencebirds_adds_the_mode_byte() -> None:
    assert encode_request(Configure(28888, 0), "sciencebirds").hex() == "01000070d800"
    assert decode_request(bytes.fromhex("01000070d801"), "sciencebirds") == Configure(28888, 1)
    # the reply is 3 bytes in both dialects
    assert decode_reply(MID.CONFIGURE, bytes.fromhex("010015"), "sciencebirds") == (1, 0, 21)


def test_naive_agent_cshoot_vector() -> None:
    req = decode_request(bytes.fromhex(NAIVE_CSHOOT))
    assert req == ShotRequest(MID.CSHOOT, 188, 273, -725, 83, 0, 787)
    assert encode_request(req).hex() == NAIVE_CSHOOT
    # the 6-int form is also the sciencebirds reading of a 25-byte cshoot
    assert decode_request(bytes.fromhex(NAIVE_CSHOOT), "sciencebirds") == req


def test_sciencebirds_four_int_absolute_cshoot() -> None:
    data = bytes.fromhex("1f") + struct.pack("!iiii", -537, 356, 0, 787)
    req = decode_request(data, "sciencebirds")
    assert req == AbsoluteShotRequest(MID.CSHOOT, -537, 356, 0, 787)
    assert encode_request(req, "sciencebirds") == data
    with pytest.raises(ProtocolError, match="expected 24 bytes, got 16"):
        decode_request(data, "aibirds")


@pytest.mark.parametrize("w,h", [(840, 480), (640, 480), (3, 2), (1, 1)])
def test_screenshot_reply_is_8_plus_w_h_3_bytes(w: int, h: int) -> None:
    image = np.random.default_rng(w).integers(0, 256, (h, w, 3), dtype=np.uint8)
    data = encode_reply(MID.DO_SCREENSHOT, image)
    assert len(data) == 8 + w * h * 3
    assert struct.unpack("!ii", data[:8]) == (w, h)
    assert bytes(data[8:11]) == bytes(image[0, 0])  # R, G, B of the top-left pixel first
    assert bytes(data[-3:]) == bytes(image[-1, -1])
    assert np.array_equal(decode_reply(MID.DO_SCREENSHOT, data), image)


def test_load_level_and_current_level_per_dialect() -> None:
    assert encode_request(LoadLevel(3)).hex() == "3303"
    assert encode_request(LoadLevel(3), "sciencebirds").hex() == "3300000003"
    assert decode_reply(MID.GET_CURRENT_LEVEL, b"\x07") == 7
    assert decode_reply(MID.GET_CURRENT_LEVEL, bytes.fromhex("00000107"), "sciencebirds") == 263
    with pytest.raises(ValueError, match="1-byte level field"):
        encode_request(LoadLevel(256))


def test_scores_per_dialect() -> None:
    scores = list(range(1000, 22000, 1000))
    aib = encode_reply(MID.GET_MY_SCORE, scores)
    assert len(aib) == 84  # 21 × i32, no count: the original ABServer
    assert decode_reply(MID.GET_MY_SCORE, aib, n_levels=21) == scores
    sb = encode_reply(MID.GET_MY_SCORE, scores, "sciencebirds")
    assert sb[:4] == struct.pack("!i", 21) and len(sb) == 88
    assert decode_reply(MID.GET_MY_SCORE, sb, "sciencebirds") == scores


def test_ground_truth_is_padded_with_five_spaces_inside_len() -> None:
    text = '[{"type": "FeatureCollection", "features": []}]'
    data = encode_reply(MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT, text)
    n = struct.unpack("!i", data[:4])[0]
    assert n == len(text) + 5 and data[4:] == text.encode() + b"     "
    assert data[4:-5].decode() == text  # what the organisers' clients parse ([:-5])
    assert decode_reply(MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT, data) == text
    image = np.zeros((2, 3, 3), np.uint8)
    both = encode_reply(MID.GET_GROUND_TRUTH_WITH_SCREENSHOT, (text, image))
    assert len(both) == 4 + n + 8 + 18
    got_text, got_image = decode_reply(MID.GET_GROUND_TRUTH_WITH_SCREENSHOT, both)
    assert got_text == text and got_image.shape == (2, 3, 3)


def test_polar_conversion_matches_the_protocol() -> None:
    # dx = -r cos θ, dy = r sin θ; θ = 0 pulls straight left, θ > 0 pulls down
    assert codec.polar_to_cartesian(100, 0) == (-100, 0)
    assert codec.polar_to_cartesian(100, 9000) == (0, 100)
    assert codec.polar_to_cartesian(200, -3000) == (-173, -100)
    assert codec.cartesian_to_polar(-173, -100) == (200, -3003)


def test_message_table_covers_both_protocols() -> None:
    original = {1, 11, 12, 13, 14, 23, 31, 32, 33, 34, 35, 36, 41, 42, 43, 51, 52}
    science_birds = {2, 15, 53, 61, 62, 63, 64, 65}
    sail_on = {38, 66, 67, 68, 69}
    assert {int(m) for m in MESSAGES} == original | science_birds | sail_on


# ----------------------------------------------------------------------------- termination
@pytest.mark.parametrize("mid", list(MID))
def test_0xff_where_any_reply_starts_is_termination(mid: MID) -> None:
    with pytest.raises(ServerTerminated, match="0xFF") as info:
        decode_reply(mid, b"\xff", n_shots=2)
    assert info.value.byte == 0xFF


@pytest.mark.parametrize("mid", [m for m in MID if MESSAGES[m].reply in (Reply.OK, Reply.SEQUENCE)])
def test_0x02_where_ok_err_is_expected_is_termination(mid: MID) -> None:
    with pytest.raises(ServerTerminated, match="0x02") as info:
        decode_reply(mid, b"\x02", n_shots=1)
    assert info.value.byte == 2


def test_0x02_elsewhere_is_an_ordinary_value() -> None:
    assert decode_reply(MID.GET_STATE, b"\x02") is GameState.EPISODE_MENU
    assert decode_reply(MID.GET_CURRENT_LEVEL, b"\x02") == 2
    assert decode_reply(MID.CONFIGURE, b"\x02\x00\x15") == (2, 0, 21)


# ----------------------------------------------------------------------------- bad replies
def test_bad_replies_say_what_was_expected_and_what_came() -> None:
    with pytest.raises(ProtocolError, match=r"cshoot \(31\) reply: expected 0 or 1, got 0x37"):
        decode_reply(MID.CSHOOT, b"\x37")
    with pytest.raises(ProtocolError, match="screenshot size .* got 100000×480"):
        decode_reply(MID.DO_SCREENSHOT, struct.pack("!ii", 100000, 480))
    with pytest.raises(ProtocolError, match="truncated reply: expected 18 more bytes, got 5"):
        decode_reply(MID.DO_SCREENSHOT, struct.pack("!ii", 3, 2) + b"\x00" * 5)
    with pytest.raises(ProtocolError, match="1 bytes more than"):
        decode_reply(MID.GET_STATE, b"\x05\x05")
    with pytest.raises(ProtocolError, match="game state"):
        decode_reply(MID.GET_STATE, b"\x40")
    with pytest.raises(ProtocolError, match="text length"):
        decode_reply(MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT, struct.pack("!i", 2**30))


def test_bad_requests_are_protocol_errors() -> None:
    with pytest.raises(ProtocolError, match="expected 24 bytes, got 3"):
        decode_request(b"\x1f\x00\x00\x00")
    with pytest.raises(ProtocolError, match="unknown message id 99"):
        decode_request(b"\x63")
    bad_inner = b"\x21\x01\x2a" + b"\x00" * 24
    with pytest.raises(ProtocolError, match="inner MID 31 or 32, got 42"):
        decode_request(bad_inner)
    with pytest.raises(ProtocolError, match="1 \\+ 25 × n"):
        decode_request(b"\x21\x02" + b"\x00" * 25)
    with pytest.raises(ValueError, match="at most 16 shots"):
        encode_request(ShootSequence(MID.SHOOT_SEQ, (ShotRequest(MID.CSHOOT, 0, 0, 0, 0),) * 17))


# ----------------------------------------------------------------------------- round trips
i32 = st.integers(-(2**31), 2**31 - 1)
shot6 = st.builds(ShotRequest, st.sampled_from([MID.CSHOOT, MID.PSHOOT, MID.CFAST_SHOOT,
                                                 MID.PFAST_SHOOT]), i32, i32, i32, i32, i32, i32)
seq_shot = st.builds(ShotRequest, st.sampled_from([MID.CSHOOT, MID.PSHOOT]),
                     i32, i32, i32, i32, i32, i32)
common_requests = st.one_of(
    st.builds(Command, st.sampled_from(sorted(BODYLESS))),
    st.builds(SetSimulationSpeed, i32),
    shot6,
    st.builds(ShootSequence, st.sampled_from([MID.SHOOT_SEQ, MID.SHOOT_SEQ_FAST]),
              st.lists(seq_shot, max_size=16).map(tuple)),
)
aibirds_requests = st.one_of(
    common_requests,
    st.builds(Configure, i32),
    st.builds(LoadLevel, st.integers(0, 255)),
)
sciencebirds_requests = st.one_of(
    common_requests,
    st.builds(Configure, i32, st.integers(0, 255)),
    st.builds(LoadLevel, i32),
    st.builds(AbsoluteShotRequest, st.sampled_from([MID.CSHOOT, MID.CFAST_SHOOT]),
              i32, i32, i32, i32),
    st.builds(GamePolarShotRequest, st.sampled_from([MID.PSHOOT, MID.PFAST_SHOOT]),
              i32, i32, i32, i32),
)
f32 = st.floats(width=32, allow_nan=False)
sail_on_requests = st.one_of(
    st.builds(GroundTruthShot, i32, i32, i32, i32, i32, st.none() | i32),
    st.builds(NoveltyLikelihood, f32, f32, st.lists(i32, max_size=20).map(tuple), i32,
              st.text(max_size=40), st.binary(max_size=40)),
    st.builds(NoveltyDescription, st.text(max_size=200)),
)


@settings(max_examples=300, deadline=None)
@given(aibirds_requests)
def test_every_aibirds_request_round_trips(req: codec.Request) -> None:
    data = encode_request(req, "aibirds")
    assert data[0] == codec.request_mid(req)
    assert decode_request(data, "aibirds") == req


@settings(max_examples=300, deadline=None)
@given(sciencebirds_requests)
def test_every_sciencebirds_request_round_trips(req: codec.Request) -> None:
    data = encode_request(req, "sciencebirds")
    assert decode_request(data, "sciencebirds") == req


@settings(max_examples=300, deadline=None)
@given(sail_on_requests, st.sampled_from(["aibirds", "sciencebirds"]))
def test_every_sail_on_request_round_trips_and_frames_itself(req: codec.Request,
                                                             dialect: str) -> None:
    """The server finds a request's end from its bytes alone: body_needed walks the counts
    inside the body, optional_tail says what may follow."""
    data = encode_request(req, dialect)
    assert decode_request(data, dialect) == req
    mid, body = data[0], data[1:]
    have = b""
    while need := codec.body_needed(mid, have, dialect):
        assert len(have) + need <= len(body)
        have = body[: len(have) + need]
    tail = len(body) - len(have)
    allowed = codec.optional_tail(mid, dialect)
    assert tail == 0 or allowed == codec.ANY_TAIL or tail == allowed


nonneg_i32 = st.integers(0, 2**31 - 1)
u8 = st.integers(0, 255)
small_image = st.tuples(st.integers(0, 6), st.integers(0, 6), st.integers(0, 2**32 - 1)).map(
    lambda t: np.random.default_rng(t[2]).integers(0, 256, (t[1], t[0], 3), dtype=np.uint8)
)
text = st.text(max_size=50)


score = st.integers(0, codec.MAX_SCORE)


def reply_values(kind: Reply, dialect: str, mid: MID) -> st.SearchStrategy:
    states = list(GameState) if dialect == "sciencebirds" else [
        s for s in GameState if s <= MAX_STATE_AIBIRDS]
    ints = i32 if mid is MID.GET_NOVELTY_INFO else st.integers(0, codec.MAX_LEVELS)
    return {
        Reply.OK: st.booleans(),
        Reply.STATE: st.sampled_from(states),
        Reply.CONFIGURE: st.tuples(st.integers(0, 254), u8, u8),
        Reply.SCREENSHOT: small_image,
        Reply.SCORES: st.lists(score, max_size=30),
        Reply.LEVEL: st.integers(0, codec.MAX_LEVELS) if dialect == "sciencebirds"
        else st.integers(0, 254),
        Reply.INT: ints,
        Reply.SEQUENCE: st.lists(st.booleans(), min_size=1, max_size=16),
        Reply.GROUND_TRUTH: text,
        Reply.GROUND_TRUTH_SCREENSHOT: st.tuples(text, small_image),
        Reply.GROUND_TRUTH_BATCH: st.lists(text, max_size=5),
        Reply.NEW_SET: st.builds(NewSetInfo, nonneg_i32, nonneg_i32, nonneg_i32, nonneg_i32,
                                 u8, u8, u8),
    }[kind]


def _equal(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(map(_equal, a, b))
    return a == b


@settings(max_examples=400, deadline=None)
@given(st.data(), st.sampled_from(list(MID)), st.sampled_from(["aibirds", "sciencebirds"]))
def test_every_reply_round_trips(data: st.DataObject, mid: MID, dialect: str) -> None:
    value = data.draw(reply_values(MESSAGES[mid].reply, dialect, mid))
    wire = encode_reply(mid, value, dialect)
    n = len(value) if isinstance(value, list) else 1
    back = decode_reply(mid, wire, dialect, n_levels=n, n_shots=n)
    assert _equal(value, back), (value, back)


# ----------------------------------------------------------------------------- issue 14
def test_only_a_lone_0xff_where_a_reply_starts_is_termination() -> None:
    # a negative i32 begins with 0xFF too: it arrives whole, the termination byte alone
    assert decode_reply(MID.GET_NOVELTY_INFO, bytes.fromhex("ffffffff")) == -1
    assert decode_reply(MID.GET_NOVELTY_INFO, bytes.fromhex("ffffff00")) == -256
    with pytest.raises(ServerTerminated, match="0xFF"):
        decode_reply(MID.GET_NOVELTY_INFO, b"\xff")
    # where a negative value cannot be, the whole value is a mismatch, not termination
    with pytest.raises(ReplyMismatch, match="expected a score 0..10000000, got -1"):
        decode_reply(MID.GET_CURRENT_LEVEL_SCORE, bytes.fromhex("ffffffff"))
    with pytest.raises(ReplyMismatch, match="screenshot size"):
        decode_reply(MID.DO_SCREENSHOT, bytes.fromhex("ffffffff000001e0"))
    # 0xFF after a reply's first byte is data, never looked at for termination
    assert decode_reply(MID.GET_MY_SCORE, bytes.fromhex("000000ff" "0000ffff"),
                        n_levels=2) == [255, 65535]
    assert decode_reply(MID.GET_STATE, b"\x05") is GameState.PLAYING


def test_a_lone_0x02_where_configure_or_aibirds_scores_start_is_time_up() -> None:
    for mid in (MID.CONFIGURE, MID.GET_MY_SCORE, MID.GET_BEST_SCORES):
        with pytest.raises(ServerTerminated, match="0x02") as info:
            decode_reply(mid, b"\x02")
        assert info.value.byte == 2
    assert decode_reply(MID.CONFIGURE, b"\x02\x00\x15") == (2, 0, 21)  # round 2: data
    with pytest.raises(ProtocolError, match="truncated"):  # Science Birds has no 0x02 byte
        decode_reply(MID.CONFIGURE, b"\x02", "sciencebirds")


def test_states_beyond_the_dialect_are_a_mismatch() -> None:
    assert decode_reply(MID.GET_STATE, b"\x07") is GameState.LOST
    assert decode_reply(MID.GET_STATE, b"\x0c", "sciencebirds") is (
        GameState.REQUESTNOVELTYLIKELIHOOD)
    with pytest.raises(ReplyMismatch, match=r"expected a game state 0-7 \(aibirds\), got 8"):
        decode_reply(MID.GET_STATE, b"\x08")
    with pytest.raises(ReplyMismatch, match=r"0-13 \(sciencebirds\), got 14"):
        decode_reply(MID.GET_STATE, b"\x0e", "sciencebirds")


def test_implausible_values_are_mismatches_that_say_what_came() -> None:
    with pytest.raises(ReplyMismatch, match="expected a score 0..10000000, got 117440560"):
        decode_reply(MID.GET_MY_SCORE, struct.pack("!i", 117440560), n_levels=1)
    with pytest.raises(ReplyMismatch, match="score count"):
        decode_reply(MID.GET_MY_SCORE, struct.pack("!i", 10**6), "sciencebirds")
    with pytest.raises(ReplyMismatch, match="expected a level 0..1000000"):
        decode_reply(MID.GET_CURRENT_LEVEL, struct.pack("!i", 2**30), "sciencebirds")
    with pytest.raises(ReplyMismatch, match="at most 4194304 pixels, got 4096×2048"):
        decode_reply(MID.DO_SCREENSHOT, struct.pack("!ii", 4096, 2048))
    assert decode_reply(MID.DO_SCREENSHOT, struct.pack("!ii", 2, 1) + bytes(6),
                        max_pixels=2).shape == (1, 2, 3)


def test_sail_on_vectors() -> None:
    # readyForNewSet: the organisers' "IIIIBBB", 19 bytes
    info = decode_reply(MID.READY_FOR_NEW_SET, struct.pack("!IIIIBBB", 1800, 0, 75, 3, 1, 0, 1))
    assert info == NewSetInfo(1800, 0, 75, 3, 1, 0, 1) and info.n_levels == 75
    assert len(encode_reply(MID.READY_FOR_NEW_SET, info)) == 19
    # 38: [i32 n] then n × [i32 len][json + 5 spaces]
    wire = encode_reply(MID.SHOOT_AND_RECORD_GROUND_TRUTH, ["[1]", "[2]"])
    assert wire.hex() == "00000002" + "00000008" + b"[1]     ".hex() + "00000008" + \
        b"[2]     ".hex()
    assert decode_reply(MID.SHOOT_AND_RECORD_GROUND_TRUTH, wire) == ["[1]", "[2]"]
    # 66 as the organisers' client packs it: "ffi" + n × "i" + "ii" + len × "s"
    body = struct.pack("!ffi3iii5s", 0.9, 0.1, 3, 1, -2, -398879789, 0, 5, b"novel")
    req = decode_request(b"\x42" + body + b"\x00\x00\x00\x05")  # + a client's extra length
    assert req == NoveltyLikelihood(pytest.approx(0.9), pytest.approx(0.1),
                                    (1, -2, -398879789), 0, "novel", b"\x00\x00\x00\x05")
    assert codec.body_needed(MID.REPORT_NOVELTY_LIKELIHOOD, body[:12]) == 3 * 4 + 8
    assert decode_request(b"\x43\x00\x00\x00\x02hi") == NoveltyDescription("hi")
    # 4-int shots: absolute Cartesian, and polar from the game's focus point
    assert decode_request(bytes.fromhex("20" + "00000050" + "00000bb8" + "0" * 16),
                          "sciencebirds") == GamePolarShotRequest(MID.PSHOOT, 80, 3000, 0, 0)
    with pytest.raises(ValueError, match="only in the sciencebirds dialect"):
        encode_request(AbsoluteShotRequest(MID.CSHOOT, 1, 2), "aibirds")
    with pytest.raises(ProtocolError, match="object id count: expected 0..100000"):
        codec.body_needed(MID.REPORT_NOVELTY_LIKELIHOOD, struct.pack("!ffi", 0, 0, -1))
