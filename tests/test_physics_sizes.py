"""Flight sizes: the robust choice flies its best shots at other sizes of flight (v²/g), in the
nominal world itself, and prefers the shot that wins over the sizes to one that wins only at
the nominal size — what decides a one-bird level in a game launching a few per cent off."""

from __future__ import annotations

import glob
import os
from pathlib import Path

import pytest

from game.launch import get_model
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_level
from simulator.perturb import NONE, PerturbError, launch_only, sized
from strategy.physics.rollout import SIZE_VARIANT, Candidate, Outcome, Rollouts, size_of, variant
from strategy.physics.think import (
    PhysicsChooser,
    ThinkConfig,
    _robust_key,
    _Scored,
)
from strategy.physics.truth import oracle_sight
from vision.pipeline import analyse

SHARED = Path(os.environ.get("CORNERSHOT_SHARED", Path(__file__).resolve().parents[2] / "shared"))


def _level(name: str):
    return load_level(next(p for p in bundled_level_paths() if str(p).endswith(name)))


def test_a_flight_size_scales_the_launch_and_keeps_the_world():
    assert sized(1.0) == NONE and launch_only(sized(1.21)) and not launch_only(
        variant(0, 1))
    assert sized(1.21).launch_speed == pytest.approx(1.1)
    assert [size_of(j, 0.1) for j in range(4)] == [0.9, 1.1, 0.95, 1.05]
    assert variant(0, SIZE_VARIANT + 1, (0.02, 0.15, 2.0, 0.1)) == sized(1.1)
    with pytest.raises(PerturbError, match="expected a flight size"):
        sized(3.0)


def test_a_flight_size_flies_in_the_nominal_world_and_its_apex_scales_with_the_size():
    model = get_model("sciencebirds")
    backend = SimulatorBackend([_level("std_01_open_pig.xml")], launch_model=model)
    roll = Rollouts(oracle_sight(backend.world), model)
    assert roll.world(SIZE_VARIANT)[0] is roll.world(0)[0]   # no world built for a size
    cand = Candidate(model.release_point(backend.sling_box(), 60.0), 0, "sweep", None, "60°")
    rest_y = roll.camera.to_screen([list(roll.world(0)[0].bird_rest)])[0][1]

    def apex_px(k: int) -> float:
        return float(rest_y - min(y for _x, y in roll.fly(cand, k).path))

    ratio = apex_px(SIZE_VARIANT + 1) / apex_px(0)   # size 1.1 (the default spread)
    assert ratio == pytest.approx(1.1, rel=0.03)
    assert roll.fly(cand, 0) == roll.fly(cand, 0)     # the nominal world is left untouched


def _scored(won_at: dict[int, bool], pigs: int = 1) -> _Scored:
    def out(win: bool) -> Outcome:
        return Outcome(pigs, pigs if win else 0, 5000 if win else 0, 0.0)
    nominal = out(won_at.pop(-1))
    return _Scored(Candidate((0, 0), 0, "sweep", None, ""), nominal, [nominal.value],
                   sizes={j: out(w).value for j, w in won_at.items()})


def test_a_shot_winning_over_the_sizes_outranks_one_winning_only_at_the_nominal_size():
    fragile = _scored({-1: True, 0: False, 1: False, 2: False, 3: True})
    sturdy = _scored({-1: True, 0: False, 1: True, 2: True, 3: True})
    lucky = _scored({-1: False, 0: True, 1: True, 2: True, 3: True})
    keys = [_robust_key(s, 0.25) for s in (fragile, sturdy, lucky)]
    assert keys[1] > keys[0] and keys[1] > keys[2]


@pytest.mark.skipif(not (SHARED / "levels" / "phyq").is_dir(),
                    reason="needs ../shared/levels/phyq (the Phy-Q templates)")
def test_the_chosen_one_bird_shot_wins_in_games_launching_five_per_cent_off():
    # 2_3_1_1: one bird; its nominal window is wide, but only part of it survives a longer or
    # shorter flight (the size pass finds that part)
    path = next(p for p in sorted(glob.glob(str(SHARED / "levels" / "phyq" / "*.xml")))
                if p.endswith("2_3_1_1.xml"))
    backend = SimulatorBackend([path])
    model = get_model("sciencebirds")
    chooser = PhysicsChooser(model, ThinkConfig(safety_factor=100.0), seed=0)
    plan = chooser.choose(analyse(backend.screenshot()), oracle_sight(backend.world))
    for speed in (0.975, 1.0, 1.025):   # v²/g × 0.95 … 1.05
        game = SimulatorBackend([path])
        game.perturbation = lambda _i, k=speed: sized(k * k)  # type: ignore[method-assign]
        assert game.play_release(plan.release, plan.tap_ms)["state"] == "WON", speed


def test_a_shot_losing_at_the_nominal_size_is_not_chosen_over_nominal_winners():
    # btc_04's windows (Science Birds) are broken into pieces 0.25–2.5° wide: a shot between
    # two pieces can win at four other sizes and lose at the nominal one; with nominal
    # winners about, such a bet is not taken
    model = get_model("sciencebirds")
    backend = SimulatorBackend([_level("btc_04_ceiling_pit.xml")], launch_model=model)
    chooser = PhysicsChooser(model, ThinkConfig(safety_factor=100.0), seed=0)
    plan = chooser.choose(analyse(backend.screenshot()), oracle_sight(backend.world))
    assert plan.predicted is not None and plan.predicted.pigs_killed == 1
    assert backend.play_release(plan.release, plan.tap_ms)["state"] == "WON"
