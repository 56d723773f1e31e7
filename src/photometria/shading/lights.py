"""Light arriving at a point (docs/lights/point.md, spot.md, directional.md): the illuminance E_i and the direction l_i.

``arrival`` dispatches on the light's type code to the falloff and spot-cone factors.
Shared by flat, Gouraud and Phong shading and by the path tracer's next-event estimation.
Visibility is not included here: the caller multiplies by the shadow ray's answer.
"""

from __future__ import annotations

import math

from numba import njit

from .records import (FALLOFF_INVERSE_SQUARE, FALLOFF_NONE, L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT,
                      L_FALLOFF, L_HARD_EDGE, L_KC, L_KL, L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE,
                      LIGHT_DIRECTIONAL, LIGHT_SPOT)


@njit(cache=True, nogil=True, inline="always")
def distance_attenuation(mode, kc, kl, kq, rng, d):
    """att(d): 1/d² (Lambert's second law), 1, or OpenGL's 1/(kc + kl·d + kq·d²); times glTF's range window."""
    if mode == FALLOFF_INVERSE_SQUARE:
        att = 1.0 / (d * d) if d > 0.0 else 0.0
    elif mode == FALLOFF_NONE:
        att = 1.0
    else:
        den = kc + kl * d + kq * d * d
        att = 1.0 / den if den > 0.0 else 0.0
    if rng > 0.0:
        q = d / rng
        w = 1.0 - q * q * q * q
        att *= min(max(w, 0.0), 1.0)
    return att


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
    lx = dx / d
    ly = dy / d
    lz = dz / d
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
