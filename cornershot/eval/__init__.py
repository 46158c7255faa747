"""``cornershot eval``: Cornershot on many levels, strategies and seeds, on every core or a
Ray cluster (``docs/eval.md``).

Modules, in the order a run uses them: :mod:`~cornershot.eval.tasks` (what to play),
:mod:`~cornershot.eval.executors` (where), :mod:`~cornershot.eval.worker` (one game),
:mod:`~cornershot.eval.results` (``results.csv``, ``run.json``),
:mod:`~cornershot.eval.report` (the tables), :mod:`~cornershot.eval.chart_draw` (the chart),
:mod:`~cornershot.eval.runner` (all of it, resumable).
"""

from __future__ import annotations

from cornershot.eval.results import Row
from cornershot.eval.runner import EvalOutcome, run_eval
from cornershot.eval.tasks import EvalError, Settings, Task, make_tasks

__all__ = ["EvalError", "EvalOutcome", "Row", "Settings", "Task", "make_tasks", "run_eval"]
