"""The angle-dependent launch speed of the refinement (``SearchParams.speed_ref``).

The real game launches at a speed that depends on the angle (the AIBirds table of
``game.launch.aibirds2014``); the refinement can fly that instead of one constant speed.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from game.launch import aibirds2014 as trajectory
from planner.flight import PixelScene, fly_fan
from planner.rebound import SearchParams, plan_rebounds
from planner.refine import fly_fan_profiled, speed_factors, target_mask
from planner.zones import load_representation


def test_constant_profile_is_the_given_velocity():
    assert speed_factors(np.linspace(-80, 80, 17), None).tolist() == [1.0] * 17


def test_factors_follow_the_aibirds_table():
    ang = np.array([0.0, 20.0, 40.0, 60.0, 75.0])
    f = speed_factors(ang, trajectory.SPEEDS[0])
    for a, fa in zip(ang, f):
        launch = trajectory.actual_to_launch(math.radians(a))
        assert fa == pytest.approx(trajectory.launch_speed(launch, 1.0) / trajectory.SPEEDS[0])
    # the table's speeds fall with the angle: steep shots fly slower
    assert np.all(np.diff(f) <= 0) and f[-1] < f[0]


def test_profiled_fan_flies_each_angle_at_its_own_speed():
    rep = np.zeros((200, 400, 3), np.uint8)
    rep[150:, :, 0] = 1  # ground
    rep[150, :, 1:] = (127, 0)
    rep[140:150, 295:305, 0] = 9  # a small pig on the ground
    scene = PixelScene.from_representation(rep)
    mask = target_mask(scene, (300, 145), 9)
    ang = np.arange(5.0, 80.0, 0.5)
    ref = trajectory.SPEEDS[6]
    hit = fly_fan_profiled(scene, (20, 140), ang, 60.0, 9.81, 0.4, 0.4, mask, speed_ref=ref)
    assert hit.any() and not hit.all()  # some angles reach the pig, others do not
    f = speed_factors(ang, ref)
    for a, fa, h in zip(ang, f, hit):
        one = fly_fan(scene, (20, 140), np.array([a]), 60.0 * fa, 9.81, 0.4, 0.4, mask)
        assert bool(one.hit[0]) == bool(h), a


def test_search_params_reject_a_non_positive_reference():
    with pytest.raises(ValueError, match="speed_ref"):
        SearchParams(speed_ref=0.0)


def test_game_model_on_btc4_is_precise(shared_dir):
    """BTC-4 with the default (the bench's game model): every returned degree is a
    hand-found one."""
    from benchmarks.btc import precision_recall

    btc = shared_dir / "btc"
    if not (btc / "scenes.json").is_file():
        pytest.skip(f"no BTC scenes in {btc}")
    s = next(s for s in json.loads((btc / "scenes.json").read_text())["scenes"]
             if s["name"] == "BTC-4")
    res = plan_rebounds(load_representation(btc / s["image"]), s["origin"], s["target"],
                        s["velocity"], s["gravity"], s["restitution"], s["friction"], edge=8,
                        max_expansions=20000)
    p, r, solved = precision_recall(res.intervals, s["possible_intervals_deg"])
    assert solved and p >= 0.95 and r >= 0.5, (res.intervals, p, r)
