"""Light arriving at a point (SPEC §2): the illuminance E_i and the direction l_i.

One numba function per light type, and ``light_arrival`` dispatching on the record's type code.
Shared by flat, Gouraud and Phong shading and by the path tracer's next-event estimation.
Visibility is not included here: the caller multiplies by the shadow ray's answer.
"""

from __future__ import annotations

import math

from numba import njit

from .records import (FALLOFF_INVERSE_SQUARE, FALLOFF_NONE, L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT,
                      L_FALLOFF, L_HARD_EDGE, L_KC, L_KL, L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE,
                      LIGHT_DIRECTIONAL, LIGHT_SPOT)


@njit(cache=True, inline="always")
def distance_attenuation(rec, d):
    """att(d): 1/d² (Lambert's second law), 1, or OpenGL's 1/(kc + kl·d + kq·d²); times glTF's range window."""
    mode = rec[L_FALLOFF]
    if mode == FALLOFF_INVERSE_SQUARE:
        att = 1.0 / (d * d) if d > 0.0 else 0.0
    elif mode == FALLOFF_NONE:
        att = 1.0
    else:
        den = rec[L_KC] + rec[L_KL] * d + rec[L_KQ] * d * d
        att = 1.0 / den if den > 0.0 else 0.0
    rng = rec[L_RANGE]
    if rng > 0.0:
        q = d / rng
        w = 1.0 - q * q * q * q
        att *= min(max(w, 0.0), 1.0)
    return att


@njit(cache=True, inline="always")
def spot_factor(rec, lx, ly, lz):
    """s(θ) for a spot light, θ the angle between its direction and −l (glTF cone, OpenGL exponent)."""
    cos_theta = -(rec[L_DIR] * lx + rec[L_DIR + 1] * ly + rec[L_DIR + 2] * lz)
    cos_outer = rec[L_COS_OUTER]
    if rec[L_HARD_EDGE] != 0.0:
        s = 1.0 if cos_theta >= cos_outer else 0.0
    else:
        t = (cos_theta - cos_outer) / (rec[L_COS_INNER] - cos_outer)
        t = min(max(t, 0.0), 1.0)
        s = t * t
    e = rec[L_EXPONENT]
    if e != 0.0 and s != 0.0:
        s *= max(cos_theta, 0.0) ** e
    return s


@njit(cache=True)
def light_arrival(rec, x0, x1, x2):
    """(lx, ly, lz, dist, Er, Eg, Eb) for a point light, spot or directional light at x.

    l is the unit vector toward the light, dist the distance to it (inf for directional), E the
    illuminance (lux) on a surface facing the light, without visibility.
    """
    kind = rec[L_TYPE]
    if kind == LIGHT_DIRECTIONAL:
        return (-rec[L_DIR], -rec[L_DIR + 1], -rec[L_DIR + 2], math.inf,
                rec[L_RGB], rec[L_RGB + 1], rec[L_RGB + 2])
    dx = rec[L_POS] - x0
    dy = rec[L_POS + 1] - x1
    dz = rec[L_POS + 2] - x2
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d <= 0.0:
        return 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0
    lx = dx / d
    ly = dy / d
    lz = dz / d
    k = distance_attenuation(rec, d)
    if kind == LIGHT_SPOT:
        k *= spot_factor(rec, lx, ly, lz)
    return lx, ly, lz, d, rec[L_RGB] * k, rec[L_RGB + 1] * k, rec[L_RGB + 2] * k
