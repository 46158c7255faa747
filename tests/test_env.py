"""``cornershot.env``: the Gymnasium environment passes ``check_env``, its episodes are the
simulator's games, and Cornershot's own strategy plays it as a policy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cornershot.env  # noqa: F401 - registers the id
from cornershot.env import BIRDS, ENV_ID, MAX_OBJECTS, AngryBirdsEnv
from cornershot.env_policy import CornershotPolicy
from simulator.levels import bundled_level_paths
from simulator.view import BIRD_KIND, KINDS

REPO = Path(__file__).resolve().parent.parent
LEVELS = {p.stem: p for p in bundled_level_paths()}


# the action is in the game's units (degrees, ms) on purpose; RescaleAction normalises it
@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")
@pytest.mark.parametrize("observation", ["image", "symbolic"])
def test_check_env_passes(observation: str) -> None:
    env = gym.make(ENV_ID, levels=[LEVELS["std_01_open_pig"], LEVELS["btc_02_back_wall"]],
                   observation=observation, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.close()


def test_an_episode_is_a_level_played_to_the_end_with_the_score_as_reward() -> None:
    env = AngryBirdsEnv(LEVELS["std_01_open_pig"], render_mode="rgb_array")
    obs, info = env.reset(seed=3)
    assert obs.shape == (480, 840, 3) and obs.dtype == np.uint8
    assert info == {"level": 1, "level_name": "std_01_open_pig", "pigs_left": 1,
                    "birds_left": 2, "score": 0, "state": "PLAYING"}
    assert np.array_equal(env.render(), obs)
    policy = CornershotPolicy("full")
    total, steps, terminated = 0.0, 0, False
    while not terminated and steps < 3:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        total, steps = total + reward, steps + 1
        assert not truncated
    policy.end(info)
    assert terminated and info["state"] == "WON" and info["pigs_left"] == 0
    assert total == info["score"] > 5000  # the pig, and 10 000 per bird left
    # a step after the end changes nothing
    _, reward, terminated, _, after = env.step([45.0, 0.0])
    assert (reward, terminated, after) == (0.0, True, info)


def test_seeded_resets_pick_the_same_levels_and_options_pick_one() -> None:
    env = AngryBirdsEnv(sorted(LEVELS.values()))
    picks = [[env.reset(seed=s)[1]["level_name"] for s in range(6)] for _ in range(2)]
    assert picks[0] == picks[1] and len(set(picks[0])) > 1
    assert env.reset(options={"level": 2})[1]["level"] == 2
    with pytest.raises(ValueError, match="expected a level 1-12"):
        env.reset(options={"level": 13})
    with pytest.raises(ValueError, match="launch angle deg, tap ms"):
        env.step([45.0])


def test_the_symbolic_observation_is_the_simulators_scene() -> None:
    env = AngryBirdsEnv(LEVELS["std_02_wood_hut"], observation="symbolic")
    obs, info = env.reset(seed=0)
    objects = obs["objects"]
    used = objects[objects[:, 0] > 0]
    pig = KINDS.index("pig") + 1
    assert (used[:, 0] == pig).sum() == info["pigs_left"] >= 1
    assert len(used) < MAX_OBJECTS and (used[:, 3:] > 0).all()   # sizes in px
    x, y, w, h = obs["sling"]
    assert 0 < x < 840 and 0 < y < 480 and w > 0 and h > 0
    assert (obs["birds"] > 0).sum() == info["birds_left"]
    # pigs stand right of the sling and on the screen (px, y down)
    pigs = used[used[:, 0] == pig]
    assert (pigs[:, 1] > x).all() and ((pigs[:, 2] > 0) & (pigs[:, 2] < 480)).all()
    assert set(BIRDS) == set(BIRD_KIND.values())


def test_the_two_examples_run(tmp_path: Path) -> None:
    out = {}
    for name in ("random_agent", "cornershot_policy"):
        done = subprocess.run([sys.executable, str(REPO / "examples" / f"{name}.py")],
                              capture_output=True, text=True, timeout=300, cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-2000:]
        out[name] = done.stdout.split()
    assert out["random_agent"][1] in ("WON", "LOST")
    # seed 0 picks std_02_wood_hut; Cornershot wins it
    assert out["cornershot_policy"][:2] == ["std_02_wood_hut", "WON"]
