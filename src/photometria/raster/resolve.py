"""From shading-point terms to pixels: per sample by the triangle's shading mode, then the box filter.

Phong samples read their own point; flat samples their triangle's; Gouraud samples interpolate
their three vertex points with the perspective-correct barycentrics (the colours, not the
normals, are interpolated — that is the difference from Phong shading).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..shading.area import emitted_cosine_at
from ..shading.records import A_RADIANCE, SHADING_FLAT, SHADING_PHONG
from .shade import gouraud_side

# Indices of the resolve output channels; the renderer names them.
AOV_CHANNELS = ("ambient", "diffuse", "specular", "illuminance", "normal", "albedo", "emission")
N_CHANNELS = 3 * len(AOV_CHANNELS)


@njit(cache=True, inline="always")
def _distance_and_emission(x0, x1, x2, t, tri_light, area_lights, has_emitters, NG, eye, fwd, ortho, acc):
    """The distance along the camera ray to x; adds an emitter's radiance toward the eye into acc."""
    d0 = x0 - eye[0]
    d1 = x1 - eye[1]
    d2 = x2 - eye[2]
    if ortho:
        dist = d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2]
        w0 = -fwd[0]; w1 = -fwd[1]; w2 = -fwd[2]
    else:
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        w0 = -d0 / dist; w1 = -d1 / dist; w2 = -d2 / dist
    if has_emitters:
        emitter = tri_light[t]
        # One-sidedness by the triangle's own geometric normal (an emitting mesh has many).
        if emitter >= 0 and emitted_cosine_at(area_lights[emitter], NG[t, 0], NG[t, 1], NG[t, 2], w0, w1, w2) > 0.0:
            for d in range(3):
                acc[18 + d] += area_lights[emitter, A_RADIANCE + d]
    return dist


@njit(cache=True, parallel=True)
def resolve(g_tri, g_b1, g_b2, sample_point, tri_point, vert_point, terms, NS, X, F, P, N, NG, tri_shading,
            albedo, tri_light, area_lights, has_emitters, eye, fwd, ortho, background, rgb, chans, depth,
            want):
    """Box-filter every pixel's samples into ``rgb`` (H, W, 3), the AOVs ``chans`` (a tuple of
    (H, W, 3) arrays in AOV_CHANNELS order) and ``depth`` (H, W: mean distance along the camera ray
    over samples that hit, +inf if none). ``want`` (len(AOV_CHANNELS) + 1 flags, depth last) says
    which AOVs to write; the others are never touched (they may be 1×1 placeholders).
    An emitter seen from its emitting side adds its radiance (the ``emission`` AOV).
    ``albedo`` (P, 3) is each shading point's kd (textured): a Phong sample's own, a flat
    triangle's, Gouraud's interpolated from the vertices like the colours."""
    H, W, S = g_tri.shape
    inv_s = 1.0 / S
    for j in prange(H):
        acc = np.zeros(21)
        for i in range(W):
            for k in range(21):
                acc[k] = 0.0
            miss = 0
            dsum = 0.0
            for s in range(S):
                t = g_tri[j, i, s]
                if t < 0:
                    miss += 1
                    continue
                mode = tri_shading[t]
                if mode == SHADING_PHONG:
                    # The sample is its own shading point: everything, its position included, is
                    # in the point arrays, read in order (no random reads of triangles, vertices).
                    q = sample_point[j, i, s]
                    for k in range(12):
                        acc[k] += terms[q, k]
                    for d in range(3):
                        acc[12 + d] += NS[q, d]
                        acc[15 + d] += albedo[q, d]
                    x0 = X[q, 0]
                    x1 = X[q, 1]
                    x2 = X[q, 2]
                    dsum += _distance_and_emission(x0, x1, x2, t, tri_light, area_lights, has_emitters, NG,
                                                   eye, fwd, ortho, acc)
                    continue
                b1 = g_b1[j, i, s]
                b2 = g_b2[j, i, s]
                b0 = 1.0 - b1 - b2
                a = F[t, 0]
                b = F[t, 1]
                c = F[t, 2]
                if mode == SHADING_FLAT:
                    q = tri_point[t]
                    for k in range(12):
                        acc[k] += terms[q, k]
                    for d in range(3):
                        acc[12 + d] += NS[q, d]
                        acc[15 + d] += albedo[q, d]
                else:
                    qa = vert_point[a, gouraud_side(P, F, NG, t, 0, eye, fwd, ortho)]
                    qb = vert_point[b, gouraud_side(P, F, NG, t, 1, eye, fwd, ortho)]
                    qc = vert_point[c, gouraud_side(P, F, NG, t, 2, eye, fwd, ortho)]
                    for k in range(12):
                        acc[k] += b0 * terms[qa, k] + b1 * terms[qb, k] + b2 * terms[qc, k]
                    for d in range(3):
                        acc[15 + d] += b0 * albedo[qa, d] + b1 * albedo[qb, d] + b2 * albedo[qc, d]
                    n0 = b0 * NS[qa, 0] + b1 * NS[qb, 0] + b2 * NS[qc, 0]
                    n1 = b0 * NS[qa, 1] + b1 * NS[qb, 1] + b2 * NS[qc, 1]
                    n2 = b0 * NS[qa, 2] + b1 * NS[qb, 2] + b2 * NS[qc, 2]
                    ln = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
                    if ln > 0.0:
                        acc[12] += n0 / ln
                        acc[13] += n1 / ln
                        acc[14] += n2 / ln
                x0 = b0 * P[a, 0] + b1 * P[b, 0] + b2 * P[c, 0]
                x1 = b0 * P[a, 1] + b1 * P[b, 1] + b2 * P[c, 1]
                x2 = b0 * P[a, 2] + b1 * P[b, 2] + b2 * P[c, 2]
                dsum += _distance_and_emission(x0, x1, x2, t, tri_light, area_lights, has_emitters, NG,
                                               eye, fwd, ortho, acc)
            for d in range(3):
                rgb[j, i, d] = (acc[d] + acc[3 + d] + acc[6 + d] + acc[18 + d] + miss * background[d]) * inv_s
            if want[7]:
                hits = S - miss
                depth[j, i] = dsum / hits if hits > 0 else np.inf
            for c in range(7):
                if want[c]:
                    out = chans[c]
                    for d in range(3):
                        out[j, i, d] = acc[3 * c + d] * inv_s
