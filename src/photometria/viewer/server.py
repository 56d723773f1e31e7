"""The viewer's HTTP and WebSocket server: asyncio from the standard library, on 127.0.0.1 only
(docs/viewer.md).

Safety, because a local server is reachable by every web page the user opens:

- it binds the loopback address, never all interfaces;
- every request (page, assets, WebSocket) must carry the random token of the URL the server
  printed, else 403; the token is compared in constant time;
- the ``Host`` header must name this server (127.0.0.1 or localhost at its port), which stops DNS
  rebinding; a WebSocket handshake whose ``Origin`` is not the page's own is refused (403);
- the server sends only its own packaged assets, chosen from a fixed list, and the page cannot
  name a file: the controls set scene values, never file names;
- bad input from the page is a message back to the page, never the end of the server.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import secrets
import signal
import sys
from importlib import resources
from urllib.parse import parse_qs, urlsplit

from ..errors import PhotometriaError
from .websocket import ConnectionClosed, WebSocket, accept_key

__all__ = ["ViewerServer", "ASSETS"]

HOST = "127.0.0.1"
MAX_REQUEST = 16384
MAX_QUEUED_TEXTS = 256   # replies waiting for a slow page; the oldest go first
REQUEST_TIMEOUT = 10.0

# URL path -> (file in viewer/static, content type). Nothing else is ever served.
ASSETS = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/viewer.js": ("viewer.js", "text/javascript; charset=utf-8"),
    "/viewer.css": ("viewer.css", "text/css; charset=utf-8"),
}

_REASONS = {200: "OK", 400: "Bad Request", 403: "Forbidden", 404: "Not Found", 405: "Method Not Allowed",
            426: "Upgrade Required", 431: "Request Header Fields Too Large"}


class _Client:
    """One page's WebSocket: text messages in order, and only the newest frame of each side (a
    frame not yet sent when a newer one arrives is dropped: a slow page skips frames, it never
    falls behind)."""

    def __init__(self, ws: WebSocket):
        self.ws = ws
        self.texts: list = []
        self.frames: dict = {}
        self.wake = asyncio.Event()

    def push(self, message):
        if isinstance(message, (bytes, bytearray)):
            # Side is the first key of the header: cheap to find without parsing the JSON.
            side = bytes(message[4:40]).split(b'"side":"', 1)[-1][:1]
            self.frames[side] = message
        else:
            # A page that sends faster than it reads gets the newest replies, not an ever longer queue.
            if len(self.texts) >= MAX_QUEUED_TEXTS:
                del self.texts[0]
            self.texts.append(message)
        self.wake.set()

    async def sender(self):
        while True:
            await self.wake.wait()
            self.wake.clear()
            while self.texts or self.frames:
                if self.texts:
                    text = self.texts.pop(0)
                    await self.ws.send_text(text)
                    continue
                side = next(iter(self.frames))
                await self.ws.send_binary(self.frames.pop(side))


class ViewerServer:
    """Serve ``engine`` (a :class:`photometria.viewer.engine.Engine`-like object with ``start``,
    ``stop`` and ``submit``) on 127.0.0.1:``port`` (0: any free port)."""

    def __init__(self, make_engine, port: int = 0, token: str | None = None):
        self._make_engine = make_engine
        self.requested_port = int(port)
        self.token = token or secrets.token_urlsafe(24)
        self.port = None
        self.clients: set = set()
        self._server = None
        self._loop = None
        self.engine = None

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}/?token={self.token}"

    # --- publishing (from the engine's thread) ------------------------------------------------
    def publish(self, message):
        """Thread-safe: hand a message (dict or packed frame) to every connected page."""
        if isinstance(message, dict):
            message = json.dumps(message, separators=(",", ":"), allow_nan=False)
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        try:
            loop.call_soon_threadsafe(self._broadcast, message)
        except RuntimeError:  # the loop closed meanwhile: we are stopping
            pass

    def _broadcast(self, message):
        for c in list(self.clients):
            c.push(message)

    # --- serving ------------------------------------------------------------------------------
    async def start(self):
        self._loop = asyncio.get_running_loop()
        self._server = await asyncio.start_server(self._handle, host=HOST, port=self.requested_port,
                                                  limit=MAX_REQUEST)
        self.port = self._server.sockets[0].getsockname()[1]
        self.engine = self._make_engine(self.publish)
        self.engine.start()

    async def close(self):
        if self._server is not None:
            self._server.close()
        for c in list(self.clients):
            await c.ws.close(1001)
        if self.engine is not None:
            await asyncio.get_running_loop().run_in_executor(None, self.engine.stop)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        try:
            await self._serve(reader, writer)
        except (ConnectionError, asyncio.IncompleteReadError, asyncio.TimeoutError, asyncio.LimitOverrunError):
            pass
        except asyncio.CancelledError:
            raise
        except Exception:  # noqa: BLE001 -- a bug handling one request must not stop the server
            import traceback
            traceback.print_exc(file=sys.stderr)
        finally:
            try:
                writer.close()
            except (ConnectionError, RuntimeError):
                pass

    async def _respond(self, writer, status: int, body: bytes = b"", content_type="text/plain; charset=utf-8",
                       extra=()):
        head = [f"HTTP/1.1 {status} {_REASONS.get(status, 'Error')}",
                f"Content-Type: {content_type}", f"Content-Length: {len(body)}",
                "Cache-Control: no-store", "X-Content-Type-Options: nosniff",
                # The token is in the URL: no Referer may carry it elsewhere.
                "Referrer-Policy: no-referrer", "X-Frame-Options: DENY", "Connection: close", *extra]
        writer.write(("\r\n".join(head) + "\r\n\r\n").encode("latin-1") + body)
        await writer.drain()

    async def _serve(self, reader, writer):
        try:
            raw = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), REQUEST_TIMEOUT)
        except asyncio.LimitOverrunError:
            await self._respond(writer, 431, b"request too large\n")
            return
        lines = raw.decode("latin-1").split("\r\n")
        parts = lines[0].split(" ")
        if len(parts) != 3 or not parts[2].startswith("HTTP/1."):
            await self._respond(writer, 400, b"bad request\n")
            return
        method, target, _ = parts
        headers = {}
        for line in lines[1:]:
            if ":" in line:
                k, v = line.split(":", 1)
                headers[k.strip().lower()] = v.strip()
        if method not in ("GET", "HEAD"):
            await self._respond(writer, 405, b"only GET\n", extra=("Allow: GET",))
            return
        if headers.get("host") not in self._hosts():
            await self._respond(writer, 403, f"forbidden: open the address photometria view printed, "
                                             f"http://{HOST}:{self.port}/?token=...\n".encode("ascii"))
            return
        url = urlsplit(target)
        token = parse_qs(url.query).get("token", [""])[0]
        if not hmac.compare_digest(token.encode("utf-8", "replace"), self.token.encode("utf-8")):
            await self._respond(writer, 403, b"forbidden: this needs the URL with the token that "
                                             b"photometria view printed\n")
            return
        if url.path == "/ws":
            await self._websocket(reader, writer, headers)
            return
        if url.path not in ASSETS:
            await self._respond(writer, 404, b"not found\n")
            return
        name, content_type = ASSETS[url.path]
        body = resources.files("photometria.viewer").joinpath("static", name).read_bytes()
        extra = ()
        if name == "index.html":
            body = body.replace(b"{{TOKEN}}", self.token.encode("ascii"))
            sockets = " ".join(f"ws://{h}" for h in self._hosts())
            extra = (f"Content-Security-Policy: default-src 'self'; connect-src {sockets}; "
                     "img-src 'self' data: blob:; style-src 'self'; script-src 'self'; frame-ancestors 'none'",)
        await self._respond(writer, 200, b"" if method == "HEAD" else body, content_type, extra)

    def _hosts(self) -> tuple:
        """The Host headers this server answers to: the address it printed, only. (A DNS-rebinding
        page names another host; "localhost" would be a second origin for the WebSocket check.)"""
        return (f"{HOST}:{self.port}",)

    async def _websocket(self, reader, writer, headers):
        origin = headers.get("origin")
        # The page's own origin: the address it was loaded from (127.0.0.1 or localhost, this port).
        if origin not in tuple(f"http://{h}" for h in self._hosts()):
            await self._respond(writer, 403, b"forbidden: WebSocket from another origin\n")
            return
        key = headers.get("sec-websocket-key", "")
        if headers.get("upgrade", "").lower() != "websocket" or "upgrade" not in headers.get("connection", "").lower() \
                or headers.get("sec-websocket-version") != "13" or not key or not key.isascii():
            await self._respond(writer, 426, b"a WebSocket (version 13) handshake is expected\n",
                                extra=("Sec-WebSocket-Version: 13",))
            return
        writer.write(("HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                      f"Sec-WebSocket-Accept: {accept_key(headers['sec-websocket-key'])}\r\n\r\n").encode("latin-1"))
        await writer.drain()
        ws = WebSocket(reader, writer)
        client = _Client(ws)
        self.clients.add(client)
        sender = asyncio.create_task(client.sender())
        try:
            self.engine.submit({"type": "hello"})
            while True:
                text = await ws.receive()
                if isinstance(text, bytes):
                    client.push(json.dumps({"type": "error", "message": "binary messages are not understood",
                                            "path": None}))
                    continue
                self._message(client, text)
        except ConnectionClosed:
            pass
        finally:
            self.clients.discard(client)
            sender.cancel()
            await ws.close()

    def _message(self, client, text: str):
        """One message from a page; a bad one is answered with an error, the connection stays."""
        try:
            try:
                msg = json.loads(text)
            except ValueError:
                raise PhotometriaError("a message that is not JSON", "a JSON object") from None
            if not isinstance(msg, dict):
                raise PhotometriaError("a message that is not a JSON object", '{"type": ...}')
            self.engine.submit(msg)
        except PhotometriaError as e:
            client.push(json.dumps({"type": "error", "message": str(e), "path": e.key}))
        except (TypeError, ValueError, KeyError, RecursionError) as e:
            client.push(json.dumps({"type": "error", "message": f"malformed message: {type(e).__name__}",
                                    "path": None}))


def serve(make_engine, port: int = 0, on_ready=None) -> int:
    """Run the viewer until Ctrl-C or SIGTERM; returns the exit status (0)."""

    async def main():
        server = ViewerServer(make_engine, port)
        await server.start()
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, stop.set)
            except (NotImplementedError, RuntimeError):  # pragma: no cover - not on POSIX
                signal.signal(sig, lambda *_: loop.call_soon_threadsafe(stop.set))
        if on_ready is not None:
            on_ready(server)
        await stop.wait()
        await server.close()
        return 0

    return asyncio.run(main())
