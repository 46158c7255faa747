"""The protocol's errors. Every message says what was expected and what came.

::

    ProtocolError                 bad or implausible reply, malformed request, short buffer
    ├── ReplyMismatch             a reply that does not fit its request: unknown state byte,
    │                             implausible score or size, bytes beyond the reply
    ├── ServerTerminated          the server's termination byte (time is up)
    ├── ConnectionLost            EOF or reset, refused connection, not connected
    └── RequestTimeout            no complete reply within the client's timeout

After a :class:`ReplyMismatch` nothing of that reply may be used (a stray byte can make a
lost level read as won): the client has closed the connection, the caller reconnects and
asks again.

>>> issubclass(ServerTerminated, ProtocolError), issubclass(ReplyMismatch, ProtocolError)
(True, True)
"""

from __future__ import annotations


class ProtocolError(Exception):
    """A reply or request that does not fit the protocol (short, implausible or unknown)."""


class ReplyMismatch(ProtocolError):
    """A reply that cannot be the answer to its request: the stream is out of step.

    Raised for a state byte the dialect does not have, a score, count, level or size beyond
    what a game sends, an OK byte other than 0/1, and bytes arriving beyond the reply's
    layout. The value read is not returned; the client closed the connection.
    """


class ServerTerminated(ProtocolError):
    """The server sent its termination byte (0xFF, or the 2014 server's 0x02).

    The round is over: save state and stop. ``byte`` is the byte that came.
    """

    def __init__(self, message: str, byte: int = 0xFF) -> None:
        super().__init__(message)
        self.byte = byte


class ConnectionLost(ProtocolError):
    """The connection ended (EOF, reset, refused) or was never made."""


class RequestTimeout(ProtocolError):
    """The server did not send the complete reply within the timeout."""
