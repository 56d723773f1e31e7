"""Exact shadows for point, spot and directional lights: one Embree occlusion ray per (point, light).

Only pairs that could contribute get a ray (the light delivers E > 0 and n·l > 0), so a surface
facing away from a light, or outside a spot's cone, costs nothing. The ray starts a small offset
off the surface along the geometric normal on the light's side, which removes shadow acne without
letting light leak through contacts: the offset is 1e-5 of the scene's size (Embree works in
float32, whose rounding is ~1e-7 of the coordinates), and the ray stops the same distance short
of a point light.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..shading.lights import light_arrival

FAR = 1e30  # tfar for directional lights (float32-safe)


@njit(cache=True, parallel=True)
def count_shadow_rays(X, NS, lights, counts):
    for q in prange(X.shape[0]):
        c = 0
        for i in range(lights.shape[0]):
            lx, ly, lz, dist, e0, e1, e2 = light_arrival(lights[i], X[q, 0], X[q, 1], X[q, 2])
            if max(e0, max(e1, e2)) > 0.0 and NS[q, 0] * lx + NS[q, 1] * ly + NS[q, 2] * lz > 0.0:
                c += 1
        counts[q] = c


@njit(cache=True, parallel=True)
def fill_shadow_rays(X, NS, NO, lights, start, eps, org, dirs, tfar, ray_point, ray_light):
    for q in prange(X.shape[0]):
        r = start[q]
        for i in range(lights.shape[0]):
            lx, ly, lz, dist, e0, e1, e2 = light_arrival(lights[i], X[q, 0], X[q, 1], X[q, 2])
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


def light_visibility(ray_scene, X, NS, NO, lights, extent, threads) -> np.ndarray:
    """(P, n_lights) float64: 1 where light i reaches point q (or cannot contribute), 0 in shadow."""
    P, L = X.shape[0], lights.shape[0]
    vis = np.ones((P, L))
    if P == 0 or L == 0 or ray_scene is None:
        return vis
    counts = np.empty(P, dtype=np.int64)
    count_shadow_rays(X, NS, lights, counts)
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
    fill_shadow_rays(X, NS, NO, lights, start, 1e-5 * extent, org, dirs, tfar, ray_point, ray_light)
    hit = ray_scene.occluded(org, dirs, tfar, threads)
    vis[ray_point[hit], ray_light[hit]] = 0.0
    return vis
