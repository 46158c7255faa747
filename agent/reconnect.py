"""Reconnecting after a dropped connection: exponential backoff with a cap and a try limit.

The delays are a pure function of the attempt number, so the policy is testable without
sleeping; :func:`reconnect` does the sleeping (through an injectable ``sleep``) and the
connecting (through the duck-typed client's ``close()`` and ``connect()``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

log = logging.getLogger(__name__)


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
    """Every reconnect attempt failed; the message says how many and the last error."""


def reconnect(
    client: Any,
    backoff: Backoff,
    *,
    sleep: Callable[[float], None],
    retry_on: tuple[type[BaseException], ...],
    after_connect: Callable[[], Any] | None = None,
) -> int:
    """Close ``client`` and connect it again, waiting ``backoff`` delays between tries.

    ``after_connect`` (e.g. sending configure again) runs after each successful ``connect()``
    and counts as part of the attempt. Exceptions in ``retry_on`` make the attempt fail and
    the next one start; any other exception propagates. Returns the number of the attempt
    that succeeded; raises :class:`ReconnectFailed` when all ``backoff.max_tries`` failed.
    """
    last: BaseException | None = None
    for attempt, delay in enumerate(backoff.delays(), start=1):
        try:
            client.close()
        except Exception:  # a broken socket may fail to close; it is dropped anyway
            pass
        if delay > 0:
            sleep(delay)
        try:
            client.connect()
            if after_connect is not None:
                after_connect()
        except retry_on as exc:
            last = exc
            log.info("reconnect attempt %d/%d failed: %s", attempt, backoff.max_tries, exc)
            continue
        return attempt
    raise ReconnectFailed(
        f"could not reconnect after {backoff.max_tries} attempts; last error: {last}"
    )
