"""Planar polygons of area lights: their normal by vertex order, and their triangles (docs/lights/area.md).

A leaf module (numpy and the errors only), so that the scene model can check an area light when it
is made, and the compile step triangulate it, with the same code.
"""

from __future__ import annotations

import numpy as np

from ..errors import PhotometriaError

__all__ = ["newell_normal", "ear_clip", "planar_polygon"]


def newell_normal(P: np.ndarray) -> np.ndarray:
    """Twice the vector area of a polygon (Newell's method): its normal by vertex order."""
    return np.cross(P, np.roll(P, -1, axis=0)).sum(axis=0)


def ear_clip(P2: np.ndarray) -> list:
    """Triangles (index triples) of a simple counter-clockwise polygon given in 2-D."""
    idx = list(range(len(P2)))
    tris = []

    def cross2(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    guard = 0
    while len(idx) > 3 and guard < 10000:
        guard += 1
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if cross2(P2[a], P2[b], P2[c]) <= 0:
                continue
            if any(cross2(P2[a], P2[b], P2[q]) >= 0 and cross2(P2[b], P2[c], P2[q]) >= 0
                   and cross2(P2[c], P2[a], P2[q]) >= 0 for q in idx if q not in (a, b, c)):
                continue
            tris.append((a, b, c))
            idx.pop(k)
            break
        else:
            raise PhotometriaError("the polygon is not simple (its edges cross)",
                                   "vertices of a simple planar polygon", key="vertices")
    tris.append(tuple(idx))
    return tris



def _unit(v) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    return a / np.linalg.norm(a)


def planar_polygon(P) -> tuple:
    """Check a polygon light's vertices and triangulate it: ``(P, n, faces)`` with ``n`` the unit
    normal of its lit side (counter-clockwise) and ``faces`` (k, 3) indices into P, counter-clockwise
    about n. Raises PhotometriaError for no area, a non-planar or a self-crossing polygon."""
    P = np.asarray(P, dtype=np.float64)
    vec_area = newell_normal(P)
    twice_area = float(np.linalg.norm(vec_area))
    size = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))
    if twice_area <= 1e-12 * max(size, 1e-300) ** 2:
        raise PhotometriaError("the polygon has no area", "vertices spanning a plane", key="vertices")
    n = vec_area / twice_area
    c = P.mean(axis=0)
    off_plane = float(np.abs((P - c) @ n).max())
    if off_plane > 1e-6 * size:
        raise PhotometriaError(f"the polygon is not planar (a vertex is {off_plane:.3g} m off its plane)",
                               "planar vertices", key="vertices")
    # Triangulate in the polygon's own plane (counter-clockwise about n).
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a1 = _unit(np.cross(helper, n))
    a2 = np.cross(n, a1)
    P2 = np.stack([(P - c) @ a1, (P - c) @ a2], axis=1)
    return P, n, np.array(ear_clip(P2), dtype=np.int64)
