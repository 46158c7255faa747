"""Candidate shots: each module turns a scene into :class:`game.plan.ShotPlan` candidates.

- :mod:`~strategy.candidates.direct` — the launch model's low and high arcs at each pig and TNT
  box, with their path checks (:mod:`strategy.reachability`);
- :mod:`~strategy.candidates.rebound` — the rebound planner's intervals, re-flown at each
  angle's own launch speed;
- :mod:`~strategy.candidates.naive` — the official naive agent's shot (and the naive shot at a
  chosen target);
- :mod:`~strategy.candidates.arcs`, :mod:`~strategy.candidates.fan`,
  :mod:`~strategy.candidates.sweep` — exploration shots for a scene no plan has solved: the
  model's plain arcs, a dense numeric fan, a coarse-to-fine sweep of launch angles.

Which candidate is shot is decided elsewhere: :mod:`strategy.ladder` (one decision) and
:mod:`strategy.policy` (across the attempts at a level).
"""
