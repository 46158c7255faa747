"""``--strategy naive`` is the official naive agent (issue 11, item 7): its choices on scripted
scenes against the official rules, drawn from a seeded random stream, and its level order.

The expected choices are worked out here independently from the rules of
``ClientNaiveAgent.java`` (2014) and the organisers' ``naive_agent_groundtruth.py`` (Science
Birds): the same draws, in the same order, from a second ``random.Random`` with the same seed.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from test_agent_fakes import FakeClient, FakeClock

from agent.config import PlayConfig
from agent.connection import Backoff
from agent.levels import LevelChooser
from agent.loop import Agent
from game.launch import get_model
from game.launch.aibirds2014 import official_release_points, official_tap_ms
from game.launch.sciencebirds import organisers_release_points, organisers_tap_ms
from game.scene import Bird, Pig, Scene, Sling
from protocol.gamestate import GameState
from strategy.candidates.naive import OfficialNaive
from strategy.policy import make_policy

SLING = Sling(179, 262, 18, 73)
# pig 0: one official solution; pigs 1 and 2: two (low, high)
PIGS = (Pig(560.4, 330.9, 8), Pig(700.2, 300.7, 8), Pig(620.0, 350.0, 8))
TAPS_2014 = {"red": None, "yellow": (65, 89), "blue": (65, 84), "white": (50, 69),
             "black": None}


def _scene(bird: str | None = "yellow", pigs=PIGS) -> Scene:
    birds = () if bird is None else (Bird(bird, 188.0, 280.0, on_sling=True),)
    return Scene(840, 480, SLING, "", pigs=pigs, birds=birds)


def _expected_2014(rng: random.Random, scene: Scene, prev, first: bool):
    """One shot of ClientNaiveAgent.solve, by its rules."""
    pig = scene.pigs[rng.randrange(len(scene.pigs))]  # nextInt(pigs.size())
    target = (int(pig.x), int(pig.y))                  # getCenter(): whole px
    if prev is not None and math.dist(prev, target) < 10:
        phi = rng.random() * 2 * math.pi               # nextDouble() * 2π
        target = (target[0] + int(math.cos(phi) * 10), target[1] + int(math.sin(phi) * 10))
    pts = official_release_points(SLING.box, target)
    if first and len(pts) > 1:
        release = pts[1]
    elif len(pts) == 1:
        release = pts[0]
    else:
        release = pts[1] if rng.randrange(6) == 0 else pts[0]
    bird = scene.bird_on_sling
    if bird not in TAPS_2014:
        pct = 60  # "default": no draw
    else:
        span = TAPS_2014[bird]
        pct = 0 if span is None else span[0] + rng.randrange(span[1] - span[0] + 1)
    tap = max(0, official_tap_ms(SLING.box, release, target, pct))
    return target, release, pct, tap


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_2014_choices_follow_the_official_client_draw_by_draw(seed):
    agent = OfficialNaive("aibirds2014", seed=seed)
    rng = random.Random(seed)
    prev, first = None, True
    birds = ["yellow", "red", "blue", "white", "black", None, "yellow", "blue"] * 3
    outcomes = [GameState.PLAYING, GameState.LOST, GameState.LOST, GameState.PLAYING,
                GameState.WON, GameState.PLAYING] * 4
    for bird, outcome in zip(birds, outcomes):
        scene = _scene(bird)
        target, release, pct, tap = _expected_2014(rng, scene, prev, first)
        plan = agent.plan(scene)
        assert (plan.target, plan.release, plan.tap_ms) == ((float(target[0]), float(target[1])),
                                                            release, tap), (seed, bird)
        assert plan.focus == (188, 273) and (plan.dx, plan.dy) == (release[0] - 188,
                                                                   release[1] - 273)
        assert f"tap at {pct} %" in plan.reason or pct == 0
        prev = target
        agent.booked(outcome)
        # the first shot: again after a win; over after a shot that leaves the level PLAYING
        first = True if outcome == GameState.WON else (False if outcome == GameState.PLAYING
                                                       else first)
        assert agent.first_shot == first


def test_2014_first_shot_of_a_level_and_after_each_lost_first_shot_is_high():
    """The stub-server observation: one bird a level, so every shot is a level's first and
    loses: every shot with two solutions takes the high arc."""
    agent = OfficialNaive("aibirds2014", seed=3)
    two = (PIGS[1],)
    for _ in range(20):
        plan = agent.plan(_scene("red", two))  # the target moves 10 px: the same pig again
        assert plan.release == _releases(plan)[1]
        agent.booked(GameState.LOST)
    agent.booked(GameState.PLAYING)  # a shot that left the level playing: the first is over
    plans = [agent.plan(_scene("red", two)) for _ in range(600)]
    lows = sum(p.release == _releases(p)[0] for p in plans)
    assert 440 < lows < 560  # the high one one time in six


def _releases(plan):
    return official_release_points(SLING.box, tuple(int(v) for v in plan.target))


def test_2014_unreachable_target_is_shot_as_the_official_planner_says():
    """Its NaN arithmetic gives one release point at 0.025 rad (1.43°): the official agent
    shoots it (the strategy's own naive shot would lob at 45° instead)."""
    plan = OfficialNaive("aibirds2014").plan(_scene("red", (Pig(5000.0, 300.0, 8),)))
    assert plan.release == (-541, 291) and plan.launch_angle_deg == pytest.approx(1.43, abs=0.1)


def test_2014_a_target_near_the_previous_one_moves_ten_pixels():
    agent = OfficialNaive("aibirds2014", seed=5)
    first = agent.choose(_scene("red", PIGS[:1]))
    second = agent.choose(_scene("red", PIGS[:1]))
    assert not first.moved and second.moved
    dx, dy = second.target[0] - first.target[0], second.target[1] - first.target[1]
    assert 9 <= math.hypot(dx, dy) <= 10.5 or (abs(dx), abs(dy)) in ((10, 0), (0, 10))


def test_science_birds_agent_uses_the_organisers_planner_and_rules():
    agent = OfficialNaive("sciencebirds", seed=11)
    rng = random.Random(11)
    prev = None
    highs = 0
    for k in range(300):
        bird = ["white", "black", "yellow", "blue"][k % 4]
        scene = _scene(bird)
        pig = scene.pigs[rng.randrange(len(scene.pigs))]
        target = (int(pig.x), int(pig.y))
        if prev is not None and math.dist(prev, target) < 10:
            phi = rng.random() * 2 * math.pi
            target = (target[0] + int(math.cos(phi)) * 10, target[1] + int(math.sin(phi)) * 10)
        prev = target
        pts = organisers_release_points(SLING.box, target) or [(-100, 450)]
        high = len(pts) == 2 and rng.randrange(6) == 0  # no first-shot rule
        release = pts[1] if high else pts[0]
        span = {"white": (50, 69), "black": None, "yellow": (65, 89), "blue": (65, 84)}[bird]
        pct = 0 if span is None else span[0] + rng.randrange(span[1] - span[0] + 1)
        plan = agent.plan(scene)
        assert plan.release == release and plan.focus == (187, 268)
        assert plan.tap_ms == max(0, organisers_tap_ms(SLING.box, release, target, pct))
        highs += high
        agent.booked(GameState.PLAYING if k % 3 else GameState.WON)
    assert 25 < highs < 80
    far = OfficialNaive("sciencebirds").plan(_scene("red", (Pig(5000.0, 300.0, 8),)))
    assert far.release == (-100, 450)  # its "just shoot" when the planner finds nothing


def test_the_naive_policy_follows_the_game_of_the_launch_model():
    policy = make_policy("naive", seed=0)
    assert policy.choose(1, 1, _scene(), 1.0).plan.focus == (188, 273)
    policy.use_model(get_model("sciencebirds"))
    assert policy.choose(1, 1, _scene(), 1.0).plan.focus == (187, 268)


# --- the level order ---------------------------------------------------------------------------
def _see(image: np.ndarray) -> Scene:
    level = int(image[0, 0, 0])
    if level == 0:
        return Scene(image.shape[1], image.shape[0], None, "blank")
    return _scene("red", (PIGS[1],))


def _play(client, strategy_model: str, **cfg):
    clock = FakeClock()
    policy = make_policy("naive", seed=0, model=get_model(strategy_model))
    config = PlayConfig(**{"backoff": Backoff(initial_s=0.0, max_tries=2), "strict": True,
                           "order": "naive", "settle_poll_s": 0.01,
                           "launch_model": strategy_model, **cfg})
    agent = Agent(client, policy, see=_see, config=config, draw=lambda *a: a[0], clock=clock,
                  sleep=clock.sleep)
    return agent.play()


def test_2014_order_restarts_three_losses_then_loads_the_next_unsolved_level():
    client = FakeClient([None, None, None], birds=1)
    result = _play(client, "aibirds2014", max_attempts=4, levels=(1, 2))
    loads = [c[:2] if c[0] == "load_level" else (c[0],) for c in client.log
             if c[0] in ("load_level", "restart_level")]
    assert loads == [("load_level", 1), ("restart_level",), ("restart_level",),
                     ("restart_level",), ("load_level", 2), ("restart_level",),
                     ("restart_level",), ("restart_level",)]
    # one bird, every shot a lost first shot: always the high arc (the stub-server figure)
    for shot, rec in zip(client.shots, result.records, strict=True):
        highs = official_release_points(SLING.box, tuple(int(v) for v in rec.target))
        assert (shot[0] + shot[2], shot[1] + shot[3]) == highs[1]
    assert len(result.records) == 8


def test_science_birds_order_moves_on_after_every_loss():
    client = FakeClient([None, None, None], birds=1)
    _play(client, "sciencebirds", max_attempts=2)
    loads = [c[1] for c in client.log if c[0] == "load_level"]
    # 3 is the last level: getNextLevel wraps to the first unsolved one
    assert loads == [1, 2, 3, 1, 2, 3]
    assert "restart_level" not in [c[0] for c in client.log]


def test_the_failed_counter_is_over_the_round_not_per_level():
    ch = LevelChooser([1, 2, 3], max_attempts=9, order="naive", naive_restarts=3)
    assert ch.next_level(None, None) == 1
    for _ in range(2):
        ch.record_outcome(1, won=False, score=0)
        assert ch.next_level(1, None) == 1
    ch.record_outcome(1, won=True, score=100)
    assert ch.next_level(1, None) == 2
    ch.record_outcome(2, won=False, score=0)  # the third loss of the round: restart
    assert ch.next_level(2, None) == 2
    ch.record_outcome(2, won=False, score=0)  # the fourth: move on
    assert ch.next_level(2, None) == 3
