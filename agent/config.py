"""Everything that shapes a round (:class:`PlayConfig`) and what a round gives back
(:class:`RoundResult`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from agent.connection import Backoff
from agent.records import ShotRecord
from game.launch import MODEL_NAMES

#: ``PlayConfig.ground_truth``'s values.
GROUND_TRUTH_MODES = ("auto", "on", "off")
#: The longest wait of the ground-truth probe (seconds).
PROBE_S = 3.0


@dataclass(frozen=True)
class PlayConfig:
    """Everything that shapes a round; times in seconds unless the name says ``_min``.

    ``levels`` ``None`` = all the server's levels; ``order`` the level order ("gain" or
    "naive", see :mod:`agent.levels`); ``time_limit_min`` the user's cap on the round: the
    agent stops when it is spent (``None``/0 = none). The server's own limit from configure
    only shapes the budgets: the server ends the round (its termination byte), not the
    agent's clock. ``plan_budget_s`` the
    most the planner may think per shot (less when the level's time budget runs short);
    ``deep_budget_s`` the deep think's budget (0: never); ``max_shots_per_attempt`` restarts a
    level whose shots never end it; ``settle_*`` the polling after a shot (the scene is still
    when two screenshots, ``settle_poll_s`` apart, differ by at most ``settle_diff`` grey
    levels on average); ``region_check`` shortens drags whose release point the 2014 server
    would silently refuse (x > 600 or y < 100); ``seed`` seeds the policy's random choices
    (the naive strategy's, the exploration shots'); ``strict`` makes every resilience boundary
    raise instead of falling back (tests: a swallowed bug fails them); ``reconnect_budget_s``
    the most time all reconnects of the round may take together (None: no bound);
    ``launch_model`` the launch model's name (:data:`game.launch.MODEL_NAMES`), None = pick it
    for the game being played (:mod:`agent.launch_model`); ``think_seconds`` /
    ``think_workers`` the physics policy's think budget per shot and its rollout processes
    (:class:`strategy.physics.think.ThinkConfig`: the budget is turned into counted rollouts);
    ``ground_truth`` whether the full policy rebuilds each scene from the server's ground truth
    (MIDs 61–64): "on", "off" (vision only) or "auto" (the Science Birds dialect: on; else one
    short probe after the first configure decides, :data:`PROBE_S` seconds at most);
    ``physics`` False keeps the full policy on its rules (no simulated world at all).
    """

    team_id: int = 28_888
    levels: tuple[int, ...] | None = None
    order: str = "gain"
    max_attempts: int = 3
    time_limit_min: float | None = None
    plan_budget_s: float = 1.0
    deep_budget_s: float = 5.0
    min_plan_budget_s: float = 0.2
    sling_retries: int = 2
    max_shots_per_attempt: int = 12
    max_drops_per_level: int = 3
    max_errors: int = 5
    settle_timeout_s: float = 25.0
    settle_poll_s: float = 0.2
    settle_diff: float = 0.5
    load_timeout_s: float = 30.0
    zoom_out_on_load: bool = True
    region_check: bool = True
    seed: int = 0
    strict: bool = False
    backoff: Backoff = field(default_factory=Backoff)
    reconnect_budget_s: float | None = 180.0
    launch_model: str | None = None
    think_seconds: float = 10.0
    think_workers: int = 1
    ground_truth: str = "auto"
    physics: bool = True

    def __post_init__(self) -> None:
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {self.max_attempts}")
        if self.plan_budget_s <= 0:
            raise ValueError(f"plan_budget_s must be > 0, got {self.plan_budget_s}")
        if self.time_limit_min is not None and self.time_limit_min < 0:
            raise ValueError(f"time_limit_min must be >= 0, got {self.time_limit_min}")
        if self.reconnect_budget_s is not None and not self.reconnect_budget_s >= 0:
            raise ValueError(f"reconnect_budget_s must be >= 0 s, got {self.reconnect_budget_s}")
        if self.launch_model is not None and self.launch_model not in MODEL_NAMES:
            raise ValueError(f"launch_model must be one of {', '.join(MODEL_NAMES)} (or None: "
                             f"pick it for the game), got {self.launch_model!r}")
        if not self.think_seconds > 0 or self.think_workers < 1:
            raise ValueError(f"think_seconds must be > 0 and think_workers >= 1, got "
                             f"{self.think_seconds}, {self.think_workers}")
        if self.ground_truth not in GROUND_TRUTH_MODES:
            raise ValueError(f"ground_truth must be one of {', '.join(GROUND_TRUTH_MODES)}, got "
                             f"{self.ground_truth!r}")
        if self.max_shots_per_attempt < 1:
            raise ValueError(
                f"max_shots_per_attempt must be >= 1, got {self.max_shots_per_attempt}"
            )


#: What ``cornershot play`` exits with, and when.
EXIT_CODES: dict[int, str] = {
    0: "the round was played: done, the time limit, or the server ended it",
    1: "the round failed: the connection was lost for good, the team rejected, too many "
       "errors, or nothing could be played (every level abandoned before a shot)",
    2: "bad input: an option, or the records folder is in use by another run",
    3: "the records could not be written (a full disk): the round stopped",
    130: "interrupted (Ctrl-C); records and summary saved",
    143: "terminated (SIGTERM); records and summary saved",
}


@dataclass
class RoundResult:
    """How the round went: per-level statistics, why it stopped, the exit code
    (:data:`EXIT_CODES`), and the launch model it ended with (``launch_model``:
    :meth:`agent.launch_model.ModelKeeper.summary`)."""

    levels: list[dict[str, Any]]
    stop_reason: str
    exit_code: int
    decision_s: list[float]
    seconds: float
    records: list[ShotRecord]
    launch_model: dict[str, Any] = field(default_factory=dict)

    @property
    def levels_won(self) -> int:
        return sum(1 for lv in self.levels if lv["won"])

    @property
    def total_score(self) -> int:
        return sum(int(lv["score"]) for lv in self.levels)

    def to_json(self) -> dict[str, Any]:
        """The last line of ``cornershot play --json``."""
        return {
            "levels_won": self.levels_won,
            "total_score": self.total_score,
            "levels": self.levels,
        }
