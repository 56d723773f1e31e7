"""Light types, one module each (docs/lights/*.md): :mod:`.point`, :mod:`.spot`, :mod:`.directional`,
:mod:`.area`, :mod:`.ambient`, behind one dispatch (:mod:`.dispatch`), as the reflection models are
in :mod:`photometria.shading.models`.

A module holds what the renderers know of its type: its record (``pack``; the columns are in
:mod:`photometria.shading.records`), the numba pieces of its arrival E and l at a point (called by
the one dispatch :func:`photometria.shading.lights.dispatch.arrival`, which flat, Gouraud and Phong shading
and the path tracer share), its sampling where it is not a delta light, and its description. The
user-facing frozen dataclasses stay in :mod:`photometria.scene.lights`, which imports no numba,
so that ``import photometria`` and loading a scene stay quick. Adding a punctual type: its
dataclass there, a module here, a record code, a branch of ``arrival`` and a row of ``TYPES``.
"""

from __future__ import annotations

import numpy as np

from .. import records as R
from . import ambient, area, directional, point, spot
from .dispatch import arrival, light_arrival, light_arrival_at

# Punctual types (one record row each), by their scene class.
TYPES = {m.CLASS: m for m in (point, spot, directional)}


def _punctual(light):
    for cls, module in TYPES.items():
        if isinstance(light, cls):
            return module
    return None
__all__ = ["TYPES", "pack_lights", "describe", "arrival", "light_arrival", "light_arrival_at",
           "ambient", "area", "directional", "point", "spot", "dispatch"]


def pack_lights(lights) -> np.ndarray:
    """The (L, LIGHT_COLS) records of the punctual lights among ``lights`` (area lights are
    packed by :class:`~photometria.shading.lights.area.AreaLightBuilder`)."""
    rows = [_punctual(light).pack(light) for light in lights if _punctual(light) is not None]
    return np.ascontiguousarray(np.array(rows).reshape(-1, R.LIGHT_COLS))


def describe(light) -> str:
    """One line about a light, with its units (``photometria info``)."""
    for module in (spot, point, directional, area, ambient):
        if isinstance(light, module.CLASS):
            return module.describe(light)
    return repr(light)
