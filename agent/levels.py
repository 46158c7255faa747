"""Which level to play next, and how much time each level may take.

Two orders, both deterministic functions of the per-level statistics:

- ``"gain"`` (the Cornershot order): retry a lost level until it has lost ``max_attempts``
  times, then move to the next open level; when every level is won or exhausted and the round
  still has time, revisit the level with the most to gain — an unwon level first (worth the
  best score another team reached there, or a nominal score), else a won level whose score is
  furthest below the best known score.
- ``"naive"`` (the official naive agents' order, the baseline; ``ClientNaiveAgent.java`` and
  the organisers' Science Birds agent): after a loss, restart the level while the losses in a
  row (counted over the round, not per level, as the official ``failedCounter``) are at most
  ``naive_restarts`` (2014: 3, Science Birds: 0); else, and after a win, the official
  ``getNextLevel`` (:func:`official_next_level`) over the open levels; when none is open,
  only in a time-limited round, the next level cyclically. Our one addition: a level lost
  ``max_attempts`` times is no longer open, so that a round without a time limit ends.

Levels are numbered from 1 as in the protocol.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

log = logging.getLogger(__name__)

ORDERS = ("gain", "naive")

#: the value of winning a level nobody has scored on yet (a typical one-pig level score)
NOMINAL_LEVEL_SCORE = 30_000


class LevelSpecError(ValueError):
    """A ``--levels`` value that is neither ``all`` nor a list like ``1-5,8``."""


def parse_level_spec(spec: str) -> tuple[int, ...] | None:
    """Parse ``--levels``: ``"all"`` → ``None``; ``"1-3,8"`` → ``(1, 2, 3, 8)`` (sorted, unique).

    >>> parse_level_spec("all") is None
    True
    >>> parse_level_spec("5,1-3,2")
    (1, 2, 3, 5)
    >>> parse_level_spec("3-1")
    Traceback (most recent call last):
    ...
    agent.levels.LevelSpecError: level range '3-1' runs backwards (expected like 1-3)
    """
    text = spec.strip().lower()
    if text == "all":
        return None
    if not text:
        raise LevelSpecError("empty --levels (expected 'all' or a list like 1-5,8)")
    levels: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if m is None:
            raise LevelSpecError(
                f"bad level item {part!r} in {spec!r} (expected 'all' or a list like 1-5,8)"
            )
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) else lo
        if lo < 1:
            raise LevelSpecError(f"levels are numbered from 1, got {lo} in {spec!r}")
        if hi < lo:
            raise LevelSpecError(f"level range {part!r} runs backwards (expected like {hi}-{lo})")
        levels.update(range(lo, hi + 1))
    return tuple(sorted(levels))


def select_levels(wanted: Sequence[int] | None, n_levels: int) -> tuple[int, ...]:
    """The levels to play: ``wanted`` (``None`` = all) restricted to ``1..n_levels``.

    >>> select_levels(None, 3)
    (1, 2, 3)
    >>> select_levels((2, 9), 4)
    (2,)
    """
    every = tuple(range(1, n_levels + 1))
    if wanted is None:
        return every
    missing = [lv for lv in wanted if lv > n_levels]
    if missing:
        log.warning("the server has %d levels; skipping requested levels %s", n_levels, missing)
    return tuple(lv for lv in wanted if 1 <= lv <= n_levels)


def _same_attempt(prev: Mapping[str, Any], rec: Mapping[str, Any]) -> bool:
    """Whether ``rec`` continues the attempt of ``prev`` (the record before it)."""
    if prev.get("level") != rec.get("level") or prev.get("attempt") != rec.get("attempt"):
        return False
    if prev.get("state_after") in ("WON", "LOST", "CONNECTION_LOST"):
        return False
    a, b = prev.get("shot_in_attempt"), rec.get("shot_in_attempt")
    return isinstance(a, int) and isinstance(b, int) and b > a


def official_next_level(current: int | None, levels: Sequence[int],
                        unsolved: set[int]) -> int | None:
    """The official naive agents' ``getNextLevel`` over ``levels`` (ascending): the first
    unsolved level after ``current``; if there is none, the *last* unsolved one at or before it
    (the first one when ``current`` is the last level or None); None when all are solved.

    >>> official_next_level(2, [1, 2, 3, 4, 5], {1, 4})
    4
    >>> official_next_level(4, [1, 2, 3, 4, 5], {1, 2, 4})   # its quirk: the last, not the first
    4
    >>> official_next_level(5, [1, 2, 3, 4, 5], {2, 3}), official_next_level(None, [1, 2], {2})
    (2, 2)
    """
    cur = -1 if current is None else current
    found = None
    for lv in levels:
        if lv in unsolved:
            found = lv
            if lv <= cur and cur < levels[-1]:
                continue
            return lv
    return found


@dataclass
class LevelStats:
    """What the agent knows about one level (mutable bookkeeping, owned by the chooser)."""

    level: int
    allowed_losses: int
    attempts: int = 0
    losses: int = 0
    won: bool = False
    score: int = 0
    shots: int = 0
    seconds: float = 0.0
    revisits: int = 0
    unavailable: bool = False
    methods: list[str] = field(default_factory=list)
    decision_s: list[float] = field(default_factory=list)

    @property
    def open(self) -> bool:
        """Still worth playing in the normal order: not won, loadable, losses left."""
        return not self.won and not self.unavailable and self.losses < self.allowed_losses

    def summary(self) -> dict[str, Any]:
        """The per-level entry of ``cornershot play --json``."""
        return {
            "level": self.level,
            "won": self.won,
            "score": self.score,
            "shots": self.shots,
            "methods": list(self.methods),
        }


#: Once the agent's own clock says the server's time is up, budgets act as if this much were
#: left: the server decides the end (its termination byte), so the agent plays on until then.
OVERTIME_S = 30.0


@dataclass(frozen=True)
class RoundClock:
    """The round's time on the agent's clock (seconds): ``start``, the user's cap ``cap_s``
    (``--time-limit``; None: none) and the server's limit ``server_s`` (from configure; None:
    none).

    Only the cap stops the agent (:meth:`cap_left`); the server's limit only shapes budgets
    (:meth:`left`) and never ends the round before the server does.

    >>> rc = RoundClock(0.0, cap_s=None, server_s=60.0)
    >>> rc.left(10.0), rc.left(50.0), rc.left(70.0), rc.cap_left(70.0)
    (50.0, 30.0, 30.0, None)
    """

    start: float
    cap_s: float | None = None
    server_s: float | None = None

    def cap_left(self, now: float) -> float | None:
        """Seconds left of the user's cap (≤ 0: stop), None without a cap."""
        return None if self.cap_s is None else self.start + self.cap_s - now

    def left(self, now: float) -> float | None:
        """Seconds left for budgeting: the cap's, or the server's estimated time (at least
        :data:`OVERTIME_S` while the server has not ended the round), whichever is less."""
        values = [v for v in (self.cap_left(now),) if v is not None]
        if self.server_s is not None:
            values.append(max(self.start + self.server_s - now, OVERTIME_S))
        return min(values) if values else None


class LevelChooser:
    """Chooses the next level from per-level statistics; see the module docstring.

    >>> ch = LevelChooser([1, 2, 3], max_attempts=2)
    >>> ch.next_level(None, None)
    1
    >>> ch.record_outcome(1, won=False, score=0)
    >>> ch.next_level(1, None)            # retry after one loss
    1
    >>> ch.record_outcome(1, won=False, score=0)
    >>> ch.next_level(1, None)            # two losses: move on
    2
    >>> ch.record_outcome(2, won=True, score=41000)
    >>> ch.record_outcome(3, won=True, score=20000)
    >>> ch.next_level(3, None) is None    # no time limit: done
    True
    >>> ch.next_level(3, 600.0, best_scores=[0, 41000, 52000])   # 32000 to gain on level 3
    3
    >>> ch.next_level(3, 600.0, best_scores=[0, 41000, 52000])   # 30000 > 32000 / 2
    1
    """

    def __init__(
        self,
        levels: Iterable[int],
        *,
        max_attempts: int = 3,
        order: str = "gain",
        max_revisits: int | None = None,
        naive_restarts: int = 3,
    ) -> None:
        self.levels = tuple(dict.fromkeys(int(lv) for lv in levels))
        if not self.levels:
            raise ValueError("no levels to play (check --levels against the server's levels)")
        if any(lv < 1 for lv in self.levels):
            raise ValueError(f"levels are numbered from 1, got {self.levels}")
        if max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {max_attempts}")
        if order not in ORDERS:
            raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
        self.max_attempts = max_attempts
        self.order = order
        self.max_revisits = max_attempts if max_revisits is None else max_revisits
        #: the naive order: losses in a row restarted before moving on (see the module)
        self.naive_restarts = naive_restarts
        self._failed = 0  # losses since the naive order last moved on
        self.stats: dict[int, LevelStats] = {
            lv: LevelStats(lv, allowed_losses=max_attempts) for lv in self.levels
        }

    # --- bookkeeping --------------------------------------------------------------------
    def record_shot(self, level: int, method: str, decision_s: float) -> None:
        st = self.stats[level]
        st.shots += 1
        st.methods.append(method)
        st.decision_s.append(decision_s)

    def record_outcome(self, level: int, *, won: bool, score: int, seconds: float = 0.0) -> None:
        """One finished attempt: a win (with the level's score) or a loss."""
        st = self.stats[level]
        st.attempts += 1
        st.seconds += seconds
        if won:
            st.won = True
        else:
            st.losses += 1
            self._failed += 1
        st.score = max(st.score, int(score))

    def record_abandon(self, level: int, seconds: float = 0.0) -> None:
        """Give up on the level for this pass (its time budget is spent, or no sling was seen)."""
        st = self.stats[level]
        st.attempts += 1
        st.seconds += seconds
        st.losses = max(st.losses, st.allowed_losses)

    def mark_unavailable(self, level: int) -> None:
        """The server refused to load the level: never choose it again."""
        self.stats[level].unavailable = True

    def record_cut(self, level: int) -> None:
        """An attempt cut short by a dropped connection: it counts as an attempt, not a loss
        (the level is played again after the reconnect)."""
        self.stats[level].attempts += 1

    def restore(self, records: Iterable[Mapping[str, Any]]) -> int:
        """Replay shot records of an earlier run (see :mod:`agent.records`); return their count.

        The records are cut into attempts (a new one starts when the level changes or the shot
        number within the attempt does not go up). An attempt ends as its last shot left it:
        WON is a win, LOST a loss; one cut by a dropped connection (``CONNECTION_LOST``) an
        attempt but no loss, as during a run; any other end — the run was killed or stopped
        mid-attempt — counts as a loss, so a resumed run does not replay it for free.
        """
        n = 0
        last: Mapping[str, Any] | None = None
        for rec in records:
            level = rec.get("level")
            if level not in self.stats:
                continue
            n += 1
            if last is not None and not _same_attempt(last, rec):
                self._restore_end(last)
            last = rec
            st = self.stats[level]
            st.shots += 1
            st.methods.append(str(rec.get("method", "?")))
            if rec.get("decision_s") is not None:
                st.decision_s.append(float(rec["decision_s"]))
            score = rec.get("score")
            if isinstance(score, int):
                st.score = max(st.score, score)
        if last is not None:
            self._restore_end(last)
        return n

    def _restore_end(self, rec: Mapping[str, Any]) -> None:
        """Book an earlier run's attempt by its last record."""
        st = self.stats[int(rec["level"])]
        state = rec.get("state_after")
        st.attempts += 1
        if state == "WON":
            st.won = True
        elif state != "CONNECTION_LOST":
            st.losses += 1

    # --- choice ---------------------------------------------------------------------------
    def open_levels(self) -> list[int]:
        return [lv for lv in self.levels if self.stats[lv].open]

    def level_budget_s(self, time_left_s: float | None) -> float | None:
        """Seconds the next level may take: the time left shared among the open levels."""
        if time_left_s is None:
            return None
        return max(0.0, time_left_s) / max(1, len(self.open_levels()))

    def next_level(
        self,
        current: int | None,
        time_left_s: float | None,
        best_scores: Sequence[int] | None = None,
    ) -> int | None:
        """The level to play next, or ``None`` when the round is over for this agent.

        ``current`` is the level just played (``None`` at the start), ``time_left_s`` the
        seconds left in the round (``None`` = no limit: no revisits), ``best_scores`` the
        server's best score per level, level 1 first (``None`` = unknown).
        """
        if time_left_s is not None and time_left_s <= 0:
            return None
        if self.order == "naive":
            return self._naive_next(current, time_left_s)
        if current in self.stats and self.stats[current].open:
            return current
        after = self._first_open_after(current)
        if after is not None:
            return after
        if time_left_s is None:
            return None
        return self._revisit(best_scores)

    def _naive_next(self, current: int | None, time_left_s: float | None) -> int | None:
        """The official naive agents' choice (see the module docstring)."""
        st = self.stats.get(current) if current is not None else None
        if st is not None and st.open:  # the last attempt there was lost
            if self._failed <= self.naive_restarts:
                return current
            self._failed = 0
        opened = set(self.open_levels())
        if opened:
            return official_next_level(current, self.levels, opened)
        return None if time_left_s is None else self._naive_cycle(current)

    def _first_open_after(self, current: int | None) -> int | None:
        """The first open level after ``current`` in the selection, wrapping round."""
        opened = self.open_levels()
        if not opened:
            return None
        later = [lv for lv in opened if current is None or lv > current]
        return later[0] if later else opened[0]

    def _naive_cycle(self, current: int | None) -> int | None:
        playable = [lv for lv in self.levels if not self.stats[lv].unavailable]
        if not playable:
            return None
        later = [lv for lv in playable if current is None or lv > current]
        return later[0] if later else playable[0]

    def gain(self, level: int, best_scores: Sequence[int] | None) -> int:
        """Score points a revisit of ``level`` may add (0: nothing to gain)."""
        st = self.stats[level]
        best = 0
        if best_scores is not None and 0 < level <= len(best_scores):
            best = int(best_scores[level - 1])
        if not st.won:
            return max(best, NOMINAL_LEVEL_SCORE)
        return max(0, best - st.score)

    def _revisit(self, best_scores: Sequence[int] | None) -> int | None:
        candidates = [
            lv
            for lv in self.levels
            if not self.stats[lv].unavailable and self.stats[lv].revisits < self.max_revisits
        ]
        # each earlier revisit that did not pay halves, thirds, … a level's priority
        scored = [
            (self.gain(lv, best_scores) / (1 + self.stats[lv].revisits), -lv) for lv in candidates
        ]
        scored = [(g, neg) for g, neg in scored if g > 0]
        if not scored:
            return None
        _, neg = max(scored)
        level = -neg
        st = self.stats[level]
        st.revisits += 1
        if not st.won:
            st.allowed_losses = st.losses + 1  # one more try
        log.info("revisiting level %d (gain %d)", level, self.gain(level, best_scores))
        return level
