"""The playing loop: connect, configure, then level after level — see, decide, shoot, settle.

:class:`Agent` drives a duck-typed client (the methods of ``protocol.client.AgentClient``) with
a ``decide(scene, budget_s) -> plan`` function (:class:`strategy.decider.Decider`) and a
``see(image) -> Scene`` function (``vision.pipeline.analyse``); which plan to shoot on a scene
(and what the scene memory adds) is :class:`strategy.choice.ShotChooser`'s business. It never
dies mid-round:

- vision finds no sling → zoom out and look again (``sling_retries`` times), then reuse the
  last sling seen, else give the level up for this pass;
- the decide function fails → the default shot (the Decider itself falls back to naive first);
- the connection drops (``ConnectionLost``, a timeout, a garbled reply, an ``OSError``) →
  reconnect with backoff, configure again and resume the level (the attempt is replayed);
- the termination byte (``ServerTerminated``) → save everything and stop with exit code 0.

Every such event is one log line (``logging`` at WARNING/INFO) and one line of
``OUT/events.jsonl``. Level choice and time budgets come from :class:`agent.levels.LevelChooser`.
Coordinates are screen pixels, y down.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from agent.levels import LevelChooser, LevelStats, select_levels
from agent.reconnect import Backoff, ReconnectFailed, reconnect
from agent.records import ShotLog, ShotRecord, summarise_scene
from protocol.errors import ConnectionLost, ProtocolError, ServerTerminated
from protocol.gamestate import GameState
from strategy.choice import ShotChooser
from strategy.decider import fit_region, sling_box
from strategy.memory import ShotMemory

log = logging.getLogger(__name__)

#: errors after which the connection is presumed unusable (the stream may be out of step)
CONNECTION_ERRORS: tuple[type[BaseException], ...] = (ProtocolError, OSError)


@dataclass(frozen=True)
class PlayConfig:
    """Everything that shapes a round; times in seconds unless the name says ``_min``.

    ``levels`` ``None`` = all the server's levels; ``order`` the level order ("gain" or
    "naive", see :mod:`agent.levels`); ``time_limit_min`` our own cap on the round (the
    server's limit from configure applies as well; ``None``/0 = none); ``plan_budget_s`` the
    most the planner may think per shot (less when the level's time budget runs short);
    ``max_shots_per_attempt`` restarts a level whose shots never end it; ``settle_*`` the
    polling after a shot (the scene is still when two screenshots, ``settle_poll_s`` apart,
    differ by at most ``settle_diff`` grey levels on average); ``region_check`` shortens drags
    whose release point the 2014 server would silently refuse (x > 600 or y < 100).
    """

    team_id: int = 28_888
    levels: tuple[int, ...] | None = None
    order: str = "gain"
    max_attempts: int = 3
    time_limit_min: float | None = None
    time_margin_s: float = 5.0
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
    backoff: Backoff = field(default_factory=Backoff)

    def __post_init__(self) -> None:
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {self.max_attempts}")
        if self.plan_budget_s <= 0:
            raise ValueError(f"plan_budget_s must be > 0, got {self.plan_budget_s}")
        if self.time_limit_min is not None and self.time_limit_min < 0:
            raise ValueError(f"time_limit_min must be >= 0, got {self.time_limit_min}")
        if self.max_shots_per_attempt < 1:
            raise ValueError(
                f"max_shots_per_attempt must be >= 1, got {self.max_shots_per_attempt}"
            )


@dataclass
class RoundResult:
    """How the round went: per-level statistics, why it stopped, the exit code."""

    levels: list[dict[str, Any]]
    stop_reason: str
    exit_code: int
    decision_s: list[float]
    seconds: float
    records: list[ShotRecord]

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


class _Blind:
    """A scene stand-in when vision itself failed: no sling, and why."""

    def __init__(self, width: int, height: int, reason: str) -> None:
        self.width, self.height, self.reason = width, height, reason
        self.sling = None
        self.pigs = self.birds = self.blocks = self.tnt = self.hills = ()
        self.bird_on_sling = None
        self.representation = None


class _AttemptOver(Exception):
    """Internal: the attempt ended without a WON/LOST state (skip, budget, stuck)."""


def _still(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether two screenshots show a still scene (same shape, mean |a − b| ≤ tol)."""
    if a.shape != b.shape:
        return False
    step = 4  # every 4th pixel each way: movement is never that fine
    da = a[::step, ::step].astype(np.int16)
    db = b[::step, ::step].astype(np.int16)
    return float(np.abs(da - db).mean()) <= tol


class Agent:
    """Plays one round on ``client``; see the module docstring. Call :meth:`play` once.

    ``see`` defaults to ``vision.pipeline.analyse`` and ``draw`` (the overlay for each shot) to
    ``agent.overlay_draw.draw_overlay``, both imported on first use. ``shot_log`` (a
    :class:`~agent.records.ShotLog`) receives records, images and events; without it records
    are only kept in memory. ``on_level`` is called with the level's
    :class:`~agent.levels.LevelStats` whenever an attempt ends (a progress bar hooks in
    there). ``clock`` and ``sleep`` are injectable so tests need no real time.
    """

    def __init__(
        self,
        client: Any,
        decide: Callable[[Any, float], Any],
        *,
        see: Callable[[np.ndarray], Any] | None = None,
        config: PlayConfig | None = None,
        shot_log: ShotLog | None = None,
        draw: Callable[..., np.ndarray] | None = None,
        on_level: Callable[[LevelStats], None] | None = None,
        memory: ShotMemory | None = None,
        explore: Callable[[Any, float], Any] | None = None,
        fan: Callable[[Any, float], list[Any]] | None = None,
        arcs: Callable[[Any, float], list[Any]] | None = None,
        sweep: Callable[[Any, float], list[Any]] | None = None,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.client = client
        self.decide = decide
        self._see = see
        self.config = config or PlayConfig()
        self.shot_log = shot_log
        self._draw = draw
        self.on_level = on_level
        self.shots = ShotChooser(
            decide,
            memory=memory,
            ideas=(("arc", arcs), ("fan", fan), ("sweep", sweep)),
            explore=explore,
            deep_budget_s=self.config.deep_budget_s,
            deep_allowed=self._deep_allowed,
            event=self._event,
        )
        self.clock = clock
        self.sleep = sleep
        self.chooser: LevelChooser | None = None
        self.records: list[ShotRecord] = []
        self.decision_s: list[float] = []
        self.n_levels = 0
        self._deadline: float | None = None
        self._start = 0.0
        self._loaded: int | None = None  # level shown now, None after (re)connecting
        self._last_level: int | None = None
        self._last_state: GameState = GameState.UNKNOWN
        self._last_sling: Any = None
        self._pending: np.ndarray | None = None  # a settled screenshot to reuse
        self._drops: dict[int, int] = {}
        self._bugs = 0
        self._shot_score = 0
        self._restored = 0

    # --- events ---------------------------------------------------------------------------
    def _event(
        self, name: str, message: str, severity: int = logging.WARNING, **fields: Any
    ) -> None:
        """One clear log line and one events.jsonl line."""
        log.log(severity, "%s", message)
        if self.shot_log is not None:
            try:
                self.shot_log.event(name, message=message, **fields)
            except OSError as exc:
                log.error("could not write the event log: %s", exc)

    # --- the round ------------------------------------------------------------------------
    def play(self) -> RoundResult:
        self._start = self.clock()
        stop_reason, code = "done", 0
        try:
            self._connect_first()
            while True:
                try:
                    left = self._time_left()
                    level = None if left is not None and left <= 0 else self._choose_level()
                    if level is None:
                        left = self._time_left()
                        if left is not None and left <= 0:
                            stop_reason = "time limit"
                            self._event("time_up", "the round's time is up; stopping",
                                        logging.INFO)
                        break
                    self._play_attempt(level)
                except ServerTerminated:
                    raise
                except CONNECTION_ERRORS as exc:
                    self._on_drop(exc)
                except (ReconnectFailed, _Fatal):
                    raise
                except Exception as exc:  # a bug must cost one level, never the round
                    self._on_bug(exc)
        except ServerTerminated as exc:
            stop_reason = "terminated"
            self._event(
                "terminated",
                f"server sent the termination byte ({exc}); records saved, stopping",
                logging.WARNING,
            )
        except ReconnectFailed as exc:
            stop_reason, code = "connection lost", 1
            self._event("gave_up", f"giving up: {exc}", logging.ERROR)
        except _Fatal as exc:
            stop_reason, code = exc.reason, 1
            self._event(exc.reason, str(exc), logging.ERROR)
        except KeyboardInterrupt:
            stop_reason, code = "interrupted", 130
            self._event("interrupted", "interrupted; records saved", logging.WARNING)
        finally:
            try:
                self.client.close()
            except Exception as exc:  # closing a dead socket must not hide the result
                log.debug("close failed: %s", exc)
        result = self._result(stop_reason, code)
        self._save_summary(result)
        return result

    def _result(self, stop_reason: str, code: int) -> RoundResult:
        levels = [] if self.chooser is None else [
            self.chooser.stats[lv].summary() for lv in self.chooser.levels
        ]
        return RoundResult(
            levels=levels,
            stop_reason=stop_reason,
            exit_code=code,
            decision_s=list(self.decision_s),
            seconds=self.clock() - self._start,
            records=list(self.records),
        )

    def _save_summary(self, result: RoundResult) -> None:
        if self.shot_log is None:
            return
        path = self.shot_log.folder / "summary.json"
        try:
            path.write_text(
                json.dumps({**result.to_json(), "stop_reason": result.stop_reason}, indent=1)
                + "\n",
                encoding="utf-8",
            )
        except OSError as exc:
            log.error("could not write %s: %s", path, exc)

    # --- connection -----------------------------------------------------------------------
    def _configure(self) -> None:
        round_id, limit_min, n_levels = self.client.configure(self.config.team_id)
        if round_id == 0:
            raise _Fatal(f"the server rejected team {self.config.team_id} (round 0)")
        if n_levels <= 0:
            n_levels = max(self.config.levels or (0,))
        if n_levels <= 0:
            raise _Fatal("the server reports 0 levels and --levels names none")
        self.n_levels = n_levels
        if self.chooser is None:
            levels = select_levels(self.config.levels, n_levels)
            if not levels:
                raise _Fatal(f"none of the requested levels exist (the server has {n_levels})")
            self.chooser = LevelChooser(
                levels, max_attempts=self.config.max_attempts, order=self.config.order
            )
            if self.shot_log is not None:
                self._restored = self.chooser.restore(self.shot_log.records())
                if self._restored:
                    won = [lv for lv in levels if self.chooser.stats[lv].won]
                    self._event(
                        "resumed",
                        f"resumed from {self._restored} logged shots; levels won: {won or 'none'}",
                        logging.INFO,
                        shots=self._restored,
                        won=won,
                    )
            self._set_deadline(limit_min)
            log.info(
                "configured: round %d, time limit %s min, %d levels; playing %s",
                round_id, limit_min, n_levels, list(levels),
            )

    def _set_deadline(self, server_limit_min: int) -> None:
        limits = [m for m in (server_limit_min, self.config.time_limit_min) if m]
        if limits:
            self._deadline = self._start + 60.0 * min(limits) - self.config.time_margin_s

    def _connect_first(self) -> None:
        try:
            self.client.connect()
            self._configure()
        except ServerTerminated:
            raise
        except CONNECTION_ERRORS as exc:
            self._event("connect_failed", f"could not connect ({exc}); retrying with backoff")
            self._reconnect()

    def _reconnect(self) -> None:
        attempt = reconnect(
            self.client,
            self.config.backoff,
            sleep=self.sleep,
            retry_on=CONNECTION_ERRORS,
            after_connect=self._configure,
        )
        self._loaded = None
        self._pending = None
        self._event("reconnected", f"reconnected on attempt {attempt}", logging.INFO,
                    attempt=attempt)

    def _on_drop(self, exc: BaseException) -> None:
        level = self._last_level
        kind = type(exc).__name__
        self._event(
            "connection_lost",
            f"connection lost during level {level} ({kind}: {exc}); reconnecting with backoff",
            level=level,
            error=kind,
        )
        if level is not None and self.chooser is not None and level in self.chooser.stats:
            self._drops[level] = self._drops.get(level, 0) + 1
            if self._drops[level] >= self.config.max_drops_per_level:
                self.chooser.record_abandon(level)
                self._event(
                    "level_abandoned",
                    f"level {level}: the connection dropped {self._drops[level]} times; moving on",
                    level=level,
                )
                self._emit_level(level)
        self._reconnect()

    def _on_bug(self, exc: Exception) -> None:
        level = self._last_level
        self._bugs += 1
        log.debug("unexpected error during level %s", level, exc_info=exc)
        self._event(
            "error",
            f"unexpected {type(exc).__name__} during level {level}: {exc}; leaving the level",
            logging.ERROR,
            level=level,
            error=type(exc).__name__,
        )
        if self._bugs >= self.config.max_errors:
            raise _Fatal(f"{self._bugs} unexpected errors; stopping", "errors") from exc
        if level is not None and self.chooser is not None and level in self.chooser.stats:
            self.chooser.record_abandon(level)
            self._emit_level(level)
        self._loaded = None  # load the next level afresh
        self._pending = None

    # --- time -----------------------------------------------------------------------------
    def _time_left(self) -> float | None:
        if self._deadline is None:
            return None
        return self._deadline - self.clock()

    def _choose_level(self) -> int | None:
        assert self.chooser is not None
        left = self._time_left()
        best = None
        if left is not None and not self.chooser.open_levels():
            best = self.client.get_best_scores()  # only revisits need it
        return self.chooser.next_level(self._last_level, left, best)

    def _plan_budget(self, level_budget_left: float | None) -> float:
        cfg = self.config
        if level_budget_left is None:
            return cfg.plan_budget_s
        share = level_budget_left / 3.0  # about three birds to go
        return max(cfg.min_plan_budget_s, min(cfg.plan_budget_s, share))

    # --- one attempt ----------------------------------------------------------------------
    def _load(self, level: int) -> bool:
        if self._loaded == level and self._last_state in (GameState.WON, GameState.LOST):
            ok = self.client.restart_level()
            how = "restart"
        else:
            ok = self.client.load_level(level)
            how = "load"
        if not ok and how == "restart":
            ok = self.client.load_level(level)
        if not ok:
            return False
        self._loaded = level
        self._pending = None
        if self.config.zoom_out_on_load:
            self.client.fully_zoom_out()
        return True

    def _play_attempt(self, level: int) -> None:
        assert self.chooser is not None
        stats = self.chooser.stats[level]
        self._last_level = level
        if not self._load(level):
            self.chooser.mark_unavailable(level)
            self._event("load_refused", f"the server would not load level {level}; skipping it",
                        level=level)
            self._emit_level(level)
            return
        attempt = stats.attempts + 1
        t0 = self.clock()
        budget = self.chooser.level_budget_s(self._time_left())
        shot_in_attempt = 0
        reloaded = False
        while True:
            state = self._wait_playing(level)
            self._last_state = state
            if state in (GameState.WON, GameState.LOST) and shot_in_attempt == 0:
                # an end screen before our first shot is the previous level's, not a result
                if not reloaded:
                    self._event("stale_state", f"level {level} shows {state.name} before any "
                                "shot; loading it again", level=level)
                    reloaded = True
                    self.client.load_level(level)
                    self._pending = None
                    continue
                self._event("stale_state", f"level {level} still shows {state.name} after "
                            "reloading; giving it up for now", level=level)
                state = GameState.UNKNOWN  # give the level up below, count nothing
            elif state in (GameState.WON, GameState.LOST):
                self._finish(level, state, self.clock() - t0)
                return
            spent = self.clock() - t0
            try:
                if state != GameState.PLAYING:
                    raise _AttemptOver(f"level {level} shows {state.name}, not PLAYING")
                if budget is not None and spent > budget and len(self.chooser.open_levels()) > 1:
                    raise _AttemptOver(
                        f"level {level}: its time budget of {budget:.0f} s is spent; moving on"
                    )
                left = self._time_left()
                if left is not None and left <= 0:
                    raise _AttemptOver(f"level {level}: the round's time is up")
                if shot_in_attempt >= self.config.max_shots_per_attempt:
                    raise _AttemptOver(
                        f"level {level}: {shot_in_attempt} shots and still PLAYING; moving on"
                    )
                seen = self._observe(level)
            except _AttemptOver as exc:
                self.chooser.record_abandon(level, self.clock() - t0)
                self._event("level_abandoned", str(exc), level=level)
                self._emit_level(level)
                return
            image, scene, vision_s, fallbacks = seen
            shot_in_attempt += 1
            plan_budget = self._plan_budget(None if budget is None else budget - spent)
            state_after = self._shoot(
                level, attempt, shot_in_attempt, image, scene, vision_s, fallbacks, plan_budget
            )
            self._last_state = state_after
            if state_after in (GameState.WON, GameState.LOST):
                self._finish(level, state_after, self.clock() - t0, self._shot_score)
                return

    def _finish(
        self, level: int, state: GameState, seconds: float, score: int | None = None
    ) -> None:
        """Book a WON/LOST attempt; ``score`` as read after the last shot (None: read it)."""
        assert self.chooser is not None
        won = state == GameState.WON
        if score is None:
            score = self._my_score(level) if won else 0
        score = max(score, self.chooser.stats[level].score)
        self.chooser.record_outcome(level, won=won, score=score, seconds=seconds)
        log.info("level %d %s (score %d)", level, "won" if won else "lost", score)
        self._emit_level(level)

    def _emit_level(self, level: int) -> None:
        if self.on_level is not None and self.chooser is not None:
            self.on_level(self.chooser.stats[level])

    def _my_score(self, level: int) -> int:
        """The server's best score of ours on ``level``; 0 when it cannot say."""
        try:
            scores = self.client.get_my_score()
        except CONNECTION_ERRORS:
            raise
        except Exception as exc:  # a score is a nicety: never lose a won level for it
            self._event("score_failed", f"getMyScore failed ({type(exc).__name__}: {exc})",
                        level=level)
            return 0
        if 0 < level <= len(scores):
            return int(scores[level - 1])
        return 0

    def _wait_playing(self, level: int) -> GameState:
        """Poll the state until PLAYING, WON or LOST (reloading from a menu); give up after
        ``load_timeout_s`` and return what is shown."""
        deadline = self.clock() + self.config.load_timeout_s
        reloaded = False
        while True:
            state = GameState(self.client.get_game_state())
            if state in (GameState.PLAYING, GameState.WON, GameState.LOST):
                return state
            if state in (GameState.MAIN_MENU, GameState.EPISODE_MENU, GameState.LEVEL_SELECTION):
                if not reloaded:
                    self._event(
                        "menu", f"{state.name} shown during level {level}; loading it again",
                        level=level,
                    )
                    self.client.load_level(level)
                    self._pending = None
                    reloaded = True
            if self.clock() >= deadline:
                return state
            self.sleep(self.config.settle_poll_s)

    def _look(self) -> tuple[np.ndarray, Any, float]:
        """One screenshot (a settled one if we have it) and what vision makes of it."""
        image = self._pending if self._pending is not None else self.client.do_screenshot()
        self._pending = None
        t = self.clock()
        scene = self._safe_see(image)
        return image, scene, self.clock() - t

    def _safe_see(self, image: np.ndarray) -> Any:
        h, w = (image.shape[:2] if isinstance(image, np.ndarray) and image.ndim >= 2 else (0, 0))
        if self._see is None:
            from vision.pipeline import analyse

            self._see = analyse
        try:
            return self._see(image)
        except Exception as exc:  # vision must never end the round
            return _Blind(w, h, f"vision failed: {type(exc).__name__}: {exc}")

    def _observe(self, level: int) -> tuple[np.ndarray, Any, float, list[str]]:
        """A screenshot with a sling in it: zoom out and retry, then reuse the last sling."""
        fallbacks: list[str] = []
        image, scene, vision_s = self._look()
        tries = 0
        while sling_box(scene) is None and tries < self.config.sling_retries:
            tries += 1
            why = getattr(scene, "reason", "") or "no sling"
            self._event(
                "no_sling",
                f"level {level}: no sling ({why}); zooming out and looking again "
                f"({tries}/{self.config.sling_retries})",
                level=level,
                reason=why,
            )
            fallbacks.append(f"no sling ({why}): zoom out")
            self.client.fully_zoom_out()
            state = GameState(self.client.get_game_state())
            if state != GameState.PLAYING:
                raise _AttemptOver(f"level {level}: no sling and the game shows {state.name}")
            image, scene, vision_s = self._look()
        if sling_box(scene) is None:
            why = getattr(scene, "reason", "") or "no sling"
            if self._last_sling is None:
                raise _AttemptOver(f"level {level}: still no sling ({why}); skipping the level")
            try:
                scene = replace(scene, sling=self._last_sling, reason="")
            except TypeError:  # not a dataclass scene: a minimal stand-in with the old sling
                blind = _Blind(getattr(scene, "width", 0), getattr(scene, "height", 0), "")
                blind.sling = self._last_sling
                blind.pigs = tuple(getattr(scene, "pigs", ()) or ())
                scene = blind
            self._event("reused_sling", f"level {level}: still no sling ({why}); "
                        f"shooting from the last sling seen {sling_box(scene)}", level=level)
            fallbacks.append("reused last sling")
        else:
            self._last_sling = scene.sling
        return image, scene, vision_s, fallbacks

    def _shoot(
        self,
        level: int,
        attempt: int,
        shot_in_attempt: int,
        image: np.ndarray,
        scene: Any,
        vision_s: float,
        fallbacks: list[str],
        plan_budget: float,
    ) -> GameState:
        t = self.clock()
        chosen = self.shots.choose(level, attempt, scene, plan_budget, fallbacks)
        plan, choice = chosen.plan, chosen.choice
        decision_s = self.clock() - t
        if str(getattr(plan, "reason", "")).startswith("fallback:"):
            self._event("fallback", f"level {level}: {plan.reason}", logging.INFO, level=level)
        plan = self._fit_region(level, scene, plan)
        fx, fy = (int(v) for v in plan.focus)
        record = functools.partial(
            self._record, level, attempt, shot_in_attempt, image, scene, plan, vision_s,
            decision_s, fallbacks=fallbacks, choice=choice,
        )
        self.decision_s.append(vision_s + decision_s)
        accepted = False
        try:
            accepted = bool(self.client.shoot(
                fx, fy, int(plan.dx), int(plan.dy), 0, int(plan.tap_ms), fast=False
            ))
            state_after = self._settle(level)
            assert self.chooser is not None
            score = self.chooser.stats[level].score
            if state_after == GameState.WON:
                score = max(score, self._my_score(level))
        except ServerTerminated:
            # the shot may have been made: log it before the round ends (the log is complete)
            record(accepted, "TERMINATED", self.chooser.stats[level].score)
            raise
        except CONNECTION_ERRORS:
            record(accepted, "CONNECTION_LOST", self.chooser.stats[level].score)
            raise
        except Exception:
            record(accepted, "ERROR", self.chooser.stats[level].score)
            raise
        record(accepted, state_after.name, score)
        self._shot_score = score
        self.shots.booked(chosen, state_after)
        return state_after

    def _fit_region(self, level: int, scene: Any, plan: Any) -> Any:
        """The plan with its drag shortened, if need be, to pass the 2014 server's region
        check (see :func:`strategy.decider.fit_region`); the same plan otherwise."""
        if not self.config.region_check:
            return plan
        fx, fy = (int(v) for v in plan.focus)
        box = sling_box(scene)
        ref = None if box is None else (box[0] + 0.5 * box[2], box[1] + 0.65 * box[2])
        dx, dy = fit_region(fx, fy, int(plan.dx), int(plan.dy), ref)
        if (dx, dy) == (int(plan.dx), int(plan.dy)):
            return plan
        try:
            fitted = replace(plan, dx=dx, dy=dy, release=(fx + dx, fy + dy))
        except (TypeError, ValueError) as exc:
            log.debug("cannot shorten the drag of %r: %s", plan, exc)
            return plan
        self._event(
            "drag_shortened",
            f"level {level}: release {tuple(plan.release)} fails the server's region check "
            f"(x <= 600, y >= 100); same direction, shorter drag: {(fx + dx, fy + dy)}",
            logging.INFO, level=level,
        )
        return fitted

    def _deep_allowed(self, deep_budget: float) -> bool:
        left = self._time_left()
        return left is None or left > 4 * deep_budget

    def _settle(self, level: int) -> GameState:
        """Poll after a shot until WON/LOST or two screenshots agree; keep the last one."""
        deadline = self.clock() + self.config.settle_timeout_s
        prev: np.ndarray | None = None
        while True:
            state = GameState(self.client.get_game_state())
            if state in (GameState.WON, GameState.LOST):
                return state
            if state == GameState.PLAYING:
                image = self.client.do_screenshot()
                if prev is not None and _still(prev, image, self.config.settle_diff):
                    self._pending = image
                    return state
                prev = image
            if self.clock() >= deadline:
                self._event("unsettled", f"level {level}: the scene did not settle in "
                            f"{self.config.settle_timeout_s:.0f} s; going on", level=level)
                self._pending = None
                return state
            self.sleep(self.config.settle_poll_s)

    def _record(
        self,
        level: int,
        attempt: int,
        shot_in_attempt: int,
        image: np.ndarray,
        scene: Any,
        plan: Any,
        vision_s: float,
        decision_s: float,
        accepted: bool,
        state_after: str,
        score: int,
        *,
        fallbacks: list[str],
        choice: str = "quick",
    ) -> None:
        assert self.chooser is not None
        method = str(getattr(plan, "method", "?"))
        self.chooser.record_shot(level, method, vision_s + decision_s)
        number = (self.shot_log.next_shot_number() if self.shot_log is not None
                  else len(self.records) + 1)
        screenshot = overlay = None
        interval = getattr(plan, "interval_deg", None)
        target = getattr(plan, "target", None)
        release = getattr(plan, "release", None)
        launch = getattr(plan, "launch_angle_deg", None)
        record = ShotRecord(
            shot=number,
            level=level,
            attempt=attempt,
            shot_in_attempt=shot_in_attempt,
            scene=summarise_scene(scene),
            method=method,
            target=None if target is None else (float(target[0]), float(target[1])),
            target_kind=getattr(plan, "target_kind", None),
            interval_deg=None if interval is None else (float(interval[0]), float(interval[1])),
            launch_angle_deg=None if launch is None or not math.isfinite(launch) else float(launch),
            focus=(int(plan.focus[0]), int(plan.focus[1])),
            release=None if release is None else (int(release[0]), int(release[1])),
            dx=int(plan.dx),
            dy=int(plan.dy),
            tap_ms=int(plan.tap_ms),
            reason=str(getattr(plan, "reason", "")),
            vision_s=round(vision_s, 4),
            decision_s=round(decision_s, 4),
            accepted=accepted,
            state_after=state_after,
            score=int(score),
            fallbacks=tuple(fallbacks),
            choice=choice,
        )
        if self.shot_log is not None and self.shot_log.save_images:
            screenshot = self.shot_log.save_png(
                image, self.shot_log.image_path(number, level, "screen")
            )
            drawn = self._overlay(image, scene, plan, record)
            if drawn is not None:
                overlay = self.shot_log.save_png(
                    drawn, self.shot_log.image_path(number, level, "overlay")
                )
            record = replace(record, screenshot=screenshot, overlay=overlay)
        self.records.append(record)
        if self.shot_log is not None:
            try:
                self.shot_log.append(record)
            except OSError as exc:
                log.error("could not append to the shot log: %s", exc)
        log.info(
            "level %d shot %d: %s %s → %s", level, shot_in_attempt, method,
            record.interval_deg or "", state_after,
        )

    def _overlay(self, image: np.ndarray, scene: Any, plan: Any, record: ShotRecord):
        try:
            if self._draw is None:
                from agent.overlay_draw import draw_overlay

                self._draw = draw_overlay
            return self._draw(image, scene, plan, label=_label(record))
        except Exception as exc:  # an overlay is a convenience: never stop for one
            log.warning("overlay for shot %d failed: %s", record.shot, exc)
            return None


def _label(record: ShotRecord) -> str:
    iv = "" if record.interval_deg is None else (
        f" [{record.interval_deg[0]:.1f}°, {record.interval_deg[1]:.1f}°]"
    )
    return (
        f"level {record.level} attempt {record.attempt} shot {record.shot_in_attempt}: "
        f"{record.method}{iv} tap {record.tap_ms} ms -> {record.state_after} "
        f"(think {record.vision_s + record.decision_s:.2f} s)"
    )


class _Fatal(Exception):
    """The round cannot go on: configure refused (round 0), no requested level exists, or
    too many unexpected errors. ``reason`` is the stop reason."""

    def __init__(self, message: str, reason: str = "rejected") -> None:
        super().__init__(message)
        self.reason = reason


__all__ = ["Agent", "PlayConfig", "RoundResult", "CONNECTION_ERRORS", "ConnectionLost"]
