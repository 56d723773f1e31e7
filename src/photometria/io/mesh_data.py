"""Triangle meshes as loaded, and the checks every loader applies to them (docs/errors.md).

A leaf of the ``io`` package (numpy, the errors and the material model only), so that every file
format — OBJ, PLY, STL, glTF — and meshes built in code share one check without importing each
other: a NaN or infinite vertex, a coordinate beyond 1e15, a face index out of range and a mesh
with no valid triangle raise :class:`PhotometriaError`; degenerate triangles (zero area or a
repeated index) are dropped with one warning.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import PhotometriaError, warn
from ..scene.material import Material

__all__ = ["LIMIT", "MeshPart", "plural", "check_vertices", "check_indices", "degenerate_faces", "clean_mesh", "warn_dropped"]

LIMIT = 1e15  # docs/errors.md: no coordinate beyond this magnitude


@dataclass
class MeshPart:
    """One piece of a mesh file with one material.

    ``vertices`` (N, 3) float64 (the file's units, metres for glTF), ``faces`` (M, 3) int64
    counter-clockwise triangles, ``normals`` (N, 3) float64 unit vertex normals only where the file
    has its own (OBJ ``vn``, PLY ``nx ny nz``, glTF ``NORMAL``), else None; ``material`` the file's
    material for these faces, or None; ``uvs`` (N, 2) float64 texture coordinates where the
    material has a texture (OBJ ``vt`` with v flipped, glTF ``TEXCOORD_0``: (0, 0) is the top-left
    of the image, see :mod:`photometria.shading.texture`), else None.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: Optional[np.ndarray] = None
    material: Optional[Material] = None
    name: str = ""
    uvs: Optional[np.ndarray] = None


# --------------------------------------------------------------------------- validation

def plural(n: int, word: str, many: Optional[str] = None) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {many or word + 's'}"


def check_vertices(V: np.ndarray, *, source=None, key=None, what: str = "vertex", base: int = 0, lines=None) -> None:
    """Raise PhotometriaError at the first non-finite or over-large (> 1e15) row of ``V``.

    ``base`` is the number of the first row in messages (1 for OBJ); ``lines`` optionally gives
    each row's line in the file.
    """
    finite = np.isfinite(V).all(axis=1)
    big = np.zeros(len(V), dtype=bool)
    big[finite] = (np.abs(V[finite]) > LIMIT).any(axis=1)
    bad = ~finite | big
    if not bad.any():
        return
    i = int(np.argmax(bad))
    row = V[i]
    if np.isnan(row).any():
        msg = f"{what} {i + base} is NaN"
    elif not np.isfinite(row).all():
        msg = f"{what} {i + base} is infinite"
    else:
        msg = f"{what} {i + base} has a coordinate beyond {LIMIT:g} in magnitude"
    raise PhotometriaError(msg, f"finite coordinates, |x| <= {LIMIT:g}", file=source,
                           line=None if lines is None else int(lines[i]), key=key)


def check_indices(F: np.ndarray, n_vertices: int, *, source=None, key=None, number_faces: bool = True) -> None:
    """Raise PhotometriaError at the first face index outside 0..n_vertices-1 (``number_faces``:
    say which face, where the face numbers mean something to the user)."""
    bad = (F < 0) | (F >= n_vertices)
    if bad.any():
        j = int(np.argmax(bad.any(axis=1)))
        idx = int(F[j][bad[j]][0])
        which = f"face {j}" if number_faces else "a face"
        raise PhotometriaError(f"{which} refers to vertex {idx}, out of range ({plural(n_vertices, 'vertex', 'vertices')})",
                               f"vertex indices 0..{n_vertices - 1}" if n_vertices else "vertices for the faces",
                               file=source, key=key)


def degenerate_faces(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Boolean mask of degenerate triangles: a repeated index, or an area so small against the
    longest edge (|cross| ≤ 1e-12·edge²) that no normal can be computed from it."""
    rep = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2])
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    e1, e2, e3 = b - a, c - a, c - b
    # The cross product by components: several times faster than np.cross on big arrays.
    cx = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    cy = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    cz = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    cross_len = np.sqrt(cx * cx + cy * cy + cz * cz)
    longest2 = np.maximum(np.maximum(np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e2, e2)),
                          np.einsum("ij,ij->i", e3, e3))
    return rep | (cross_len <= 1e-12 * longest2)


def _compact(V, F, N, UV=None):
    """Drop vertices no face uses, keeping the order of the others."""
    used = np.zeros(len(V), dtype=bool)
    used[F.ravel()] = True
    if used.all():
        return V, F, N, UV
    remap = np.cumsum(used) - 1
    return V[used], remap[F], (None if N is None else N[used]), (None if UV is None else UV[used])


def clean_mesh(vertices, faces, normals=None, *, source=None, key=None, allow_empty: bool = False,
               number_faces: bool = True, uvs=None):
    """Check a triangle mesh as docs/errors.md asks and drop its degenerate triangles.

    Returns ``(V (N,3) float64, F (M,3) int64, N (N,3) unit float64 or None, dropped)``, with
    vertices that no remaining face uses removed (the others keep their order). Raises
    PhotometriaError (``file=source``) for a non-finite vertex or normal, an index out of range, or
    (unless ``allow_empty``) no valid triangle. Zero-length normals are kept as zero rows, for the
    caller to replace by computed ones. Does not warn: the caller reports ``dropped`` once per file.
    With ``uvs`` (N, 2) texture coordinates given (not None), they are checked and compacted with
    the vertices and returned fifth: ``(V, F, N, dropped, UV)``.
    """
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces)
    if V.ndim != 2 or V.shape[1] != 3:
        raise PhotometriaError(f"vertices have shape {V.shape}", "an (N, 3) array", file=source, key=key)
    if F.size == 0:
        F = np.zeros((0, 3), dtype=np.int64)
    if F.ndim != 2 or F.shape[1] != 3:
        raise PhotometriaError(f"faces have shape {F.shape}", "an (M, 3) array of vertex indices", file=source, key=key)
    if not np.issubdtype(F.dtype, np.integer):
        Ff = np.asarray(F, dtype=np.float64)
        if not np.all(np.isfinite(Ff)) or np.any(Ff != np.round(Ff)):
            raise PhotometriaError("face indices are not integers", "integer vertex indices", file=source, key=key)
    F = F.astype(np.int64)
    check_vertices(V, source=source, key=key)
    N = None
    if normals is not None:
        N = np.asarray(normals, dtype=np.float64)
        if N.shape != V.shape:
            raise PhotometriaError(f"normals have shape {N.shape}, vertices {V.shape}", "one normal per vertex",
                                   file=source, key=key)
        check_vertices(N, source=source, key=key, what="normal")
        length = np.sqrt(np.einsum("ij,ij->i", N, N))
        N = N / np.where(length > 0, length, 1.0)[:, None]
    UV = None
    if uvs is not None:
        UV = np.asarray(uvs, dtype=np.float64)
        if UV.shape != (V.shape[0], 2):
            raise PhotometriaError(f"texture coordinates have shape {UV.shape}, vertices {V.shape}",
                                   "one (u, v) per vertex", file=source, key=key)
        check_vertices(UV, source=source, key=key, what="texture coordinate")
    check_indices(F, len(V), source=source, key=key, number_faces=number_faces)
    bad = degenerate_faces(V, F) if len(F) else np.zeros(0, dtype=bool)
    dropped = int(bad.sum())
    if dropped:
        F = F[~bad]
    if len(F) == 0:
        if allow_empty:
            out = V[:0], F, (None if N is None else N[:0]), dropped
            return out if uvs is None else out + (None if UV is None else UV[:0],)
        extra = f" (its {plural(dropped, 'triangle')} {'is' if dropped == 1 else 'are all'} degenerate)" if dropped else ""
        raise PhotometriaError("the mesh has no valid triangle" + extra, "at least one triangle of non-zero area",
                               file=source, key=key)
    V, F, N, UV = _compact(V, F, N, UV)
    return (V, F, N, dropped) if uvs is None else (V, F, N, dropped, UV)


def warn_dropped(source, dropped: int) -> None:
    """The one warning for a mesh's degenerate triangles (docs/errors.md)."""
    if dropped:
        warn(f"{source}: dropped {plural(dropped, 'degenerate triangle')}")


# --------------------------------------------------------------------------- entry point
