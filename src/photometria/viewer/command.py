"""``photometria view [SCENE] [--port N] [--no-browser]``: the scene, live in a browser (docs/viewer.md)."""

from __future__ import annotations

import sys

from ..errors import PhotometriaError

__all__ = ["add_parser", "cmd_view"]


def add_parser(sub) -> None:
    """Register ``view`` on the command line's subparsers."""
    v = sub.add_parser("view", help="show a scene live in the browser: sliders, compare, explain a pixel")
    v.add_argument("scene", nargs="?", help="scene file; omitted: the built-in demo scene")
    v.add_argument("--port", default="0", help="port on 127.0.0.1 (default 0: any free port)")
    v.add_argument("--no-browser", action="store_true", dest="no_browser",
                   help="print the URL only; do not open a browser")


def _port(text) -> int:
    try:
        port = int(text)
    except (TypeError, ValueError):
        raise PhotometriaError(f"--port {text!r} is not an integer", "0 .. 65535") from None
    if not 0 <= port <= 65535:
        raise PhotometriaError(f"--port {port} is out of range", "0 .. 65535")
    return port


def cmd_view(args) -> int:
    from ..io.load import load_any
    from .engine import Engine
    from .server import serve

    port = _port(args.port)
    scene = load_any(args.scene)
    preset = "demo" if args.scene is None else None

    def make_engine(publish):
        return Engine(scene, publish, preset=preset)

    def ready(server):
        # The first line of stdout, exactly: tests and scripts read the URL from it.
        print(f"photometria: viewer at {server.url}", flush=True)
        print("photometria: Ctrl-C stops the viewer", file=sys.stderr, flush=True)
        if not args.no_browser:
            import webbrowser
            try:
                webbrowser.open(server.url)
            except Exception:  # noqa: BLE001 -- no browser is no reason to stop serving
                print("photometria: warning: could not open a browser; open the URL above", file=sys.stderr)

    try:
        return serve(make_engine, port, ready)
    except OSError as e:
        raise PhotometriaError(f"cannot listen on 127.0.0.1:{port}: {e.strerror or e}",
                               "a free port, or --port 0 for any") from None
