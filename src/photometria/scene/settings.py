"""The ``[render]`` table: image size, renderer, shading and output settings (SPEC §6)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Optional

from ..color import TONEMAPS
from ..errors import PhotometriaError
from ._checks import boolean, choice, color, integer, number
from .material import MODELS
from .objects import NORMALS, SHADINGS

RENDERERS = ("raster", "path")
REFLECTIONS = ("classic", "normalized")
MAX_SIZE = 16384


@dataclass(frozen=True)
class RenderSettings:
    """How to render: ``width``×``height`` pixels, ``renderer`` "raster" | "path", ``shading``
    "flat" | "gouraud" | "phong", ``reflection`` "classic" | "normalized", ``shadows``,
    ``samples`` per pixel (raster), ``spp``, ``max_depth`` and ``seed`` (path), ``background``
    radiance (nits), ``exposure`` (EV, PNG only), ``tonemap`` (PNG only), ``threads`` (None: all
    cores). ``model`` and ``normals`` (None: as the scene says) override every material's model
    and every object's normals, as the command-line flags do. ``area_samples`` is the raster
    renderer's soft-shadow quality: shadow rays per area light per shading point.
    ``sample_offset`` K (path): the pass renders samples K … K + spp − 1 of every pixel, so that
    passes of one scene and seed merge into the longer render (docs/passes.md).
    """

    width: int = 640
    height: int = 480
    renderer: str = "raster"
    shading: str = "phong"
    reflection: str = "classic"
    shadows: bool = True
    samples: int = 1
    spp: int = 64
    max_depth: int = 8
    seed: int = 0
    background: tuple = (0.0, 0.0, 0.0)
    exposure: float = 0.0
    tonemap: str = "clamp"
    threads: Optional[int] = None
    model: Optional[str] = None
    normals: Optional[str] = None
    area_samples: int = 64
    sample_offset: int = 0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "width", integer(self.width, "width", lo=1, hi=MAX_SIZE))
        s(self, "height", integer(self.height, "height", lo=1, hi=MAX_SIZE))
        s(self, "renderer", choice(self.renderer, "renderer", RENDERERS))
        s(self, "shading", choice(self.shading, "shading", SHADINGS))
        s(self, "reflection", choice(self.reflection, "reflection", REFLECTIONS))
        s(self, "shadows", boolean(self.shadows, "shadows"))
        s(self, "samples", integer(self.samples, "samples", lo=1, hi=1024))
        s(self, "spp", integer(self.spp, "spp", lo=1, hi=1 << 20))
        s(self, "max_depth", integer(self.max_depth, "max_depth", lo=0, hi=1024))
        s(self, "seed", integer(self.seed, "seed", lo=0, hi=1e15))  # the limit of every number (SPEC §9)
        s(self, "background", color(self.background, "background"))
        s(self, "exposure", number(self.exposure, "exposure", lo=-64, hi=64))
        s(self, "tonemap", choice(self.tonemap, "tonemap", TONEMAPS))
        if self.threads is not None:
            s(self, "threads", integer(self.threads, "threads", lo=1, hi=4096))
        if self.model is not None:
            s(self, "model", choice(self.model, "model", MODELS))
        if self.normals is not None:
            s(self, "normals", choice(self.normals, "normals", NORMALS))
        s(self, "area_samples", integer(self.area_samples, "area_samples", lo=1, hi=4096))
        s(self, "sample_offset", integer(self.sample_offset, "sample_offset", lo=0, hi=1 << 40))

    def with_overrides(self, **overrides) -> "RenderSettings":
        """A copy with the given keys replaced (None values are ignored); unknown keys are errors."""
        names = {f.name for f in fields(self)}
        for k in overrides:
            if k not in names:
                from ..errors import did_you_mean
                hint = did_you_mean(k, names)
                raise PhotometriaError(f"unknown render setting {k!r}" + (f", {hint}" if hint else ""),
                                       "a key of [render]", key=k)
        return replace(self, **{k: v for k, v in overrides.items() if v is not None})
