"""The agent's pure parts and the strategy's policy: level choice, backoff, fallbacks, policy,
overlay, CLI, replay, scene memory, exploration shots, the drag fit."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from PIL import Image
from test_agent_fakes import SLING, FakeThinker, make_plan

from agent.connection import Backoff, ReconnectFailed, reconnect
from agent.levels import LevelChooser, LevelSpecError, parse_level_spec, select_levels
from agent.overlay_draw import draw_overlay
from game.launch import get_model
from game.plan import PlanError, ShotPlan
from game.scene import Pig, Scene
from protocol.errors import ConnectionLost, ServerTerminated
from protocol.gamestate import GameState
from strategy import fallbacks
from strategy.candidates.naive import OfficialNaive
from strategy.fallbacks import default_plan, fallback_plan
from strategy.ladder import NoShotError
from strategy.memory import ShotMemory
from strategy.policy import Decision, Policy, RuleThinker, make_policy


# --- levels -------------------------------------------------------------------------------
@pytest.mark.parametrize("spec", ["", "1-", "a", "0-3", "2,,3", "1-2-3"])
def test_bad_level_specs_say_what_was_expected(spec):
    with pytest.raises(LevelSpecError, match="expected|numbered from 1"):
        parse_level_spec(spec)


def test_level_spec_and_selection():
    assert parse_level_spec(" 1-3, 8 ") == (1, 2, 3, 8)
    assert select_levels(parse_level_spec("1-3,8"), 5) == (1, 2, 3)


def test_naive_order_is_next_unsolved_after_current_then_first_unsolved():
    ch = LevelChooser([1, 2, 3, 4], max_attempts=1, order="naive")
    ch.record_outcome(3, won=True, score=10)
    assert ch.next_level(2, None) == 2 or ch.stats[2].open
    ch.record_outcome(2, won=False, score=0)  # 2 exhausted
    assert ch.next_level(2, None) == 4
    ch.record_outcome(4, won=True, score=10)
    assert ch.next_level(4, None) == 1  # wraps to the first unsolved
    ch.record_outcome(1, won=True, score=10)
    assert ch.next_level(1, None) is None  # everything done, no time limit
    assert ch.next_level(1, 100.0) == 2  # time left: the naive agent just goes on cyclically


def test_level_budget_shares_the_time_left_among_open_levels():
    ch = LevelChooser([1, 2, 3, 4], max_attempts=1)
    assert ch.level_budget_s(None) is None
    assert ch.level_budget_s(400.0) == 100.0
    ch.record_outcome(1, won=True, score=5)
    assert ch.level_budget_s(300.0) == 100.0


def test_unavailable_levels_are_never_chosen():
    ch = LevelChooser([1, 2], max_attempts=3)
    ch.mark_unavailable(1)
    assert ch.next_level(None, None) == 2
    ch.record_outcome(2, won=True, score=1)
    assert ch.next_level(2, 1000.0, best_scores=[99999, 1]) is None


def test_restore_from_records():
    ch = LevelChooser([1, 2], max_attempts=2)
    n = ch.restore([
        {"level": 1, "method": "direct", "state_after": "LOST", "score": 0},
        {"level": 1, "method": "rebound", "state_after": "WON", "score": 41000},
        {"level": 2, "method": "direct", "state_after": "PLAYING", "score": 0},
        {"level": 7, "method": "direct", "state_after": "WON", "score": 5},  # not selected
    ])
    assert n == 3
    assert ch.stats[1].won and ch.stats[1].score == 41000 and ch.stats[1].losses == 1
    assert ch.next_level(None, None) == 2


# --- backoff ------------------------------------------------------------------------------
def test_backoff_validates():
    with pytest.raises(ValueError, match="factor"):
        Backoff(factor=0.5)
    with pytest.raises(ValueError, match="1-based"):
        Backoff().delay(0)


def test_reconnect_sleeps_the_backoff_and_reports_the_last_error():
    class Refusing:
        def __init__(self, ok_after):
            self.tries, self.ok_after = 0, ok_after

        def close(self):
            raise OSError("already closed")  # must not stop the reconnect

        def connect(self):
            self.tries += 1
            if self.tries <= self.ok_after:
                raise ConnectionLost(f"refused #{self.tries}")

    slept = []
    b = Backoff(initial_s=1.0, factor=3.0, max_delay_s=5.0, max_tries=4)
    assert reconnect(Refusing(2), b, sleep=slept.append, retry_on=(ConnectionLost,)) == 3
    assert slept == [1.0, 3.0, 5.0]
    with pytest.raises(ReconnectFailed, match="after 4 attempts; last error: refused #4"):
        reconnect(Refusing(9), b, sleep=lambda s: None, retry_on=(ConnectionLost,))


def test_reconnect_stops_at_the_termination_byte():
    """The round is over: reconnecting again and again would end it as 'connection lost'."""
    class Over:
        tries = 0

        def close(self):
            pass

        def connect(self):
            Over.tries += 1
            raise ServerTerminated("termination byte 0xff")

    with pytest.raises(ServerTerminated):
        reconnect(Over(), Backoff(initial_s=0, max_tries=5), sleep=lambda s: None,
                  retry_on=(ConnectionLost, ServerTerminated))
    assert Over.tries == 1


# --- plans and fallbacks --------------------------------------------------------------------
def _scene():
    return Scene(840, 480, SLING, "", pigs=(Pig(500.0, 300.0, 8.0), Pig(620.0, 350.0, 8.0)))


def test_default_plan_aims_45_degrees_at_the_rightmost_pig():
    p = default_plan(_scene(), "test")
    assert p.target == (620.0, 350.0) and p.launch_angle_deg == pytest.approx(45.0, abs=0.1)
    assert (p.release[0] - p.focus[0], p.release[1] - p.focus[1]) == (p.dx, p.dy) == (-516, 516)
    assert p.focus == tuple(int(v) for v in SLING.reference_point)  # the one reference point
    with pytest.raises(NoShotError, match="blank"):
        default_plan(Scene(840, 480, None, "blank screenshot"), "x")


def test_shot_plan_checks_its_fields():
    with pytest.raises(PlanError, match="release − focus"):
        ShotPlan(None, "pig", "direct", None, 10.0, (0, 0), (5, 5), 4, 5, 0, "")
    with pytest.raises(PlanError, match="method"):
        ShotPlan(None, "pig", "lucky", None, 10.0, (0, 0), (5, 5), 5, 5, 0, "")
    with pytest.raises(PlanError, match="finite"):
        ShotPlan(None, "pig", "direct", None, float("nan"), (0, 0), (5, 5), 5, 5, 0, "")
    with pytest.raises(PlanError, match="tap_ms"):
        ShotPlan(None, "pig", "direct", None, 10.0, (0, 0), (5, 5), 5, 5, -1, "")
    plan = ShotPlan.from_release(SLING.box, (-328, 789), target=None, method="sweep", reason="r")
    assert (plan.dx, plan.dy, plan.target_kind, plan.planned) == (-516, 516, "structure", True)
    assert not make_plan("naive", -1).planned and make_plan("rebound", -1).planned


def test_fallback_is_the_naive_shot_then_the_default_lob(monkeypatch):
    plan = fallback_plan(_scene(), "search blew up")
    assert plan.method == "naive"
    assert plan.reason.startswith("fallback: search blew up; official naive agent")

    def broken(*args, **kwargs):
        raise ValueError("no")

    monkeypatch.setattr(fallbacks, "choose_shot", broken)
    plan = fallback_plan(_scene(), "search blew up")
    assert plan.method == "default" and "naive failed: no" in plan.reason


# --- the policy -----------------------------------------------------------------------------
def test_make_policy_builds_the_naive_and_the_full_policy():
    naive, full = make_policy("naive", seed=3), make_policy("full", deep_budget_s=2.0)
    assert naive.memory is None and full.memory is not None and full.deep_budget_s == 2.0
    assert isinstance(naive.thinker, OfficialNaive) and naive.thinker.rules.game == "aibirds2014"
    sb = make_policy("naive", model=get_model("sciencebirds"))
    assert sb.thinker.rules.game == "sciencebirds"
    with pytest.raises(ValueError, match="strategy"):
        make_policy("clever")
    with pytest.raises(ValueError, match="idea"):
        RuleThinker().ideas("dream", _scene(), 1.0)
    with pytest.raises(ValueError, match="choice"):
        Decision(make_plan("direct", -1), "lucky")


def test_naive_policy_decides_every_scene_afresh_with_one_random_stream():
    policy = make_policy("naive", seed=0)
    plans = [policy.choose(1, 1, _scene(), 1.0).plan for _ in range(12)]
    assert {p.method for p in plans} == {"naive"}
    picked = {p.reason.split("random pig ")[1][0] for p in plans}
    assert picked == {"1", "2"}  # the random pig varies from shot to shot
    again = make_policy("naive", seed=0)
    shots = [(p.target, p.dx, p.dy, p.tap_ms) for p in plans]
    assert [(p.target, p.dx, p.dy, p.tap_ms) for p in
            (again.choose(1, 1, _scene(), 1.0).plan for _ in range(12))] == shots  # seeded


def test_full_policy_skips_a_missed_plan_and_thinks_deeper_without_time_limit_only():
    thinker = FakeThinker(lambda s, b: make_plan("rebound", -100 if b < 2 else -60))
    policy = Policy(thinker, memory=ShotMemory(), deep_budget_s=4.0)
    first = policy.choose(1, 1, _scene(), 1.0)
    assert first.choice == "quick" and first.plan.dx == -100
    policy.booked(first, GameState.LOST)
    # 10 s left in the round: too little for a 4 s deep think, so the model's arcs (none) and
    # the quick plan's miss leave only exploring
    short = policy.choose(1, 2, _scene(), 1.0, round_left_s=10.0)
    assert short.choice == "explore"
    deep = policy.choose(1, 2, _scene(), 1.0)
    assert (deep.choice, deep.plan.dx) == ("deep", -60)
    assert [n.event for n in deep.notes] == ["deep_think"]


# --- overlay ------------------------------------------------------------------------------
def test_overlay_marks_sling_target_and_caption_without_touching_the_input():
    image = np.full((480, 840, 3), 90, np.uint8)
    plan = make_plan("rebound", -100)
    out = draw_overlay(image, _scene(), plan, "level 1: rebound")
    assert out.shape == image.shape and out.dtype == np.uint8
    assert (image == 90).all()
    assert tuple(out[300, 500]) == (255, 40, 40)  # red cross-hair at the target
    assert tuple(out[262, 179]) == (255, 230, 0)  # yellow sling box corner
    assert (out[:13] != 90).any()  # the caption bar


# --- CLI ------------------------------------------------------------------------------------
def test_play_parser_reads_host_port_team_from_the_environment(monkeypatch):
    from cornershot.cli import build_parser

    monkeypatch.setenv("CORNERSHOT_HOST", "10.0.0.7")
    monkeypatch.setenv("CORNERSHOT_PORT", "2099")
    monkeypatch.setenv("CORNERSHOT_TEAM", "42")
    args = build_parser().parse_args(["play", "--levels", "1-3", "--json"])
    assert (args.host, args.port, args.team, args.levels, args.strategy) == (
        "10.0.0.7", 2099, 42, (1, 2, 3), "full"
    )
    args = build_parser().parse_args(["play", "--port", "3000", "--strategy", "naive"])
    assert args.port == 3000 and args.strategy == "naive"


def test_play_against_nothing_gives_up_cleanly(capsys):
    """No server on the port: backoff, one clear message, exit 1, still a JSON last line."""
    import socket

    from cornershot.cli import main

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    code = main(["play", "--port", str(port), "--reconnect-tries", "1", "--json"])
    assert code == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert json.loads(last) == {"levels_won": 0, "total_score": 0, "levels": []}


def test_table_format():
    from agent.report import format_table

    text = format_table(
        [{"level": 3, "won": False, "score": 0, "shots": 4, "methods": ["direct"] * 4}], {}
    )
    assert text.splitlines()[1].split() == ["3", "no", "0", "4", "-", "-"]


# --- replay -------------------------------------------------------------------------------
def test_replay_writes_an_overlay_and_a_json_line_per_screenshot(tmp_path):
    from agent.replay import replay_folder

    src = tmp_path / "src"
    src.mkdir()
    Image.fromarray(np.full((48, 84, 3), 7, np.uint8)).save(src / "a.png")
    Image.fromarray(np.zeros((48, 84, 3), np.uint8)).save(src / "b.png")
    (src / "c.png").write_bytes(b"not a png")

    def see(image):
        if image[0, 0, 0] == 7:
            return Scene(84, 48, SLING, "", pigs=(Pig(50.0, 30.0, 4.0),))
        return Scene(84, 48, None, "black screenshot")

    out = tmp_path / "out"
    stream = io.StringIO()
    code = replay_folder(src, out=out, stream=stream, see=see,
                         thinker=FakeThinker(lambda s, b: make_plan("direct", -50)))
    assert code == 0
    lines = [json.loads(x) for x in stream.getvalue().splitlines()]
    assert [x["file"] for x in lines] == ["a.png", "b.png", "c.png"]
    assert lines[0]["plan"]["method"] == "direct" and lines[0]["error"] is None
    assert lines[1]["plan"] is None and lines[1]["error"] == "no sling: black screenshot"
    assert lines[2]["error"].startswith("cannot read c.png")
    assert (out / "a-overlay.png").is_file() and (out / "b-overlay.png").is_file()
    assert replay_folder(tmp_path / "missing", stream=io.StringIO()) == 1


# --- memory and exploration ----------------------------------------------------------------
def test_scene_memory_outcomes_and_near_misses():
    from strategy.memory import ShotMemory, plan_key, scene_signature

    mem = ShotMemory()
    sig = mem.key(scene_signature(1, _scene()))
    jittered = Scene(840, 480, SLING, "", pigs=(Pig(502.0, 301.0, 8.0), Pig(619.0, 349.0, 8.0)))
    assert mem.key(scene_signature(1, jittered)) == sig  # a few px off: the same scene
    assert mem.key(scene_signature(2, jittered)) != sig  # another level
    a, b = make_plan("rebound", -100), make_plan("direct", -50)
    assert plan_key(a) != plan_key(b)
    mem.used(sig, a, "quick").outcome = "miss"
    assert mem.missed(sig, a) and not mem.missed(sig, b) and mem.good(sig) is None
    assert mem.near_miss(sig, b)  # both plans fly launch 11.0°
    mem.used(sig, b, "deep").outcome = "hit"
    assert mem.good(sig) is b


def test_exploration_arcs_and_sweep_cover_the_range():
    from strategy.candidates.arcs import model_arcs
    from strategy.candidates.sweep import sweep, sweep_angles

    scene = Scene(840, 480, SLING, "", pigs=(Pig(700.0, 330.0, 8.0),))
    arcs = model_arcs(scene)
    assert [p.method for p in arcs] == ["arc", "arc"]
    assert arcs[0].launch_angle_deg < 30 < 60 < arcs[1].launch_angle_deg
    angles = sweep_angles()
    assert len(set(round(a, 6) for a in angles)) == len(angles) == 32
    assert -10.0 <= min(angles) and max(angles) <= 75.0
    # every prefix is spread: the first 8 leave no gap wider than a quarter of the range
    first = sorted(angles[:8])
    assert max(b - a for a, b in zip([-10.0, *first], [*first, 75.0])) <= 85.0 / 4 + 1e-9
    plans = sweep(scene)
    assert all(p.method == "sweep" and p.tap_ms == 0 for p in plans)
    assert abs(plans[0].launch_angle_deg - angles[0]) < 0.5  # integer release points
    assert sweep(Scene(840, 480, None, "black screenshot")) == []


def test_fan_search_finds_a_pig_in_the_open():
    """On an empty field a fan of numeric flights reaches a pig on the ground directly."""
    from strategy.candidates.fan import fan_plans

    rep = np.zeros((480, 840, 3), np.uint8)
    rep[400:, :, 0] = 1  # ground
    rep[390:400, 595:605, 0] = 9  # a pig
    scene = Scene(840, 480, SLING, "", pigs=(Pig(600.0, 395.0, 5.0),), representation=rep)
    plans = fan_plans(scene, budget_s=5.0)
    assert plans and all(p.method == "fan" for p in plans)
    best = plans[0]
    assert best.interval_deg[0] <= best.launch_angle_deg <= best.interval_deg[1] + 0.5
    assert fan_plans(Scene(840, 480, SLING, "", pigs=())) == []


def test_fit_region_keeps_the_direction_and_passes_the_2014_region_check():
    import math

    from agent.drag import MIN_DRAG_PX, fit_region, fitted

    for angle in (-60.0, -45.0, -33.0, -20.0):
        rad = math.radians(angle)
        dx, dy = int(-640 * math.cos(rad)), int(640 * math.sin(rad))
        fdx, fdy = fit_region(192, 343, dx, dy)
        assert 343 + fdy >= 100 and 192 + fdx <= 600
        assert math.hypot(fdx, fdy) >= MIN_DRAG_PX
        assert abs(math.degrees(math.atan2(dy, dx) - math.atan2(fdy, fdx))) < 0.1
    assert fit_region(192, 343, -600, 300) == (-600, 300)
    steep = ShotPlan.from_release(SLING.box, (700, -200), target=None, method="sweep", reason="")
    short = fitted(steep)
    assert short.release[1] >= 100 and short.release[0] <= 600 and short.dx != steep.dx
    assert (short.release[0] - short.focus[0], short.release[1] - short.focus[1]) == (
        short.dx, short.dy)
    normal = make_plan("direct", -50)
    assert fitted(normal) is normal


def test_the_command_line_knows_every_launch_model():
    from agent.commands import MODEL_CHOICES
    from game.launch import MODEL_NAMES

    assert MODEL_CHOICES == MODEL_NAMES
