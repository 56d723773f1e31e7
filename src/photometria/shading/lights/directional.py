"""The directional light (docs/lights/directional.md): parallel rays along ``direction``, ``intensity``
the illuminance in lux on a surface facing it, the same everywhere (no falloff).

Its record (:func:`pack`) and description; its arrival (l = −direction, E = color·intensity, at
infinite distance) is the first branch of :func:`photometria.shading.lights.dispatch.arrival`.
:class:`~photometria.scene.DirectionalLight` is in :mod:`photometria.scene.lights`.
"""

from __future__ import annotations

import numpy as np

from ...scene.lights import DirectionalLight
from .. import records as R
from .point import emitter_row, fmt, unit_direction

CLASS = DirectionalLight
CODE = R.LIGHT_DIRECTIONAL


def pack(light: DirectionalLight) -> np.ndarray:
    row = emitter_row(CODE, light)
    row[R.L_DIR:R.L_DIR + 3] = unit_direction(light)
    return row


def describe(light: DirectionalLight) -> str:
    return f"directional along {fmt(light.direction)}, {light.intensity:g} lx × {fmt(light.color)}"
