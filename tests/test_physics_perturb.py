"""Perturbed worlds: the server's --perturb draws each level's physics within ±P from the seed
(and changes what a shot does), the robust choice's worlds stay in their ranges, and a
perturbed world is built from the same level and parameters every time."""

from __future__ import annotations

import pytest

from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level
from simulator.params import PhysicsParams
from simulator.perturb import (
    NONE,
    Perturbation,
    PerturbError,
    apply_level,
    apply_params,
    robust,
    served,
)

FACTORS = ("launch_speed", "gravity", "friction", "restitution", "density", "damage")


def _level(name: str):
    return load_level(next(p for p in bundled_level_paths() if str(p).endswith(name)))


def test_served_perturbations_lie_within_p_and_follow_the_seed():
    draws = [served(0.05, 11, k) for k in range(20)]
    for p in draws:
        assert all(0.95 <= getattr(p, f) <= 1.05 for f in FACTORS) and p.shift_px == (0, 0)
    assert len({p.launch_speed for p in draws}) == 20          # per level, not one for all
    assert draws == [served(0.05, 11, k) for k in range(20)]   # the seed decides
    assert served(0.05, 12, 0) != draws[0] and served(0.0, 11, 0) == NONE
    with pytest.raises(PerturbError, match="expected a perturbation in"):
        served(0.7, 0, 0)
    with pytest.raises(PerturbError, match="launch_speed"):
        Perturbation(launch_speed=-1.0)


def test_robust_worlds_keep_to_their_ranges():
    for k in range(1, 30):
        p = robust(5, k)
        assert 0.98 <= p.launch_speed <= 1.02 and p.gravity == 1.0 and p.damage == 1.0
        assert all(0.85 <= getattr(p, f) <= 1.15 for f in ("friction", "restitution", "density"))
        assert abs(p.shift_px[0]) <= 2.0 and 0.0 <= p.shift_px[1] <= 2.0


def test_applied_perturbations_scale_the_physics_and_move_the_scene():
    base = PhysicsParams()
    p = apply_params(base, Perturbation(friction=1.1, restitution=2.0, density=0.9, damage=1.2))
    assert p.material("wood").friction == pytest.approx(base.material("wood").friction * 1.1)
    assert p.material("ice").restitution == pytest.approx(0.4)
    assert p.bird("BirdRed").restitution == pytest.approx(0.86)
    assert p.material("stone").density == pytest.approx(base.material("stone").density * 0.9)
    assert p.damage_scale == pytest.approx(base.damage_scale * 1.2)
    level = _level("std_03_stone_tower.xml")
    moved = apply_level(level, Perturbation(shift_px=(28.0, 0.0)), ppu=28.0)
    assert moved.pigs[0].x == pytest.approx(level.pigs[0].x + 1.0)
    assert moved.slingshot == level.slingshot


def test_the_server_perturbs_what_a_shot_does():
    level = _level("btc_02_back_wall.xml")
    plain = SimulatorBackend([level]).play_angle(28.0)
    bent = SimulatorBackend([level], perturb=0.05, seed=1)
    out = bent.play_angle(28.0)
    k = bent.perturbation(0).launch_speed
    assert out["velocity"][0] == pytest.approx(plain["velocity"][0] * k, abs=1e-4)
    assert SimulatorBackend([level], perturb=0.05, seed=1).play_angle(28.0) == out
