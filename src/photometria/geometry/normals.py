"""Face and vertex normals of triangle meshes (docs/shading.md): face, vertex and crease-split normals.

All functions take ``V`` (N, 3) float positions and ``F`` (M, 3) integer vertex indices of
counter-clockwise triangles, and are vectorized (numpy) or compiled (numba): a million triangles
take well under a second.

Vertex normals are weighted sums of the unit face normals around each vertex:

- ``"angle"``: by the triangle's angle at that vertex (Thürmer & Wüthrich 1998, "Computing vertex
  normals from polygonal facets"); independent of how a surface is cut into triangles.
- ``"area"``: by the triangle's area (the plain sum of unnormalized cross products).
- ``"uniform"``: every face counts once (Gouraud 1971).
"""

from __future__ import annotations

import numpy as np
from numba import njit

WEIGHTINGS = ("angle", "area", "uniform")


def _as_arrays(V, F):
    V = np.ascontiguousarray(np.asarray(V, dtype=np.float64).reshape(-1, 3))
    F = np.ascontiguousarray(np.asarray(F, dtype=np.int64).reshape(-1, 3))
    return V, F


@njit(cache=True, nogil=True, inline="always")
def face_cross(V, a, b, c):
    """(b − a) × (c − a) for the vertices a, b, c of V: the face normal times twice the area."""
    e1x, e1y, e1z = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
    e2x, e2y, e2z = V[c, 0] - V[a, 0], V[c, 1] - V[a, 1], V[c, 2] - V[a, 2]
    return e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x


@njit(cache=True)
def _face_kernel(V, F, want_angles):
    """Per triangle: unit normal (zero if degenerate), |(b-a) × (c-a)| (twice the area) and,
    if asked, the interior angle at each corner (radians)."""
    m = F.shape[0]
    fn = np.zeros((m, 3))
    area2 = np.zeros(m)
    angles = np.zeros((m, 3)) if want_angles else np.zeros((0, 3))
    for t in range(m):
        a, b, c = F[t, 0], F[t, 1], F[t, 2]
        nx, ny, nz = face_cross(V, a, b, c)
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        area2[t] = length
        if length > 0.0:
            fn[t, 0] = nx / length
            fn[t, 1] = ny / length
            fn[t, 2] = nz / length
        if want_angles:
            # atan2(|u × w|, u · w) for each corner: |u × w| is the same doubled area at every
            # corner, and atan2 stays accurate near 0 and π where acos loses digits.
            e1x, e1y, e1z = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
            e2x, e2y, e2z = V[c, 0] - V[a, 0], V[c, 1] - V[a, 1], V[c, 2] - V[a, 2]
            e3x, e3y, e3z = V[c, 0] - V[b, 0], V[c, 1] - V[b, 1], V[c, 2] - V[b, 2]
            angles[t, 0] = np.arctan2(length, e1x * e2x + e1y * e2y + e1z * e2z)
            angles[t, 1] = np.arctan2(length, -(e1x * e3x + e1y * e3y + e1z * e3z))
            angles[t, 2] = np.arctan2(length, e2x * e3x + e2y * e3y + e2z * e3z)
    return fn, area2, angles


@njit(cache=True)
def _scatter_kernel(F, fn, w, n_vertices):
    """acc[v] = Σ over corners at v of w[corner] · fn[face of corner]."""
    acc = np.zeros((n_vertices, 3))
    for t in range(F.shape[0]):
        for k in range(3):
            v = F[t, k]
            wk = w[t, k]
            acc[v, 0] += wk * fn[t, 0]
            acc[v, 1] += wk * fn[t, 1]
            acc[v, 2] += wk * fn[t, 2]
    return acc


def _normalize_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``a`` scaled to unit length (zero rows stay zero), and their original lengths."""
    length = np.sqrt(np.einsum("ij,ij->i", a, a))
    safe = np.where(length > 0, length, 1.0)
    return a / safe[:, None], length


def face_normals(V, F) -> np.ndarray:
    """Unit geometric normals ``(b - a) × (c - a)`` of each triangle, (M, 3); zero for a
    degenerate (zero-area) triangle."""
    V, F = _as_arrays(V, F)
    return _face_kernel(V, F, False)[0]


def corner_angles(V, F) -> np.ndarray:
    """Interior angle (radians) of each triangle at each of its corners, (M, 3). A degenerate
    triangle's angles are 0 or π, never NaN."""
    V, F = _as_arrays(V, F)
    return _face_kernel(V, F, True)[2]


def _face_data(V, F, weighting: str):
    """Unit face normals, doubled areas and the weight of each corner's face normal in its
    vertex's normal, (M, 3)."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown normal weighting {weighting!r} (expected one of {', '.join(WEIGHTINGS)})")
    fn, area2, angles = _face_kernel(V, F, weighting == "angle")
    if weighting == "angle":
        w = angles
    elif weighting == "area":
        w = np.repeat((0.5 * area2)[:, None], 3, axis=1)
    else:
        w = np.ones(F.shape, dtype=np.float64)
    return fn, area2, w


def vertex_normals(V, F, weighting: str = "angle") -> np.ndarray:
    """Smooth unit vertex normals, (N, 3): the weighted sum of the face normals around each vertex.

    ``weighting`` is "angle" (default), "area" or "uniform" (see the module docstring). Where the
    sum vanishes (faces that cancel, e.g. a two-sided sheet), a vertex takes the normal of one of
    its faces; a vertex that no valid face uses keeps a zero normal.
    """
    V, F = _as_arrays(V, F)
    fn, area2, w = _face_data(V, F, weighting)
    acc = _scatter_kernel(F, fn, np.ascontiguousarray(w), V.shape[0])
    out, length = _normalize_rows(acc)
    bad = length <= 1e-300
    if bad.any():
        # Fallback: any incident non-degenerate face's normal (the last one written wins).
        fallback = np.zeros_like(out)
        good = area2 > 0
        fallback[F[good].ravel()] = np.repeat(fn[good], 3, axis=0)
        out[bad] = fallback[bad]
    return out


def split_faces(V, F):
    """Unshared vertices, for faceted ("face") normals: returns ``(V2, F2, N2)`` where triangle t
    has its own vertices 3t, 3t+1, 3t+2, all carrying its unit face normal (zero if degenerate)."""
    V, F = _as_arrays(V, F)
    fn = face_normals(V, F)
    V2 = V[F].reshape(-1, 3)
    F2 = np.arange(3 * F.shape[0], dtype=np.int64).reshape(-1, 3)
    N2 = np.repeat(fn, 3, axis=0)
    return V2, F2, N2


@njit(cache=True)
def _crease_kernel(corner_vertex, order, starts, fn, w, cos_limit):
    """For each corner (a vertex of a triangle), sum the weighted normals of the faces around its
    vertex that lie within the crease angle of the corner's own face, then give each distinct
    result at a vertex one output vertex.

    corner_vertex (3M,): vertex of each corner; order: corners sorted (stably) by vertex; starts:
    where each vertex's run of corners begins in ``order`` (length N + 1); fn (M, 3) unit face
    normals; w (3M,) corner weights. Returns the output vertex of each corner, the source vertex
    of each output vertex and its unit normal.
    """
    n_corners = corner_vertex.shape[0]
    new_index = np.empty(n_corners, dtype=np.int64)
    src = np.empty(n_corners, dtype=np.int64)
    normals = np.empty((n_corners, 3), dtype=np.float64)
    count = 0
    n_vertices = starts.shape[0] - 1
    acc = np.empty(3, dtype=np.float64)
    for v in range(n_vertices):
        s0 = starts[v]
        s1 = starts[v + 1]
        first_new = count
        for p in range(s0, s1):
            ca = order[p]
            fa = ca // 3
            acc[0] = 0.0
            acc[1] = 0.0
            acc[2] = 0.0
            # The same loop order for every corner of this vertex, so corners that see the same
            # set of faces get bit-identical sums and share one output vertex.
            for q in range(s0, s1):
                cb = order[q]
                fb = cb // 3
                d = fn[fa, 0] * fn[fb, 0] + fn[fa, 1] * fn[fb, 1] + fn[fa, 2] * fn[fb, 2]
                if d >= cos_limit:
                    acc[0] += w[cb] * fn[fb, 0]
                    acc[1] += w[cb] * fn[fb, 1]
                    acc[2] += w[cb] * fn[fb, 2]
            length = np.sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2])
            if length > 1e-300:
                acc[0] /= length
                acc[1] /= length
                acc[2] /= length
            else:
                # Nothing to average (zero weights or a degenerate face): the face's own normal.
                acc[0] = fn[fa, 0]
                acc[1] = fn[fa, 1]
                acc[2] = fn[fa, 2]
            found = -1
            for k in range(first_new, count):
                dx = normals[k, 0] - acc[0]
                dy = normals[k, 1] - acc[1]
                dz = normals[k, 2] - acc[2]
                if dx * dx + dy * dy + dz * dz <= 1e-24:
                    found = k
                    break
            if found < 0:
                found = count
                src[count] = v
                normals[count, 0] = acc[0]
                normals[count, 1] = acc[1]
                normals[count, 2] = acc[2]
                count += 1
            new_index[ca] = found
    return new_index, src[:count], normals[:count]


def crease_split(V, F, crease_angle_deg: float = 60.0, weighting: str = "angle"):
    """Vertex normals that stay sharp across creases: returns ``(V2, F2, N2)``.

    Each triangle corner gets the weighted (``weighting``) average of the normals of the faces
    around its vertex whose normal is within ``crease_angle_deg`` (degrees) of the corner's own
    face normal. A vertex whose corners end up with different normals is duplicated, one copy
    per distinct normal; a vertex on no crease stays one vertex. Output vertices are ordered by
    their source vertex (unused vertices are dropped), so a mesh without creases keeps its
    vertex order. ``crease_angle_deg`` ≥ 180 gives :func:`vertex_normals`; 0 splits every edge
    between faces that are not coplanar. Cost: Σ over vertices of valence², compiled.
    """
    V, F = _as_arrays(V, F)
    n_v = V.shape[0]
    fn, _, w = _face_data(V, F, weighting)
    w = w.ravel()
    corner_vertex = F.ravel()
    order = np.argsort(corner_vertex, kind="stable")
    starts = np.zeros(n_v + 1, dtype=np.int64)
    np.cumsum(np.bincount(corner_vertex, minlength=n_v), out=starts[1:])
    # A little slack so that coplanar faces (dot product 1 - ulp) are never split at 0°.
    cos_limit = np.cos(np.radians(min(max(float(crease_angle_deg), 0.0), 180.0))) - 1e-9
    new_index, src, N2 = _crease_kernel(corner_vertex, order.astype(np.int64), starts,
                                        np.ascontiguousarray(fn), np.ascontiguousarray(w), cos_limit)
    return V[src], new_index.reshape(-1, 3), N2
