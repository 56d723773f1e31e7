"""The server side of the WebSocket protocol (RFC 6455), on asyncio streams, as much as the viewer needs.

The viewer talks to one page on the same machine: text frames carry JSON, binary frames carry
images. What is implemented: the opening handshake (``Sec-WebSocket-Accept``), masked client
frames, fragmented messages, ping/pong and the closing handshake. Not implemented, because a
browser only uses them when asked: extensions (``permessage-deflate`` is simply not offered back)
and subprotocols.
"""

from __future__ import annotations

import asyncio
import base64
import hashlib
import struct

__all__ = ["accept_key", "WebSocket", "ConnectionClosed", "MAX_MESSAGE"]

# RFC 6455 §1.3: the GUID appended to the client's key before hashing.
_GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"

OP_CONT, OP_TEXT, OP_BINARY, OP_CLOSE, OP_PING, OP_PONG = 0x0, 0x1, 0x2, 0x8, 0x9, 0xA

# The page sends small JSON messages (a slider's value, a click); anything this large is not ours.
MAX_MESSAGE = 1 << 20
MAX_FRAGMENTS = 1024   # frames of one message


class ConnectionClosed(Exception):
    """The peer closed the connection (or broke the protocol, and we closed it)."""


def accept_key(key: str) -> str:
    """``Sec-WebSocket-Accept`` for a client's ``Sec-WebSocket-Key`` (RFC 6455 §4.2.2)."""
    return base64.b64encode(hashlib.sha1(key.strip().encode("ascii") + _GUID).digest()).decode("ascii")


def _unmask(data: bytes, mask: bytes) -> bytes:
    # XOR with the 4-byte mask repeated, done as one big-integer XOR rather than byte by byte.
    n = len(data)
    if n == 0:
        return data
    key = (mask * (n // 4 + 1))[:n]
    return (int.from_bytes(data, "little") ^ int.from_bytes(key, "little")).to_bytes(n, "little")


def _header(opcode: int, length: int) -> bytes:
    # Server frames are never masked (RFC 6455 §5.1) and always final (we never fragment).
    first = 0x80 | opcode
    if length < 126:
        return struct.pack("!BB", first, length)
    if length < 1 << 16:
        return struct.pack("!BBH", first, 126, length)
    return struct.pack("!BBQ", first, 127, length)


class WebSocket:
    """One open WebSocket connection over an asyncio (reader, writer) pair, after the handshake."""

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        self.reader = reader
        self.writer = writer
        self.closed = False
        self._send_lock = asyncio.Lock()

    async def _write(self, opcode: int, payload: bytes) -> None:
        if self.closed:
            raise ConnectionClosed()
        async with self._send_lock:
            try:
                self.writer.write(_header(opcode, len(payload)))
                self.writer.write(payload)
                await self.writer.drain()
            except (ConnectionError, RuntimeError) as e:
                self.closed = True
                raise ConnectionClosed() from e

    async def send_text(self, text: str) -> None:
        await self._write(OP_TEXT, text.encode("utf-8"))

    async def send_binary(self, data: bytes) -> None:
        await self._write(OP_BINARY, bytes(data))

    async def _read_frame(self):
        try:
            b0, b1 = await self.reader.readexactly(2)
            length = b1 & 0x7F
            if length == 126:
                (length,) = struct.unpack("!H", await self.reader.readexactly(2))
            elif length == 127:
                (length,) = struct.unpack("!Q", await self.reader.readexactly(8))
            if length > MAX_MESSAGE:
                await self.close(1009)
                raise ConnectionClosed()
            if not b1 & 0x80:
                # A client must mask every frame (RFC 6455 §5.1): close with a protocol error.
                await self.close(1002)
                raise ConnectionClosed()
            mask = await self.reader.readexactly(4)
            payload = _unmask(await self.reader.readexactly(length), mask)
        except (asyncio.IncompleteReadError, ConnectionError) as e:
            self.closed = True
            raise ConnectionClosed() from e
        return bool(b0 & 0x80), b0 & 0x0F, payload

    async def receive(self):
        """The next whole message: ``str`` for text, ``bytes`` for binary. Answers pings on the way;
        raises :class:`ConnectionClosed` when the peer closes."""
        parts, kind, size = [], None, 0
        while True:
            fin, opcode, payload = await self._read_frame()
            if opcode == OP_PING:
                await self._write(OP_PONG, payload)
                continue
            if opcode == OP_PONG:
                continue
            if opcode == OP_CLOSE:
                code = struct.unpack("!H", payload[:2])[0] if len(payload) >= 2 else 1000
                await self.close(code if code in (1000, 1001) else 1000)
                raise ConnectionClosed()
            if opcode in (OP_TEXT, OP_BINARY):
                if kind is not None:
                    await self.close(1002)
                    raise ConnectionClosed()
                kind = opcode
            elif opcode != OP_CONT or kind is None:
                await self.close(1002)
                raise ConnectionClosed()
            parts.append(payload)
            size += len(payload)
            # Also a bound on the count: empty continuation frames would grow the list for free.
            if size > MAX_MESSAGE or len(parts) > MAX_FRAGMENTS:
                await self.close(1009)
                raise ConnectionClosed()
            if fin:
                data = b"".join(parts)
                if kind == OP_TEXT:
                    try:
                        return data.decode("utf-8")
                    except UnicodeDecodeError:
                        await self.close(1007)
                        raise ConnectionClosed() from None
                return data

    async def close(self, code: int = 1000) -> None:
        """Send a close frame (once) and close the connection."""
        if self.closed:
            return
        try:
            await self._write(OP_CLOSE, struct.pack("!H", code))
        except ConnectionClosed:
            pass
        self.closed = True
        try:
            self.writer.close()
        except (ConnectionError, RuntimeError):
            pass
