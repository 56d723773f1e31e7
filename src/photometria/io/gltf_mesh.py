"""The triangle geometry of a glTF document's scene: one part per placed primitive, in world space
(docs/scene-format.md, docs/errors.md; the mapping is in :mod:`photometria.io.gltf`'s docstring)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..geometry.transforms import flip_faces, flips_winding, transform_normals, transform_points
from .gltf import COMPRESSION_EXTENSIONS, INDEX_TYPES, GltfDocument, read_gltf, scene_nodes, show, singular
from .gltf_material import material_of
from .mesh_data import check_vertices

__all__ = ["mesh_parts", "document_mesh_parts", "gltf_mesh_parts"]


# ------------------------------------------------------------------------------- geometry

def _triangles(d: GltfDocument, idx: np.ndarray, mode: int, ptr: str) -> np.ndarray:
    n = len(idx)
    if mode == 4:
        if n % 3:
            raise d.error(ptr, f"has {n} vertex indices, not a multiple of 3", "3 indices per triangle (mode 4)")
        return idx.reshape(-1, 3)
    if n < 3:
        return np.zeros((0, 3), dtype=np.int64)
    i = np.arange(n - 2)
    if mode == 5:  # strip: p_i = (v_i, v_{i+1+i%2}, v_{i+2-i%2})
        return np.stack([idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]], axis=1)
    return np.stack([idx[i + 1], idx[i + 2], np.full_like(i, idx[0])], axis=1)  # fan


def _primitives(d: GltfDocument, mi: int) -> list:
    """The triangle primitives of mesh ``mi``, in its own frame: (V, F, N or None, material
    index or None, pointer) each; ``None`` for a skipped (point or line) primitive."""
    if mi in d._meshes:
        return d._meshes[mi]
    mptr = f"/meshes/{mi}"
    mesh = d.item("meshes", mi)
    prims = mesh.get("primitives")
    if not isinstance(prims, list) or not prims:
        raise d.error(f"{mptr}/primitives", "is missing or empty", "an array of primitives")
    if "weights" in mesh or any(isinstance(p, dict) and "targets" in p for p in prims):
        d.note("morph targets are ignored; using the base shape")
    out = []
    for pi in range(len(prims)):
        ptr = f"{mptr}/primitives/{pi}"
        p = d.obj(prims[pi], ptr)
        mode = d.integer(p.get("mode", 4), f"{ptr}/mode", lo=0, hi=6)
        exts = p.get("extensions")
        if isinstance(exts, dict) and COMPRESSION_EXTENSIONS & set(exts):
            raise d.error(f"{ptr}/extensions", "holds compressed geometry, which photometria cannot decode",
                          "uncompressed geometry")
        attrs = d.obj(p.get("attributes"), f"{ptr}/attributes")
        material = None if p.get("material") is None else d.ref(p["material"], "materials", f"{ptr}/material")
        if mode < 4 or "POSITION" not in attrs:
            out.append(None)
            continue
        V = d.accessor(d.ref(attrs["POSITION"], "accessors", f"{ptr}/attributes/POSITION"),
                       f"{ptr}/attributes/POSITION", ("VEC3",))
        check_vertices(V, source=d.path, key=f"{ptr}/attributes/POSITION")
        N = None
        if "NORMAL" in attrs:
            N = d.accessor(d.ref(attrs["NORMAL"], "accessors", f"{ptr}/attributes/NORMAL"),
                           f"{ptr}/attributes/NORMAL", ("VEC3",))
            if len(N) != len(V):
                raise d.error(f"{ptr}/attributes/NORMAL", f"has {len(N)} normals for {len(V)} positions",
                              "one normal per position")
            check_vertices(N, source=d.path, key=f"{ptr}/attributes/NORMAL", what="normal")
        if any(k.startswith("COLOR_") for k in attrs):
            d.note("vertex colours (COLOR_n) are ignored")
        if "JOINTS_0" in attrs:
            d.note("skins are ignored; using the bind pose")
        if "indices" in p:
            iptr = f"{ptr}/indices"
            ai = d.ref(p["indices"], "accessors", iptr)
            ctype = d.item("accessors", ai).get("componentType")
            if ctype not in INDEX_TYPES:
                raise d.error(iptr, f"refers to an accessor of componentType {show(ctype)}",
                              "indices of componentType 5121, 5123 or 5125 (unsigned)")
            idx = d.accessor(ai, iptr, ("SCALAR",)).reshape(-1)
            if idx.size and int(idx.max()) >= len(V):
                raise d.error(iptr, f"refers to vertex {int(idx.max())}, but POSITION has {len(V)}",
                              f"vertex indices 0..{len(V) - 1}")
        else:
            idx = np.arange(len(V), dtype=np.int64)
        F = _triangles(d, idx, mode, ptr)
        out.append((V, F, N, material, ptr, attrs))
    d._meshes[mi] = out
    return out


def _texcoords(d: GltfDocument, attrs: dict, n: int, ptr: str):
    """A primitive's TEXCOORD_0 (n, 2) float64, or None (with a note) where it has none."""
    if "TEXCOORD_0" not in attrs:
        d.note(f"{ptr} has a base colour texture but no TEXCOORD_0; drawn untextured")
        return None
    aptr = f"{ptr}/attributes/TEXCOORD_0"
    UV = d.accessor(d.ref(attrs["TEXCOORD_0"], "accessors", aptr), aptr, ("VEC2",))
    if len(UV) != n:
        raise d.error(aptr, f"has {len(UV)} texture coordinates for {n} positions", "one per position")
    check_vertices(UV, source=d.path, key=aptr, what="texture coordinate")
    return UV


def _part_name(d: GltfDocument, node_index: int, node: dict, mi: int, pi: int, n_prims: int) -> str:
    name = node.get("name")
    if not isinstance(name, str) or not name:
        mname = d.item("meshes", mi).get("name")
        name = mname if isinstance(mname, str) and mname else f"node {node_index}"
    return name if n_prims == 1 else f"{name} [{pi}]"


def mesh_parts(d: GltfDocument) -> list:
    """The raw parts of the document's scene (what it skipped noted on ``d``), possibly none."""
    nodes = d.array("nodes")
    out, skipped, hidden = [], 0, 0
    for ni, M in scene_nodes(d):
        node = nodes[ni]
        if node.get("mesh") is None:
            continue
        mi = d.ref(node["mesh"], "meshes", f"/nodes/{ni}/mesh")
        prims = _primitives(d, mi)
        if singular(M):
            hidden += 1
            continue
        for pi, prim in enumerate(prims):
            if prim is None:
                skipped += 1
                continue
            V, F, N, mat, ptr, attrs = prim
            P = transform_points(M, V)
            Nw = None if N is None else transform_normals(M, N)
            Fw = flip_faces(F) if flips_winding(M) else F
            material = material_of(d, mat)
            UV = None
            if material is not None and material.kd_texture is not None:
                UV = _texcoords(d, attrs, len(V), ptr)
                if UV is None:
                    material = replace(material, kd_texture=None)
            out.append((P, Fw, Nw, material, _part_name(d, ni, node, mi, pi, len(prims)), ptr, UV))
    d.skipped = []
    if skipped:
        d.skipped.append(f"skipped {skipped} point, line or position-less primitive{'s' if skipped != 1 else ''}")
    if hidden:
        d.skipped.append(f"skipped {hidden} mesh node{'s' if hidden != 1 else ''} with a zero scale (hidden)")
    for message in d.skipped:
        d.note(message)
    return out


def document_mesh_parts(d: GltfDocument) -> list:
    """The triangle geometry of a read glTF document's scene: ``(vertices, faces, normals or None,
    material or None, name, key, uvs or None)`` per placed primitive, in world space (metres),
    counter-clockwise; an error where it has none. Gives the document's notes (warnings)."""
    parts = mesh_parts(d)
    if not parts:
        # One line: what was skipped is part of the error, not a warning before it.
        why = "; ".join(d.skipped)
        raise d.error("/meshes" if d.array("meshes") else "/",
                      "the scene has no triangle primitives" + (f": {why}" if why else ""),
                      "a mesh node with triangles in the scene")
    d.flush_notes()
    return parts


def gltf_mesh_parts(path) -> list:
    """:func:`document_mesh_parts` of the file ``path``, for :func:`photometria.io.meshes.load_mesh`."""
    return document_mesh_parts(read_gltf(path))
