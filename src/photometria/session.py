"""Render sessions: ``photometria.Renderer`` keeps what a scene's frames share (docs/sessions.md).

A session holds the current Scene (immutable; ``set`` makes a new one by dotted path), a
:class:`~photometria.compile.BuildCache` of built and joined geometry, the Embree scene of the
joined triangles, the raster renderer's reusable buffers and the path tracer's accumulated passes.
A change of material, light, ambient or camera re-packs a few records and re-shades; geometry is
rebuilt only when an object (or the normals policy) changes, and the BVH only when triangles do.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import types
import warnings
import weakref

import numba
import numpy as np

from .aovs import check_aovs
from .compile import BuildCache, compile_scene
from .errors import PhotometriaError, PhotometriaWarning, warn
from .image import Image
from .scene import Scene
from .scene.paths import apply_values

__all__ = ["Renderer", "thread_count"]


def thread_count(requested) -> int:
    """Threads for a render: ``requested`` (None: every core), at most what numba was started with."""
    available = numba.config.NUMBA_NUM_THREADS
    n = requested or os.cpu_count() or 1
    return max(1, min(int(n), available))


def _saturate(a: np.ndarray) -> np.ndarray:
    """Radiance beyond float32's range (inputs near the 1e15 limits multiplied together) saturates
    at the largest float32 instead of becoming infinite (docs/errors.md: no infinity in an output)."""
    # A finite maximum rules out any +inf without a full-frame temporary (nan or inf: look closer).
    if a.size and not np.isfinite(a.max()) and np.isinf(a).any():
        a = np.minimum(a, np.finfo(np.float32).max)
    return a


class Renderer:
    """A render session for one scene: ``r = Renderer(scene, width=320)``, then ``r.render()``,
    ``r.set("materials.jade.p", 40)``, ``r.render()`` again, ``r.pick(x, y)``.

    ``overrides`` are ``[render]`` keys, as for :func:`photometria.render`. Values set by path are
    validated like a scene file's; a :class:`PhotometriaError` leaves the session as it was.
    """

    def __init__(self, scene: Scene, **overrides):
        if not isinstance(scene, Scene):
            raise PhotometriaError(f"Renderer() needs a Scene, not {type(scene).__name__}", "photometria.Scene(...)")
        self._scene = scene.with_render(**overrides) if overrides else scene
        self._build = BuildCache()
        self._rays = None              # (positions, faces, RayScene)
        self._raster_state = types.SimpleNamespace()
        self._accumulator = None       # the path tracer's passes of the current scene
        self._lock = threading.RLock()  # one frame at a time (a viewer renders from a worker thread)

    # ----------------------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        """The scene as it is now, every ``set`` applied."""
        return self._scene

    @property
    def settings(self):
        """The render settings (``[render]`` keys) in force."""
        return self._scene.render

    @property
    def spp_done(self) -> int:
        """Samples per pixel accumulated by :meth:`render_pass` since the last change."""
        return 0 if self._accumulator is None else int(self._accumulator.spp)

    def set(self, path, value=None):
        """Set values by dotted path: ``set("lights.0.intensity", 20)`` or ``set({PATH: VALUE, ...})``
        (docs/parameters.md). All are applied, or none (a bad one raises PhotometriaError)."""
        values = dict(path) if isinstance(path, dict) else {path: value}
        with self._lock:
            scene = apply_values(self._scene, values)
            if scene is not self._scene:
                self._scene = scene
                self._accumulator = None
        return self

    def use_scene(self, scene: Scene):
        """Render ``scene`` from now on: what it shares with the current scene (the same objects,
        the same triangles) is kept, as after :meth:`set`. A sweep's frames are each the base scene
        with their own values (``base.with_values(values)``), not the previous frame changed again."""
        if not isinstance(scene, Scene):
            raise PhotometriaError(f"use_scene() needs a Scene, not {type(scene).__name__}", "photometria.Scene(...)")
        with self._lock:
            if scene is not self._scene:
                self._scene = scene
                self._accumulator = None

    def use_settings(self, settings):
        """Render with these :class:`RenderSettings` from now on (what ``render(scene, **overrides)``
        does with its overrides); a no-op when they are the ones in force."""
        with self._lock:
            if settings != self._scene.render:
                self._scene = dataclasses.replace(self._scene, render=settings)
                self._accumulator = None

    def reset(self):
        """Drop the accumulated path-traced passes (the next :meth:`render_pass` starts again)."""
        with self._lock:
            self._accumulator = None

    # ----------------------------------------------------------------------------------------
    def _prepare(self, scene, settings=None, transient=False):
        """(settings, threads, CompiledScene, RayScene or None) for a frame of ``scene``.

        Compiling again every frame costs a few records (the geometry comes from the build cache,
        after a check that no mesh file changed on disk). ``transient``: a frame of a scene the
        session has moved on from (an old image's AOV), which must not evict the current geometry.
        """
        settings = settings or scene.render
        threads = thread_count(settings.threads)
        numba.set_num_threads(threads)
        cs = compile_scene(scene, settings, self._build, transient=transient)
        needs_rays = settings.renderer == "path" or (
            settings.shadows and (cs.lights.shape[0] > 0 or cs.n_area_lights > 0))
        return settings, threads, cs, (self._ray_scene(cs) if cs.n_triangles and needs_rays else None)

    def _ray_scene(self, cs):
        """The Embree scene of the compiled triangles, kept while the same joined arrays come back."""
        from .trace.rays import RayScene
        held = self._rays
        if held is not None and held[0] is cs.positions and held[1] is cs.faces:
            return held[2]
        rs = RayScene(cs.positions, cs.faces)
        self._rays = (cs.positions, cs.faces, rs)
        return rs

    def _image(self, rgb, aovs, settings, names, lazy, attributes=None) -> Image:
        out = {k: (v if k == "depth" else _saturate(v)) for k, v in aovs.items() if k in names}
        # The raster kernels saturate the rgb they write (raster/outputs.saturate): no scan.
        return Image(rgb if settings.renderer == "raster" else _saturate(rgb), out, exposure=settings.exposure, tonemap=settings.tonemap, lazy=lazy,
                     attributes=attributes)

    def render(self, aovs=(), progress=None, checkpoint=None) -> Image:
        """Render a frame of the current scene → :class:`Image`.

        ``aovs``: AOV names to compute with it (docs/aovs.md); any other AOV the renderer makes is
        computed on first access of ``Image.aovs[NAME]`` (a second frame of the same scene).
        ``progress(stage, fraction)`` reports how far it is. ``checkpoint = (seconds, callback)``
        (path tracer) calls ``callback(image, spp_done)`` at most every ``seconds``; Ctrl-C during a
        path-traced render returns the image of the samples finished so far.
        """
        with self._lock:
            settings = self._scene.render
            names = check_aovs(aovs, settings.renderer)
            scene = self._scene
            stats = {}
            rgb, out = self._frame(scene, settings, names, progress, checkpoint, stats)
            image = self._image(rgb, out, settings, names, self._lazy(scene, settings, names),
                                stats.get("attributes"))
            if settings.renderer == "path":
                image.spp, image.interrupted = stats.get("spp", settings.spp), bool(stats.get("interrupted"))
                if image.interrupted:
                    warn(f"render interrupted: the image holds {image.spp} of {settings.spp} samples per pixel")
            return image

    def _frame(self, scene, settings, names, progress=None, checkpoint=None, stats=None, transient=False):
        settings, threads, cs, ray_scene = self._prepare(scene, settings, transient)
        if settings.renderer == "raster":
            from .raster.renderer import render_raster
            return render_raster(cs, ray_scene, threads, progress, aovs=frozenset(names), state=self._raster_state)
        from .passes import pass_attributes, scene_hash
        from .trace.path import render_path
        wrapped = None
        if checkpoint is not None:
            seconds, callback = checkpoint
            scene_id = scene_hash(cs)
            wrapped = (float(seconds), lambda rgb_, aovs_, spp_: callback(
                self._image(rgb_, aovs_, settings, tuple(aovs_), None,
                            pass_attributes(cs, spp_, settings.sample_offset, scene_id)), spp_))
        # stats["attributes"]: the EXR header of this pass (docs/passes.md)
        return render_path(cs, ray_scene, threads, progress, checkpoint=wrapped, stats=stats)

    def _lazy(self, scene, settings, have):
        """What ``Image.aovs`` computes on first access: the other AOVs of this very frame (the
        scene it was rendered from, even if the session has moved on since). The image holds the
        session weakly: once the session is gone, a fresh one renders the AOV."""
        from .aovs import aovs_of
        missing = tuple(n for n in aovs_of(settings.renderer) if n not in have)
        session = weakref.ref(self)

        def compute(name):
            # The frame was rendered once already, with its warnings: a second pass says nothing.
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PhotometriaWarning)
                r = session()
                if r is None:
                    r = Renderer(scene)
                with r._lock:
                    rgb, out = r._frame(scene, settings, (name,), transient=scene is not r._scene)
                    return r._image(rgb, out, settings, (name,), None).aovs[name]

        return (missing, compute) if missing else None

    # ----------------------------------------------------------------------------------------
    def render_pass(self, spp: int = 1) -> Image:
        """Path tracer, progressively: render ``spp`` more samples per pixel, add them to the passes
        so far and return the image of all of them (``spp_done`` says how many). Any ``set``
        restarts the accumulation (docs/passes.md)."""
        with self._lock:
            settings = self._scene.render
            if settings.renderer != "path":
                raise PhotometriaError(f"render_pass() is for the path renderer, not {settings.renderer!r}",
                                       'renderer = "path" (a raster frame is exact: use render())', key="renderer")
            settings, threads, cs, ray_scene = self._prepare(self._scene, settings)
            from .trace.path import PathAccumulator
            if self._accumulator is None:
                self._accumulator = PathAccumulator(cs, ray_scene, threads, sample_offset=settings.sample_offset)
            self._accumulator.add(int(spp))
            rgb, out = self._accumulator.result()
            return self._image(rgb, out, settings, tuple(out), None, self._accumulator.attributes())

    # ----------------------------------------------------------------------------------------
    def pick(self, x: int, y: int) -> dict:
        """Explain pixel (x, y) (column, row from the top left): the terms of the local model at the
        pixel's centre sample, per light, summing to its radiance (docs/sessions.md)."""
        from .explain import explain_pixel
        with self._lock, warnings.catch_warnings():
            # What compiling for the raster renderer warns about was said by the session's frames.
            warnings.simplefilter("ignore", PhotometriaWarning)
            settings = dataclasses.replace(self._scene.render, samples=1, renderer="raster")
            settings, threads, cs, ray_scene = self._prepare(self._scene, settings)
            return explain_pixel(cs, ray_scene, threads, int(x), int(y), scene=self._scene)
