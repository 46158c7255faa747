"""The resilience boundary: a bug in vision, the strategy or a drawing costs one fallback.

Every place where the agent runs code whose failure must not end the round — vision on a
screenshot, the policy's choice, the overlay, the score read after a win, and (one level up) a
whole attempt — goes through :meth:`Guard.run`: the work, and what to use instead if it raises.
The failure is one event line (name ``<what>_failed``); with ``strict=True`` (the tests) it is
raised instead, so that a swallowed bug fails them. Connection errors and the termination
byte are not bugs: they pass through to the loop, which reconnects or stops.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TypeVar

from agent.connection import CONNECTION_ERRORS
from agent.records import EventLog

T = TypeVar("T")


class Guard:
    """See the module docstring; ``events`` receives one line per failure."""

    def __init__(self, events: EventLog, *, strict: bool = False) -> None:
        self.events = events
        self.strict = strict

    def run(self, what: str, work: Callable[[], T], fallback: Callable[[str], T], *,
            instead: str, level: int | None = None) -> T:
        """``work()``; if it raises (anything but a connection error), one event line —
        "<what> failed (<error>); <instead>" — and ``fallback(error text)``."""
        try:
            return work()
        except CONNECTION_ERRORS:
            raise
        except Exception as exc:  # the one resilience boundary (see the module docstring)
            if self.strict:
                raise
            error = f"{type(exc).__name__}: {exc}"
            logging.getLogger(__name__).debug("%s failed", what, exc_info=exc)
            self.events(f"{what}_failed", f"level {level}: {what} failed ({error}); {instead}",
                        level=level, error=type(exc).__name__)
            return fallback(error)
