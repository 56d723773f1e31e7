"""``photometria.render`` (implemented here, in ``rendering`` so the function is never shadowed by a module): settings, threads and the choice of renderer."""

from __future__ import annotations

import os

import numba
import numpy as np

from .compile import compile_scene
from .errors import PhotometriaError, warn
from .image import Image
from .scene import AreaLight, Scene


# The path tracer's AOVs: first-hit quantities (a path has no separate ambient/diffuse/specular),
# and the variance of each pixel's mean (nits², per channel), the Monte Carlo error squared.
PATH_AOV_NAMES = ("normal", "depth", "albedo", "variance")
RASTER_AOV_NAMES = ("ambient", "diffuse", "specular", "emission", "normal", "depth", "albedo", "illuminance")
AOV_NAMES = tuple(dict.fromkeys(RASTER_AOV_NAMES + PATH_AOV_NAMES))


def thread_count(requested) -> int:
    available = numba.config.NUMBA_NUM_THREADS
    n = requested or os.cpu_count() or 1
    return max(1, min(int(n), available))


def render(scene: Scene, progress=None, checkpoint=None, aovs="all", **overrides) -> Image:
    """Render ``scene``; keyword arguments override its ``[render]`` keys (SPEC §8).

    ``aovs``: "all" (default) fills ``Image.aovs`` with every AOV the renderer has; a list of names
    computes only those (the command line asks for what ``--aov`` names; skipping them saves the
    memory traffic of a dozen full-size float32 channels).

    ``progress(stage, fraction)`` reports how far the render is. ``checkpoint = (seconds,
    callback)`` (path tracer only) calls ``callback(image, spp_done)`` with the :class:`Image` of
    the samples finished so far, at most every ``seconds``; Ctrl-C during a path-traced render
    returns the image of the finished samples.
    """
    if not isinstance(scene, Scene):
        raise PhotometriaError(f"render() needs a Scene, not {type(scene).__name__}", "photometria.Scene(...)")
    settings = scene.render.with_overrides(**overrides)
    if not scene.objects and not any(isinstance(light, AreaLight) for light in scene.lights):
        # Not an error: an empty scene renders its background, as other renderers do; but a
        # black image and no word is a puzzle (docs/errors.md).
        warn((f"{scene.source}: " if scene.source else "") + "the scene has no objects; "
             "the image shows only the background")
    threads = thread_count(settings.threads)
    numba.set_num_threads(threads)
    cs = compile_scene(scene, settings)
    # Embree is needed for every path-traced ray, but by the raster renderer only for shadows.
    needs_rays = settings.renderer == "path" or (
        settings.shadows and (cs.lights.shape[0] > 0 or cs.n_area_lights > 0))
    ray_scene = _ray_scene(cs) if cs.n_triangles and needs_rays else None
    if settings.renderer == "raster":
        from .raster.renderer import render_raster
        rgb, out_aovs = render_raster(cs, ray_scene, threads, progress, want_aovs=aovs != () and aovs != [])
    else:
        from .trace.path import render_path
        wrapped = None
        if checkpoint is not None:
            seconds, callback = checkpoint
            wrapped = (float(seconds), lambda rgb_, aovs_, spp_: callback(
                Image(rgb_, aovs_, exposure=settings.exposure, tonemap=settings.tonemap), spp_))
        stats: dict = {}
        rgb, out_aovs = render_path(cs, ray_scene, threads, progress, checkpoint=wrapped, stats=stats)
    if aovs != "all":
        wanted = set(aovs)
        out_aovs = {k: v for k, v in out_aovs.items() if k in wanted}
    image = Image(_saturate(rgb), {k: (v if k == "depth" else _saturate(v)) for k, v in out_aovs.items()},
                  exposure=settings.exposure, tonemap=settings.tonemap)
    if settings.renderer == "path":
        image.spp, image.interrupted = stats.get("spp", settings.spp), bool(stats.get("interrupted"))
        if image.interrupted:
            warn(f"render interrupted: the image holds {image.spp} of {settings.spp} samples per pixel")
    return image


_LAST_RAY_SCENE = [None]  # (positions, faces, RayScene) of the last render


def _ray_scene(cs):
    """The Embree scene of the compiled triangles; the last one is kept while the very same arrays
    come back (a scene rendered again reuses its cached geometry, so its BVH too)."""
    from .trace.rays import RayScene
    held = _LAST_RAY_SCENE[0]
    if held is not None and held[0] is cs.positions and held[1] is cs.faces:
        return held[2]
    rs = RayScene(cs.positions, cs.faces)
    _LAST_RAY_SCENE[0] = (cs.positions, cs.faces, rs)
    return rs


def _saturate(a: np.ndarray) -> np.ndarray:
    """Radiance beyond float32's range (inputs near the 1e15 limits multiplied together) saturates
    at the largest float32 instead of becoming infinite (SPEC §9: no infinity in an output)."""
    if np.isinf(a).any():
        a = np.minimum(a, np.finfo(np.float32).max)
    return a
