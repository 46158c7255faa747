"""The protocol's errors. Every message says what was expected and what came.

::

    ProtocolError                 bad or implausible reply, malformed request, short buffer
    ├── ServerTerminated          the server's termination byte (time is up)
    ├── ConnectionLost            EOF or reset, refused connection, not connected
    └── RequestTimeout            no complete reply within the client's timeout

>>> issubclass(ServerTerminated, ProtocolError), issubclass(RequestTimeout, ProtocolError)
(True, True)
"""

from __future__ import annotations


class ProtocolError(Exception):
    """A reply or request that does not fit the protocol (short, implausible or unknown)."""


class ServerTerminated(ProtocolError):
    """The server sent its termination byte (0xFF anywhere, 0x02 in place of OK/ERR).

    The round is over: save state and stop. ``byte`` is the byte that came.
    """

    def __init__(self, message: str, byte: int = 0xFF) -> None:
        super().__init__(message)
        self.byte = byte


class ConnectionLost(ProtocolError):
    """The connection ended (EOF, reset, refused) or was never made."""


class RequestTimeout(ProtocolError):
    """The server did not send the complete reply within the timeout."""
