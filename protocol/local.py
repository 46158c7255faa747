"""``LocalClient``: the game in process — every ``AgentClient`` method over a ``GameBackend``.

No socket and no thread: each call encodes its request as on the wire, a
:class:`protocol.session.GameSession` (the very code a :class:`GameServer` connection runs)
answers it, and the reply is decoded and validated by the same :func:`codec.read_reply`. So an
agent, a test or an evaluation worker plays the simulator directly and gets exactly the
replies it would get through ``cornershot serve`` (``tests/test_local_client.py`` checks it),
without a port, a server thread or the loopback copies.

::

    from protocol.local import LocalClient
    from simulator.backend import SimulatorBackend

    with LocalClient(lambda: SimulatorBackend(levels), dialect="sciencebirds") as client:
        client.configure(1)
        client.load_level(1)
        image = client.do_screenshot()       # (H, W, 3) uint8, as over TCP

Like a connection to the server, ``connect()`` starts a new game (a new backend from the
factory) and ``close()`` ends it (``backend.close()``); given a backend instance instead of
a factory, the client plays that one game and cannot reconnect once closed.
"""

from __future__ import annotations

import time
from typing import Any

from protocol import codec
from protocol.client import GameClient
from protocol.codec import MAX_PIXELS
from protocol.errors import ConnectionLost, ReplyMismatch, ServerTerminated
from protocol.messages import Dialect, describe
from protocol.session import BackendSource, BackendUnavailable, GameSession


class LocalClient(GameClient):
    """An in-process client (module docstring). ``backend``: a :class:`GameBackend` or a
    factory of them; ``round_id`` and ``time_limit_min`` as for :class:`GameServer`."""

    def __init__(self, backend: BackendSource, dialect: str | Dialect = "aibirds", *,
                 round_id: int = 1, time_limit_min: float | None = None,
                 max_pixels: int = MAX_PIXELS) -> None:
        super().__init__(dialect, max_pixels=max_pixels)
        if time_limit_min is not None and not time_limit_min > 0:
            raise ValueError(f"time_limit_min must be > 0 minutes, got {time_limit_min}")
        self._source = backend
        self._round_id = round_id
        self._time_limit_min = time_limit_min
        self._started = time.monotonic()  # the round's clock, as the server's: one per client
        self._session: GameSession | None = self._new_session()

    def time_up(self) -> bool:
        """True once ``time_limit_min`` has passed since the client was made."""
        limit = self._time_limit_min
        return limit is not None and time.monotonic() - self._started >= limit * 60.0

    def _new_session(self) -> GameSession:
        return GameSession(self._source, self.dialect, round_id=self._round_id,
                           time_limit_min=self._time_limit_min, time_up=self.time_up)

    @property
    def connected(self) -> bool:
        return self._session is not None

    @property
    def backend(self) -> Any:
        """The game being played (built on first use); ``ConnectionLost`` once closed."""
        if self._session is None:
            raise ConnectionLost("the local game is closed (call connect())")
        return self._session.backend

    def connect(self) -> LocalClient:
        """Start a new game (closing the current one); returns ``self``."""
        if not callable(self._source) and self._session is None:
            raise ConnectionLost("this LocalClient was given one backend, now closed; give it"
                                 " a factory to start new games")
        if callable(self._source):
            self.close()
            self._session = self._new_session()
        self.terminated = False
        return self

    def close(self) -> None:
        """End the game: ``backend.close()`` (idempotent)."""
        session, self._session = self._session, None
        if session is not None:
            session.close()

    def __enter__(self) -> LocalClient:
        return self

    def __repr__(self) -> str:
        state = "open" if self.connected else "closed"
        return f"LocalClient(dialect={self.dialect.value!r}, {state})"

    def _call(self, request: codec.Request, **read_args: Any) -> Any:
        mid = codec.request_mid(request)
        data = codec.encode_request(request, self.dialect)
        with self._lock:
            session = self._session
            if session is None:
                what = describe(mid)
                if self.terminated:
                    raise ServerTerminated(f"cannot send {what}: the game ended the round")
                raise ConnectionLost(f"cannot send {what}: the local game is closed")
            try:
                reply = session.handle(data[0], data[1:])
            except BackendUnavailable as exc:
                self.close()
                raise ConnectionLost(f"no game: {exc}") from exc
            # the parts as the server would send them: a screenshot is copied once, into
            # the caller's array
            reader = codec.BytesReader(*(reply if isinstance(reply, tuple) else (reply,)))
            try:
                value = codec.read_reply(mid, reader, self.dialect, max_pixels=self.max_pixels,
                                         **read_args)
            except ServerTerminated:
                self.terminated = True
                self.close()
                raise
            if reader.remaining:
                raise ReplyMismatch(f"{describe(mid)} reply: {reader.remaining} bytes more than"
                                    " its layout")
            return value
