"""Every part of the strategy flies the launch model it is given: the planner's physics is the
game's flight (both models), the rule ladder and its ideas aim with the model the policy was
told, the physics chooser's sweep covers the feasible range (steep downward shots from a sling
on a tower), and the simulator flies Science Birds unless told otherwise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from game.launch import get_model
from game.launch.aibirds2014 import reference_point
from planner.params import SearchParams, SpeedProfile
from planner.refine import speed_factors
from protocol.backend import Shot
from simulator.backend import SimulatorBackend
from simulator.launch import DEFAULT_LAUNCH_MODEL, plan_launch
from simulator.levels import bundled_level_paths, load_level
from strategy.candidates.arcs import model_arcs
from strategy.candidates.sweep import sweep
from strategy.candidates.sweep import sweep_angles as sweep_angles_of_ideas
from strategy.ladder import choose_shot
from strategy.launch_physics import planner_flight
from strategy.physics.candidates import SWEEP_MIN_RUN_S, sweep_angles, terrain_run_px
from strategy.physics.rollout import Rollouts
from strategy.physics.think import PhysicsChooser, ThinkConfig
from strategy.physics.truth import oracle_sight
from strategy.policy import make_policy
from vision.pipeline import analyse

MODELS = ("aibirds2014", "sciencebirds")
SLINGS = ((183, 332, 18, 64), (179, 262, 18, 73))


def _level(stem: str):
    return load_level(next(p for p in bundled_level_paths() if p.stem.startswith(stem)))


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("sling", SLINGS)
def test_the_planners_parabola_is_the_games_flight(name: str, sling) -> None:
    """From the planner's one origin, each launch angle's direction and speed there trace the
    model's own flight of that release point: exactly for the 2014 table, within 1.2 px for
    Science Birds (its flights start 1 unit behind the rest point)."""
    model = get_model(name)
    pf = planner_flight(model, sling)
    worst = 0.0
    for launch in np.arange(-60.0, 80.0, 1.7):
        release = pf.release(float(launch))
        flight = model.fly(sling, release)
        actual = pf.to_actual(model.release_angle(sling, release))
        if not pf.flyable(actual):
            continue
        v = pf.velocity * float(speed_factors(np.array([actual]), pf.speed_ref)[0])
        t = math.radians(actual)
        ox, oy = pf.origin
        for dx in (100.0, 300.0, 500.0):
            up = dx * math.tan(t) - pf.gravity * dx * dx / (2 * v * v * math.cos(t) ** 2)
            if -300 < oy - up < 480:
                worst = max(worst, abs(oy - up - float(flight.y_at(ox + dx))))
    assert worst <= (1e-4 if name == "aibirds2014" else 1.2)


@pytest.mark.parametrize("name", MODELS)
def test_the_rule_ladder_aims_with_the_model_it_is_given(name: str) -> None:
    """An open pig: the ladder's direct shot, aimed with each game's model, wins in the
    simulator flying that model; the policy told the model (use_model) aims the same way."""
    backend = SimulatorBackend([_level("std_01")], launch_model=name)
    scene = analyse(backend.screenshot())
    model = get_model(name)
    plan = choose_shot(scene, model=model, budget_s=1.0)
    assert plan.method == "direct"
    assert SimulatorBackend([_level("std_01")], launch_model=name).play_release(
        plan.release, plan.tap_ms)["state"] == "WON"
    policy = make_policy("full")          # the 2014 model by default, then told the game's
    policy.use_model(model)
    decision = policy.choose(1, 1, scene, 1.0)
    assert decision.choice == "quick" and decision.plan.release == plan.release


def test_the_exploration_ideas_aim_with_the_model() -> None:
    """The ideas (plain arcs, sweep) release where the given model puts its arcs and angles."""
    backend = SimulatorBackend([_level("std_01")], launch_model="sciencebirds")
    scene = analyse(backend.screenshot())
    sb = get_model("sciencebirds")
    assert scene.sling is not None
    pig = scene.pigs[0]
    arcs = model_arcs(scene, sb)
    assert [p.release for p in arcs] == [a.release for a in sb.aim(scene.sling.box,
                                                                   (pig.x, pig.y))]
    assert arcs != model_arcs(scene)     # the 2014 model's arcs are other release points
    first = sweep(scene, model=sb)[0]
    assert first.release == sb.release_point(scene.sling.box, sweep_angles_of_ideas()[0])


@pytest.mark.parametrize("name", MODELS)
def test_the_sweep_covers_steep_downward_shots_from_a_raised_sling(name: str) -> None:
    """btc_06's sling stands on a tower: the sweep reaches below −45° (its rebounds are around
    −48…−29°); from a sling on the ground it stops where shots meet the ground at the sling's
    foot, and every angle left out does meet the terrain within one sling scale."""
    model = get_model(name)
    for stem, lowest in (("btc_06", -45.0), ("btc_01", None)):
        sight = oracle_sight(SimulatorBackend([_level(stem)], launch_model=name).world)
        world = Rollouts(sight, model).world(0)[0]
        angles = sweep_angles(model, sight.sling, world, sight.camera, 2.5)
        assert angles == sorted(angles) and angles[-1] == 85.0
        s = float(sight.sling[2] + sight.sling[3])
        if lowest is not None:
            assert angles[0] < lowest
        else:
            assert -35.0 < angles[0] < -15.0
        for angle in np.arange(-85.0, angles[0], 2.5):
            rel = model.release_point(sight.sling, float(angle))
            assert terrain_run_px(model, sight.sling, rel, world, sight.camera) < \
                SWEEP_MIN_RUN_S * s


def test_a_tower_sling_level_falls_to_a_rebound_under_science_birds() -> None:
    """btc_06 (steep downward rebounds from a tower), birds flying the Science Birds model: the
    planner's interval in that game's physics gives the winning first shot."""
    backend = SimulatorBackend([_level("btc_06")], launch_model="sciencebirds")
    scene, sight = analyse(backend.screenshot()), oracle_sight(backend.world)
    plan = PhysicsChooser(get_model("sciencebirds"),
                          ThinkConfig(think_seconds=2.0, robust_worlds=2, robust_top=3,
                                      lookahead=False, safety_factor=100.0)  # counted work
                          ).choose(scene, sight)
    assert plan.method == "rebound" and plan.launch_angle_deg < -25.0
    assert any("rebound search (sciencebirds)" in line for line in plan.log)
    assert SimulatorBackend([_level("btc_06")], launch_model="sciencebirds").play_release(
        plan.release, plan.tap_ms)["state"] == "WON"


def test_the_simulator_flies_science_birds_by_default() -> None:
    """Issue 11: the simulator is Science Birds unless told otherwise (aibirds2014 on request)."""
    assert DEFAULT_LAUNCH_MODEL == "sciencebirds"
    backend = SimulatorBackend([_level("std_01")])
    assert backend.launch_model.name == "sciencebirds"
    box = backend.sling_box()
    release = get_model("sciencebirds").release_point(box, 30.0)
    fx, fy = (int(v) for v in reference_point(box))
    shot = Shot(fx, fy, release[0] - fx, release[1] - fy)
    launch = plan_launch(shot, box, backend.camera())
    assert launch is not None and launch.model == "sciencebirds"
    assert launch.speed == pytest.approx(10.0, abs=0.05)       # constant speed, any angle
    old = plan_launch(shot, box, backend.camera(), "aibirds2014")
    assert old is not None and old.model == "aibirds2014"


def test_a_speed_profile_is_checked_and_flown_by_the_planner() -> None:
    """The planner takes a game's speed profile (``SearchParams(speed_ref=SpeedProfile)``): it
    says what is wrong with a bad one, and interpolates a good one."""
    profile = SpeedProfile((-10.0, 0.0, 10.0), (1.05, 1.0, 0.95))
    assert SearchParams(speed_ref=profile).speed_ref is profile
    assert speed_factors(np.array([-20.0, -5.0, 5.0, 30.0]), profile).tolist() == \
        [1.05, 1.025, 0.975, 0.95]
    for bad, what in ((((0.0,), (1.0,)), "2 angles"), (((0.0, 0.0), (1.0, 1.0)), "ascending"),
                      (((0.0, 1.0), (1.0, 0.0)), "factors > 0")):
        with pytest.raises(ValueError, match=what):
            SpeedProfile(*bad)
