"""The spot light (docs/lights/spot.md): a point light restricted to a cone, ``intensity`` in candela.

Its record (:func:`pack`: the point light's columns plus the cone), its cone factor s(θ) (glTF's
smooth t² fade between the inner and outer angles, OpenGL's cos^e exponent; a numba function that
:func:`photometria.shading.lights.dispatch.arrival` multiplies into the point light's E) and its
description. :class:`~photometria.scene.SpotLight` is in :mod:`photometria.scene.lights`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...scene.lights import SpotLight
from .. import records as R
from .point import fmt, positioned_row, unit_direction

CLASS = SpotLight
CODE = R.LIGHT_SPOT


def pack(light: SpotLight) -> np.ndarray:
    row = positioned_row(CODE, light)
    row[R.L_DIR:R.L_DIR + 3] = unit_direction(light)
    row[R.L_COS_OUTER] = math.cos(math.radians(light.outer_angle))
    row[R.L_COS_INNER] = math.cos(math.radians(light.inner_angle))
    # A hard edge also where the two cosines are too close to divide by their difference.
    hard = light.inner_angle == light.outer_angle or row[R.L_COS_INNER] - row[R.L_COS_OUTER] < 1e-12
    row[R.L_HARD_EDGE] = 1.0 if hard else 0.0
    row[R.L_EXPONENT] = light.exponent
    return row


def describe(light: SpotLight) -> str:
    return (f"spot at {fmt(light.position)} toward {fmt(light.direction)}, {light.intensity:g} cd × {fmt(light.color)}, "
            f"cone {light.inner_angle:g}°–{light.outer_angle:g}°, falloff {light.falloff}")


@njit(cache=True, nogil=True, inline="always")
def spot_factor(a0, a1, a2, cos_outer, cos_inner, hard_edge, e, lx, ly, lz):
    """s(θ) for a spot light pointing along a, θ the angle between a and −l (glTF cone, OpenGL exponent)."""
    cos_theta = -(a0 * lx + a1 * ly + a2 * lz)
    if hard_edge != 0.0:
        s = 1.0 if cos_theta >= cos_outer else 0.0
    else:
        t = (cos_theta - cos_outer) / (cos_inner - cos_outer)
        t = min(max(t, 0.0), 1.0)
        s = t * t
    if e != 0.0 and s != 0.0:
        s *= max(cos_theta, 0.0) ** e
    return s
