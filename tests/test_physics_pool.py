"""The rollout pool: workers give the same outcomes as the agent's own process, and a broken
worker is replaced and the shot still chosen."""

from __future__ import annotations

from game.launch.aibirds2014 import AIBirds2014
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level
from strategy.physics.pool import RolloutPool
from strategy.physics.rollout import Candidate
from strategy.physics.think import PhysicsChooser, ThinkConfig
from strategy.physics.truth import oracle_sight
from vision.pipeline import analyse


def _backend() -> SimulatorBackend:
    path = next(p for p in bundled_level_paths() if str(p).endswith("std_02_wood_hut.xml"))
    return SimulatorBackend([load_level(path)])


def test_a_broken_worker_is_replaced_and_the_outcomes_do_not_change():
    backend = _backend()
    sight = oracle_sight(backend.world)
    model = AIBirds2014()
    cands = [Candidate(model.release_point(backend.sling_box(), a), 0, "sweep", None, f"{a}°")
             for a in (0.0, 8.0, 30.0, 60.0)]
    local = RolloutPool(1).open(sight, model, 0)
    expected = [local.local.fly(c, k) for k in (0, 1) for c in cands]
    pool = RolloutPool(2)
    try:
        job = pool.open(sight, model, 0)
        pool.crash_worker(0)
        got = job.fly_many(cands, 0, float("inf"), lambda: 0.0)
        got += job.fly_many(cands, 1, float("inf"), lambda: 0.0)
        assert got == expected
        assert pool.replaced == 1
    finally:
        pool.close()


def test_the_shot_is_chosen_with_a_broken_pool():
    backend = _backend()
    chooser = PhysicsChooser(AIBirds2014(), ThinkConfig(think_seconds=1.0, think_workers=2,
                                                        robust_worlds=1, lookahead=False))
    try:
        chooser.pool.open(oracle_sight(backend.world), chooser.model, 0)
        chooser.pool.crash_worker(1)
        plan = chooser.choose(analyse(backend.screenshot()), oracle_sight(backend.world))
        assert plan.predicted is not None
        assert backend.play_release(plan.release, plan.tap_ms)["state"] == "WON"
    finally:
        chooser.close()
