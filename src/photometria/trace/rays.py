"""Ray queries against the scene's triangles through Intel Embree (embreex).

Queries go in batches (wavefront). Embree releases the GIL, so a batch is split across threads to
keep every core busy; the answer does not depend on the split.
"""

from __future__ import annotations

import threading

import numpy as np


def _embree():
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh
    return rtcore_scene, TriangleMesh


class RayScene:
    """The triangles (positions in m, faces as indices) as an Embree scene."""

    def __init__(self, positions: np.ndarray, faces: np.ndarray):
        self.n_triangles = int(faces.shape[0])
        self._batched = None     # embreex's scene, for the batched queries below (built on first use)
        self._embree = None      # embree.EmbreeScene, for numba kernels (built on first use)
        self._lock = threading.Lock()
        # Keep the arrays alive as long as the scenes: Embree reads them in place.
        self._vertices = np.ascontiguousarray(positions, dtype=np.float32)
        self._faces = np.ascontiguousarray(faces, dtype=np.int32)

    @property
    def _scene(self):
        """embreex's scene of the triangles (None without triangles); each BVH is built only when
        a query needs it, so a path-traced render builds one, not two."""
        if self.n_triangles and self._batched is None:
            with self._lock:
                if self._batched is None:
                    rtcore_scene, TriangleMesh = _embree()
                    scene = rtcore_scene.EmbreeScene()
                    TriangleMesh(scene, self._vertices, self._faces)
                    self._batched = scene
        return self._batched

    def embree(self):
        """The same triangles as an ``embree.EmbreeScene`` (built on first use), whose handle
        numba kernels pass to ``rtcIntersect1``/``rtcOccluded1`` (the path tracer)."""
        with self._lock:
            if self._embree is None:
                from .embree import EmbreeScene
                self._embree = EmbreeScene(self._vertices, self._faces)
            return self._embree

    def _run(self, origins, directions, tfar, query, threads, output=None):
        n = origins.shape[0]
        origins = np.ascontiguousarray(origins, dtype=np.float32)
        directions = np.ascontiguousarray(directions, dtype=np.float32)
        tfar = np.ascontiguousarray(tfar, dtype=np.float32)
        if output is None:
            output = query == "INTERSECT"
        threads = max(1, min(int(threads), (n + 4095) // 4096))
        if threads == 1:
            return [self._scene.run(origins, directions, dists=tfar.copy(), query=query, output=output or None)]
        bounds = np.linspace(0, n, threads + 1).astype(np.int64)
        results = [None] * threads

        def work(k):
            a, b = bounds[k], bounds[k + 1]
            results[k] = self._scene.run(origins[a:b], directions[a:b], dists=tfar[a:b].copy(), query=query,
                                         output=output or None)

        pool = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
        for th in pool:
            th.start()
        for th in pool:
            th.join()
        return results

    def occluded(self, origins, directions, tfar, threads: int = 1) -> np.ndarray:
        """True where something lies on the segment origin + t·direction, 0 < t < tfar.

        Traced by a numba kernel calling ``rtcOccluded1`` itself (no embreex round trip, no
        per-batch copies), split over ``threads`` Python threads (the kernel releases the GIL)."""
        n = origins.shape[0]
        out = np.zeros(n, dtype=np.bool_)
        if self.n_triangles == 0 or n == 0:
            return out
        from .embree import occluded_batch
        handle = self.embree().handle
        origins = np.ascontiguousarray(origins, dtype=np.float32)
        directions = np.ascontiguousarray(directions, dtype=np.float32)
        tfar = np.ascontiguousarray(tfar, dtype=np.float32)
        threads = max(1, min(int(threads), (n + 4095) // 4096))
        if threads == 1:
            occluded_batch(handle, origins, directions, tfar, 0, n, out)
            return out
        bounds = np.linspace(0, n, threads + 1).astype(np.int64)
        pool = [threading.Thread(target=occluded_batch, args=(handle, origins, directions, tfar,
                                                              int(bounds[k]), int(bounds[k + 1]), out))
                for k in range(threads)]
        for th in pool:
            th.start()
        for th in pool:
            th.join()
        return out

    def intersect(self, origins, directions, tfar, threads: int = 1):
        """Closest hits of the rays origin + t·direction, 0 < t < tfar (float32 arrays, n×3 and n).

        Returns (t, prim, u, v): the hit distance (float32; tfar where nothing is hit), the
        triangle index (int32, −1 = miss) and Embree's barycentrics u, v of the hit (float32:
        the point is (1 − u − v)·p0 + u·p1 + v·p2 of the triangle's corners).
        """
        n = origins.shape[0]
        if self._scene is None or n == 0:
            return (np.asarray(tfar, dtype=np.float32).copy(), np.full(n, -1, dtype=np.int32),
                    np.zeros(n, dtype=np.float32), np.zeros(n, dtype=np.float32))
        parts = self._run(origins, directions, tfar, "INTERSECT", threads)
        if len(parts) == 1:
            p = parts[0]
            return p["tfar"], p["primID"], p["u"], p["v"]
        return tuple(np.concatenate([p[k] for p in parts]) for k in ("tfar", "primID", "u", "v"))

    def closest(self, origins, directions, tfar, threads: int = 1) -> np.ndarray:
        """The triangle each ray origin + t·direction (0 < t < tfar) hits first (int32, −1 = miss).

        The cheapest closest-hit query (no distances or barycentrics come back); the path tracer
        recomputes the hit on that triangle in float64.
        """
        n = origins.shape[0]
        if self._scene is None or n == 0:
            return np.full(n, -1, dtype=np.int32)
        parts = self._run(origins, directions, tfar, "INTERSECT", threads, output=False)
        return parts[0] if len(parts) == 1 else np.concatenate(parts)
