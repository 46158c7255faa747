"""The AIBirds TCP protocol: message codec, client, server and backends.

The error hierarchy and the game states are importable from here; so are the client and
the server (loaded on first use, so that importing ``protocol`` stays cheap).

>>> from protocol import ProtocolError, ServerTerminated
>>> issubclass(ServerTerminated, ProtocolError)
True
"""

from __future__ import annotations

from typing import Any

from protocol.errors import ConnectionLost, ProtocolError, RequestTimeout, ServerTerminated
from protocol.gamestate import GameState

__all__ = [
    "AgentClient",
    "ConnectionLost",
    "GameServer",
    "GameState",
    "ProtocolError",
    "RequestTimeout",
    "ServerTerminated",
]


def __getattr__(name: str) -> Any:
    if name == "AgentClient":
        from protocol.client import AgentClient

        return AgentClient
    if name == "GameServer":
        from protocol.server import GameServer

        return GameServer
    raise AttributeError(f"module 'protocol' has no attribute {name!r}")
