"""The resolve of a frame lit at shading points only, fast: flat and Gouraud shading (docs/shading.md).

Where every sample reads the terms of shading points (flat triangles' centroids, Gouraud
vertices, Phong samples that have points of their own), ``resolve.shade_resolve`` lights nothing
and only gathers: the triangle of each sample, its corners' points, their terms. On a mesh of a
million triangles those reads land all over memory, and in ``shade_resolve``'s one big loop body
they wait for each other. Here a row goes through a few short loops over arrays of its samples
(structure of arrays, as ``phong.py`` does): first the triangles and barycentrics, then the
corners' point indices, then the terms, so that the reads of one loop are independent of each
other and overlap. The sums are those of ``shade_resolve``, term by term in the same order, so
the pixels are the same to the last bit. Frames that want AOVs, or show emitters, take
``shade_resolve``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..shading.records import SHADING_FLAT, SHADING_PHONG
from .outputs import fill_background, saturate
from .shade import gouraud_side, interpolate_corners, vertex_side


@njit(cache=True, nogil=True, error_model="numpy")
def resolve_point_rows(j0, j1, gb, span, mesh, pts, view, out):
    """Rows j0 … j1−1 of ``out.rgb`` (and ``out.depth`` where wanted) as ``shade_resolve`` computes
    them for a frame whose samples all read shading points (no Phong sample lit in resolve, no
    AOV but depth, no emitter): the bundles of raster/bundles.py. ``span`` (H, 2): no sample of
    row j outside pixels span[j, 0] … span[j, 1] is hit; the pixels outside it get the
    background as a pixel of misses would (``outputs.fill_background``)."""
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2
    F, P, NG, tri_shading = mesh.faces, mesh.positions, mesh.face_normals, mesh.tri_shading
    sample_point, tri_point, vert_point = pts.sample_point, pts.tri_point, pts.vert_point
    terms, X, VV = pts.terms, pts.X, pts.VV
    eye, fwd, ortho, background = view.eye, view.forward, view.orthographic, view.background
    rgb, depth, want = out.rgb, out.depth, out.want
    H, W, S = g_tri.shape
    inv_s = 1.0 / S
    want_depth = want[7]
    per_sample_points = sample_point.shape[0] == H and sample_point.shape[1] == W and sample_point.shape[2] == S
    vertex_views = VV.shape[0] == P.shape[0] and P.shape[0] > 1
    n_max = W * S
    # Unsigned, so that an index read from them needs no wraparound (docs/renderers/raster.md,
    # "Speed").
    TRI = np.empty(n_max, dtype=np.uint64)
    PI = np.empty(n_max, dtype=np.uint64)     # the sample's pixel column
    SI = np.empty(n_max, dtype=np.uint64)     # and its index within the pixel
    B1 = np.empty(n_max); B2 = np.empty(n_max)
    QA = np.empty(n_max, dtype=np.uint64); QB = np.empty(n_max, dtype=np.uint64)
    QC = np.empty(n_max, dtype=np.uint64)
    WA = np.empty(n_max); WB = np.empty(n_max); WC = np.empty(n_max)
    ONE = np.empty(n_max, dtype=np.bool_)  # the sample reads one point (flat, Phong), not three
    G = np.empty((9, n_max))  # ambient, diffuse, specular (RGB each) at each sample
    DIST = np.empty(n_max)
    acc = np.zeros((W, 4))  # per pixel: RGB, distance
    hits = np.zeros(W, dtype=np.int64)
    # A pixel of S misses, as the loop at the end of a row writes it.
    bg0 = saturate((0.0 + S * background[0]) * inv_s)
    bg1 = saturate((0.0 + S * background[1]) * inv_s)
    bg2 = saturate((0.0 + S * background[2]) * inv_s)
    for j in range(j0, j1):
        n = 0
        lo = max(span[j, 0], 0)
        hi = min(span[j, 1], W - 1)
        if hi < lo:
            fill_background(rgb, depth, j, 0, W, bg0, bg1, bg2, want_depth)
            continue
        fill_background(rgb, depth, j, 0, lo, bg0, bg1, bg2, want_depth)
        fill_background(rgb, depth, j, hi + 1, W, bg0, bg1, bg2, want_depth)
        for i in range(lo, hi + 1):
            hits[i] = 0
            for s in range(S):
                t = g_tri[j, i, s]
                if t >= 0:
                    TRI[n] = t
                    PI[n] = i
                    SI[n] = s
                    B1[n] = g_b1[j, i, s]
                    B2[n] = g_b2[j, i, s]
                    hits[i] += 1
                    n += 1
        # Each sample's points and weights: a Gouraud sample its three corners' points with its
        # barycentrics; a flat or Phong sample one point, weights (1, 0, 0) (which give its
        # terms exactly, as shade_resolve reads them).
        for k in range(n):
            t = TRI[k]
            mode = tri_shading[t]
            if mode == SHADING_PHONG or mode == SHADING_FLAT:
                q = sample_point[j, PI[k], SI[k]] if mode == SHADING_PHONG and per_sample_points else tri_point[t]
                QA[k] = q; QB[k] = q; QC[k] = q
                ONE[k] = True
                WA[k] = 1.0; WB[k] = 0.0; WC[k] = 0.0
            else:
                a = F[t, 0]
                b = F[t, 1]
                c = F[t, 2]
                if vertex_views:
                    QA[k] = vert_point[a, vertex_side(NG, t, VV, a)]
                    QB[k] = vert_point[b, vertex_side(NG, t, VV, b)]
                    QC[k] = vert_point[c, vertex_side(NG, t, VV, c)]
                else:
                    QA[k] = vert_point[a, gouraud_side(P, F, NG, t, 0, eye, fwd, ortho)]
                    QB[k] = vert_point[b, gouraud_side(P, F, NG, t, 1, eye, fwd, ortho)]
                    QC[k] = vert_point[c, gouraud_side(P, F, NG, t, 2, eye, fwd, ortho)]
                b1 = B1[k]
                b2 = B2[k]
                WA[k] = 1.0 - b1 - b2; WB[k] = b1; WC[k] = b2
                ONE[k] = False
        # The ambient, diffuse and specular terms at each sample (RGB each).
        for c in range(9):
            for k in range(n):
                G[c, k] = WA[k] * terms[QA[k], c] + WB[k] * terms[QB[k], c] + WC[k] * terms[QC[k], c]
        if want_depth:
            # The distance along the camera ray to the sample's point: a Phong sample's own
            # point, else the sample's place on its triangle.
            for k in range(n):
                t = TRI[k]
                q = QA[k]
                if tri_shading[t] == SHADING_PHONG and per_sample_points:
                    x0 = X[q, 0]; x1 = X[q, 1]; x2 = X[q, 2]
                else:
                    x0, x1, x2 = interpolate_corners(t, B1[k], B2[k], F, P)
                d0 = x0 - eye[0]
                d1 = x1 - eye[1]
                d2 = x2 - eye[2]
                DIST[k] = (d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2]) if ortho else math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        # The box filter, the samples of a pixel in their order.
        for i in range(lo, hi + 1):
            acc[i, 0] = 0.0; acc[i, 1] = 0.0; acc[i, 2] = 0.0; acc[i, 3] = 0.0
        # Added as shade_resolve adds them, so that the pixels are the same to the last bit: a
        # Gouraud sample's interpolated terms one by one, a point's radiance as one sum.
        for k in range(n):
            i = PI[k]
            if ONE[k]:
                for d in range(3):
                    acc[i, d] += (G[d, k] + G[3 + d, k]) + G[6 + d, k]
            else:
                for d in range(3):
                    acc[i, d] += G[d, k]
                    acc[i, d] += G[3 + d, k]
                    acc[i, d] += G[6 + d, k]
            if want_depth:
                acc[i, 3] += DIST[k]
        for i in range(lo, hi + 1):
            miss = S - hits[i]
            rgb[j, i, 0] = saturate((acc[i, 0] + miss * background[0]) * inv_s)
            rgb[j, i, 1] = saturate((acc[i, 1] + miss * background[1]) * inv_s)
            rgb[j, i, 2] = saturate((acc[i, 2] + miss * background[2]) * inv_s)
            if want_depth:
                depth[j, i] = acc[i, 3] / hits[i] if hits[i] > 0 else np.inf
