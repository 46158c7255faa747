"""The playing loop: connect, configure, then level after level — see, decide, shoot, settle.

:class:`Agent` plays one round. Each part has its own module: the connection
(:mod:`agent.connection`: connect, configure, reconnect with backoff within a budget), what the
game shows (:mod:`agent.observe`: screenshots through vision, sling retries, settling), the
decision (one :class:`strategy.policy.Policy`), the launch model (:mod:`agent.launch_model`),
the records (:mod:`agent.records`) and which level next (:mod:`agent.levels`). Here is only the
order of things, and what ends what:

- a shot: observe → ``policy.choose`` → shorten the drag if the server would refuse it
  (:mod:`agent.drag`) → shoot → settle → the flight (calibrate the launch model) → record →
  ``policy.booked``. Vision, the policy and the overlay run inside the resilience boundary
  (:mod:`agent.guard`): a bug costs that shot a logged fallback (strict mode: it is raised);
- an attempt ends WON or LOST, or is over (no sling, its time budget spent, too many shots);
  a bug in the loop itself costs the level (at most ``max_errors`` times);
- the connection drops (``ConnectionLost``, a timeout, a garbled reply, an ``OSError``) →
  reconnect with backoff, configure again and replay the level (the cut attempt counts as an
  attempt, not a loss); a level whose loadLevel goes unanswered is looked up with
  getCurrentLevel first the next time;
- the termination byte (``ServerTerminated``) → save everything and stop with exit code 0:
  the server decides when the round ends, the agent's clock only when the user capped it
  (``--time-limit``);
- a record that cannot be written (a full disk) → stop at once, exit code 3;
- Ctrl-C or SIGTERM (:class:`Interrupted`) → save everything, exit code 130 / 143;
- no level could be played at all (every one abandoned before a shot reached the server) →
  exit code 1 with the reasons, not a "done".

Every such event is one log line and one line of ``OUT/events.jsonl``. Screen pixels, y down.
"""

from __future__ import annotations

import logging
import signal
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from agent.config import PROBE_S, PlayConfig, RoundResult
from agent.connection import (
    CONNECTION_ERRORS,
    Connection,
    GameClient,
    ReconnectFailed,
    Rejected,
    RoundInfo,
)
from agent.drag import fitted
from agent.files import RecordsError
from agent.guard import Guard
from agent.launch_model import FlightCheck, ModelKeeper, trail_of
from agent.levels import LevelChooser, LevelStats, RoundClock, select_levels
from agent.observe import AttemptOver, Observation, Observer, See, SeenWorld
from agent.overlay_draw import draw_overlay
from agent.records import EventLog, ShotLog, ShotRecord
from agent.resume import remember_tried
from game.plan import ShotPlan
from game.scene import Scene
from protocol.errors import RequestTimeout, ServerTerminated
from protocol.gamestate import GameState
from strategy.candidates.naive import OFFICIAL_RULES
from strategy.fallbacks import fallback_plan
from strategy.policy import Decision, Policy

log = logging.getLogger(__name__)

Draw = Callable[[np.ndarray, Scene, ShotPlan, str], np.ndarray]


class Interrupted(KeyboardInterrupt):
    """The run was asked to stop by signal ``signum`` (SIGINT: Ctrl-C, SIGTERM: ``kill``,
    ``docker stop``); the round ends as after Ctrl-C, with exit code 128 + ``signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


#: Stop signals taken but maybe not yet raised: a signal that arrives while Python code runs
#: inside a C callback (pymunk's collision handlers, during an in-process rollout) raises
#: there, and cffi drops the exception. The handler notes it here too; the loop raises it at
#: its next step (:func:`raise_pending`).
_PENDING: list[int] = []


def note_signal(signum: int) -> None:
    """Remember that stop signal ``signum`` was taken (called by the signal handler)."""
    _PENDING.append(signum)


def raise_pending() -> None:
    """Raise :class:`Interrupted` for a stop signal taken but dropped on its way (see
    :data:`_PENDING`); nothing when none is pending."""
    if _PENDING:
        signum = _PENDING[0]
        _PENDING.clear()
        raise Interrupted(signum)


class _Stop(Exception):
    """The round cannot go on: no requested level exists, or too many unexpected errors.
    ``reason`` is the stop reason."""

    def __init__(self, message: str, reason: str) -> None:
        super().__init__(message)
        self.reason = reason


class Agent:
    """Plays one round on ``client`` with ``policy``; see the module docstring. Call
    :meth:`play` once; it closes ``shot_log`` when it is done.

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
                                     self.events, sleep, clock=clock,
                                     budget_s=self.config.reconnect_budget_s)
        self.observer = Observer(client, self.config, self.events, self.guard, see=see,
                                 clock=clock, sleep=sleep)
        self.models = ModelKeeper(self.config.launch_model, str(client.dialect), self.events)
        self.draw: Draw = draw or draw_overlay
        self.on_level = on_level
        self.clock = clock
        self.chooser: LevelChooser | None = None
        self.records: list[ShotRecord] = []
        self.decision_s: list[float] = []
        self._time = RoundClock(0.0)
        self._loaded: int | None = None  # level shown now, None after (re)connecting
        self._last_level: int | None = None
        self._last_state: GameState = GameState.UNKNOWN
        self._drops: dict[int, int] = {}
        self._abandoned: dict[int, str] = {}  # level → why it was left without a result
        self._load_unanswered = False  # a loadLevel went unanswered since it last worked
        self._open_at_start = 0
        self._bugs = 0
        self._shot_score = 0
        self._attempt_shots = 0
        self._flight: FlightCheck | None = None

    # --- the round ------------------------------------------------------------------------
    def play(self) -> RoundResult:
        self._time = RoundClock(self.clock())
        stop_reason, code = "done", 0
        try:
            self._start_round(self.connection.open())
            stop_reason, code = self._levels()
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
        except RecordsError as exc:
            stop_reason, code = f"records failed: {exc}", 3
            log.error("stopping: %s", exc)
        except KeyboardInterrupt as exc:
            _PENDING.clear()  # it got through: nothing left to raise
            signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
            stop_reason, code = "interrupted", 128 + int(signum)
            self.events("interrupted", f"{signal.Signals(signum).name}: stopping; records "
                        "saved", logging.WARNING, signal=signal.Signals(signum).name)
        finally:
            self.connection.close()
        result = self._result(stop_reason, code)
        self._summarise(result)
        return result

    def _summarise(self, result: RoundResult) -> None:
        """``summary.json`` (it agrees with the log: its shot counts are the log's), then the
        records folder is released. A summary that cannot be written makes the exit code 3."""
        slog = self.shot_log
        if slog is None:
            return
        summary = {**result.to_json(), "stop_reason": result.stop_reason,
                   "exit_code": result.exit_code, "shots_logged": slog.next_shot_number() - 1,
                   "launch_model": result.launch_model, "seed": self.config.seed}
        try:
            try:
                slog.write_summary(summary)
            except KeyboardInterrupt:  # a stop signal while wrapping up: write it anyway
                slog.write_summary(summary)
        except RecordsError as exc:
            log.error("%s", exc)
            if result.exit_code == 0:
                result.exit_code, result.stop_reason = 3, f"records failed: {exc}"
        finally:
            slog.close()

    def _levels(self) -> tuple[str, int]:
        """Attempt after attempt until no level is left or the time is up; the stop reason and
        the exit code."""
        while True:
            raise_pending()
            cap = self._time.cap_left(self.clock())
            level = None if cap is not None and cap <= 0 else self._choose_level()
            if level is None:
                cap = self._time.cap_left(self.clock())
                if cap is not None and cap <= 0:
                    self.events("time_up", "the --time-limit is spent; stopping", logging.INFO)
                    return "time limit", 0
                return self._done()
            try:
                self._play_attempt(level)
            except (ServerTerminated, RecordsError):
                raise
            except CONNECTION_ERRORS as exc:
                self._on_drop(exc)
            except Exception as exc:  # the round's boundary: a bug costs one level, not the round
                if self.config.strict:
                    raise
                self._on_bug(exc)

    def _done(self) -> tuple[str, int]:
        """Nothing left to play: "done" (exit 0) if a shot reached the server in this run or
        nothing was open; else the reasons every level was left (exit 1)."""
        played = any(r.accepted for r in self.records)
        if played or self._open_at_start == 0 or not self._abandoned:
            return "done", 0
        why = "; ".join(f"level {lv}: {r}" for lv, r in sorted(self._abandoned.items()))
        reason = f"nothing played: every level was abandoned before a shot ({why})"
        self.events("nothing_played", reason, logging.ERROR)
        return reason, 1

    def _result(self, stop_reason: str, code: int) -> RoundResult:
        levels = [] if self.chooser is None else [
            self.chooser.stats[lv].summary() for lv in self.chooser.levels
        ]
        return RoundResult(levels=levels, stop_reason=stop_reason, exit_code=code,
                           decision_s=list(self.decision_s),
                           seconds=self.clock() - self._time.start,
                           records=list(self.records), launch_model=self.models.summary())

    def _start_round(self, info: RoundInfo) -> None:
        """After the first configure: the levels to play, what an earlier run already did
        (the records folder: the levels' results and, for the policy, the shots tried), the
        round's clock and the launch model."""
        n_levels = info.n_levels if info.n_levels > 0 else max(self.config.levels or (0,))
        if n_levels <= 0:
            raise _Stop("the server reports 0 levels and --levels names none", "rejected")
        levels = select_levels(self.config.levels, n_levels)
        if not levels:
            raise _Stop(f"none of the requested levels exist (the server has {n_levels})",
                        "rejected")
        self.chooser = LevelChooser(levels, max_attempts=self.config.max_attempts,
                                    order=self.config.order,
                                    naive_restarts=self._naive_restarts())
        if self.shot_log is not None:
            self._resume(self.shot_log, levels)
        self._open_at_start = len(self.chooser.open_levels())
        cap = self.config.time_limit_min or None
        server = info.time_limit_min or None
        self._time = RoundClock(self._time.start, None if cap is None else 60.0 * cap,
                                None if server is None else 60.0 * server)
        self.models.start()
        if self.config.physics and self.policy.physics is not None:
            # Ground truth feeds the physics' world and tells the game: the 2014 Chrome
            # server has none, so one that answers is Science Birds (unless --launch-model).
            truth = self._ground_truth()
            if truth and self.models.on_ground_truth():
                self._model_changed()
            self.policy.use_world_source(SeenWorld(
                self.client, truth=truth, events=self.events,
                image_of=lambda: self.observer.last_image))
        self.policy.use_model(self.models.model)
        log.info("configured: round %d, time limit %s min, %d levels; playing %s",
                 info.round_id, info.time_limit_min, n_levels, list(levels))

    def _ground_truth(self) -> bool:
        """Whether the full policy asks the server for ground truth (``PlayConfig.ground_truth``):
        "auto" asks the Science Birds dialect always, any other server once, briefly, and
        connects again when the probe left the stream out of step (the 2014 server)."""
        mode = self.config.ground_truth
        if mode != "auto":
            return mode == "on"
        if self.client.dialect.is_science_birds:
            return True
        answered = self.client.probe_ground_truth(PROBE_S)
        if answered:
            self.events("ground_truth", "the server answers ground truth: each scene is "
                        "rebuilt from it", logging.INFO)
        else:
            self.events("ground_truth", f"no ground truth within {PROBE_S:g} s: scenes are "
                        "rebuilt from vision; connecting again", logging.INFO)
            self.connection.reconnect()
        return answered

    def _naive_restarts(self) -> int:
        """How many losses in a row the naive order restarts: the official agent's of the
        game being played."""
        rules = OFFICIAL_RULES.get(self.models.model.name, OFFICIAL_RULES["aibirds2014"])
        return rules.restarts

    def _model_changed(self) -> None:
        """The launch model was picked anew or calibrated: the policy aims with it, the naive
        order follows its game."""
        self.policy.use_model(self.models.model)
        if self.chooser is not None:
            self.chooser.naive_restarts = self._naive_restarts()

    def _resume(self, slog: ShotLog, levels: tuple[int, ...]) -> None:
        """What an earlier run with this records folder did: torn lines cut, levels booked."""
        for name, cut in slog.repaired.items():
            if cut:
                self.events("records_repaired", f"{name} ended in a torn line ({cut} bytes, a "
                            "write cut short by a kill); removed it", file=name, bytes=cut)
        earlier = list(slog.records())
        restored = self._levels_chooser().restore(earlier)
        if restored:
            known = (0 if self.policy.memory is None
                     else remember_tried(self.policy.memory, earlier))
            won = [lv for lv in levels if self._levels_chooser().stats[lv].won]
            self.events("resumed", f"resumed from {restored} logged shots ({known} with a known "
                        f"outcome, remembered by the policy); levels won: {won or 'none'}",
                        logging.INFO, shots=restored, remembered=known, won=won)

    def _on_drop(self, exc: BaseException) -> None:
        level = self._last_level
        kind = type(exc).__name__
        self.events("connection_lost", f"connection lost during level {level} ({kind}: {exc}); "
                    "reconnecting with backoff", level=level, error=kind)
        chooser = self._levels_chooser()
        if level is not None and level in chooser.stats:
            if self._attempt_shots:
                chooser.record_cut(level)  # the next attempt gets the next number
                self._attempt_shots = 0
            self._drops[level] = self._drops.get(level, 0) + 1
            if self._drops[level] >= self.config.max_drops_per_level:
                self._abandon(level, f"the connection dropped {self._drops[level]} times",
                              f"level {level}: the connection dropped {self._drops[level]} "
                              "times; moving on")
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
        if level is not None and level in self._levels_chooser().stats:
            self._levels_chooser().record_abandon(level)
            self._abandoned.setdefault(level, f"an unexpected {type(exc).__name__}")
            self._emit_level(level)
        self._loaded = None  # load the next level afresh
        self.observer.forget()

    def _abandon(self, level: int, why: str, message: str, seconds: float = 0.0) -> None:
        """Leave ``level`` for this pass without a result (one event line)."""
        self._levels_chooser().record_abandon(level, seconds)
        self._abandoned.setdefault(level, why)
        self.events("level_abandoned", message, level=level)
        self._emit_level(level)

    # --- time -----------------------------------------------------------------------------
    def _time_left(self) -> float | None:
        """Seconds left for budgets (see :class:`agent.levels.RoundClock`)."""
        return self._time.left(self.clock())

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
            ok = self.client.restart_level() or self._load_level(level)
        else:
            ok = self._load_level(level)
        if not ok:
            return False
        self.connection.answered()  # the game answers again: any outage is over
        self._loaded = level
        self.observer.forget()
        if self.config.zoom_out_on_load:
            self.client.fully_zoom_out()
        return True

    def _load_level(self, level: int) -> bool:
        """loadLevel; but if an earlier loadLevel went unanswered (some servers accept a
        reconnect, then ignore loadLevel), first ask what the server shows: the level
        already being played is not loaded again."""
        if self._load_unanswered:
            current = self.client.get_current_level()
            state = GameState(self.client.get_game_state())
            if current == level and state == GameState.PLAYING:
                self.events("load_skipped", f"loadLevel went unanswered before; the server "
                            f"shows level {level} PLAYING, so playing it as it is", level=level)
                return True
        try:
            ok = self.client.load_level(level)
        except RequestTimeout:
            self._load_unanswered = True
            raise
        self._load_unanswered = False
        return ok

    def _play_attempt(self, level: int) -> None:
        chooser = self._levels_chooser()
        self._last_level = level
        self._attempt_shots = 0
        if not self._load(level):
            chooser.mark_unavailable(level)
            self._abandoned.setdefault(level, "the server would not load it")
            self.events("load_refused", f"the server would not load level {level}; skipping it",
                        level=level)
            self._emit_level(level)
            return
        attempt = chooser.stats[level].attempts + 1
        t0 = self.clock()
        budget = chooser.level_budget_s(self._time_left())
        reloaded = False
        while True:
            raise_pending()  # before each shot: a stop signal a rollout swallowed
            state = self.observer.wait_playing(level)
            self._last_state = state
            if state in (GameState.WON, GameState.LOST) and self._attempt_shots == 0:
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
                self._check_attempt(level, state, self._attempt_shots, spent, budget)
                seen = self.observer.observe(level)
            except AttemptOver as exc:
                self._abandon(level, str(exc).removeprefix(f"level {level}: "), str(exc),
                              self.clock() - t0)
                return
            self._attempt_shots += 1
            plan_budget = self._plan_budget(None if budget is None else budget - spent)
            state_after = self._shoot(level, attempt, self._attempt_shots, seen, plan_budget)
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
        cap = self._time.cap_left(self.clock())
        if cap is not None and cap <= 0:
            raise AttemptOver(f"level {level}: the --time-limit is spent")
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
        self._attempt_shots = 0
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
        if self.models.on_screenshot(seen.scene.width, seen.scene.height):
            self._model_changed()
        if self.models.on_trail(seen.scene.trail)[0]:  # the last shot's flight (2014 server)
            self._model_changed()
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
        model_name = self.models.model.name
        self._flight = None

        def record(accepted: bool, state_after: str, score: int) -> None:
            number = (self.shot_log.next_shot_number() if self.shot_log is not None
                      else len(self.records) + 1)
            self._record(seen, ShotRecord.of(
                number, level, attempt, shot_in_attempt, seen.scene, plan,
                vision_s=seen.vision_s, decision_s=decision_s, accepted=accepted,
                state_after=state_after, score=score,
                fallbacks=seen.fallbacks + decision.fallbacks, choice=decision.choice,
                launch_model=model_name), plan)
            chooser.record_shot(level, plan.method, seen.vision_s + decision_s)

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
        except KeyboardInterrupt:
            record(accepted, "INTERRUPTED", chooser.stats[level].score)
            raise
        except Exception:  # a bug in the client: logged here, handled by the round's boundary
            record(accepted, "ERROR", chooser.stats[level].score)
            raise
        drop: BaseException | None = None
        if accepted and state_after == GameState.PLAYING:
            try:
                self._watch_flight(level, seen.scene, plan)
            except CONNECTION_ERRORS as exc:  # the shot's outcome is known: record it first
                drop = exc
        record(accepted, state_after.name, score)
        self._shot_score = score
        self.policy.booked(decision, state_after)
        if drop is not None:
            raise drop
        return state_after

    def _watch_flight(self, level: int, scene: Scene, plan: ShotPlan) -> None:
        """Where the server shows the flight (Science Birds' ground truth): check the launch
        model against it and calibrate (:class:`agent.launch_model.ModelKeeper`); elsewhere
        the next screenshot's trail is the flight."""
        if scene.sling is None:
            return
        if not self.client.dialect.is_science_birds:
            self.models.expect_trail(scene.sling.box, plan.release)
            return
        truth = self.guard.run("ground_truth", self.client.get_ground_truth_without_screenshot,
                               lambda error: None, instead="no flight seen", level=level)
        trail = trail_of(truth) if truth is not None else []
        if trail:
            changed, self._flight = self.models.on_flight(trail, scene.sling.box, plan.release)
            if changed:
                self._model_changed()

    def _record(self, seen: Observation, record: ShotRecord, plan: ShotPlan) -> None:
        """Keep the record; with a shot log, append it with its screenshot and overlay
        (:class:`RecordsError` when the record cannot be written: nothing is kept then)."""
        slog = self.shot_log
        if self._flight is not None:
            record = replace(record, flight=self._flight.to_json())
        if slog is not None and slog.save_images:
            screenshot = slog.save_png(seen.image, slog.image_path(record.shot, record.level,
                                                                   "screen"))
            drawn = self.guard.run(
                "overlay", lambda: self.draw(seen.image, seen.scene, plan, record.label()),
                lambda error: None, instead="no overlay", level=record.level)
            overlay = None if drawn is None else slog.save_png(
                drawn, slog.image_path(record.shot, record.level, "overlay"))
            record = replace(record, screenshot=screenshot, overlay=overlay)
        if slog is not None:
            slog.append(record)
        self.records.append(record)
        log.info("level %d shot %d: %s %s → %s", record.level, record.shot_in_attempt,
                 record.method, record.interval_deg or "", record.state_after)
