"""A random agent in the Cornershot Gymnasium environment (docs/eval.md)."""
import gymnasium as gym

import cornershot.env  # noqa: F401 - registers Cornershot/AngryBirds-v0

env = gym.make("Cornershot/AngryBirds-v0")  # levels="DIR": your own; default: bundled
obs, info = env.reset(seed=0)
done, score = False, 0.0
while not done:
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    score, done = score + reward, terminated or truncated
print(info["level_name"], info["state"], score)
