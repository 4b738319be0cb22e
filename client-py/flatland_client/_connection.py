"""One WebSocket connection to the server: binary protobuf frames with a common header."""

import asyncio
import ssl
import time
import urllib.parse
from typing import Callable, Optional

import websockets

from .errors import FlatlandError

# What the server's refusals of a WebSocket upgrade mean (docs/protocol.md).
REFUSALS = {
    401: "a wrong or missing token",
    403: "the server takes no robot (no robot token configured)",
    404: "no such endpoint (a server without --source robot has no /robot)",
    409: "a robot is already connected",
}

# The largest message accepted from the server: a full map snapshot at an unlimited budget.
MAX_MESSAGE_BYTES = 64 << 20


def ssl_context(url: str, ca_file: Optional[str]) -> Optional[ssl.SSLContext]:
    """The TLS context for a wss:// or https:// URL (checked against ``ca_file`` or the
    system's store, and against the URL's host); None for plain URLs."""
    if urllib.parse.urlsplit(url).scheme not in ("wss", "https"):
        return None
    return ssl.create_default_context(cafile=ca_file)


def auth_headers(token: Optional[str]) -> dict:
    return {"Authorization": f"Bearer {token}"} if token else {}


class Connection:
    """Sends messages with a fresh header (sequence number, send time) and hands every
    message received, parsed as ``incoming``, to ``on_message`` from a reader task."""

    def __init__(self, socket, incoming, on_message: Callable[[object], None]):
        self._socket = socket
        self._incoming = incoming
        self._on_message = on_message
        self._seq = 0
        self.closed = asyncio.get_running_loop().create_future()
        self._reader = asyncio.create_task(self._read())

    @classmethod
    async def open(cls, url: str, subprotocol: str, token: Optional[str],
                   ca_file: Optional[str], incoming,
                   on_message: Callable[[object], None]) -> "Connection":
        try:
            socket = await websockets.connect(
                url, subprotocols=[subprotocol], extra_headers=auth_headers(token),
                ssl=ssl_context(url, ca_file), max_size=MAX_MESSAGE_BYTES, open_timeout=10)
        except websockets.InvalidStatusCode as refused:
            raise FlatlandError(f"HTTP {refused.status_code}",
                                f"{url}: {REFUSALS.get(refused.status_code, 'refused')}") from None
        except (OSError, asyncio.TimeoutError, websockets.InvalidHandshake) as failed:
            raise FlatlandError("UNAVAILABLE", f"{url}: {failed or type(failed).__name__}") from None
        return cls(socket, incoming, on_message)

    async def send(self, message) -> int:
        """Sends ``message`` (a ClientMessage or RobotMessage); its sequence number."""
        self._seq += 1
        message.header.seq = self._seq
        message.header.sent_unix_us = time.time_ns() // 1000
        await self._socket.send(message.SerializeToString())
        return self._seq

    async def close(self) -> None:
        await self._socket.close()
        await asyncio.gather(self._reader, return_exceptions=True)

    async def _read(self) -> None:
        reason = "closed"
        try:
            async for data in self._socket:
                if isinstance(data, str):
                    continue  # the protocol is binary only
                message = self._incoming()
                message.ParseFromString(data)
                self._on_message(message)
        except websockets.ConnectionClosed as closed:
            reason = f"closed: {closed}"
        finally:
            if not self.closed.done():
                self.closed.set_result(reason)


class Endpoint:
    """A client of one Connection (``self._connection``): ``async with`` closes it."""

    _connection: Optional[Connection] = None

    async def __aenter__(self):
        return self

    async def __aexit__(self, *exc) -> None:
        await self.close()

    async def close(self) -> None:
        if self._connection:
            await self._connection.close()
