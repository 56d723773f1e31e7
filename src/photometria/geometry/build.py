"""From a scene Object to world-space triangle meshes with their shading normals (docs/shading.md, docs/scene-format.md).

Order of work: the object's triangles (a built-in shape, a mesh file's parts, or arrays given in
code) are placed in the world first, and the normals a policy has to compute (face normals,
smooth normals, crease splits) are computed from the world-space triangles, so that a
non-uniform scale changes the crease angles and the smooth normals as the user sees them. Normals
that come with the geometry (a file's, a shape's analytic ones) are carried with the inverse
transpose instead.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from ..errors import PhotometriaError, one_of, warn
from ..scene.material import Material
from ..scene.objects import NORMALS, Object
from . import primitives
from .normals import crease_split, split_faces, vertex_normals
from .transforms import flip_faces, flips_winding, object_matrix, transform_normals, transform_points


@dataclass
class TriangleMesh:
    """Triangles ready for a renderer, in world space.

    ``positions`` (N, 3) float64 m; ``normals`` (N, 3) float64 unit shading normals, one per vertex;
    ``faces`` (M, 3) int32, counter-clockwise seen from the side the normals point to;
    ``material`` the resolved material; ``shading`` the object's shading override (None: the
    render's); ``normals_mode`` the policy that made ``normals`` ("face" | "vertex" | "auto");
    ``uvs`` (N, 2) float64 texture coordinates where the material has a texture, else None.
    """

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    material: Material
    shading: Optional[str]
    normals_mode: str
    name: str = ""
    uvs: Optional[np.ndarray] = None


def _shape_mesh(obj: Object):
    make = getattr(primitives, obj.shape)
    V, F, N = make(**obj.params)
    return [(V, F, N, None, obj.shape, None)]


def _object_parts(obj: Object, scene):
    """(vertices, faces, normals or None, file material or None, name, uvs or None) per part,
    object space."""
    if obj.shape is not None:
        return _shape_mesh(obj)
    if obj.mesh is not None:
        return [(p.vertices, p.faces, p.normals, p.material, p.name, p.uvs) for p in scene.mesh_file(obj).parts]
    V, F, N, UV = obj.checked_mesh()
    return [(V, F, N, None, obj.name, UV)]


def _welded_normals(P, F, UV, compute):
    """Computed normals for a mesh whose vertices are split along texture seams: ``compute``
    (``(P, F) -> (P2, F2, N2)``) runs on the mesh welded by exact position, so the seams do not
    show in the shading; each output vertex is a (textured vertex, normal) pair, in the order of
    the textured vertices. Returns ``(P, F, N, UV)``."""
    Pw, weld = np.unique(P + 0.0, axis=0, return_inverse=True)
    Fw = weld.reshape(-1)[F]
    _, F2, N2 = compute(Pw, Fw)
    rows = np.stack([F.reshape(-1), np.asarray(F2).reshape(-1)], axis=1)
    uniq, inv = np.unique(rows, axis=0, return_inverse=True)
    return P[uniq[:, 0]], inv.reshape(-1, 3).astype(np.int64), N2[uniq[:, 1]], UV[uniq[:, 0]]


def _fill_normals(N: np.ndarray, P: np.ndarray, F: np.ndarray, weighting: str) -> np.ndarray:
    """Replace zero (or non-finite) rows of N by computed smooth normals, and any left over
    (a vertex whose faces cancel) by +Y, so every normal handed to a renderer is unit."""
    length = np.sqrt(np.einsum("ij,ij->i", N, N))
    bad = ~(length > 0.5)  # unit rows have length 1; NaN fails the test too
    if bad.any():
        N = N.copy()
        N[bad] = vertex_normals(P, F, weighting)[bad]
        length = np.sqrt(np.einsum("ij,ij->i", N, N))
        still = ~(length > 0.5)
        N[still] = (0.0, 1.0, 0.0)
    return N


def build_object(obj: Object, scene, normals_override: Optional[str] = None) -> list[TriangleMesh]:
    """The world-space triangle meshes of ``obj``: one per part (material) of its mesh file, one
    for a shape or an in-code mesh.

    ``normals_override`` ("face" | "vertex" | "auto", e.g. from ``--normals``) replaces
    ``obj.normals``. Materials: the object's (``scene.material_of(obj)``) wins over the file's own,
    then ``Material()``. Raises PhotometriaError for bad mesh data (docs/errors.md).
    """
    mode = obj.normals if normals_override is None else one_of(normals_override, NORMALS, "normals", key="normals")
    M = object_matrix(obj.translate, obj.rotate, obj.scale)
    identity = bool(np.array_equal(M, np.eye(4)))  # skip two passes over big in-code meshes
    mirror = flips_winding(M)
    chosen = scene.material_of(obj)
    out = []
    for V, F, N, file_material, name, UV in _object_parts(obj, scene):
        material = chosen or file_material or Material()
        if material.kd_texture is None:
            UV = None
        elif UV is None:
            warn(f"{name or 'an object'}: its material has a texture but the mesh has no texture coordinates; "
                 "drawn untextured")
            material = replace(material, kd_texture=None)
        P = np.asarray(V, dtype=np.float64) if identity else transform_points(M, V)
        F = np.asarray(F, dtype=np.int64)
        if mirror:
            F = flip_faces(F)
        if mode == "face":
            if UV is not None:
                UV = UV[F].reshape(-1, 2)
            P, F, Nw = split_faces(P, F)
        elif N is not None:
            if identity:
                length = np.sqrt(np.einsum("ij,ij->i", N, N))[:, None]
                Nw = N / np.where(length > 0, length, 1.0)  # a file's normals need not be unit
            else:
                Nw = transform_normals(M, N)
        elif mode == "vertex":
            if UV is not None:
                P, F, Nw, UV = _welded_normals(P, F, UV, lambda p, f: (p, f, vertex_normals(p, f, obj.normal_weighting)))
            else:
                Nw = vertex_normals(P, F, obj.normal_weighting)
        elif UV is not None:
            P, F, Nw, UV = _welded_normals(P, F, UV, lambda p, f: crease_split(p, f, obj.crease_angle, obj.normal_weighting))
        else:
            P, F, Nw = crease_split(P, F, obj.crease_angle, obj.normal_weighting)
        Nw = _fill_normals(Nw, P, F, obj.normal_weighting)
        if P.shape[0] >= 2**31:
            raise PhotometriaError(f"the mesh has {P.shape[0]} vertices", "fewer than 2^31 vertices", key="mesh")
        out.append(TriangleMesh(positions=np.ascontiguousarray(P, dtype=np.float64),
                                normals=np.ascontiguousarray(Nw, dtype=np.float64),
                                faces=np.ascontiguousarray(F, dtype=np.int32),
                                material=material, shading=obj.shading, normals_mode=mode, name=name or "",
                                uvs=None if UV is None else np.ascontiguousarray(UV, dtype=np.float64)))
    return out


__all__ = ["TriangleMesh", "build_object"]
