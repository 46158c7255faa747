"""Think with the physics: choose a shot by simulating candidates in the world the agent sees.

Read in this order: :mod:`~strategy.physics.sight` (the world the policy simulates: the current
scene as a :class:`simulator.levels.Level`, and where it comes from) →
:mod:`~strategy.physics.rollout` (one candidate flown to rest, scored) →
:mod:`~strategy.physics.candidates` (which shots to fly) → :mod:`~strategy.physics.pool`
(rollouts on every core, a broken worker replaced) → :mod:`~strategy.physics.think` (the budget
counted in rollouts, the robust choice under perturbed worlds, the look-ahead, learning from
the outcome) → :mod:`~strategy.physics.truth` (the in-process oracle used by the benchmark and
the tests: a simulator world's exact current state as a level).
"""
