"""Cornershot's own strategy as a policy in its Gymnasium environment (docs/eval.md)."""
import gymnasium as gym

import cornershot.env  # noqa: F401 - registers Cornershot/AngryBirds-v0
from cornershot.env_policy import CornershotPolicy

env = gym.make("Cornershot/AngryBirds-v0")  # levels="DIR": your own; default: bundled
policy = CornershotPolicy("full")
obs, info = env.reset(seed=0)
done, score = False, 0.0
while not done:
    obs, reward, terminated, truncated, info = env.step(policy(obs, info))
    score, done = score + reward, terminated or truncated
print(info["level_name"], info["state"], score)
