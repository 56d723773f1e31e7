"""Exact shadows for point, spot and directional lights: one Embree occlusion ray per (point, light).

Only pairs that could contribute get a ray (the light delivers E > 0 and n·l > 0), so a surface
facing away from a light, or outside a spot's cone, costs nothing. The ray starts a small offset
off the surface along the geometric normal on the light's side, which removes shadow acne without
letting light leak through contacts: the offset is 1e-5 of the scene's size (Embree works in
float32, whose rounding is ~1e-7 of the coordinates), and the ray stops the same distance short
of a point light. The raster frame's own samples trace theirs in packets of 16 neighbours
(``trace_phong_shadows``); shading points in one batch (``light_visibility``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..shading.lights import light_arrival_at
from ..shading.lights.dispatch import arrival
from ..shading.records import (L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT, L_FALLOFF, L_HARD_EDGE, L_KC, L_KL,
                               L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE, SHADING_PHONG)
from ..trace.embree import PACKET, PACKET_WORDS, occluded_packet, packet_buffers, set_packet_ray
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
def trace_phong_shadows(j0, j1, gb, mesh, lights, trace, view, eps, sample_point, scene, vis):
    """The shadow rays of the Phong samples of rows j0 … j1−1 that are lit in ``resolve`` or
    ``phong`` (those without a shading point of their own: sample_point < 0, or a 1×1×1
    placeholder), for each light l with ``trace[l]``: vis[l, j, i·S + s] = 0 where the light is
    hidden from sample s of pixel (i, j), 1 elsewhere in those rows.

    The same pairs and rays as ``fill_shadow_rays``: only where the light delivers E > 0 and
    n·l > 0, from a point offset along the geometric normal on the light's side. They go as
    packets of 16 (``embree.occluded_packet``), one packet being filled per light, walking the
    rows four at a time in tiles of 4×4 pixels: a packet's rays leave from nearby points."""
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
    for jb in range(j0, j1, TILE):
        for ib0 in range(0, W, TILE):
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
                        o0 = sgn * NG[t, 0]
                        o1 = sgn * NG[t, 1]
                        o2 = sgn * NG[t, 2]
                        for li in range(L):
                            if not trace[li]:
                                continue
                            # light_arrival_at's formula, inlined here: a call per (sample, light)
                            # cost more than the formula (the same operations, the same values).
                            lx, ly, lz, dist, e0, e1, e2 = arrival(
                                lights[li, L_TYPE], lights[li, L_POS], lights[li, L_POS + 1], lights[li, L_POS + 2],
                                lights[li, L_DIR], lights[li, L_DIR + 1], lights[li, L_DIR + 2],
                                lights[li, L_RGB], lights[li, L_RGB + 1], lights[li, L_RGB + 2],
                                lights[li, L_FALLOFF], lights[li, L_KC], lights[li, L_KL], lights[li, L_KQ],
                                lights[li, L_RANGE], lights[li, L_COS_OUTER], lights[li, L_COS_INNER],
                                lights[li, L_HARD_EDGE], lights[li, L_EXPONENT], x0, x1, x2)
                            if not (max(e0, max(e1, e2)) > 0.0 and n0 * lx + n1 * ly + n2 * lz > 0.0):
                                continue
                            side = 1.0 if o0 * lx + o1 * ly + o2 * lz >= 0.0 else -1.0
                            w = first + li * PACKET_WORDS
                            lane = count[li]
                            set_packet_ray(buf, ib, w, lane, x0 + side * eps * o0, x1 + side * eps * o1,
                                           x2 + side * eps * o2, lx, ly, lz,
                                           FAR if dist > FAR else max(dist - 2.0 * eps, 0.0))
                            lane_j[li, lane] = j
                            lane_p[li, lane] = i * S + s
                            count[li] = lane + 1
                            if lane + 1 == PACKET:
                                _flush(scene, buf, ib, w, PACKET, args, lane_j[li], lane_p[li], vis[li])
                                count[li] = 0
    for li in range(L):
        if count[li]:
            _flush(scene, buf, ib, first + li * PACKET_WORDS, count[li], args, lane_j[li], lane_p[li], vis[li])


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
