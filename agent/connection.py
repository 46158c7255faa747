"""The connection to the game server: connect and configure, reconnect with backoff after a drop.

:class:`Connection` wraps the client (:class:`GameClient`: the methods of
``protocol.client.AgentClient`` the agent uses). The backoff delays are a pure function of the
attempt number (:class:`Backoff`), so the policy is testable without sleeping; :func:`reconnect`
does the sleeping through an injectable ``sleep``. An error in :data:`CONNECTION_ERRORS` means
the stream may be out of step: the connection is dropped and made again.

Reconnecting is bounded twice: by the number of tries of one reconnect (``Backoff.max_tries``)
and by the total time all reconnects of the round may take (``Connection(budget_s=…)``, the
``--reconnect-budget`` option): a server that accepts connections but never answers cannot eat
the round. The client itself waits less for replies after a reconnect (``AgentClient``'s
``reconnect_timeout``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from agent.records import EventLog
from protocol.errors import ProtocolError, ServerTerminated
from protocol.gamestate import GameState
from protocol.messages import Dialect

log = logging.getLogger(__name__)

#: errors after which the connection is presumed unusable (the stream may be out of step)
CONNECTION_ERRORS: tuple[type[BaseException], ...] = (ProtocolError, OSError)


class GameClient(Protocol):
    """What the agent asks of a game client (``protocol.client.AgentClient``); screen px."""

    dialect: Dialect

    def connect(self) -> object: ...
    def close(self) -> None: ...
    def configure(self, team_id: int) -> tuple[int, int, int]: ...
    def load_level(self, level: int) -> bool: ...
    def restart_level(self) -> bool: ...
    def fully_zoom_out(self) -> bool: ...
    def get_game_state(self) -> GameState: ...
    def do_screenshot(self) -> np.ndarray: ...
    def shoot(self, fx: int, fy: int, dx: int, dy: int, t1: int = 0, t2: int = 0,
              fast: bool = False) -> bool: ...
    def get_my_score(self) -> list[int]: ...
    def get_best_scores(self) -> list[int]: ...
    def get_current_level(self) -> int: ...
    def get_ground_truth_without_screenshot(self, noisy: bool = False) -> object: ...
    def probe_ground_truth(self, timeout_s: float = 3.0) -> bool: ...


@dataclass(frozen=True)
class Backoff:
    """Delays in seconds before reconnect attempt 1, 2, …: ``initial_s · factor^(k−1)``, capped.

    >>> list(Backoff(initial_s=0.5, factor=2.0, max_delay_s=3.0, max_tries=5).delays())
    [0.5, 1.0, 2.0, 3.0, 3.0]
    """

    initial_s: float = 0.5
    factor: float = 2.0
    max_delay_s: float = 30.0
    max_tries: int = 10

    def __post_init__(self) -> None:
        if self.initial_s < 0 or self.max_delay_s < 0:
            raise ValueError(
                f"delays must be >= 0 s, got initial {self.initial_s}, cap {self.max_delay_s}"
            )
        if self.factor < 1.0:
            raise ValueError(f"factor must be >= 1, got {self.factor}")
        if self.max_tries < 1:
            raise ValueError(f"max_tries must be >= 1, got {self.max_tries}")

    def delay(self, attempt: int) -> float:
        """Seconds to wait before attempt ``attempt`` (1-based)."""
        if attempt < 1:
            raise ValueError(f"attempt is 1-based, got {attempt}")
        return min(self.max_delay_s, self.initial_s * self.factor ** (attempt - 1))

    def delays(self) -> Iterator[float]:
        """The delay before each of the ``max_tries`` attempts, in order."""
        for attempt in range(1, self.max_tries + 1):
            yield self.delay(attempt)


class ReconnectFailed(ConnectionError):
    """Every reconnect attempt failed, or the round's reconnect budget is spent; the message
    says which, how many tries and the last error."""


class Rejected(Exception):
    """The server will not play with us (configure answered round 0)."""


def reconnect(
    client: GameClient,
    backoff: Backoff,
    *,
    sleep: Callable[[float], None],
    retry_on: tuple[type[BaseException], ...],
    after_connect: Callable[[], object] | None = None,
    clock: Callable[[], float] | None = None,
    budget_s: float | None = None,
) -> int:
    """Close ``client`` and connect it again, waiting ``backoff`` delays between tries.

    ``after_connect`` (e.g. sending configure again) runs after each successful ``connect()``
    and counts as part of the attempt. Exceptions in ``retry_on`` make the attempt fail and
    the next one start; any other exception — and the termination byte — propagates. With
    ``budget_s`` (and ``clock``), no try starts whose backoff delay would end beyond the
    budget. Returns the number of the attempt that succeeded; raises :class:`ReconnectFailed`
    when all ``backoff.max_tries`` failed or the budget is spent.
    """
    last: BaseException | None = None
    start = clock() if clock is not None else 0.0
    for attempt, delay in enumerate(backoff.delays(), start=1):
        if budget_s is not None and clock is not None and clock() - start + delay > budget_s:
            raise ReconnectFailed(
                f"the reconnect budget is spent: the next try would end beyond the "
                f"{budget_s:.0f} s left ({attempt - 1} tries made); last error: {last}")
        try:
            client.close()
        except OSError:  # a broken socket may fail to close; it is dropped anyway
            pass
        if delay > 0:
            sleep(delay)
        try:
            client.connect()
            if after_connect is not None:
                after_connect()
        except retry_on as exc:
            if isinstance(exc, ServerTerminated):  # the round is over: no point in retrying
                raise
            last = exc
            log.info("reconnect attempt %d/%d failed: %s", attempt, backoff.max_tries, exc)
            continue
        return attempt
    raise ReconnectFailed(
        f"could not reconnect after {backoff.max_tries} attempts; last error: {last}"
    )


@dataclass(frozen=True)
class RoundInfo:
    """configure's answer: the round id, its time limit in minutes (0: none), its levels."""

    round_id: int
    time_limit_min: int
    n_levels: int


class Connection:
    """The client, connected and configured as team ``team_id``; every event is one line of
    ``events``. :meth:`open` and :meth:`reconnect` return what configure answered.

    ``budget_s`` bounds the time the round spends reconnecting (None: no bound; measured with
    ``clock``): from a drop (:meth:`dropped`) until the game answers again (:meth:`answered`:
    a level loaded), so a server that accepts every reconnect but then answers nothing (the
    2014 server's loadLevel after a drop) spends the budget too. :attr:`reconnect_s` is the
    time spent so far.
    """

    def __init__(self, client: GameClient, team_id: int, backoff: Backoff, events: EventLog,
                 sleep: Callable[[float], None], *, clock: Callable[[], float],
                 budget_s: float | None = None) -> None:
        self.client = client
        self.team_id = team_id
        self.backoff = backoff
        self.events = events
        self.sleep = sleep
        self.clock = clock
        self.budget_s = budget_s
        self.reconnects = 0
        self._spent = 0.0
        self._down_since: float | None = None
        self._info: RoundInfo | None = None

    @property
    def reconnect_s(self) -> float:
        """Seconds spent reconnecting this round (the current outage included)."""
        down = 0.0 if self._down_since is None else self.clock() - self._down_since
        return self._spent + down

    def dropped(self) -> None:
        """The connection broke: the outage starts now (unless one is going on)."""
        if self._down_since is None:
            self._down_since = self.clock()

    def answered(self) -> None:
        """The game answered a request of its own again: the outage is over."""
        if self._down_since is not None:
            self._spent += self.clock() - self._down_since
            self._down_since = None

    def _configure(self) -> None:
        round_id, limit_min, n_levels = self.client.configure(self.team_id)
        if round_id == 0:
            raise Rejected(f"the server rejected team {self.team_id} (round 0)")
        self._info = RoundInfo(round_id, limit_min, n_levels)

    def _answer(self) -> RoundInfo:
        if self._info is None:  # only if configure never ran: a bug
            raise RuntimeError("no configure answer yet")
        return self._info

    def open(self) -> RoundInfo:
        """Connect and configure; on a connection error, reconnect with backoff."""
        try:
            self.client.connect()
            self._configure()
        except ServerTerminated:
            raise
        except CONNECTION_ERRORS as exc:
            self.events("connect_failed", f"could not connect ({exc}); retrying with backoff")
            return self.reconnect()
        return self._answer()

    def reconnect(self) -> RoundInfo:
        """Connect and configure again (raises :class:`ReconnectFailed` when every try
        failed or the round's reconnect budget is spent, :class:`Rejected` when configure
        refuses)."""
        self.dropped()
        left = None if self.budget_s is None else self.budget_s - self.reconnect_s
        if left is not None and left <= 0:
            raise ReconnectFailed(f"the reconnect budget is spent: {self.reconnect_s:.0f} s of "
                                  f"{self.budget_s:.0f} s without an answer from the game")
        attempt = reconnect(self.client, self.backoff, sleep=self.sleep,
                            retry_on=CONNECTION_ERRORS, after_connect=self._configure,
                            clock=self.clock, budget_s=left)
        self.reconnects += 1
        self.events("reconnected", f"reconnected on attempt {attempt} ({self.reconnect_s:.0f} s "
                    "spent reconnecting this round)", logging.INFO, attempt=attempt,
                    reconnect_s=round(self.reconnect_s, 1))
        return self._answer()

    def close(self) -> None:
        try:
            self.client.close()
        except OSError as exc:  # closing a dead socket must not hide the result
            log.debug("close failed: %s", exc)
