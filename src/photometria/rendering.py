"""``photometria.render`` (implemented here, in ``rendering`` so the function is never shadowed by a
module): the one-call form of a render session (docs/sessions.md)."""

from __future__ import annotations

import threading

from .errors import PhotometriaError
from .image import Image
from .scene import Scene
from .session import Renderer, thread_count

__all__ = ["render", "thread_count"]

# The session of the last scene rendered, so that rendering the same Scene object again (a
# benchmark's next frame, a notebook cell run twice) reuses its geometry, BVH and buffers, as a
# GPU keeps its buffers between draws. One only: another scene replaces it.
_last = threading.local()


def render(scene: Scene, progress=None, checkpoint=None, aovs=(), **overrides) -> Image:
    """Render ``scene``; keyword arguments override its ``[render]`` keys (docs/python-api.md).

    ``aovs``: names of AOVs to compute with the image (docs/aovs.md); any other AOV the renderer
    makes is computed on first access of ``Image.aovs[NAME]``. An unknown name is an error.

    ``progress(stage, fraction)`` reports how far the render is. ``checkpoint = (seconds,
    callback)`` (path tracer only) calls ``callback(image, spp_done)`` with the :class:`Image` of
    the samples finished so far, at most every ``seconds``; Ctrl-C during a path-traced render
    returns the image of the finished samples.
    """
    if not isinstance(scene, Scene):
        raise PhotometriaError(f"render() needs a Scene, not {type(scene).__name__}", "photometria.Scene(...)")
    settings = scene.render.with_overrides(**overrides)
    held = getattr(_last, "session", None)
    if held is None or held[0] is not scene:
        held = (scene, Renderer(scene))
        _last.session = held
    session = held[1]
    session.use_settings(settings)
    return session.render(aovs=aovs, progress=progress, checkpoint=checkpoint)
