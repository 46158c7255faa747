"""Which shot to take: candidates, the choice between them, fallbacks and the scene memory.

Read the code in this order: :mod:`strategy.policy` (the one object the agent asks, and the
order in which it tries things across attempts) → :mod:`strategy.ladder` (one decision by
rules: direct → rebound → naive) → :mod:`strategy.candidates` (each kind of shot, as
:class:`game.plan.ShotPlan` candidates) → :mod:`strategy.memory` (what was tried on which scene)
→ :mod:`strategy.fallbacks` (what to shoot when choosing failed).
"""
