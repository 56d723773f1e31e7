"""The ambient light (docs/lights/ambient.md): constant radiance ca = color·intensity (nits) from every
direction. The raster renderer adds ka·ca; the path tracer treats it as a constant environment
(a cosine-weighted shadow ray, MIS against BRDF sampling, in :mod:`photometria.trace.path`).
:class:`~photometria.scene.AmbientLight` is in :mod:`photometria.scene.lights`.
"""

from __future__ import annotations

import numpy as np

from ...scene.lights import AmbientLight
from .point import fmt

CLASS = AmbientLight


def pack(light) -> np.ndarray:
    """ca (3,) nits; zero without an ambient light (None)."""
    return np.asarray(light.radiance if light is not None else (0.0, 0.0, 0.0), dtype=np.float64)


def describe(light: AmbientLight) -> str:
    return f"{light.intensity:g} nits × {fmt(light.color)}"
