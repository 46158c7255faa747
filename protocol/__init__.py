"""The AIBirds TCP protocol: message table, codec, clients, server and backends.

Read in this order: :mod:`protocol.messages` (the table), :mod:`protocol.codec` (bytes ↔
values), :mod:`protocol.backend` (the game interface), :mod:`protocol.session` (one game
behind the protocol), :mod:`protocol.server` and :mod:`protocol.client` (the two ends of the
socket), :mod:`protocol.local` (the in-process client).

>>> from protocol import ProtocolError, ServerTerminated
>>> issubclass(ServerTerminated, ProtocolError)
True
"""

from __future__ import annotations

from protocol.client import AgentClient, GameClient
from protocol.errors import (
    ConnectionLost,
    ProtocolError,
    ReplyMismatch,
    RequestTimeout,
    ServerTerminated,
)
from protocol.gamestate import GameState
from protocol.local import LocalClient
from protocol.server import GameServer

__all__ = [
    "AgentClient",
    "ConnectionLost",
    "GameClient",
    "GameServer",
    "GameState",
    "LocalClient",
    "ProtocolError",
    "ReplyMismatch",
    "RequestTimeout",
    "ServerTerminated",
]
