"""Object transforms (docs/scene-format.md): scale, then rotate about X, Y, Z (degrees), then translate.

Matrices are 4×4 float64 acting on column vectors, ``p' = M @ [p, 1]``.
"""

from __future__ import annotations

import math

import numpy as np


def unit(v) -> np.ndarray:
    """v / |v| as float64; a zero vector is returned as it is (callers reject it where it matters)."""
    a = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(a))
    return a / n if n > 0 else a


def rotation_x(deg: float) -> np.ndarray:
    """3×3 right-handed rotation by ``deg`` degrees about +X (Y turns toward Z)."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(deg: float) -> np.ndarray:
    """3×3 right-handed rotation by ``deg`` degrees about +Y (Z turns toward X)."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(deg: float) -> np.ndarray:
    """3×3 right-handed rotation by ``deg`` degrees about +Z (X turns toward Y)."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def object_matrix(translate=(0.0, 0.0, 0.0), rotate_deg=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """The 4×4 object-to-world matrix ``M = T · Rz · Ry · Rx · S``.

    ``translate`` (m), ``rotate_deg`` (degrees about the fixed world axes X, then Y, then Z:
    Blender's "XYZ" Euler mode; three.js would call this order "ZYX"), ``scale`` (a number or
    three factors).
    """
    if np.ndim(scale) == 0:
        scale = (scale, scale, scale)
    rx, ry, rz = (float(a) for a in rotate_deg)
    A = rotation_z(rz) @ rotation_y(ry) @ rotation_x(rx) @ np.diag(np.asarray(scale, dtype=np.float64))
    M = np.eye(4)
    M[:3, :3] = A
    M[:3, 3] = np.asarray(translate, dtype=np.float64)
    return M


def transform_points(M, P) -> np.ndarray:
    """Points (N, 3) through the affine 4×4 ``M`` (returns a new (N, 3) float64 array)."""
    M = np.asarray(M, dtype=np.float64)
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    return P @ M[:3, :3].T + M[:3, 3]


def normal_matrix(M) -> np.ndarray:
    """The 3×3 matrix that carries normals: the inverse transpose of M's linear part, so that a
    normal stays perpendicular to the transformed surface under non-uniform scale."""
    return np.linalg.inv(np.asarray(M, dtype=np.float64)[:3, :3]).T


def transform_normals(M, N) -> np.ndarray:
    """Normals (N, 3) through ``M``'s inverse transpose, renormalized to unit length (a zero
    normal stays zero)."""
    N = np.asarray(N, dtype=np.float64).reshape(-1, 3)
    out = N @ normal_matrix(M).T
    length = np.sqrt(np.einsum("ij,ij->i", out, out))
    return out / np.where(length > 0, length, 1.0)[:, None]


def flips_winding(M) -> bool:
    """True if ``M`` mirrors space (negative determinant): counter-clockwise triangles become
    clockwise, so their faces must be reversed with :func:`flip_faces` to keep facing outward."""
    return float(np.linalg.det(np.asarray(M, dtype=np.float64)[:3, :3])) < 0.0


def flip_faces(F) -> np.ndarray:
    """Faces with the winding reversed ((a, b, c) → (a, c, b)); a new array."""
    F = np.asarray(F)
    return np.ascontiguousarray(F[:, [0, 2, 1]])
