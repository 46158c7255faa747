"""Shot choice: direct where the path is free, rebound where it is blocked, naive otherwise; every
plan says why, and the shot it describes flies where the launch model says."""

from __future__ import annotations

import json
import math
import random
import time

import numpy as np
import pytest

from game.cells import Cell
from game.launch.aibirds2014 import (
    SPEEDS,
    TrajectoryModel,
    actual_angle_for_launch,
    launch_angle_for_actual,
    planner_physics,
    reference_point,
    release_angle,
    release_point,
    scene_scale,
)
from game.plan import PlanError, ShotPlan
from game.scene import TNT, Bird, Pig, Scene, Sling
from planner.flight import PixelScene, fly_fan
from planner.rebound import SearchParams
from planner.refine import target_mask
from planner.zones import load_representation
from simulator.levels import bundled_level_paths, load_level
from simulator.world import World
from strategy.candidates.rebound import RECHECK_SHARE
from strategy.ladder import NoShotError, StrategyError, choose_shot
from strategy.own_speed import REBOUND_FRICTION, REBOUND_RESTITUTION

SLING = Sling(179, 262, 18, 73)  # reference (188, 273), scale 91
MODEL = TrajectoryModel()


def _open_rep(h: int = 480, w: int = 840) -> np.ndarray:
    rep = np.zeros((h, w, 3), np.uint8)
    rep[420:, :, 0] = Cell.GROUND
    return rep


def _with_pig(rep: np.ndarray, x: int, y: int, r: int = 8) -> np.ndarray:
    yy, xx = np.ogrid[: rep.shape[0], : rep.shape[1]]
    rep[(xx - x) ** 2 + (yy - y) ** 2 <= r * r, 0] = 9
    return rep


def _scene(rep, pigs, bird="red", tnt=(), sling=SLING) -> Scene:
    birds = (Bird(bird, 188, 285, True),) if bird else ()
    return Scene(rep.shape[1], rep.shape[0], sling, "",
                 pigs=tuple(Pig(x, y, r) for x, y, r in pigs), birds=birds,
                 tnt=tuple(TNT(b) for b in tnt), ground_y=420, representation=rep)


def _bunker(rep: np.ndarray, material: int = Cell.STONE) -> np.ndarray:
    """A closed box around x 560–640 (walls and roof of ``material``): no direct path in."""
    rep[300:310, 540:660, 0] = material
    rep[300:420, 540:550, 0] = material
    rep[300:420, 650:660, 0] = material
    return rep


def _assert_consistent(plan: ShotPlan) -> None:
    fx, fy = (int(v) for v in reference_point(SLING.box))
    assert plan.focus == (fx, fy)
    assert (plan.dx, plan.dy) == (plan.release[0] - fx, plan.release[1] - fy)
    assert plan.launch_angle_deg == pytest.approx(release_angle(SLING.box, plan.release))
    json.dumps(plan.to_json())
    assert plan.reason


class _Recorder:
    """A stand-in for plan_rebounds that returns fixed intervals and records its calls."""

    def __init__(self, intervals=(), sleep_past_deadline: float = 0.0) -> None:
        self.intervals = tuple(intervals)
        self.sleep = sleep_past_deadline
        self.calls: list[dict] = []

    def __call__(self, rep, origin, target, velocity, gravity=9.81, edge=8, deadline=None,
                 target_type=9, **kw):
        self.calls.append(dict(origin=origin, target=target, velocity=velocity, gravity=gravity,
                               edge=edge, deadline=deadline, target_type=target_type))
        if self.sleep:
            time.sleep(max(0.0, deadline - time.monotonic()) + self.sleep)

        class Result:
            intervals = self.intervals
            expansions = 7

        return Result()


def test_open_scene_takes_the_direct_low_shot_with_the_birds_tap() -> None:
    rep = _with_pig(_open_rep(), 600, 411)
    plan = choose_shot(_scene(rep, [(600, 411, 8)], bird="yellow"), planner=_Recorder())
    assert (plan.method, plan.target_kind, plan.target) == ("direct", "pig", (600.0, 411.0))
    assert plan.interval_deg is None and "low arc" in plan.reason and "free" in plan.reason
    _assert_consistent(plan)
    # the bird flies through the pig's centre (within 2 px), and taps by arrival: when the
    # flight comes within 2.5 scene scales of the pig (not at a share of the distance)
    flight = MODEL.flight_from_release(SLING.box, plan.release)
    assert abs(flight.y_at(600) - 411) < 2.0
    x, y = flight.position(float(plan.tap_ms))
    s = SLING.box[2] + SLING.box[3]
    assert 2.4 * s <= ((float(x) - 600) ** 2 + (float(y) - 411) ** 2) ** 0.5 <= 2.5 * s
    assert plan.bird == "yellow"


def test_direct_path_through_breakable_blocks_is_still_direct() -> None:
    rep = _with_pig(_open_rep(), 600, 411)
    flight = MODEL.flight(SLING.box, MODEL.solve(SLING.box, (600, 411))[0])
    y = int(flight.y_at(452))
    rep[y - 30 : y + 30, 450:453, 0] = Cell.WOOD  # a 3 px plank
    plan = choose_shot(_scene(rep, [(600, 411, 8)]), planner=_Recorder())
    assert plan.method == "direct" and "low arc" in plan.reason and "crossed wood" in plan.reason


def test_blocked_direct_path_asks_the_rebound_planner_in_its_units() -> None:
    rep = _bunker(_with_pig(_open_rep(), 600, 411))
    planner = _Recorder(intervals=[(10.0, 14.0), (30.0, 31.0)])
    t0 = time.monotonic()
    plan = choose_shot(_scene(rep, [(600, 411, 8)]), planner=planner, budget_s=2.0, edge=6)
    call = planner.calls[0]
    v, g = planner_physics(SLING.box)
    assert call["origin"] == reference_point(SLING.box) and call["target"] == (600.0, 411.0)
    assert call["velocity"] == pytest.approx(v) and call["gravity"] == scene_scale(SLING.box)
    assert call["velocity"] == pytest.approx(1.005 * SPEEDS[6] * 91)
    assert call["edge"] == 6 and call["target_type"] == 9
    assert call["deadline"] <= t0 + 2.0 * (1 - RECHECK_SHARE) + 0.05
    # the fake intervals do not really hit (the numeric re-check says so): centre of the widest
    assert plan.method == "rebound" and "NOT confirmed" in plan.reason
    assert actual_angle_for_launch(plan.launch_angle_deg) == pytest.approx(12.0, abs=0.1)
    assert plan.interval_deg == pytest.approx(
        (launch_angle_for_actual(10.0), launch_angle_for_actual(14.0)))
    assert plan.tap_ms == 0
    _assert_consistent(plan)


def test_no_rebound_falls_back_to_the_most_exposed_pig() -> None:
    rep = _with_pig(_with_pig(_open_rep(), 600, 411), 300, 150, 6)
    rep = _bunker(rep)
    rep[120:180, 262:272, 0] = Cell.STONE  # a stone shield in front of the second pig too
    rep[100:200, 262:340, 0] = np.where(rep[100:200, 262:340, 0] == 9, 9, Cell.HILL)
    plan = choose_shot(_scene(rep, [(600, 411, 8), (300, 150, 6)]), planner=_Recorder())
    assert plan.method == "naive" and plan.target == (600.0, 411.0)
    assert "most exposed pig" in plan.reason
    _assert_consistent(plan)


def test_every_pig_behind_terrain_targets_the_structure_holding_most_pigs() -> None:
    rep = _open_rep()
    rep[380:420, 600:700, 0] = Cell.WOOD  # a wooden structure with two pigs on it
    rep = _with_pig(_with_pig(rep, 620, 372), 680, 372)
    rep[200:215, 330:840, 0] = Cell.HILL  # a terrain roof ...
    rep[200:420, 330:345, 0] = Cell.HILL  # ... and wall: every direct path hits terrain
    pigs = [(620, 372, 8), (680, 372, 8)]
    plan = choose_shot(_scene(rep, pigs), planner=_Recorder())
    assert (plan.method, plan.target_kind) == ("naive", "structure")
    assert 600 <= plan.target[0] <= 700 and "2 pig" in plan.reason


def test_tnt_reaching_two_pigs_is_the_target() -> None:
    rep = _with_pig(_with_pig(_open_rep(), 560, 411), 640, 411)
    rep[395:420, 590:610, 0] = 18
    plan = choose_shot(_scene(rep, [(560, 411, 8), (640, 411, 8)], tnt=[(590, 395, 20, 25)]),
                       planner=_Recorder())
    assert (plan.method, plan.target_kind) == ("direct", "tnt")
    assert plan.target == (600.0, 407.5) and "2 pig" in plan.reason


def test_the_time_budget_cuts_the_search_off() -> None:
    rep = _bunker(_open_rep())
    pigs = [(570, 411, 6), (600, 411, 6), (630, 411, 6)]
    for x, y, r in pigs:
        _with_pig(rep, x, y, r)
    planner = _Recorder(sleep_past_deadline=0.5)
    plan = choose_shot(_scene(rep, pigs), planner=planner, budget_s=0.4)
    assert len(planner.calls) == 1  # the first search overran: the others were skipped
    assert sum("skipped (time budget used)" in line for line in plan.log) == 2
    assert plan.method == "naive"


def test_official_naive_strategy_random_pig_low_mostly() -> None:
    rep = _open_rep()
    pigs = [(560, 411, 8), (640, 411, 8), (720, 411, 8)]
    targets, highs = set(), 0
    for seed in range(60):
        plan = choose_shot(_scene(rep, pigs, bird="blue"), strategy="naive",
                           rng=random.Random(seed))
        assert plan.method == "naive" and "official naive" in plan.reason
        targets.add(plan.target)
        releases = MODEL.release_points(SLING.box, plan.target)
        assert plan.release in releases  # the official (truncated) release points
        highs += plan.release == releases[-1] and len(releases) == 2
        lo = MODEL.tap_time_ms(SLING.box, plan.target, plan.launch_angle_deg, 65)
        hi = MODEL.tap_time_ms(SLING.box, plan.target, plan.launch_angle_deg, 84)
        assert lo <= plan.tap_ms <= hi
    assert len(targets) == 3 and 2 <= highs <= 25


def test_no_sling_raises_and_no_pig_still_shoots() -> None:
    empty = Scene(840, 480, None, "black screenshot")
    with pytest.raises(NoShotError, match="black screenshot"):
        choose_shot(empty)
    rep = _open_rep()
    rep[380:420, 600:650, 0] = Cell.WOOD
    plan = choose_shot(_scene(rep, []))
    assert (plan.method, plan.target_kind) == ("naive", "structure")
    plan = choose_shot(_scene(_open_rep(), []))
    assert plan.method == "naive" and round(plan.launch_angle_deg) == 45
    with pytest.raises(StrategyError, match="strategy"):
        choose_shot(_scene(rep, []), strategy="clever")


def test_shot_plan_validates() -> None:
    good = dict(target=(1.0, 2.0), target_kind="pig", method="direct", interval_deg=None,
                launch_angle_deg=10.0, focus=(188, 273), release=(-500, 300), dx=-688, dy=27,
                tap_ms=0, reason="x", decision_s=0.0)
    assert ShotPlan(**good).to_json()["dx"] == -688
    with pytest.raises(PlanError, match="method"):
        ShotPlan(**{**good, "method": "lucky"})
    with pytest.raises(PlanError, match="release − focus"):
        ShotPlan(**{**good, "dx": 0})


# -- the real rebound planner on the paper's scenes ------------------------------------------
def _btc_sling(origin, velocity, gravity) -> tuple[int, int, int, int]:
    """A sling box whose reference point is ``origin`` and whose mid-speed v²/g matches the
    scene's (the BTC scenes give v and g, the launch model a scale)."""
    s = round(velocity * velocity / gravity / (1.005 * SPEEDS[6]) ** 2)
    w = 2 * max(3, round(0.1 * s))
    h = s - w
    x, y = int(origin[0] - 0.5 * w), int(origin[1] - 0.65 * w)
    while int(y + 0.65 * w) < origin[1]:
        y += 1
    return x, y, w, h


def _btc_scene(shared_dir, name: str):
    meta = json.loads((shared_dir / "btc" / "scenes.json").read_text())
    scene = next(s for s in meta["scenes"] if s["name"] == name)
    rep = load_representation(shared_dir / "btc" / scene["image"])
    sling = Sling(*_btc_sling(scene["origin"], scene["velocity"], scene["gravity"]))
    assert reference_point(sling.box) == tuple(map(float, scene["origin"]))
    pig = Pig(*map(float, scene["target"]), 6.0)
    return Scene(rep.shape[1], rep.shape[0], sling, "", pigs=(pig,), representation=rep), scene


def _flies_into_pig(scene: Scene, plan: ShotPlan) -> bool:
    """Independent check: the planner's numeric flight of the shot, at the model's own speed."""
    flight = MODEL.flight_from_release(scene.sling.box, plan.release)
    px = PixelScene.from_representation(scene.representation)
    mask = target_mask(px, plan.target, 9)
    res = fly_fan(px, flight.origin, np.array([flight.actual_angle_deg]), flight.speed_px,
                  flight.gravity_px, 0.4, 0.4, mask)
    return bool(res.hit[0])


@pytest.mark.slow
def test_btc4_blocked_direct_path_takes_the_rebound_shot(shared_dir) -> None:
    scene, meta = _btc_scene(shared_dir, "BTC-4")
    plan = choose_shot(scene, budget_s=8.0)
    assert plan.method == "rebound", plan.reason
    assert any("direct low arc" in line and "blocked by hill" in line for line in plan.log)
    # (not the paper's hand-found interval: the numeric flight model is not the game's)
    assert "hits at its own launch speed" in plan.reason
    assert plan.interval_deg[0] <= plan.launch_angle_deg <= plan.interval_deg[1]
    assert _flies_into_pig(scene, plan)
    assert plan.tap_ms == 0


def test_btc6_free_direct_path_takes_the_direct_shot(shared_dir) -> None:
    scene, _ = _btc_scene(shared_dir, "BTC-6")
    plan = choose_shot(scene, planner=_Recorder())
    assert plan.method == "direct" and "high arc" in plan.reason
    assert _flies_into_pig(scene, plan)
    # the release point is the one of the chosen angle, within the model's integer resolution
    assert plan.release == release_point(scene.sling.box, plan.launch_angle_deg, nearest=True) \
        or abs(release_angle(scene.sling.box, plan.release) - plan.launch_angle_deg) < 1e-9
    assert math.isfinite(plan.decision_s)


def test_a_tiny_budget_is_a_hard_bound_and_keeps_the_best_shot_so_far() -> None:
    rep = _bunker(_with_pig(_open_rep(), 600, 411))
    planner = _Recorder(intervals=[(10.0, 14.0), (30.0, 31.0)], sleep_past_deadline=0.2)
    budget = 0.1
    plan = choose_shot(_scene(rep, [(600, 411, 8)]), planner=planner, budget_s=budget)
    # the search overran its deadline: no own-speed re-check, the widest interval's centre
    assert plan.method == "rebound" and "NOT confirmed" in plan.reason
    assert any("no time left for the own-speed re-check" in line for line in plan.log)
    assert actual_angle_for_launch(plan.launch_angle_deg) == pytest.approx(12.0, abs=0.1)
    assert plan.decision_s <= 3 * budget + 0.5
    _assert_consistent(plan)


def test_the_rebound_planner_gets_the_simulators_bounce() -> None:
    seen: list[dict] = []

    def planner(rep, origin, target, velocity, **kw):
        seen.append(kw)
        return _Recorder()(rep, origin, target, velocity, deadline=kw["deadline"])

    choose_shot(_scene(_bunker(_with_pig(_open_rep(), 600, 411)), [(600, 411, 8)]),
                planner=planner, budget_s=0.5)
    # measured in simulator.world: normal speed back at 0.43 (red bird), tangential kept ~2/3
    assert seen and seen[0]["restitution"] == REBOUND_RESTITUTION == 0.43
    assert 0.4 < seen[0]["friction"] == REBOUND_FRICTION <= 2 / 3


def test_the_bounce_constants_match_the_simulators_bounce_off_the_ground() -> None:
    path = next(p for p in bundled_level_paths() if p.name.startswith("btc_07"))
    world = World(load_level(path))
    world.run_until_stable()
    a = math.radians(-35.0)
    world.launch((10 * math.cos(a), 10 * math.sin(a)), 9.81, origin=(-6.5, -1.0))
    world.step(80)
    v = np.diff(np.array(world.trajectory), axis=0)  # world units per step, y up
    k = int(np.argmax(v[:, 1] > 0))  # the first step moving up: just after the bounce
    before, after = v[k - 2], v[k + 1]
    assert -after[1] / before[1] == pytest.approx(REBOUND_RESTITUTION, abs=0.03)
    assert after[0] / before[0] == pytest.approx(2 / 3, abs=0.03)  # the disc leaves rolling


def test_the_planner_flies_the_launch_models_table_speeds() -> None:
    """The strategy asks the rebound planner to refine at each direction's own table speed,
    the table speed at the ACTUAL angle as the official model flies it (v_mid is the speed of
    table entry MID_SPEED_INDEX)."""
    from game.launch.aibirds2014 import MID_SPEED_INDEX, speed_for_actual
    from strategy.launch_physics import table_profile

    seen: list[dict] = []

    def planner(rep, origin, target, velocity, **kw):
        seen.append(kw)
        return _Recorder()(rep, origin, target, velocity, deadline=kw["deadline"])

    choose_shot(_scene(_bunker(_with_pig(_open_rep(), 600, 411)), [(600, 411, 8)]),
                planner=planner, budget_s=0.5)
    params = seen[0]["params"]
    assert isinstance(params, SearchParams) and params.speed_ref == table_profile()
    for actual in (-20.0, 9.0, 30.0, 44.0, 60.0, 80.0):
        expected = speed_for_actual(math.radians(actual), 1.0) / SPEEDS[MID_SPEED_INDEX]
        assert float(table_profile().at([actual])[0]) == pytest.approx(expected, abs=1e-8)
