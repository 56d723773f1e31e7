"""``photometria view``: a scene live in the browser (docs/viewer.md).

``server`` (HTTP and WebSocket on 127.0.0.1, token, Host and Origin checks), ``websocket`` (RFC
6455 framing), ``engine`` (the render sessions in a worker thread, coalesced input), ``controls``
(one control per parameter path), ``frames`` and ``display`` (what is sent: 8-bit pixels, false
colour, differences), ``orbit`` (mouse camera, pick's vectors on screen), ``presets`` (one scene
per lecture concept), ``command`` (the command line); the page is in ``static/``.
"""
