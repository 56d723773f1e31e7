"""``photometria.render``: settings, threads and the choice of renderer."""

from __future__ import annotations

import os

import numba

from .compile import compile_scene
from .errors import PhotometriaError
from .image import Image
from .scene import Scene


AOV_NAMES = ("ambient", "diffuse", "specular", "normal", "depth", "albedo", "illuminance")


def thread_count(requested) -> int:
    available = numba.config.NUMBA_NUM_THREADS
    n = requested or os.cpu_count() or 1
    return max(1, min(int(n), available))


def render(scene: Scene, progress=None, **overrides) -> Image:
    """Render ``scene``; keyword arguments override its ``[render]`` keys (SPEC §8)."""
    if not isinstance(scene, Scene):
        raise PhotometriaError(f"render() needs a Scene, not {type(scene).__name__}", "photometria.Scene(...)")
    settings = scene.render.with_overrides(**overrides)
    threads = thread_count(settings.threads)
    numba.set_num_threads(threads)
    cs = compile_scene(scene, settings)
    from .trace.rays import RayScene
    ray_scene = RayScene(cs.positions, cs.faces) if cs.n_triangles else None
    if settings.renderer == "raster":
        from .raster.renderer import render_raster
        rgb, aovs = render_raster(cs, ray_scene, threads, progress)
    else:
        raise PhotometriaError('renderer = "path" is not available in this version', 'renderer = "raster"',
                               file=scene.source, key="render.renderer")
    return Image(rgb, aovs, exposure=settings.exposure, tonemap=settings.tonemap)
