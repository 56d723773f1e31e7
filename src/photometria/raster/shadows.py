"""Exact shadows for point, spot and directional lights: one Embree occlusion ray per (point, light).

Only pairs that could contribute get a ray (the light delivers E > 0 and n·l > 0), so a surface
facing away from a light, or outside a spot's cone, costs nothing. The ray starts a small offset
off the surface along the geometric normal on the light's side, which removes shadow acne without
letting light leak through contacts: the offset is 1e-5 of the scene's size (Embree works in
float32, whose rounding is ~1e-7 of the coordinates), and the ray stops the same distance short
of a point light. The raster frame's own samples trace theirs in packets of 16 neighbours
(``trace_phong_shadows``), but for the tiles whose rays ``tile_clear`` proves clear of every
triangle (``trace/occluders.py``: boxes, flat and convex pieces), which need none; shading
points in one batch (``light_visibility``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..shading.lights import light_arrival_at
from ..shading.lights.dispatch import arrival
from ..shading.records import (L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT, L_FALLOFF, L_HARD_EDGE, L_KC, L_KL,
                               L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE, LIGHT_DIRECTIONAL, SHADING_PHONG)
from ..trace.embree import PACKET, PACKET_WORDS, occluded_packet, packet_buffers, set_packet_ray
from ..trace.occluders import PIECE_CONVEX_IN, PIECE_CONVEX_OUT, PIECE_FLAT
from .parallel import run_chunks
from .shade import phong_point

FAR = 1e30  # tfar for directional lights (float32-safe)
TILE = 4    # packets gather the rays of TILE×TILE pixels (16 at one sample per pixel)


@njit(cache=True, nogil=True)
def count_shadow_rays(chunk, n_chunks, X, NS, lights, counts):
    for q in range(chunk * X.shape[0] // n_chunks, (chunk + 1) * X.shape[0] // n_chunks):
        c = 0
        for i in range(lights.shape[0]):
            lx, ly, lz, dist, e0, e1, e2 = light_arrival_at(lights, i, X[q, 0], X[q, 1], X[q, 2])
            if max(e0, max(e1, e2)) > 0.0 and NS[q, 0] * lx + NS[q, 1] * ly + NS[q, 2] * lz > 0.0:
                c += 1
        counts[q] = c


@njit(cache=True, nogil=True)
def fill_shadow_rays(chunk, n_chunks, X, NS, NO, lights, start, eps, org, dirs, tfar, ray_point, ray_light):
    for q in range(chunk * X.shape[0] // n_chunks, (chunk + 1) * X.shape[0] // n_chunks):
        r = start[q]
        for i in range(lights.shape[0]):
            lx, ly, lz, dist, e0, e1, e2 = light_arrival_at(lights, i, X[q, 0], X[q, 1], X[q, 2])
            if not (max(e0, max(e1, e2)) > 0.0 and NS[q, 0] * lx + NS[q, 1] * ly + NS[q, 2] * lz > 0.0):
                continue
            side = 1.0 if NO[q, 0] * lx + NO[q, 1] * ly + NO[q, 2] * lz >= 0.0 else -1.0
            for d in range(3):
                org[r, d] = X[q, d] + side * eps * NO[q, d]
            dirs[r, 0] = lx
            dirs[r, 1] = ly
            dirs[r, 2] = lz
            tfar[r] = FAR if dist > FAR else max(dist - 2.0 * eps, 0.0)
            ray_point[r] = q
            ray_light[r] = i
            r += 1


def visibility_lights(lights: np.ndarray) -> np.ndarray:
    """The light records the shadow rays are cast for: colour·intensity replaced by 1 (or 0 for
    a light that delivers nothing). Which pairs get a ray then depends on where a light's
    falloff and cone leave anything (and on n·l), not on how much it delivers: a pair that now
    gets a ray for nothing does not change the image (its E is 0 whatever the answer), and a
    change of colour or intensity alone leaves every answer as it was (raster/renderer.py keeps
    them)."""
    out = np.array(lights, dtype=np.float64, copy=True)
    if out.shape[0]:
        lit = (out[:, L_RGB:L_RGB + 3] > 0.0).any(axis=1)
        out[:, L_RGB:L_RGB + 3] = np.where(lit, 1.0, 0.0)[:, None]
    return out


@njit(cache=True, nogil=True)
def trace_phong_shadows(j0, j1, gb, mesh, lights, trace, view, eps, sample_point, scene, occ, vis):
    """The shadow rays of the Phong samples of rows j0 … j1−1 that are lit in ``resolve`` or
    ``phong`` (those without a shading point of their own: sample_point < 0, or a 1×1×1
    placeholder), for each light l with ``trace[l]``: vis[l, j, i·S + s] = 0 where the light is
    hidden from sample s of pixel (i, j), 1 elsewhere in those rows.

    The same pairs and rays as ``fill_shadow_rays``: only where the light delivers E > 0 and
    n·l > 0, from a point offset along the geometric normal on the light's side. They go as
    packets of 16 (``embree.occluded_packet``), one packet being filled per light, walking the
    rows four at a time in tiles of 4×4 pixels: a packet's rays leave from nearby points.

    A tile's rays toward a light are not traced where ``tile_clear`` proves that none of them
    can meet a triangle (``occ``: the pieces of ``trace/occluders.py``): Embree would answer
    "not occluded" for each, which vis already holds."""
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2  # the bundles of raster/bundles.py
    F, P, N, NG, tri_shading = mesh.faces, mesh.positions, mesh.normals, mesh.face_normals, mesh.tri_shading
    eye, fwd, ortho = view.eye, view.forward, view.orthographic
    H, W, S = g_tri.shape
    L = lights.shape[0]
    per_sample_points = sample_point.shape[0] == H
    any_trace = False
    for li in range(L):
        if trace[li]:
            any_trace = True
            for j in range(j0, j1):
                vis[li, j, :] = 1
    if not any_trace or scene == 0:
        return
    buf, ib, first, args = packet_buffers(L)
    count = np.zeros(L, dtype=np.int64)
    lane_j = np.empty((L, PACKET), dtype=np.int64)
    lane_p = np.empty((L, PACKET), dtype=np.int64)
    # One tile's samples: position, shading normal, offset normal (sgn·NG), triangle, row, column.
    M = TILE * TILE * S
    tx = np.empty((M, 3))
    tn = np.empty((M, 3))
    to = np.empty((M, 3))
    tt = np.empty(M, dtype=np.int64)
    tj = np.empty(M, dtype=np.int64)
    tp = np.empty(M, dtype=np.int64)
    # A piece may be passed over for a ray leaving one of its own faces (trace/occluders.py) only
    # where the ray's offset eps keeps it clear of the tolerance and of float32 rounding.
    self_ok = 8.0 * (occ.tol + 2.0 ** -23 * occ.reach) <= eps
    hit = np.empty(occ.box.shape[1], dtype=np.bool_)
    for jb in range(j0, j1, TILE):
        for ib0 in range(0, W, TILE):
            m = 0
            for j in range(jb, min(jb + TILE, j1)):
                for i in range(ib0, min(ib0 + TILE, W)):
                    for s in range(S):
                        t = g_tri[j, i, s]
                        if t < 0 or tri_shading[t] != SHADING_PHONG:
                            continue
                        if per_sample_points and sample_point[j, i, s] >= 0:
                            continue
                        x0, x1, x2, n0, n1, n2, v0, v1, v2, sgn = phong_point(t, g_b1[j, i, s], g_b2[j, i, s], F,
                                                                              P, N, NG, eye, fwd, ortho)
                        tx[m, 0] = x0
                        tx[m, 1] = x1
                        tx[m, 2] = x2
                        tn[m, 0] = n0
                        tn[m, 1] = n1
                        tn[m, 2] = n2
                        to[m, 0] = sgn * NG[t, 0]
                        to[m, 1] = sgn * NG[t, 1]
                        to[m, 2] = sgn * NG[t, 2]
                        tt[m] = t
                        tj[m] = j
                        tp[m] = i * S + s
                        m += 1
            if m == 0:
                continue
            c0, c1, c2, r, own, one_tri = tile_bounds(tx, tt, m, occ, eps)
            for li in range(L):
                if not trace[li]:
                    continue
                if tile_clear(tx, tt, m, c0, c1, c2, r, own, one_tri, lights, li, NG, occ, eps, self_ok, hit):
                    continue
                w = first + li * PACKET_WORDS
                for q in range(m):
                    x0, x1, x2 = tx[q, 0], tx[q, 1], tx[q, 2]
                    # light_arrival_at's formula, inlined here: a call per (sample, light) cost
                    # more than the formula (the same operations, the same values).
                    lx, ly, lz, dist, e0, e1, e2 = arrival(
                        lights[li, L_TYPE], lights[li, L_POS], lights[li, L_POS + 1], lights[li, L_POS + 2],
                        lights[li, L_DIR], lights[li, L_DIR + 1], lights[li, L_DIR + 2],
                        lights[li, L_RGB], lights[li, L_RGB + 1], lights[li, L_RGB + 2],
                        lights[li, L_FALLOFF], lights[li, L_KC], lights[li, L_KL], lights[li, L_KQ],
                        lights[li, L_RANGE], lights[li, L_COS_OUTER], lights[li, L_COS_INNER],
                        lights[li, L_HARD_EDGE], lights[li, L_EXPONENT], x0, x1, x2)
                    if not (max(e0, max(e1, e2)) > 0.0 and tn[q, 0] * lx + tn[q, 1] * ly + tn[q, 2] * lz > 0.0):
                        continue
                    o0, o1, o2 = to[q, 0], to[q, 1], to[q, 2]
                    side = 1.0 if o0 * lx + o1 * ly + o2 * lz >= 0.0 else -1.0
                    lane = count[li]
                    set_packet_ray(buf, ib, w, lane, x0 + side * eps * o0, x1 + side * eps * o1,
                                   x2 + side * eps * o2, lx, ly, lz,
                                   FAR if dist > FAR else max(dist - 2.0 * eps, 0.0))
                    lane_j[li, lane] = tj[q]
                    lane_p[li, lane] = tp[q]
                    count[li] = lane + 1
                    if lane + 1 == PACKET:
                        _flush(scene, buf, ib, w, PACKET, args, lane_j[li], lane_p[li], vis[li])
                        count[li] = 0
    for li in range(L):
        if count[li]:
            _flush(scene, buf, ib, first + li * PACKET_WORDS, count[li], args, lane_j[li], lane_p[li], vis[li])


# Inlined: a call with its arrays (each reference-counted on the way in and out) would cost more
# than the test.
@njit(cache=True, nogil=True, inline="always")
def tile_bounds(tx, tt, m, occ, eps):
    """(c, r, own, one_tri) of a tile's samples tx[:m] on triangles tt[:m]: the centre of their
    box, the farthest sample from it plus eps, the piece they all lie on (−1: several), whether
    they all lie on one triangle."""
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    own = occ.piece[tt[0]]
    one_tri = True
    for q in range(m):
        lo0 = min(lo0, tx[q, 0])
        lo1 = min(lo1, tx[q, 1])
        lo2 = min(lo2, tx[q, 2])
        hi0 = max(hi0, tx[q, 0])
        hi1 = max(hi1, tx[q, 1])
        hi2 = max(hi2, tx[q, 2])
        if tt[q] != tt[0]:
            one_tri = False
            if occ.piece[tt[q]] != own:
                own = -1
    c0, c1, c2 = 0.5 * (lo0 + hi0), 0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2)
    r = 0.5 * np.sqrt((hi0 - lo0) * (hi0 - lo0) + (hi1 - lo1) * (hi1 - lo1) + (hi2 - lo2) * (hi2 - lo2)) + eps
    return c0, c1, c2, r, own, one_tri


@njit(cache=True, nogil=True, inline="always")
def tile_clear(tx, tt, m, c0, c1, c2, r, own, one_tri, lights, li, NG, occ, eps, self_ok, hit):
    """True where no shadow ray from the tile's samples tx[:m] (on triangles tt[:m]) toward light
    li can meet any triangle, whichever of them gets a ray: each ray leaves its sample x by eps
    and runs toward the light (to it, for a point or spot light; without end, for a directional
    one). Every such ray lies within r of the one from the tile's centre c, r = the farthest
    sample from c plus eps (for rays that end at one point, the same fraction along each), so
    it cannot meet a piece whose box, grown by r and a margin for float32 rounding, the central
    ray misses. A piece whose box it does meet may still be passed over where all the samples
    lie on that piece and it is flat, or convex with each ray leaving its face outward: the
    piece lies behind the face's plane, and the ray starts in front of it and moves away.
    (c, r, own, one_tri): ``tile_bounds``; ``hit``: scratch, one flag per piece."""
    directional = lights[li, L_TYPE] == LIGHT_DIRECTIONAL
    if directional:
        # Toward the light: −(its direction of travel), a unit vector, as far as any box reaches.
        d0, d1, d2 = -lights[li, L_DIR], -lights[li, L_DIR + 1], -lights[li, L_DIR + 2]
        far = 0.0
    else:
        d0, d1, d2 = lights[li, L_POS] - c0, lights[li, L_POS + 1] - c1, lights[li, L_POS + 2] - c2
        far = np.sqrt(lights[li, L_POS] * lights[li, L_POS] + lights[li, L_POS + 1] * lights[li, L_POS + 1]
                      + lights[li, L_POS + 2] * lights[li, L_POS + 2])
    # Float32 rounding of the rays (origins, directions, and where they run) and of the vertices:
    # 2^-18 of the largest coordinate, a few float32 ulps over, and eps besides.
    grow = r + 4.0 * eps + 2.0 ** -18 * (occ.reach + far)
    if directional:
        # Past t_end the ray is farther from the origin than any box (every box lies within
        # √3·reach + grow of it).
        t_end = 2.0 * (np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) + 2.0 * occ.reach + grow)
    else:
        t_end = 1.0
    # The slab test (Kay and Kajiya) with the reciprocal direction, for every box at once. An
    # axis the ray does not move along gets a direction 2^-60 of the others (the ray then stays
    # within 2^-60·t_end·|d| of itself, far inside grow), so that no 0·∞ arises.
    tiny = 2.0 ** -60 * (abs(d0) + abs(d1) + abs(d2))
    i0 = 1.0 / (d0 if d0 != 0.0 else tiny)
    i1 = 1.0 / (d1 if d1 != 0.0 else tiny)
    i2 = 1.0 / (d2 if d2 != 0.0 else tiny)
    box = occ.box
    for k in range(box.shape[1]):
        a0 = (box[0, k] - grow - c0) * i0
        b0 = (box[3, k] + grow - c0) * i0
        a1 = (box[1, k] - grow - c1) * i1
        b1 = (box[4, k] + grow - c1) * i1
        a2 = (box[2, k] - grow - c2) * i2
        b2 = (box[5, k] + grow - c2) * i2
        t0 = max(max(0.0, min(a0, b0)), max(min(a1, b1), min(a2, b2)))
        t1 = min(min(t_end, max(a0, b0)), min(max(a1, b1), max(a2, b2)))
        hit[k] = t0 <= t1
    for k in range(box.shape[1]):
        if hit[k] and k != own:
            return False
    return own < 0 or not hit[own] or (self_ok and _leaves_piece(tx, tt, m, lights, li, directional, NG, occ,
                                                                 occ.kind[own], one_tri, c0, c1, c2, r))


# How steeply a ray must leave its face's plane to be passed over (of its length): more than a
# float32 rounding of its direction, so that the ray Embree traces leaves the plane too.
LEAVE = 2.0 ** -20


@njit(cache=True, nogil=True, inline="always")
def _leaves_piece(tx, tt, m, lights, li, directional, NG, occ, kind, one_tri, c0, c1, c2, r):
    """Whether every sample's ray toward light li leaves its own face away from the piece: to
    either side for a flat piece, along the face's normal for a piece convex outward, against it
    for one convex inward (trace/occluders.py). The ray's offset side follows NG·l (the sign of
    the renderer's face normal NG); it must agree with the piece's own normal n of that face,
    of the float32 vertices, which the ray must leave by more than LEAVE of its length. Where
    all the samples lie on one triangle, once for the tile: NG·d and n·d, d = light − x, differ
    from their values at the centre c by at most r (unit normals, |x − c| ≤ r), and |d| from
    |light − c| by at most r."""
    if kind != PIECE_FLAT and kind != PIECE_CONVEX_OUT and kind != PIECE_CONVEX_IN:
        return False
    for q in range(1 if one_tri else m):
        t = tt[q]
        slack = 0.0
        if directional:
            d0, d1, d2 = -lights[li, L_DIR], -lights[li, L_DIR + 1], -lights[li, L_DIR + 2]
        elif one_tri:
            d0, d1, d2 = lights[li, L_POS] - c0, lights[li, L_POS + 1] - c1, lights[li, L_POS + 2] - c2
            slack = r
        else:
            d0 = lights[li, L_POS] - tx[q, 0]
            d1 = lights[li, L_POS + 1] - tx[q, 1]
            d2 = lights[li, L_POS + 2] - tx[q, 2]
        n0, n1, n2 = occ.normal[t, 0], occ.normal[t, 1], occ.normal[t, 2]
        if not NG[t, 0] * n0 + NG[t, 1] * n1 + NG[t, 2] * n2 >= 0.5:
            return False  # a sliver, whose two normals need not agree
        g = NG[t, 0] * d0 + NG[t, 1] * d1 + NG[t, 2] * d2
        h = n0 * d0 + n1 * d1 + n2 * d2
        steep = LEAVE * (np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) + slack) + slack
        away = g > slack and h > steep
        back = g < -slack and h < -steep
        if not (away if kind == PIECE_CONVEX_OUT else back if kind == PIECE_CONVEX_IN else away or back):
            return False
    return True


@njit(cache=True, nogil=True, inline="always")
def _flush(scene, buf, ib, w, n, args, lane_j, lane_p, vis):
    occluded_packet(scene, buf, ib, w, n, args)
    for lane in range(n):
        if buf[w + 8 * PACKET + lane] < 0.0:
            vis[lane_j[lane], lane_p[lane]] = 0


def light_visibility(ray_scene, X, NS, NO, lights, extent, threads) -> np.ndarray:
    """(P, n_lights) float64: 1 where light i reaches point q (or cannot contribute), 0 in shadow."""
    P, L = X.shape[0], lights.shape[0]
    vis = np.ones((P, L))
    if P == 0 or L == 0 or ray_scene is None:
        return vis
    counts = np.empty(P, dtype=np.int64)
    n_chunks = max(1, min(P, 4 * threads))
    run_chunks(count_shadow_rays, n_chunks, threads, X, NS, lights, counts)
    start = np.zeros(P, dtype=np.int64)
    np.cumsum(counts[:-1], out=start[1:])
    n = int(counts.sum())
    if n == 0:
        return vis
    org = np.empty((n, 3), dtype=np.float32)
    dirs = np.empty((n, 3), dtype=np.float32)
    tfar = np.empty(n, dtype=np.float32)
    ray_point = np.empty(n, dtype=np.int64)
    ray_light = np.empty(n, dtype=np.int64)
    run_chunks(fill_shadow_rays, n_chunks, threads, X, NS, NO, lights, start, 1e-5 * extent, org, dirs, tfar,
               ray_point, ray_light)
    hit = ray_scene.occluded(org, dirs, tfar, threads)
    vis[ray_point[hit], ray_light[hit]] = 0.0
    return vis
