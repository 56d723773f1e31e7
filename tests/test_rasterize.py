"""The z-buffer against a brute-force one: every triangle's edge functions and depth key at every
sample of the screen, in triangle order (docs/renderers/raster.md).

The rasterizer visits only each triangle's pixel rectangle, and a wide triangle's rows only over
the span its edges' lines allow (with a pixel to spare); neither may ever leave out a sample the
edge functions cover. The brute force computes the same numbers with the same functions
(``barycentrics.edge_weights``, ``depth_key``), so the two must agree exactly, sample for sample.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from photometria.raster.barycentrics import depth_key, edge_weights, triangle_area
from photometria.raster.bundles import ClippedPieces, ScreenTriangles
from photometria.raster.rasterize import _zbuffer, raster_bands, setup_triangles
from photometria.sampling.pixel import pixel_sample_offsets

W, H = 72, 56


@njit(cache=False)
def brute_force(F, sx, sy, zc, vw, sample_off, W, H):
    S = sample_off.shape[0]
    tri = np.full((H, W, S), -1, dtype=np.int32)
    key = np.full((H, W, S), -np.inf)
    for t in range(F.shape[0]):
        a, b, c = F[t, 0], F[t, 1], F[t, 2]
        x0, y0, x1, y1, x2, y2 = sx[a], sy[a], sx[b], sy[b], sx[c], sy[c]
        area = triangle_area(x0, y0, x1, y1, x2, y2)
        if area == 0.0 or not math.isfinite(area):
            continue
        inv_area = 1.0 / area
        for s in range(S):
            for j in range(H):
                py = j + sample_off[s, 1]
                c0, c1, c2 = y0 - py, y1 - py, y2 - py
                for i in range(W):
                    l0, l1, l2 = edge_weights(i + sample_off[s, 0], x0, x1, x2, c0, c1, c2, inv_area)
                    if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                        continue
                    k = depth_key(l0, l1, l2, vw[a], vw[b], vw[c], zc[a], zc[b], zc[c], False)
                    if k > key[j, i, s]:
                        key[j, i, s] = k
                        tri[j, i, s] = t
    return tri, key


def triangles(rng, n):
    """n screen triangles of every kind the rasterizer treats apart: small and wide (at least 8
    pixels, the span path), slivers, edges a hair from horizontal, vertices off the screen, both
    windings; depths 1–10."""
    pts = []
    for k in range(n):
        kind = k % 5
        centre = rng.uniform([-10, -10], [W + 10, H + 10])
        if kind == 0:      # small
            p = centre + rng.normal(0, 2.5, (3, 2))
        elif kind == 1:    # wide
            p = centre + rng.normal(0, 25, (3, 2))
        elif kind == 2:    # a sliver
            d = rng.normal(0, 30, 2)
            p = np.stack([centre, centre + d, centre + d * rng.uniform(0.3, 0.7) + rng.normal(0, 0.05, 2)])
        elif kind == 3:    # an edge about horizontal, and a wide triangle
            p = np.stack([centre, centre + [rng.uniform(10, 60), rng.choice([1e-9, 1e-6, 1e-3])],
                          centre + rng.normal(0, 15, 2)])
        else:              # a wide one reaching far off the screen
            p = centre + rng.normal(0, 200, (3, 2))
        pts.append(p)
    P = np.concatenate(pts)
    z = rng.uniform(1.0, 10.0, P.shape[0])
    F = np.arange(P.shape[0], dtype=np.int32).reshape(-1, 3)
    return F, np.ascontiguousarray(P[:, 0]), np.ascontiguousarray(P[:, 1]), z


@pytest.mark.parametrize("samples", [1, 4, 5])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_zbuffer_is_the_brute_force_one(samples, seed):
    rng = np.random.default_rng(seed)
    F, sx, sy, zc = triangles(rng, 300)
    vw = 1.0 / zc
    sample_off = np.ascontiguousarray(pixel_sample_offsets(samples))
    nt = F.shape[0]
    box = np.empty((nt, 4), dtype=np.int32)
    needs_clip = np.empty(nt, dtype=np.uint8)
    inv_area = np.empty(nt)
    offx, offy = sample_off[:, 0], sample_off[:, 1]
    setup_triangles(0, 1, F, sx, sy, zc, 0.0, W, H, offx.min(), offx.max(), offy.min(), offy.max(),
                    np.zeros(nt, dtype=np.bool_), box, needs_clip, inv_area)
    wide = (box[:, 0] >= 0) & (box[:, 1] - box[:, 0] + 1 >= 8)
    assert wide.sum() > 50 and ((box[:, 0] >= 0) & ~wide).sum() > 30
    zb = _zbuffer(None, H, W, samples)
    pieces = ClippedPieces(np.zeros(0, dtype=np.int32), *(np.zeros((0, 3)) for _ in range(4)),
                           np.zeros((0, 3, 3)), np.zeros((0, 4), dtype=np.int32))
    for n_chunks in (1, 3):
        for chunk in range(n_chunks):
            raster_bands(chunk, n_chunks, ScreenTriangles(F, sx, sy, zc, vw, inv_area, box), pieces, sample_off,
                         False, zb, False)
        tri, key = brute_force(F, sx, sy, zc, vw, sample_off, W, H)
        assert (tri >= 0).mean() > 0.3
        np.testing.assert_array_equal(zb.tri, tri)
        hit = tri >= 0
        np.testing.assert_array_equal(zb.key[hit], key[hit])
