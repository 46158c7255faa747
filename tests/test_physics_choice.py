"""Thinking with the physics: the simulated choice wins where the naive shot fails, a rebound
level is won by a rebound on the first shot, decisions are deterministic and bounded by counted
rollouts, the policy avoids a bird's own misses, taps are timed by arrival and the launch model
learns from an observed flight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from game.launch import get_model
from game.launch.aibirds2014 import AIBirds2014, reference_point
from game.launch.sciencebirds import SIM_SLING_SCALE_UNITS, ScienceBirds
from game.plan import ShotPlan
from game.scene import Scene
from protocol.backend import Shot
from protocol.gamestate import GameState
from simulator.backend import SimulatorBackend
from simulator.launch import plan_launch
from simulator.levels import bundled_level_paths, load_level
from strategy.candidates.naive import naive_shot
from strategy.memory import ShotMemory
from strategy.physics.candidates import arrival_tap_ms, candidates, targets_of
from strategy.physics.rollout import Candidate, Rollouts
from strategy.physics.think import PhysicsChooser, ThinkConfig, refit, rollout_budget
from strategy.physics.truth import level_now, oracle_sight
from strategy.policy import make_policy
from vision.pipeline import analyse

# the wall-clock safety net off: a decision must not depend on the machine's load (a loaded
# machine cut a decision short at the default 1.8 budgets)
SMALL = ThinkConfig(think_seconds=2.0, robust_worlds=2, robust_top=3, lookahead=False,
                    safety_factor=100.0)


def _level(name: str):
    path = next(p for p in bundled_level_paths() if str(p).endswith(name))
    return load_level(path)


def _seen(backend: SimulatorBackend) -> tuple[Scene, object]:
    return analyse(backend.screenshot()), oracle_sight(backend.world)


@pytest.fixture(scope="module", params=["aibirds2014", "sciencebirds"])
def back_wall(request):
    """btc_02 (a pig under a roof, reached only off the back wall) with birds flying under
    each game's launch model: the chooser's plan, aimed with that model."""
    name = request.param
    backend = SimulatorBackend([_level("btc_02_back_wall.xml")], launch_model=name)
    scene, sight = _seen(backend)
    chooser = PhysicsChooser(get_model(name), SMALL, seed=3)
    return backend, scene, sight, chooser, chooser.choose(scene, sight)


def test_the_simulated_shot_wins_where_the_naive_shot_fails(back_wall):
    backend, scene, _sight, chooser, plan = back_wall
    name = chooser.model.name
    pig = scene.pigs[0]
    naive = naive_shot(backend.sling_box(), (pig.x, pig.y), bird="red", model=chooser.model)
    assert SimulatorBackend([_level("btc_02_back_wall.xml")], launch_model=name).play_release(
        naive.release)["state"] != "WON"          # the naive shot hits the roof
    out = SimulatorBackend([_level("btc_02_back_wall.xml")], launch_model=name).play_release(
        plan.release, plan.tap_ms)
    assert out["state"] == "WON"
    # a rebound-only level falls to a rebound on the first shot, predicted and explained
    assert plan.method == "rebound" and plan.planned
    assert plan.predicted is not None and plan.predicted.pigs_killed == 1
    assert plan.predicted.contacts and plan.predicted.path
    assert plan.candidates[0].release == plan.release and len(plan.candidates) >= 3
    assert plan.to_json()["predicted"]["pigs_killed"] == 1


def test_a_fixed_seed_gives_the_same_decision(back_wall):
    _backend, scene, sight, chooser, plan = back_wall
    again = PhysicsChooser(chooser.model, SMALL, seed=3).choose(scene, sight)
    assert (again.release, again.tap_ms, again.predicted) == (plan.release, plan.tap_ms,
                                                              plan.predicted)


def test_the_budget_holds_by_counted_rollouts():
    backend = SimulatorBackend([_level("std_03_stone_tower.xml")])
    scene, sight = _seen(backend)
    config = ThinkConfig(min_rollouts=30, max_rollouts=30, robust_worlds=3)
    chooser = PhysicsChooser(AIBirds2014(), config)
    chooser.choose(scene, sight)
    bodies = len(chooser.pool.open(sight, chooser.model, 0).nominal_world().objects())
    assert rollout_budget(config, bodies) == 30
    assert 0 < chooser.last_work <= 30


def test_world_forks_and_the_oracle_level_reproduce_the_game():
    level = _level("std_02_wood_hut.xml")
    model = get_model("sciencebirds")
    backend = SimulatorBackend([level], launch_model=model)
    sight = oracle_sight(backend.world)
    roll = Rollouts(sight, model)
    release = model.release_point(backend.sling_box(), 8.0)
    cand = Candidate(release, 0, "sweep", None, "8°")
    first, second = roll.fly(cand), roll.fly(cand)
    assert first == second                      # forks of one settled world: identical
    played = backend.play_release(release)
    assert first.pigs_killed == played["pigs_before"] - played["pigs_left"]
    after = level_now(backend.world)
    assert after is not None and len(after.birds) == len(level.birds) - 1


def test_taps_are_timed_by_arrival_not_by_distance():
    model = AIBirds2014()
    sling = (183, 332, 18, 64)
    target = (560.0, 390.0)
    high = model.aim(sling, target)[-1]  # a steep lob: distance-timed taps fire far above
    tap = arrival_tap_ms(model, sling, high.release, target, 40.0)
    assert tap is not None
    x, y = model.fly(sling, high.release).position(float(tap))
    assert math.hypot(float(x) - target[0], float(y) - target[1]) <= 41.0
    naive_tap = model.tap_ms(sling, high.release, target, 79)
    nx, ny = model.fly(sling, high.release).position(float(naive_tap))
    assert math.hypot(float(nx) - target[0], float(ny) - target[1]) > 100.0


def test_birds_with_an_ability_get_arrival_taps_and_no_tap():
    backend = SimulatorBackend([_level("std_01_open_pig.xml")])
    world = backend.world
    cands = candidates(AIBirds2014(), backend.sling_box(), "BirdYellow",
                       targets_of(world, backend.camera()))
    pig_shots = [c for c in cands if c.kind == "pig"]
    assert any(c.tap_ms == 0 for c in pig_shots) and any(c.tap_ms > 0 for c in pig_shots)
    assert len({c.key for c in cands}) == len(cands)


def test_the_policy_simulates_and_avoids_only_this_birds_misses():
    backend = SimulatorBackend([_level("btc_03_attic.xml")], launch_model="sciencebirds")
    policy = make_policy("full", think=SMALL, model=get_model("sciencebirds"),
                         world_source=lambda _scene: oracle_sight(backend.world))
    scene = analyse(backend.screenshot())
    first = policy.choose(1, 1, scene, 1.0)
    assert first.choice == "simulated" and first.plan.predicted is not None
    policy.booked(first, GameState.LOST)        # pretend it missed
    again = policy.choose(1, 2, scene, 1.0)
    assert again.choice == "simulated" and again.plan.release != first.plan.release
    mem = ShotMemory()
    sig = mem.key((1, ((500, 300),)))
    red = first.plan
    mem.used(sig, red, "simulated").outcome = "miss"
    yellow = ShotPlan.from_release(red.sling or (0, 0, 1, 1), red.release, target=None,
                                   method="direct", reason="same drag", bird="yellow")
    assert mem.missed(sig, red) and not mem.missed(sig, yellow)
    assert mem.misses(sig, bird="yellow") == []


def test_the_launch_model_learns_from_an_observed_flight(back_wall):
    backend, _scene, _sight, chooser, plan = back_wall
    model = chooser.model
    # the game flies 6 % faster (2014: its scale factor) or 6 % larger on the screen (Science
    # Birds: px per unit) than modelled
    fast = (AIBirds2014(scale_factor=1.06) if isinstance(model, AIBirds2014)
            else ScienceBirds(scale_units=SIM_SLING_SCALE_UNITS / 1.06))
    flight = fast.fly(plan.sling, plan.release)
    t = np.arange(0.0, 900.0, 20.0)
    xs, ys = flight.position(t)
    trail = [(float(x), float(y)) for x, y in zip(xs, ys)]
    line = chooser.learn(1, plan, trail)
    assert line is not None and "refitted" in line
    tuned = chooser._model(1, "red")
    if isinstance(model, AIBirds2014):
        assert isinstance(tuned, AIBirds2014)
        assert abs(tuned.scale_factor - 1.06) < abs(model.scale_factor - 1.06)
    else:
        assert isinstance(tuned, ScienceBirds)
        assert abs(tuned.scale_units - fast.scale_units) < abs(model.scale_units -
                                                               fast.scale_units)
    assert backend.state() == GameState.PLAYING


def test_science_birds_learns_the_launch_speed_the_rollouts_fly():
    """Science Birds' own calibration refits the px scale, which the rollouts (world units,
    the level's camera) never use; with the scene's px per unit known the launch speed is
    refitted instead, and the next rollouts launch the bird that much faster."""
    backend = SimulatorBackend([_level("btc_02_back_wall.xml")], launch_model="sciencebirds")
    sight = oracle_sight(backend.world)
    model = get_model("sciencebirds")
    sling, ppu = sight.sling, sight.camera.ppu
    release = model.release_point(sling, 30.0)
    fast = ScienceBirds(speed=10.4, px_per_unit=ppu)    # the game launches 4 % faster
    xs, ys = fast.fly(sling, release).position(np.arange(0.0, 900.0, 20.0))
    trail = [(float(x), float(y)) for x, y in zip(xs, ys)]
    tuned = refit(model, trail, sling, release, ppu)
    assert isinstance(tuned, ScienceBirds) and tuned.speed == pytest.approx(10.4, abs=0.03)
    assert tuned.px_per_unit == ppu
    cand = Candidate(release, 0, "sweep", None, "30°")
    shot = Rollouts(sight, tuned)
    base = Rollouts(sight, model)
    for roll, speed in ((shot, 10.4), (base, 10.0)):
        launch = plan_launch(Shot(*(int(v) for v in reference_point(sling)),
                                  release[0] - int(reference_point(sling)[0]),
                                  release[1] - int(reference_point(sling)[1])),
                             sling, sight.camera, roll.model, sight.level.slingshot)
        assert launch is not None and launch.speed == pytest.approx(speed, abs=0.03)
    assert shot.fly(cand) != base.fly(cand)      # the refitted speed is what is flown
    # without the scene's scale the model's own calibration is used (the px scale)
    assert refit(model, trail, sling, release).speed == model.speed
