"""``GameSession``: one client's game behind the protocol — a request in, its reply bytes out.

No sockets here. The server (:mod:`protocol.server`) runs one session per connection and
:class:`protocol.local.LocalClient` runs one in process, so both answer every request with
the same bytes. A session:

- builds its backend lazily, at the first request that needs it (a connection that never
  asks anything costs no game); a factory that fails raises :class:`BackendUnavailable`;
- answers an unknown MID with the 1-byte ERR, and every request after the round's time limit
  with the termination byte 0xFF;
- turns polar shots into Cartesian ones (dx = −r·cos θ, dy = r·sin θ) before the backend sees
  them; a 4-int polar shot is taken from the backend's :meth:`~GameBackend.focus_point`;
- gives a request the backend cannot serve (it raises, or the request is malformed) the
  refusal of the reply's shape (0, a 0×0 screenshot, empty text, zero scores), logged.

Example::

    session = GameSession(StaticBackend, "sciencebirds")
    session.handle(MID.GET_STATE, b"")          # b'\\x05'
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import Any

from protocol import codec
from protocol.backend import GameBackend, Shot
from protocol.codec import (
    AbsoluteShotRequest,
    Command,
    Configure,
    GamePolarShotRequest,
    GroundTruthShot,
    LoadLevel,
    NoveltyDescription,
    NoveltyLikelihood,
    SetSimulationSpeed,
    ShootSequence,
    ShotRequest,
)
from protocol.errors import ProtocolError
from protocol.messages import (
    ERR,
    FAST_SHOTS,
    MAX_SEQUENCE,
    MESSAGES,
    MID,
    SEQUENCES,
    TERMINATE,
    Dialect,
    PlayingMode,
    describe,
)

log = logging.getLogger("protocol.server")

#: A reply: bytes, or parts for one scatter-gather send (a screenshot's pixels are not copied).
ReplyParts = bytes | bytearray | tuple[bytes | memoryview, ...]

BackendSource = GameBackend | Callable[[], GameBackend]


class BackendUnavailable(RuntimeError):
    """The backend factory failed: this session has no game (the server closes the
    connection)."""


class GameSession:
    """One client's game: :meth:`handle` turns a request into its reply (module docstring).

    ``backend``: a :class:`GameBackend`, or a factory called at the first request that needs
    one. ``round_id`` is the round byte sent to accepted teams; ``time_limit_min`` fills the
    time-limit byte of the configure reply (rounded up) and the 68 reply (in seconds);
    ``time_up()`` tells when the round is over. ``name`` names the client in log lines.
    """

    def __init__(self, backend: BackendSource, dialect: str | Dialect = "aibirds", *,
                 round_id: int = 1, time_limit_min: float | None = None,
                 time_up: Callable[[], bool] | None = None, name: str = "local") -> None:
        if not 1 <= round_id <= 254:
            raise ValueError(f"round_id must be 1-254, got {round_id}")
        self.dialect = Dialect(dialect)
        self.round_id = round_id
        self.time_limit_min = time_limit_min
        self.name = name
        self._time_up = time_up or (lambda: False)
        self._source = backend
        self._backend: GameBackend | None = backend if isinstance(backend, GameBackend) else None
        self._mode = int(PlayingMode.TRAINING)
        self.closed = False

    # ----------------------------------------------------------------------- lifecycle
    @property
    def backend(self) -> GameBackend:
        """The game, built on first use (:class:`BackendUnavailable` if the factory fails)."""
        if self._backend is None:
            if self.closed:
                raise BackendUnavailable("the session is closed")
            factory = self._source
            assert callable(factory)
            try:
                self._backend = factory()
            except Exception as exc:  # a broken factory costs this client its game only
                raise BackendUnavailable(f"the backend factory failed: {exc!r}") from exc
        return self._backend

    @property
    def has_backend(self) -> bool:
        return self._backend is not None

    def close(self) -> None:
        """Close the backend if one was built (idempotent; its failure is logged)."""
        backend, self._backend = self._backend, None
        self.closed = True
        if backend is not None:
            try:
                backend.close()
            except Exception as exc:
                log.warning("client %s: backend.close() failed: %r", self.name, exc)

    # ----------------------------------------------------------------------- requests
    def handle(self, mid: int, body: bytes) -> ReplyParts:
        """The reply to one request: ``mid`` and its body (optional tail included)."""
        if mid not in MESSAGES:
            return bytes((TERMINATE if self._time_up() else ERR,))
        if self._time_up():
            return bytes((TERMINATE,))
        return self._reply(MID(mid), body)

    def _reply(self, mid: MID, body: bytes) -> ReplyParts:
        """The reply bytes to one request; the backend's failures become refusals."""
        backend = self.backend
        n_shots = body[0] if mid in SEQUENCES and body else 0
        try:
            request = codec.decode_body(mid, body, self.dialect)
            return self._dispatch(backend, request)
        except (ProtocolError, ValueError, NotImplementedError) as exc:
            log.warning("client %s: %s refused: %s", self.name, describe(mid), exc)
        except Exception as exc:
            log.exception("client %s: backend failed on %s: %r", self.name, describe(mid), exc)
        return codec.error_reply(
            mid, self.dialect, n_levels=self._n_levels(backend), n_shots=n_shots
        )

    # ----------------------------------------------------------------------- dispatch
    @staticmethod
    def _n_levels(backend: GameBackend) -> int:
        try:
            return max(0, min(255, int(backend.number_of_levels())))
        except Exception:
            return 0

    @staticmethod
    def _shot(s: ShotRequest) -> Shot:
        if s.polar:
            dx, dy = codec.polar_to_cartesian(s.a, s.b)
        else:
            dx, dy = s.a, s.b
        return Shot(s.fx, s.fy, dx, dy, s.t1, s.t2)

    @staticmethod
    def _polar_from_game_focus(backend: GameBackend, s: GamePolarShotRequest) -> Shot:
        focus = backend.focus_point()
        if focus is None:
            raise NotImplementedError("a 4-int polar shot needs the game's focus point, which"
                                      " this backend does not give")
        dx, dy = codec.polar_to_cartesian(s.r, s.theta_100)
        return Shot(focus[0], focus[1], dx, dy, s.t1, s.t2)

    def _scores(self, backend: GameBackend, scores: list[int]) -> list[int]:
        if self.dialect.is_science_birds:
            return [int(s) for s in scores]
        n = self._n_levels(backend)  # aibirds: exactly the count the configure reply gave
        return ([int(s) for s in scores] + [0] * n)[:n]

    def _configure(self, backend: GameBackend, req: Configure) -> ReplyParts:
        round_, limit, levels = backend.configure(req.team_id, req.mode)
        if req.mode is not None:
            self._mode = req.mode
        if self.time_limit_min is not None:
            limit = math.ceil(self.time_limit_min)
        reply = (self.round_id if round_ else 0, max(0, min(255, int(limit))),
                 max(0, min(255, int(levels))))
        return codec.encode_reply(MID.CONFIGURE, reply, self.dialect)

    def _shots(self, backend: GameBackend, req: codec.Request) -> ReplyParts | None:
        d = self.dialect
        if isinstance(req, ShotRequest):
            ok = backend.shoot(self._shot(req), fast=req.mid in FAST_SHOTS)
            return codec.encode_reply(req.mid, ok, d)
        if isinstance(req, AbsoluteShotRequest):
            shot = Shot(None, None, req.x, req.y, req.t1, req.t2)
            return codec.encode_reply(req.mid, backend.shoot(shot, fast=req.mid in FAST_SHOTS), d)
        if isinstance(req, GamePolarShotRequest):
            shot = self._polar_from_game_focus(backend, req)
            return codec.encode_reply(req.mid, backend.shoot(shot, fast=req.mid in FAST_SHOTS), d)
        if isinstance(req, ShootSequence):
            if len(req.shots) > MAX_SEQUENCE:
                raise ValueError(f"at most {MAX_SEQUENCE} shots per sequence, got {len(req.shots)}")
            fast = req.mid in FAST_SHOTS
            results = [bool(backend.shoot(self._shot(s), fast=fast)) for s in req.shots]
            return codec.encode_reply(req.mid, results, d)
        if isinstance(req, GroundTruthShot):
            shot = Shot(None, None, req.x, req.y, req.t1, req.t2)
            frames = backend.shoot_and_record_ground_truth(shot, req.frequency)
            return codec.encode_reply(MID.SHOOT_AND_RECORD_GROUND_TRUTH, frames, d)
        return None

    def _sailon(self, backend: GameBackend, req: codec.Request) -> ReplyParts | None:
        d = self.dialect
        if isinstance(req, NoveltyLikelihood):
            ok = backend.report_novelty_likelihood(
                req.likelihood, req.non_likelihood, req.object_ids, req.level, req.description)
            return codec.encode_reply(MID.REPORT_NOVELTY_LIKELIHOOD, ok, d)
        if isinstance(req, NoveltyDescription):
            ok = backend.report_novelty_description(req.text)
            return codec.encode_reply(MID.REPORT_NOVELTY_DESCRIPTION, ok, d)
        if isinstance(req, Command) and req.mid is MID.READY_FOR_NEW_SET:
            info = backend.ready_for_new_set(self._mode)
            if self.time_limit_min is not None:
                info = info._replace(time_limit=math.ceil(self.time_limit_min * 60))
            return codec.encode_reply(MID.READY_FOR_NEW_SET, info, d)
        return None

    def _dispatch(self, backend: GameBackend, req: codec.Request) -> ReplyParts:
        d = self.dialect
        if isinstance(req, Configure):
            return self._configure(backend, req)
        reply = self._shots(backend, req)
        if reply is None:
            reply = self._sailon(backend, req)
        if reply is not None:
            return reply
        if isinstance(req, LoadLevel):
            return codec.encode_reply(MID.LOAD_LEVEL, backend.load_level(req.level), d)
        if isinstance(req, SetSimulationSpeed):
            ok = backend.set_simulation_speed(req.speed)
            return codec.encode_reply(MID.SET_SIMULATION_SPEED, ok, d)
        assert isinstance(req, Command)
        return self._command(backend, req.mid)

    def _command(self, backend: GameBackend, m: MID) -> ReplyParts:
        d = self.dialect
        if m is MID.DO_SCREENSHOT:
            return codec.screenshot_parts(backend.screenshot())
        if m in (MID.GET_GROUND_TRUTH_WITH_SCREENSHOT, MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT):
            text = backend.ground_truth(m is MID.GET_NOISY_GROUND_TRUTH_WITH_SCREENSHOT)
            return (codec.encode_text(text), *codec.screenshot_parts(backend.screenshot()))
        handlers: dict[MID, Callable[[], Any]] = {
            MID.GET_STATE: backend.state,
            MID.GET_BEST_SCORES: lambda: self._scores(backend, backend.best_scores()),
            MID.GET_MY_SCORE: lambda: self._scores(backend, backend.my_scores()),
            MID.GET_CURRENT_LEVEL: backend.current_level,
            MID.GET_NUMBER_OF_LEVELS: backend.number_of_levels,
            MID.FULLY_ZOOM_OUT: backend.zoom_out,
            MID.FULLY_ZOOM_IN: backend.zoom_in,
            MID.CLICK_IN_CENTRE: backend.click_in_centre,
            MID.RESTART_LEVEL: backend.restart_level,
            MID.LOAD_NEXT_AVAILABLE_LEVEL: backend.load_next_available_level,
            MID.GET_GROUND_TRUTH_WITHOUT_SCREENSHOT: lambda: backend.ground_truth(False),
            MID.GET_NOISY_GROUND_TRUTH_WITHOUT_SCREENSHOT: lambda: backend.ground_truth(True),
            MID.GET_CURRENT_LEVEL_SCORE: backend.current_level_score,
            MID.GET_NOVELTY_INFO: backend.novelty_info,
        }
        return codec.encode_reply(m, handlers[m](), d)
