"""Light arriving at a point (docs/lights/point.md, spot.md, directional.md): the illuminance E_i and the direction l_i.

``arrival`` is the one dispatch on the light's type code: a directional light's E and l here, a
point light's distance attenuation (:mod:`photometria.shading.lights.point`) and a spot light's cone
factor on top of it (:mod:`photometria.shading.lights.spot`), each written once in its type's module.
Shared by flat, Gouraud and Phong shading and by the path tracer's next-event estimation.
Visibility is not included here: the caller multiplies by the shadow ray's answer.
"""

from __future__ import annotations

import math

from numba import njit

from .point import distance_attenuation
from .spot import spot_factor
from ..records import (L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT, L_FALLOFF, L_HARD_EDGE, L_KC, L_KL, L_KQ, L_POS,
                      L_RANGE, L_RGB, L_TYPE, LIGHT_DIRECTIONAL, LIGHT_SPOT)


@njit(cache=True, nogil=True, inline="always")
def arrival(kind, q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl, kq, rng, cos_outer, cos_inner, hard_edge,
            exponent, x0, x1, x2):
    """(lx, ly, lz, dist, Er, Eg, Eb) at x of a light given by its record's fields (position q,
    direction a, colour·intensity c, ...; see records.py).

    l is the unit vector toward the light, dist the distance to it (inf for directional), E the
    illuminance (lux) on a surface facing the light, without visibility.
    """
    if kind == LIGHT_DIRECTIONAL:
        return -a0, -a1, -a2, math.inf, c0, c1, c2
    dx = q0 - x0
    dy = q1 - x1
    dz = q2 - x2
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d <= 0.0:
        return 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0
    # One division, three products (within an ulp of three divisions, a third of their cost);
    # an inverse-square falloff's 1/d² is (1/d)², the same reciprocal (point.py).
    r = 1.0 / d
    lx = dx * r
    ly = dy * r
    lz = dz * r
    k = distance_attenuation(falloff, kc, kl, kq, rng, d)
    if kind == LIGHT_SPOT:
        k *= spot_factor(a0, a1, a2, cos_outer, cos_inner, hard_edge, exponent, lx, ly, lz)
    return lx, ly, lz, d, c0 * k, c1 * k, c2 * k


@njit(cache=True, nogil=True)
def light_arrival_at(lights, i, x0, x1, x2):
    """``arrival`` for light record ``lights[i]`` (a point light, spot or directional light) at x.

    The record is read in place (a row view per call would cost more than the formula in a
    per-pixel loop).
    """
    return arrival(lights[i, L_TYPE], lights[i, L_POS], lights[i, L_POS + 1], lights[i, L_POS + 2],
                   lights[i, L_DIR], lights[i, L_DIR + 1], lights[i, L_DIR + 2],
                   lights[i, L_RGB], lights[i, L_RGB + 1], lights[i, L_RGB + 2], lights[i, L_FALLOFF],
                   lights[i, L_KC], lights[i, L_KL], lights[i, L_KQ], lights[i, L_RANGE], lights[i, L_COS_OUTER],
                   lights[i, L_COS_INNER], lights[i, L_HARD_EDGE], lights[i, L_EXPONENT], x0, x1, x2)


@njit(cache=True, nogil=True)
def light_arrival(rec, x0, x1, x2):
    """``arrival`` for a single record ``rec`` (one row of the light records)."""
    return arrival(rec[L_TYPE], rec[L_POS], rec[L_POS + 1], rec[L_POS + 2], rec[L_DIR], rec[L_DIR + 1],
                   rec[L_DIR + 2], rec[L_RGB], rec[L_RGB + 1], rec[L_RGB + 2], rec[L_FALLOFF], rec[L_KC], rec[L_KL],
                   rec[L_KQ], rec[L_RANGE], rec[L_COS_OUTER], rec[L_COS_INNER], rec[L_HARD_EDGE], rec[L_EXPONENT],
                   x0, x1, x2)
