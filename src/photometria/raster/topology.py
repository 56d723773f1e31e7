"""Which back faces the raster renderer may skip: those of closed surfaces seen from outside.

Surfaces are shaded two-sided, so a back face is only skipped where it is certainly hidden. A
connected piece of the mesh (vertices welded by exact position) is *closed* when every edge
is shared by exactly two of its triangles, traversed in opposite directions (a consistently
oriented, watertight surface), and its signed volume is positive (the winding faces outward).
Seen from a point outside such a surface, the first surface point along any ray enters the
solid, through a front face; so every back face lies behind a front face of the same piece.
The eye is outside when the whole piece lies in front of the camera (z > near at all its
vertices): a surface around the eye would reach behind it. Nothing else is culled (open
meshes, planes, a box the camera is inside).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def smallest_connected(n, e0, e1):
    """label[x] = the smallest node connected to x by the edges (e0[k], e1[k]), nodes 0 … n−1.

    Union–find with path halving, the larger root always linked below the smaller one, so that
    every root is the smallest node of its set: a few operations per edge (the pieces of a
    million-triangle mesh in tens of milliseconds)."""
    parent = np.arange(n)
    for k in range(e0.shape[0]):
        a = e0[k]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        b = e1[k]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    for x in range(n):
        r = x
        while parent[r] != r:
            r = parent[r]
        parent[x] = r
    return parent


def closed_components(P: np.ndarray, F: np.ndarray):
    """(tri_comp (M,) int64, vert_comp (V,) int64, closed (C,) bool) for the mesh (P, F)."""
    M, V = F.shape[0], P.shape[0]
    if M == 0:
        return np.zeros(0, np.int64), np.zeros(V, np.int64), np.zeros(0, bool)
    Pc = np.ascontiguousarray(P, dtype=np.float64) + 0.0  # −0.0 and 0.0 weld
    key = Pc.view(np.dtype((np.void, 24))).ravel()
    _, weld = np.unique(key, return_inverse=True)
    weld = weld.reshape(-1).astype(np.int64)
    nw = int(weld.max()) + 1
    Fw = weld[F]
    a = Fw.reshape(-1)
    b = np.roll(Fw, -1, axis=1).reshape(-1)
    face = np.repeat(np.arange(M, dtype=np.int64), 3)
    code = a * nw + b
    rev = b * nw + a
    order = np.argsort(code, kind="stable")
    sc = code[order]
    # Each directed edge once, and its reverse present once: watertight and consistently oriented.
    unique_directed = sc.shape[0] < 2 or not bool(np.any(sc[1:] == sc[:-1]))
    pos = np.searchsorted(sc, rev)
    pos_c = np.minimum(pos, sc.shape[0] - 1)
    paired = sc[pos_c] == rev
    degenerate = a == b
    # Components of the triangles through shared (welded) vertices: each welded vertex labelled
    # with the smallest vertex of its piece (union–find).
    label = smallest_connected(nw, np.concatenate([Fw[:, 0], Fw[:, 1]]), np.concatenate([Fw[:, 1], Fw[:, 2]]))
    _, comp_of_weld = np.unique(label, return_inverse=True)
    comp_of_weld = comp_of_weld.reshape(-1)
    tri_comp = comp_of_weld[Fw[:, 0]]
    C = int(comp_of_weld.max()) + 1
    bad = np.zeros(C, dtype=bool)
    if not unique_directed:
        # A repeated directed edge: mark the pieces it belongs to.
        dup = np.zeros(sc.shape[0], dtype=bool)
        dup[1:] = sc[1:] == sc[:-1]
        dup[:-1] |= dup[1:]
        bad[tri_comp[face[order[dup]]]] = True
    bad[tri_comp[face[~paired | degenerate]]] = True
    # Signed volume per piece (divergence theorem, about the piece's first vertex: exact for a
    # closed surface whatever the origin, better conditioned near it).
    p0, p1, p2 = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    vol = np.einsum("ij,ij->i", p0, np.cross(p1, p2))
    volume = np.bincount(tri_comp, weights=vol, minlength=C)
    closed = ~bad & (volume > 0.0)
    return tri_comp, comp_of_weld[weld], closed


# Meshes above this many triangles get their topology on their second frame (a session's, or
# render() of the same scene again), so that a one-off render does not pay for it.
FIRST_FRAME_TRIANGLES = 100_000


def back_face_cull(cs, state, zc, near):
    """(M,) bool: triangles whose back faces are certainly hidden this frame, or None."""
    if state is None or cs.faces.shape[0] == 0:
        return None
    key = (id(cs.positions), id(cs.faces))
    held = getattr(state, "topology", None)
    if held is None or held[0] != key:
        seen = getattr(state, "topology_seen", None)
        if cs.faces.shape[0] > FIRST_FRAME_TRIANGLES and seen != key:
            state.topology_seen = key
            return None
        tri_comp, vert_comp, closed = closed_components(cs.positions, cs.faces)
        held = state.topology = (key, tri_comp, vert_comp, closed, cs.positions, cs.faces)
    _, tri_comp, vert_comp, closed, _, _ = held
    if not closed.any():
        return None
    if zc.shape[0] and float(zc.min()) > near:
        front = closed
    else:
        minz = np.full(closed.shape[0], np.inf)
        np.minimum.at(minz, vert_comp, zc)
        front = closed & (minz > near)
        if not front.any():
            return None
    return front[tri_comp]
