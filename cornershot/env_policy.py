"""Cornershot's own strategy as a policy for :class:`cornershot.env.AngryBirdsEnv`.

``CornershotPolicy(strategy)(observation, info) -> action``: vision reads the screenshot
(the env's default ``image`` observation), the agent's shot policy
(:func:`strategy.policy.make_policy`) chooses the shot, and the plan's launch angle and tap
time are the action. The full strategy remembers scenes per level and attempt: a call is a new
attempt when the level changed or as many birds are left as at the call before (every shot
uses a bird). Call :meth:`CornershotPolicy.end` with an episode's last ``info`` so that it
learns whether its last shot won or lost.

A decision that fails (no sling seen, a bug) is logged and the policy shoots a 45° lob, as
the agent's own fallback does.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from protocol.gamestate import GameState
from strategy.policy import Decision, make_policy
from vision.pipeline import analyse

log = logging.getLogger(__name__)

#: The action when no decision could be made: a 45° lob, no tap.
FALLBACK_ACTION = (45.0, 0.0)


class CornershotPolicy:
    """The policy of the module docstring: ``strategy`` "full" or "naive", ``seed`` its random
    choices, ``plan_budget_s``/``deep_budget_s`` its think budgets (seconds)."""

    def __init__(self, strategy: str = "full", *, seed: int = 0, plan_budget_s: float = 1.0,
                 deep_budget_s: float = 5.0) -> None:
        self.policy = make_policy(strategy, seed=seed, deep_budget_s=deep_budget_s)
        self.plan_budget_s = plan_budget_s
        self.attempts: dict[int, int] = {}
        self._last: tuple[int, int] | None = None   # (level, birds left) of the last call
        self._decision: Decision | None = None

    def __call__(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action (launch angle deg, tap ms) for a screenshot and the env's ``info``."""
        level, birds = int(info["level"]), int(info["birds_left"])
        if self._last is None or self._last[0] != level or birds >= self._last[1]:
            self.attempts[level] = self.attempts.get(level, 0) + 1
        self._last = (level, birds)
        try:
            scene = analyse(observation)
            decision = self.policy.choose(level, self.attempts[level], scene,
                                          self.plan_budget_s)
        except Exception as exc:  # a policy must answer: the agent's own fallback shot
            log.warning("no decision (%s: %s); shooting a 45° lob", type(exc).__name__, exc)
            self._decision = None
            return np.asarray(FALLBACK_ACTION, dtype=np.float32)
        self._decision = decision
        self.policy.booked(decision, GameState.PLAYING)  # the next scene tells hit or miss
        return np.asarray([decision.plan.launch_angle_deg, decision.plan.tap_ms],
                          dtype=np.float32)

    def end(self, info: dict[str, Any]) -> None:
        """An episode ended with ``info``: book the last shot as won or lost."""
        state = GameState[str(info.get("state", "PLAYING"))]
        if self._decision is not None and state in (GameState.WON, GameState.LOST):
            self.policy.booked(self._decision, state)
        self._decision = None
