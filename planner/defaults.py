"""The planner's defaults, in one place: the model ``cornershot bench btc`` measures.

:class:`planner.params.SearchParams`, :func:`planner.rebound.plan_rebounds`,
:func:`planner.refine.refine_intervals`, ``cornershot plan`` and ``cornershot bench btc`` all
take their defaults from here, so the same scene gives the same intervals from each. A module
without imports, so that the command line can show the defaults without loading numpy/OpenCV.
Chosen on the ten BTC scenes and checked leave-one-scene-out (benchmarks/RESULTS.md, btc).
"""

from __future__ import annotations

#: radius (px) of the bird disc in the numeric flight (0 = the point bird of the paper)
BIRD_RADIUS_PX = 5.0

#: robust core (deg): a launch angle counts only if the angles this far on both sides hit too
CORE_DEG = 0.5

#: the speed profile: the AIBirds launch-speed table, the given velocity being the speed of
#: this table speed (None would fly every angle at the given velocity, the paper's model)
SPEED_REF: float | None = 2.763

#: states the search expands at most; the BTC scenes stop by patience (8 000 expansions after
#: the last new region of launch angles) after 8 600–45 000 at e = 8 … 6
MAX_EXPANSIONS = 50000

#: launch angles the refinement flies at most (the whole 0.05° lattice has 3561; the BTC
#: scenes need 86–787)
MAX_ANGLES = 2000
