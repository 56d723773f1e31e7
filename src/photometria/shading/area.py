"""Area lights (SPEC §2): sampling points on them, and the emitted radiance toward a point.

An area light is a planar polygon (a rectangle, a polygon or an emitting mesh triangle) or a disk,
of uniform radiance L_e, emitting toward its normal (or both ways when two-sided). Points are
sampled uniformly by area, so the pdf is 1/A per m²; converted to solid angle at x it is
d²/(A·cos θ_l). The exact (noise-free) illuminance integrals live in ``area_exact``.
"""

from __future__ import annotations

import math

from numba import njit

from .records import (A_AREA, A_CENTER, A_E1, A_E2, A_NORMAL, A_RADIUS, A_SHAPE, A_TRI_COUNT, A_TRI_START,
                      A_TWO_SIDED, AREA_DISK)


@njit(cache=True, inline="always")
def concentric_disk(u1, u2):
    """Shirley & Chiu (1997): the unit square onto the unit disk, preserving area and strata."""
    a = 2.0 * u1 - 1.0
    b = 2.0 * u2 - 1.0
    if a == 0.0 and b == 0.0:
        return 0.0, 0.0
    if abs(a) > abs(b):
        r = a
        phi = (math.pi / 4.0) * (b / a)
    else:
        r = b
        phi = math.pi / 2.0 - (math.pi / 4.0) * (a / b)
    return r * math.cos(phi), r * math.sin(phi)


@njit(cache=True)
def sample_area_light(rec, tris, tri_cdf, u1, u2):
    """A point y on the light, uniform by area, from (u1, u2) ∈ [0, 1)²: returns (y0, y1, y2, pdf_area).

    Polygons: u1 picks a triangle by its share of the area and is then rescaled and reused, so
    stratified (u1, u2) stay stratified over the whole light.
    """
    area = rec[A_AREA]
    if rec[A_SHAPE] == AREA_DISK:
        dx, dy = concentric_disk(u1, u2)
        r = rec[A_RADIUS]
        y0 = rec[A_CENTER] + r * (dx * rec[A_E1] + dy * rec[A_E2])
        y1 = rec[A_CENTER + 1] + r * (dx * rec[A_E1 + 1] + dy * rec[A_E2 + 1])
        y2 = rec[A_CENTER + 2] + r * (dx * rec[A_E1 + 2] + dy * rec[A_E2 + 2])
        return y0, y1, y2, 1.0 / area
    start = int(rec[A_TRI_START])
    count = int(rec[A_TRI_COUNT])
    # Find the triangle: tri_cdf holds, per light, cumulative area fractions ending at 1.
    k = 0
    lo = 0.0
    while k < count - 1 and u1 >= tri_cdf[start + k]:
        lo = tri_cdf[start + k]
        k += 1
    hi = tri_cdf[start + k]
    u1 = (u1 - lo) / (hi - lo) if hi > lo else 0.5
    u1 = min(max(u1, 0.0), 1.0)
    # Uniform point in a triangle: b0 = 1 − √u1, b1 = √u1·(1 − u2), b2 = √u1·u2.
    s = math.sqrt(u1)
    b1 = s * (1.0 - u2)
    b2 = s * u2
    b0 = 1.0 - b1 - b2
    t = start + k
    y0 = b0 * tris[t, 0, 0] + b1 * tris[t, 1, 0] + b2 * tris[t, 2, 0]
    y1 = b0 * tris[t, 0, 1] + b1 * tris[t, 1, 1] + b2 * tris[t, 2, 1]
    y2 = b0 * tris[t, 0, 2] + b1 * tris[t, 1, 2] + b2 * tris[t, 2, 2]
    return y0, y1, y2, 1.0 / area


@njit(cache=True, inline="always")
def emitted_cosine(rec, dx, dy, dz):
    """cos θ_l of a unit direction d leaving the light toward x, or 0 where it does not emit that way."""
    c = rec[A_NORMAL] * dx + rec[A_NORMAL + 1] * dy + rec[A_NORMAL + 2] * dz
    if c > 0.0:
        return c
    if rec[A_TWO_SIDED] != 0.0:
        return -c
    return 0.0
