"""The scene's triangles as pieces that may block a shadow ray, with what bounds each piece: its
box and whether it is flat or convex (``raster/shadows.py`` skips the rays it can prove clear).

A piece is a connected set of triangles (sharing vertices). A ray can hit a piece only where it
passes through the piece's box; and it cannot hit a *flat* piece, or a *convex* one, when it
leaves one of the piece's own faces away from it: the whole piece lies behind (or in) the plane
of every one of its faces, and the ray starts in front of that plane and moves away from it.

The bounds are of the float32 vertices Embree itself intersects. ``tol`` (m) is how far a vertex
may lie in front of a face's plane and the piece still count as flat or convex: float32
rounding puts the vertices of a flat quad or of a sphere's facets off their planes by ~1e-7 of
the coordinates, which must not make them "not convex".

Pieces with more than ``CONVEX_BUDGET`` face × vertex checks are not checked for convexity
(they count as neither flat nor convex, which is always safe: their rays are traced).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..geometry.normals import face_cross

__all__ = ["Occluders", "occluders", "PIECE_OTHER", "PIECE_FLAT", "PIECE_CONVEX_OUT", "PIECE_CONVEX_IN"]

PIECE_OTHER = 0        # neither: any ray may hit it
PIECE_FLAT = 1         # every vertex in one plane
PIECE_CONVEX_OUT = 2   # behind the plane of each of its faces, as their normals (counter-clockwise) point
PIECE_CONVEX_IN = 3    # in front of each: convex with the faces wound the other way
CONVEX_BUDGET = 1 << 24


class Occluders(NamedTuple):
    """``piece`` (n_tris,) int64: the piece of each triangle; ``normal`` (n_tris, 3) float64: each
    triangle's unit normal (counter-clockwise) from the float32 vertices, the normal of the plane
    its piece was checked against (0 for a degenerate triangle); ``kind`` (K,) int64: PIECE_*;
    ``box`` (6, K) float64: lower x, y, z, upper x, y, z (m), a row each (the boxes are
    tested together, as vector code); ``tol`` (m): the flatness and
    convexity tolerance; ``reach`` (m): the largest |coordinate| of any vertex."""
    piece: np.ndarray
    normal: np.ndarray
    kind: np.ndarray
    box: np.ndarray
    tol: float
    reach: float


@njit(cache=True)
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def _pieces(F, n_verts):
    """(piece of each triangle, number of pieces): the connected components over shared vertices."""
    parent = np.arange(n_verts)
    for t in range(F.shape[0]):
        a = _find(parent, F[t, 0])
        for k in (1, 2):
            b = _find(parent, F[t, k])
            if a != b:
                parent[b] = a
    label = np.full(n_verts, -1, dtype=np.int64)
    piece = np.empty(F.shape[0], dtype=np.int64)
    K = 0
    for t in range(F.shape[0]):
        r = _find(parent, F[t, 0])
        if label[r] < 0:
            label[r] = K
            K += 1
        piece[t] = label[r]
    return piece, K


# fastmath: max and min of n·x over a piece as vector code (the bounds have tol to spare).
@njit(cache=True, fastmath=True)
def _classify(V, F, piece, K, tol, budget):
    """(kind (K,), box (K, 6)) of the pieces."""
    box = np.empty((K, 6))
    box[:, :3] = np.inf
    box[:, 3:] = -np.inf
    n_faces = np.zeros(K, dtype=np.int64)
    seen = np.full(V.shape[0], -1, dtype=np.int64)
    verts_of = np.empty(V.shape[0], dtype=np.int64)   # the pieces' vertices, grouped by piece
    start = np.zeros(K + 1, dtype=np.int64)
    count = np.zeros(K, dtype=np.int64)
    for t in range(F.shape[0]):
        k = piece[t]
        n_faces[k] += 1
        for c in range(3):
            v = F[t, c]
            if seen[v] < 0:
                seen[v] = k
                count[k] += 1
            for d in range(3):
                box[k, d] = min(box[k, d], V[v, d])
                box[k, 3 + d] = max(box[k, 3 + d], V[v, d])
    for k in range(K):
        start[k + 1] = start[k] + count[k]
    fill = start[:K].copy()
    for v in range(V.shape[0]):
        k = seen[v]
        if k >= 0:
            verts_of[fill[k]] = v
            fill[k] += 1
    # The pieces' vertices, contiguous per piece, relative to nothing (each face's plane is
    # n·x = n·a): max and min of n·x over a piece need no branch, and run as vector code.
    P = np.empty((V.shape[0], 3))
    for q in range(start[K]):
        P[q, 0] = V[verts_of[q], 0]
        P[q, 1] = V[verts_of[q], 1]
        P[q, 2] = V[verts_of[q], 2]
    kind = np.full(K, PIECE_OTHER, dtype=np.int64)
    out_ok = np.ones(K, dtype=np.bool_)
    in_ok = np.ones(K, dtype=np.bool_)
    for k in range(K):
        if n_faces[k] * count[k] > budget:
            out_ok[k] = in_ok[k] = False
    for t in range(F.shape[0]):
        k = piece[t]
        if not (out_ok[k] or in_ok[k]):
            continue
        a, b, c = F[t, 0], F[t, 1], F[t, 2]
        n0, n1, n2 = face_cross(V, a, b, c)
        ln = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if not ln > 0.0:
            continue  # a degenerate face has no plane; its vertices are checked against the others'
        n0 /= ln
        n1 /= ln
        n2 /= ln
        ha = n0 * V[a, 0] + n1 * V[a, 1] + n2 * V[a, 2]
        hi = -np.inf
        lo = np.inf
        for q in range(start[k], start[k + 1]):
            h = n0 * P[q, 0] + n1 * P[q, 1] + n2 * P[q, 2]
            hi = max(hi, h)
            lo = min(lo, h)
        if hi - ha > tol:
            out_ok[k] = False
        if lo - ha < -tol:
            in_ok[k] = False
    for k in range(K):
        if out_ok[k] and in_ok[k]:
            kind[k] = PIECE_FLAT
        elif out_ok[k]:
            kind[k] = PIECE_CONVEX_OUT
        elif in_ok[k]:
            kind[k] = PIECE_CONVEX_IN
    return kind, box


def occluders(vertices: np.ndarray, faces: np.ndarray) -> Occluders:
    """The pieces of the triangles ``faces`` over ``vertices`` (float32, as Embree has them)."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.ascontiguousarray(faces, dtype=np.int64)
    reach = float(np.abs(V).max()) if V.size else 0.0
    # 2^-20 (~1e-6) of the coordinates: ten float32 roundings and more.
    tol = reach * 2.0 ** -20
    if F.shape[0] == 0:
        return Occluders(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0, dtype=np.int64),
                         np.zeros((6, 0)), tol, reach)
    piece, K = _pieces(F, V.shape[0])
    kind, box = _classify(V, F, piece, K, tol, CONVEX_BUDGET)
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    length = np.sqrt(np.einsum("ij,ij->i", normal, normal))[:, None]
    normal = np.ascontiguousarray(normal / np.where(length > 0, length, 1.0))
    return Occluders(piece, normal, kind, np.ascontiguousarray(box.T), tol, reach)
