"""A minimal Chrome DevTools Protocol client for the viewer's bench: Chromium started directly,
one page driven over its DevTools WebSocket with ``Runtime.evaluate`` and
``Input.dispatchMouseEvent`` only.

Why not Playwright here (the tests use it): Playwright enables the ``Network`` domain on every
page, and with it Chromium reports each WebSocket frame the page receives to the driver, as
base64, forwarded on to Python. For the viewer's raw 1.2 MB frames that costs the browser
process, Playwright's Node driver and this script together about as much CPU as drawing the
frame: on two cores a cost no user has, taken from the renderer. This client enables no
domain, so Chromium sends it nothing but the answers to its own commands.

Standard library only: ``subprocess``, ``socket``, ``json``, and the client side of RFC 6455
(masked frames out, unmasked in).
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import socket
import struct
import subprocess
import tempfile
import threading
import time
import urllib.request

__all__ = ["Chromium"]

_LISTENING = re.compile(r"DevTools listening on (ws://127\.0\.0\.1:(\d+)/\S+)")


class _Socket:
    """The client side of one WebSocket (text messages only, as DevTools speaks)."""

    def __init__(self, url: str):
        m = re.match(r"ws://([^/:]+):(\d+)(/.*)", url)
        host, port, path = m.group(1), int(m.group(2)), m.group(3)
        self.sock = socket.create_connection((host, port))
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        key = base64.b64encode(os.urandom(16)).decode("ascii")
        # No Origin header: DevTools refuses WebSockets from a web origin it was not told to allow.
        self.sock.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode("ascii"))
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("DevTools closed the connection during the handshake")
            head += chunk
        head, self.buffer = head.split(b"\r\n\r\n", 1)
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise ConnectionError(head.decode("latin-1"))
        self.lock = threading.Lock()

    def send(self, text: str):
        data = text.encode("utf-8")
        n = len(data)
        head = bytes([0x81])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack("!Q", n)
        mask = os.urandom(4)
        key = (mask * (n // 4 + 1))[:n]
        masked = (int.from_bytes(data, "little") ^ int.from_bytes(key, "little")).to_bytes(n, "little") if n else b""
        with self.lock:
            self.sock.sendall(head + mask + masked)

    def _read(self, n: int) -> bytes:
        while len(self.buffer) < n:
            chunk = self.sock.recv(1 << 16)
            if not chunk:
                raise ConnectionError("DevTools closed the connection")
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def receive(self) -> str:
        parts = []
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack("!H", self._read(2))
            elif n == 127:
                (n,) = struct.unpack("!Q", self._read(8))
            payload = self._read(n)
            opcode = b0 & 0x0F
            if opcode == 0x8:
                raise ConnectionError("DevTools closed the connection")
            if opcode in (0x9, 0xA):
                continue  # ping / pong: DevTools sends none; nothing to answer here
            parts.append(payload)
            if b0 & 0x80:
                return b"".join(parts).decode("utf-8")


class Chromium:
    """Chromium (headless) showing ``url`` in one page of ``width``×``height`` CSS pixels."""

    def __init__(self, executable: str, url: str, width: int = 1300, height: int = 900, args=()):
        self.profile = tempfile.mkdtemp(prefix="photometria-bench-chromium-")
        self.proc = subprocess.Popen(
            [executable, *args, "--remote-debugging-port=0", f"--user-data-dir={self.profile}",
             f"--window-size={width},{height}", "--no-first-run", "--no-default-browser-check", url],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        port = None
        end = time.monotonic() + 60
        while port is None and time.monotonic() < end:
            line = self.proc.stderr.readline()
            if not line:
                break
            m = _LISTENING.search(line)
            if m:
                port = int(m.group(2))
        if port is None:
            self.close()
            raise RuntimeError("Chromium did not open its DevTools port")
        # Keep reading its stderr, so that Chromium never blocks on a full pipe.
        threading.Thread(target=lambda: [None for _ in self.proc.stderr], daemon=True).start()
        page = None
        while page is None and time.monotonic() < end:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list") as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            page = pages[0] if pages else None
            if page is None:
                time.sleep(0.1)
        self.ws = _Socket(page["webSocketDebuggerUrl"])
        self._next = 0
        self._answers = {}
        self._cond = threading.Condition()
        threading.Thread(target=self._reader, daemon=True).start()

    def _reader(self):
        try:
            while True:
                msg = json.loads(self.ws.receive())
                if "id" in msg:
                    with self._cond:
                        self._answers[msg["id"]] = msg
                        self._cond.notify_all()
        except (ConnectionError, OSError, ValueError):
            with self._cond:
                self._answers[None] = {"error": {"message": "connection closed"}}
                self._cond.notify_all()

    def post(self, method: str, **params) -> int:
        """Send a command without waiting; returns its id (for :meth:`answer`)."""
        with self._cond:
            self._next += 1
            cid = self._next
        self.ws.send(json.dumps({"id": cid, "method": method, "params": params}))
        return cid

    def answer(self, cid: int, timeout: float = 300.0) -> dict:
        end = time.monotonic() + timeout
        with self._cond:
            while cid not in self._answers:
                if None in self._answers:
                    raise ConnectionError("DevTools connection closed")
                left = end - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no answer to DevTools command {cid}")
                self._cond.wait(left)
            msg = self._answers.pop(cid)
        if "error" in msg:
            raise RuntimeError(msg["error"].get("message", msg["error"]))
        return msg["result"]

    def call(self, method: str, **params) -> dict:
        return self.answer(self.post(method, **params))

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (promises awaited)."""
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(r["exceptionDetails"].get("exception", {}).get("description", r["exceptionDetails"]))
        return r["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 300.0):
        end = time.monotonic() + timeout
        while True:
            try:
                value = self.evaluate(expression)
            except RuntimeError:  # the page is still loading
                value = None
            if value:
                return value
            if time.monotonic() > end:
                raise TimeoutError(expression)
            time.sleep(0.05)

    def mouse(self, kind: str, x: float, y: float, wait: bool = True):
        """A mouse event through Chromium's input pipeline (trusted, as from a real mouse):
        ``kind`` is ``mouseMoved``, ``mousePressed`` or ``mouseReleased``, left button."""
        params = {"type": kind, "x": x, "y": y, "button": "left", "buttons": 0 if kind == "mouseReleased" else 1}
        if kind != "mouseMoved":
            params["clickCount"] = 1
        cid = self.post("Input.dispatchMouseEvent", **params)
        return self.answer(cid) if wait else cid

    def close(self):
        try:
            self.proc.terminate()
            self.proc.wait(timeout=20)
        except (subprocess.TimeoutExpired, OSError):
            self.proc.kill()
            self.proc.wait()
        shutil.rmtree(self.profile, ignore_errors=True)
