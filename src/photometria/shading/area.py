"""Area lights (docs/lights/area.md): sampling points on them, and the emitted radiance toward a point.

An area light is a planar polygon (a rectangle or a polygon), a disk, or an emitting mesh part
(all the triangles of one object part whose material has ``emission``, each with its own normal),
of uniform radiance L_e, emitting toward its normal (or both ways when two-sided). Points are
sampled uniformly by area, so the pdf is 1/A per m²; converted to solid angle at x it is
d²/(A·cos θ_l). The exact (noise-free) illuminance integrals live in ``area_exact``.
"""

from __future__ import annotations

import math

from numba import njit

from ..sampling.warps import concentric_disk
from .records import (A_AREA, A_CENTER, A_E1, A_E2, A_NORMAL, A_RADIUS, A_SHAPE, A_TRI_COUNT, A_TRI_START,
                      A_TWO_SIDED, AREA_DISK, AREA_MESH)


@njit(cache=True)
def sample_area_light(rec, tris, tri_cdf, u1, u2):
    """A point y on the light, uniform by area, from (u1, u2) ∈ [0, 1)².

    Returns (y0, y1, y2, m0, m1, m2, pdf_area): the point, the light's unit normal there (an
    emitting mesh's triangles each have their own) and the pdf per m², 1/A.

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
        return y0, y1, y2, rec[A_NORMAL], rec[A_NORMAL + 1], rec[A_NORMAL + 2], (1.0 / area if area > 0.0 else 0.0)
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
    if rec[A_SHAPE] == AREA_MESH:
        m0, m1, m2 = triangle_normal(tris, t)
    else:
        m0 = rec[A_NORMAL]; m1 = rec[A_NORMAL + 1]; m2 = rec[A_NORMAL + 2]
    return y0, y1, y2, m0, m1, m2, (1.0 / area if area > 0.0 else 0.0)


@njit(cache=True, nogil=True, inline="always")
def triangle_normal(tris, t):
    """Unit geometric normal of sampling triangle t (counter-clockwise)."""
    e0 = tris[t, 1, 0] - tris[t, 0, 0]; e1 = tris[t, 1, 1] - tris[t, 0, 1]; e2 = tris[t, 1, 2] - tris[t, 0, 2]
    f0 = tris[t, 2, 0] - tris[t, 0, 0]; f1 = tris[t, 2, 1] - tris[t, 0, 1]; f2 = tris[t, 2, 2] - tris[t, 0, 2]
    c0 = e1 * f2 - e2 * f1
    c1 = e2 * f0 - e0 * f2
    c2 = e0 * f1 - e1 * f0
    ln = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    if ln == 0.0:
        return 0.0, 0.0, 0.0  # a degenerate triangle (underflowed area) emits nowhere
    return c0 / ln, c1 / ln, c2 / ln


@njit(cache=True, nogil=True, inline="always")
def emitted_cosine_at(rec, m0, m1, m2, dx, dy, dz):
    """cos θ_l of a unit direction d leaving the light (normal m at that point) toward x, or 0 where
    the light does not emit that way (one-sided lights emit toward m only)."""
    c = m0 * dx + m1 * dy + m2 * dz
    if c > 0.0:
        return c
    if rec[A_TWO_SIDED] != 0.0:
        return -c
    return 0.0
