"""The playing loop: connect, configure, then level after level — see, decide, shoot, settle.

:class:`Agent` plays one round. Each part has its own module: the connection
(:mod:`agent.connection`: connect, configure, reconnect with backoff), what the game shows
(:mod:`agent.observe`: screenshots through vision, sling retries, settling), the decision (one
:class:`strategy.policy.Policy`), the records (:mod:`agent.records`) and which level next
(:mod:`agent.levels`). Here is only the order of things, and what ends what:

- a shot: observe → ``policy.choose`` → shorten the drag if the server would refuse it
  (:mod:`agent.drag`) → shoot → settle → record → ``policy.booked``. Vision, the policy and
  the overlay run inside the resilience boundary (:mod:`agent.guard`): a bug costs that shot a
  logged fallback (strict mode: it is raised);
- an attempt ends WON or LOST, or is over (no sling, its time budget spent, too many shots);
  a bug in the loop itself costs the level (at most ``max_errors`` times);
- the connection drops (``ConnectionLost``, a timeout, a garbled reply, an ``OSError``) →
  reconnect with backoff, configure again and replay the level;
- the termination byte (``ServerTerminated``) → save everything and stop with exit code 0.

Every such event is one log line and one line of ``OUT/events.jsonl``. Screen pixels, y down.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from agent.config import PlayConfig, RoundResult
from agent.connection import (
    CONNECTION_ERRORS,
    Connection,
    GameClient,
    ReconnectFailed,
    Rejected,
    RoundInfo,
)
from agent.drag import fitted
from agent.guard import Guard
from agent.levels import LevelChooser, LevelStats, select_levels
from agent.observe import AttemptOver, Observation, Observer, See
from agent.overlay_draw import draw_overlay
from agent.records import EventLog, ShotLog, ShotRecord
from game.plan import ShotPlan
from game.scene import Scene
from protocol.errors import ServerTerminated
from protocol.gamestate import GameState
from strategy.fallbacks import fallback_plan
from strategy.policy import Decision, Policy

log = logging.getLogger(__name__)

Draw = Callable[[np.ndarray, Scene, ShotPlan, str], np.ndarray]


class _Stop(Exception):
    """The round cannot go on: no requested level exists, or too many unexpected errors.
    ``reason`` is the stop reason."""

    def __init__(self, message: str, reason: str) -> None:
        super().__init__(message)
        self.reason = reason


class Agent:
    """Plays one round on ``client`` with ``policy``; see the module docstring. Call
    :meth:`play` once.

    ``see`` is vision (default ``vision.pipeline.analyse``), ``draw`` the overlay of each shot
    (default :func:`agent.overlay_draw.draw_overlay`). ``shot_log`` receives records, images
    and events; without it records are only kept in memory. ``on_level`` is called with the
    level's :class:`~agent.levels.LevelStats` whenever an attempt ends (a progress bar hooks in
    there). ``clock`` and ``sleep`` are injectable so tests need no real time.
    """

    def __init__(
        self,
        client: GameClient,
        policy: Policy,
        *,
        see: See | None = None,
        config: PlayConfig | None = None,
        shot_log: ShotLog | None = None,
        draw: Draw | None = None,
        on_level: Callable[[LevelStats], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.config = config or PlayConfig()
        self.policy = policy
        self.shot_log = shot_log
        self.events = EventLog(shot_log)
        self.guard = Guard(self.events, strict=self.config.strict)
        self.client = client
        self.connection = Connection(client, self.config.team_id, self.config.backoff,
                                     self.events, sleep)
        self.observer = Observer(client, self.config, self.events, self.guard, see=see,
                                 clock=clock, sleep=sleep)
        self.draw: Draw = draw or draw_overlay
        self.on_level = on_level
        self.clock = clock
        self.chooser: LevelChooser | None = None
        self.records: list[ShotRecord] = []
        self.decision_s: list[float] = []
        self._deadline: float | None = None
        self._start = 0.0
        self._loaded: int | None = None  # level shown now, None after (re)connecting
        self._last_level: int | None = None
        self._last_state: GameState = GameState.UNKNOWN
        self._drops: dict[int, int] = {}
        self._bugs = 0
        self._shot_score = 0

    # --- the round ------------------------------------------------------------------------
    def play(self) -> RoundResult:
        self._start = self.clock()
        stop_reason, code = "done", 0
        try:
            self._start_round(self.connection.open())
            stop_reason = self._levels()
        except ServerTerminated as exc:
            stop_reason = "terminated"
            self.events("terminated",
                        f"server sent the termination byte ({exc}); records saved, stopping")
        except ReconnectFailed as exc:
            stop_reason, code = "connection lost", 1
            self.events("gave_up", f"giving up: {exc}", logging.ERROR)
        except Rejected as exc:
            stop_reason, code = "rejected", 1
            self.events("rejected", str(exc), logging.ERROR)
        except _Stop as exc:
            stop_reason, code = exc.reason, 1
            self.events(exc.reason, str(exc), logging.ERROR)
        except KeyboardInterrupt:
            stop_reason, code = "interrupted", 130
            self.events("interrupted", "interrupted; records saved")
        finally:
            self.connection.close()
        result = self._result(stop_reason, code)
        if self.shot_log is not None:
            self.shot_log.write_summary({**result.to_json(), "stop_reason": result.stop_reason})
        return result

    def _levels(self) -> str:
        """Attempt after attempt until no level is left or the time is up; the stop reason."""
        while True:
            left = self._time_left()
            level = None if left is not None and left <= 0 else self._choose_level()
            if level is None:
                left = self._time_left()
                if left is not None and left <= 0:
                    self.events("time_up", "the round's time is up; stopping", logging.INFO)
                    return "time limit"
                return "done"
            try:
                self._play_attempt(level)
            except ServerTerminated:
                raise
            except CONNECTION_ERRORS as exc:
                self._on_drop(exc)
            except Exception as exc:  # the round's boundary: a bug costs one level, not the round
                if self.config.strict:
                    raise
                self._on_bug(exc)

    def _result(self, stop_reason: str, code: int) -> RoundResult:
        levels = [] if self.chooser is None else [
            self.chooser.stats[lv].summary() for lv in self.chooser.levels
        ]
        return RoundResult(levels=levels, stop_reason=stop_reason, exit_code=code,
                           decision_s=list(self.decision_s), seconds=self.clock() - self._start,
                           records=list(self.records))

    def _start_round(self, info: RoundInfo) -> None:
        """After the first configure: the levels to play, what an earlier run already did
        (the records folder), the round's deadline."""
        n_levels = info.n_levels if info.n_levels > 0 else max(self.config.levels or (0,))
        if n_levels <= 0:
            raise _Stop("the server reports 0 levels and --levels names none", "rejected")
        levels = select_levels(self.config.levels, n_levels)
        if not levels:
            raise _Stop(f"none of the requested levels exist (the server has {n_levels})",
                        "rejected")
        self.chooser = LevelChooser(levels, max_attempts=self.config.max_attempts,
                                    order=self.config.order)
        if self.shot_log is not None:
            restored = self.chooser.restore(self.shot_log.records())
            if restored:
                won = [lv for lv in levels if self.chooser.stats[lv].won]
                self.events("resumed", f"resumed from {restored} logged shots; levels won: "
                            f"{won or 'none'}", logging.INFO, shots=restored, won=won)
        limits = [m for m in (info.time_limit_min, self.config.time_limit_min) if m]
        if limits:
            self._deadline = self._start + 60.0 * min(limits) - self.config.time_margin_s
        log.info("configured: round %d, time limit %s min, %d levels; playing %s",
                 info.round_id, info.time_limit_min, n_levels, list(levels))

    def _on_drop(self, exc: BaseException) -> None:
        level = self._last_level
        kind = type(exc).__name__
        self.events("connection_lost", f"connection lost during level {level} ({kind}: {exc}); "
                    "reconnecting with backoff", level=level, error=kind)
        if level is not None and self.chooser is not None and level in self.chooser.stats:
            self._drops[level] = self._drops.get(level, 0) + 1
            if self._drops[level] >= self.config.max_drops_per_level:
                self.chooser.record_abandon(level)
                self.events("level_abandoned", f"level {level}: the connection dropped "
                            f"{self._drops[level]} times; moving on", level=level)
                self._emit_level(level)
        self.connection.reconnect()
        self._loaded = None
        self.observer.forget()

    def _on_bug(self, exc: Exception) -> None:
        level = self._last_level
        self._bugs += 1
        log.debug("unexpected error during level %s", level, exc_info=exc)
        self.events("error", f"unexpected {type(exc).__name__} during level {level}: {exc}; "
                    "leaving the level", logging.ERROR, level=level, error=type(exc).__name__)
        if self._bugs >= self.config.max_errors:
            raise _Stop(f"{self._bugs} unexpected errors; stopping", "errors") from exc
        if level is not None and self.chooser is not None and level in self.chooser.stats:
            self.chooser.record_abandon(level)
            self._emit_level(level)
        self._loaded = None  # load the next level afresh
        self.observer.forget()

    # --- time -----------------------------------------------------------------------------
    def _time_left(self) -> float | None:
        return None if self._deadline is None else self._deadline - self.clock()

    def _levels_chooser(self) -> LevelChooser:
        if self.chooser is None:  # _start_round runs before any level is played
            raise RuntimeError("the round has not started")
        return self.chooser

    def _choose_level(self) -> int | None:
        chooser = self._levels_chooser()
        left = self._time_left()
        best = None
        if left is not None and not chooser.open_levels():
            best = self.client.get_best_scores()  # only revisits need it
        return chooser.next_level(self._last_level, left, best)

    def _plan_budget(self, level_budget_left: float | None) -> float:
        cfg = self.config
        if level_budget_left is None:
            return cfg.plan_budget_s
        share = level_budget_left / 3.0  # about three birds to go
        return max(cfg.min_plan_budget_s, min(cfg.plan_budget_s, share))

    # --- one attempt ----------------------------------------------------------------------
    def _load(self, level: int) -> bool:
        if self._loaded == level and self._last_state in (GameState.WON, GameState.LOST):
            ok = self.client.restart_level() or self.client.load_level(level)
        else:
            ok = self.client.load_level(level)
        if not ok:
            return False
        self._loaded = level
        self.observer.forget()
        if self.config.zoom_out_on_load:
            self.client.fully_zoom_out()
        return True

    def _play_attempt(self, level: int) -> None:
        chooser = self._levels_chooser()
        self._last_level = level
        if not self._load(level):
            chooser.mark_unavailable(level)
            self.events("load_refused", f"the server would not load level {level}; skipping it",
                        level=level)
            self._emit_level(level)
            return
        attempt = chooser.stats[level].attempts + 1
        t0 = self.clock()
        budget = chooser.level_budget_s(self._time_left())
        shots = 0
        reloaded = False
        while True:
            state = self.observer.wait_playing(level)
            self._last_state = state
            if state in (GameState.WON, GameState.LOST) and shots == 0:
                # an end screen before our first shot is the previous level's, not a result
                if not reloaded:
                    self.events("stale_state", f"level {level} shows {state.name} before any "
                                "shot; loading it again", level=level)
                    reloaded = True
                    self.client.load_level(level)
                    self.observer.forget()
                    continue
                self.events("stale_state", f"level {level} still shows {state.name} after "
                            "reloading; giving it up for now", level=level)
                state = GameState.UNKNOWN  # give the level up below, count nothing
            elif state in (GameState.WON, GameState.LOST):
                self._finish(level, state, self.clock() - t0)
                return
            spent = self.clock() - t0
            try:
                self._check_attempt(level, state, shots, spent, budget)
                seen = self.observer.observe(level)
            except AttemptOver as exc:
                chooser.record_abandon(level, self.clock() - t0)
                self.events("level_abandoned", str(exc), level=level)
                self._emit_level(level)
                return
            shots += 1
            plan_budget = self._plan_budget(None if budget is None else budget - spent)
            state_after = self._shoot(level, attempt, shots, seen, plan_budget)
            self._last_state = state_after
            if state_after in (GameState.WON, GameState.LOST):
                self._finish(level, state_after, self.clock() - t0, self._shot_score)
                return

    def _check_attempt(self, level: int, state: GameState, shots: int, spent: float,
                       budget: float | None) -> None:
        """Raise :class:`AttemptOver` when the attempt cannot take another shot."""
        if state != GameState.PLAYING:
            raise AttemptOver(f"level {level} shows {state.name}, not PLAYING")
        if budget is not None and spent > budget and len(self._levels_chooser().open_levels()) > 1:
            raise AttemptOver(f"level {level}: its time budget of {budget:.0f} s is spent; "
                              "moving on")
        left = self._time_left()
        if left is not None and left <= 0:
            raise AttemptOver(f"level {level}: the round's time is up")
        if shots >= self.config.max_shots_per_attempt:
            raise AttemptOver(f"level {level}: {shots} shots and still PLAYING; moving on")

    def _finish(self, level: int, state: GameState, seconds: float, score: int | None = None
                ) -> None:
        """Book a WON/LOST attempt; ``score`` as read after the last shot (None: read it)."""
        chooser = self._levels_chooser()
        won = state == GameState.WON
        if score is None:
            score = self._my_score(level) if won else 0
        score = max(score, chooser.stats[level].score)
        chooser.record_outcome(level, won=won, score=score, seconds=seconds)
        log.info("level %d %s (score %d)", level, "won" if won else "lost", score)
        self._emit_level(level)

    def _emit_level(self, level: int) -> None:
        if self.on_level is not None and self.chooser is not None:
            self.on_level(self.chooser.stats[level])

    def _my_score(self, level: int) -> int:
        """The server's best score of ours on ``level``; 0 when it cannot say."""
        scores = self.guard.run("score", self.client.get_my_score, lambda error: [],
                                instead="counting 0", level=level)
        return int(scores[level - 1]) if 0 < level <= len(scores) else 0

    # --- one shot -------------------------------------------------------------------------
    def _decide(self, level: int, attempt: int, seen: Observation, budget_s: float) -> Decision:
        """The policy's decision, inside the resilience boundary (its fallback: the naive
        shot); the policy's notes go to the event log."""
        def fallback(error: str) -> Decision:
            plan = fallback_plan(seen.scene, f"choosing failed: {error}")
            return Decision(plan, "fallback", fallbacks=(f"{plan.method} shot",))

        decision = self.guard.run(
            "decide", lambda: self.policy.choose(level, attempt, seen.scene, budget_s,
                                                 round_left_s=self._time_left()),
            fallback, instead="shooting the naive fallback", level=level)
        for note in decision.notes:
            self.events(note.event, note.message,
                        logging.WARNING if note.warning else logging.INFO, level=level)
        return decision

    def _shoot(self, level: int, attempt: int, shot_in_attempt: int, seen: Observation,
               plan_budget: float) -> GameState:
        t = self.clock()
        decision = self._decide(level, attempt, seen, plan_budget)
        decision_s = self.clock() - t
        plan = fitted(decision.plan) if self.config.region_check else decision.plan
        if plan is not decision.plan:
            self.events("drag_shortened", f"level {level}: release {decision.plan.release} fails "
                        "the server's region check (x <= 600, y >= 100); same direction, shorter "
                        f"drag: {plan.release}", logging.INFO, level=level)
        chooser = self._levels_chooser()
        self.decision_s.append(seen.vision_s + decision_s)

        def record(accepted: bool, state_after: str, score: int) -> None:
            chooser.record_shot(level, plan.method, seen.vision_s + decision_s)
            number = (self.shot_log.next_shot_number() if self.shot_log is not None
                      else len(self.records) + 1)
            self._record(seen, ShotRecord.of(
                number, level, attempt, shot_in_attempt, seen.scene, plan,
                vision_s=seen.vision_s, decision_s=decision_s, accepted=accepted,
                state_after=state_after, score=score,
                fallbacks=seen.fallbacks + decision.fallbacks, choice=decision.choice), plan)

        accepted = False
        try:
            fx, fy = plan.focus
            accepted = bool(self.client.shoot(fx, fy, plan.dx, plan.dy, 0, plan.tap_ms,
                                              fast=False))
            state_after = self.observer.settle(level)
            score = chooser.stats[level].score
            if state_after == GameState.WON:
                score = max(score, self._my_score(level))
        except ServerTerminated:
            # the shot may have been made: log it before the round ends (the log is complete)
            record(accepted, "TERMINATED", chooser.stats[level].score)
            raise
        except CONNECTION_ERRORS:
            record(accepted, "CONNECTION_LOST", chooser.stats[level].score)
            raise
        except Exception:  # a bug in the client: logged here, handled by the round's boundary
            record(accepted, "ERROR", chooser.stats[level].score)
            raise
        record(accepted, state_after.name, score)
        self._shot_score = score
        self.policy.booked(decision, state_after)
        return state_after

    def _record(self, seen: Observation, record: ShotRecord, plan: ShotPlan) -> None:
        """Keep the record; with a shot log, append it with its screenshot and overlay."""
        slog = self.shot_log
        if slog is not None and slog.save_images:
            screenshot = slog.save_png(seen.image, slog.image_path(record.shot, record.level,
                                                                   "screen"))
            drawn = self.guard.run(
                "overlay", lambda: self.draw(seen.image, seen.scene, plan, record.label()),
                lambda error: None, instead="no overlay", level=record.level)
            overlay = None if drawn is None else slog.save_png(
                drawn, slog.image_path(record.shot, record.level, "overlay"))
            record = replace(record, screenshot=screenshot, overlay=overlay)
        self.records.append(record)
        if slog is not None:
            try:
                slog.append(record)
            except OSError as exc:
                log.error("could not append to the shot log: %s", exc)
        log.info("level %d shot %d: %s %s → %s", record.level, record.shot_in_attempt,
                 record.method, record.interval_deg or "", record.state_after)
