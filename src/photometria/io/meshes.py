"""Mesh files: ``.obj`` (with its ``.mtl``), ``.ply``, ``.stl``, ``.glb`` and ``.gltf`` (docs/scene-format.md, docs/errors.md).

:func:`load_mesh` picks the reader by the file's suffix and returns one :class:`MeshPart` per
material (OBJ) or per placed primitive (glTF), with the triangles checked as docs/errors.md asks:
a missing or unreadable file, a NaN or infinite vertex, a face index out of range and a mesh with
no valid triangle raise :class:`PhotometriaError` naming the file; degenerate triangles (zero
area or a repeated index) are dropped with a warning (:func:`clean_mesh`, shared with meshes
built in code). One reader per format:

- OBJ: :mod:`photometria.io.obj` (its own parser: exact vertex order and ``vn``, FILE:LINE
  errors), its materials from :mod:`photometria.io.mtl` (``Ke``, ``illum``, ``map_Kd``);
- PLY: :mod:`photometria.io.ply` (any encoding, any polygon sizes, its own ``nx ny nz`` normals);
- STL: :mod:`photometria.io.stl` (trimesh, corners welded where equal);
- glTF and GLB: :mod:`photometria.io.gltf_mesh` (node transforms, the scene's nodes,
  per-primitive materials from :mod:`photometria.io.gltf_material`), which trimesh gets wrong in places.

Material mapping (into :class:`photometria.scene.Material`): MTL in :mod:`photometria.io.mtl`,
glTF ``pbrMetallicRoughness`` in :mod:`photometria.io.gltf`'s docstring.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import PhotometriaError
from .gltf_mesh import gltf_mesh_parts
from .mesh_data import MeshPart, check_vertices, clean_mesh, plural, warn_dropped  # noqa: F401 (re-exported)
from .mtl import parse_mtl  # noqa: F401 (re-exported)
from .obj import read_obj
from .ply import read_ply
from .stl import read_stl

__all__ = ["FORMATS", "MeshFile", "MeshPart", "load_mesh", "checked_parts", "clean_mesh", "parse_mtl"]

FORMATS = (".obj", ".ply", ".stl", ".glb", ".gltf")
_EXPECTED_FORMAT = "a .obj, .ply, .stl, .glb or .gltf file"


def load_mesh(path) -> list[MeshPart]:
    """Read a mesh file into its parts (see the module docstring), checked as docs/errors.md asks.

    Every returned part has at least one triangle. Raises PhotometriaError with ``file=path`` on
    bad input; warns (PhotometriaWarning) about dropped degenerate triangles, a missing MTL file
    and ignored features.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in FORMATS:
        raise PhotometriaError(f"unknown mesh format {path.suffix or '(no extension)'!r}", _EXPECTED_FORMAT, file=path)
    if not path.is_file():
        raise PhotometriaError("mesh file not found" if not path.exists() else "mesh path is not a file",
                               _EXPECTED_FORMAT, file=path)
    try:
        empty = path.stat().st_size == 0
    except OSError:
        empty = False  # reading it reports why
    if empty:
        raise PhotometriaError("the file is empty", f"a mesh file in {ext[1:].upper()} format", file=path)
    short = 0
    if ext == ".obj":
        raw = read_obj(path)
    elif ext == ".ply":
        V, F, N, short = read_ply(path)
        raw = [(V, F, N, None, path.stem, None, None)]
    elif ext in (".gltf", ".glb"):
        raw = gltf_mesh_parts(path)
    else:
        raw = read_stl(path, ext)
    return checked_parts(path, raw, short)


def checked_parts(path, raw, dropped: int = 0) -> list[MeshPart]:
    """The :class:`MeshPart` of each raw part ``(vertices, faces, normals, material, name, key,
    uvs)`` a reader returned, checked by :func:`clean_mesh`; degenerate triangles dropped (with one
    warning, counting ``dropped`` already left out by the reader), parts left empty removed."""
    parts = []
    for V, F, N, material, name, key, UV in raw:
        # No face numbers in messages here: trimesh renumbers faces when it triangulates, and
        # OBJ faces were already checked, with their line, while parsing.
        V, F, N, d, UV = clean_mesh(V, F, N, source=path, key=key, allow_empty=True, number_faces=False,
                                    uvs=UV if UV is not None else np.zeros((len(V), 2)))
        if material is None or material.kd_texture is None:
            UV = None
        dropped += d
        if len(F):
            parts.append(MeshPart(V, F, N, material, name, UV))
    if not parts:
        extra = f" (its {plural(dropped, 'triangle')} {'is' if dropped == 1 else 'are all'} degenerate)" if dropped else ""
        raise PhotometriaError("the mesh has no valid triangle" + extra, "at least one triangle of non-zero area", file=path)
    warn_dropped(path, dropped)
    return parts


def _stamp(path: Path):
    """(modification time ns, size) of a file, None where it cannot be read (loading reports why)."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size


class MeshFile:
    """A mesh file as read: its ``path``, its ``parts`` (:class:`MeshPart`, checked) and the file's
    (modification time, size) when it was read. :meth:`current` is this one, or the file read
    again where it changed on disk since (docs/sessions.md), so a scene shows the file as it is."""

    def __init__(self, path):
        self.path = Path(path)
        self.stamp = _stamp(self.path)
        self.parts = load_mesh(self.path)

    def current(self) -> "MeshFile":
        return self if _stamp(self.path) == self.stamp else MeshFile(self.path)
