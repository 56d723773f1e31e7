"""Wavefront OBJ files (docs/scene-format.md, docs/errors.md), read by photometria's own parser.

Not trimesh's: this one keeps the file's vertex order and its ``vn`` normals exactly, resolves
negative (relative) indices, reports the line of a bad entry, and reads every MTL key photometria
maps (:mod:`photometria.io.mtl`; trimesh keeps colours as 8-bit and ``Ke``/``illum`` only as
strings). A well-formed OBJ is parsed in bulk by numpy (about 1.5 s for a million triangles);
anything unusual (continuation lines, inline comments, mixed face formats, errors) goes through a
line-by-line parser that gives each error its line. Polygons become triangle fans. One part is
made per ``usemtl`` material, holding only the vertices its faces use; a vertex used with two
different ``vn`` (or, in a textured part, ``vt``) becomes two vertices.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import PhotometriaError, warn
from .mesh_data import check_vertices, plural
from .mtl import parse_mtl
from .text import floats, logical_lines, read_text

__all__ = ["read_obj"]


def _obj_index(i: int, count: int, token: str, what: str, so_far: str, path, no) -> int:
    """A 0-based index from an OBJ one: OBJ counts from 1, and negative indices count back from
    the last element read so far (``count`` of them)."""
    if i > 0:
        return i - 1
    if i < 0:
        if i + count < 0:
            raise PhotometriaError(f"{what} {token} is out of range ({so_far})", f"indices 1..{count} or -1..-{count}",
                                   file=path, line=no)
        return i + count
    raise PhotometriaError(f"{what} 0 is not an OBJ index", "indices from 1, or negative ones counting back from -1",
                           file=path, line=no)


def _parse_obj_slow(path: Path, text: str):
    """Line by line, for every OBJ (comments, continuations, odd tokens), with exact error lines."""
    v_rows, v_lines, vn_rows, vn_lines, vt_rows, vt_lines = [], [], [], [], [], []
    # Faces grouped by material (usemtl), in order of first use:
    # name -> [corner v, corner n, line per triangle, corner vt]
    groups: dict = {}
    current = groups.setdefault(None, ([], [], [], []))
    mtllibs: list[tuple[str, int]] = []
    nv = nn = nt = 0
    for no, line in logical_lines(text):
        tag, _, rest = line.replace("\t", " ").partition(" ")
        if tag == "v":
            v_rows.append(floats(rest.split(), 3, path, no, "vertex"))
            v_lines.append(no)
            nv += 1
        elif tag == "vn":
            vn_rows.append(floats(rest.split(), 3, path, no, "normal"))
            vn_lines.append(no)
            nn += 1
        elif tag == "vt":
            toks = rest.split()
            uv = floats(toks, min(2, max(len(toks), 1)), path, no, "texture coordinate")
            vt_rows.append((uv + [0.0])[:2])
            vt_lines.append(no)
            nt += 1
        elif tag == "f":
            toks = rest.split()
            if len(toks) < 3:
                raise PhotometriaError(f"a face with {len(toks)} vertices", "f with at least 3 vertices", file=path, line=no)
            cv, cn, ct = [], [], []
            for tok in toks:
                fields = tok.split("/")
                try:
                    vi = int(fields[0])
                    ni = int(fields[2]) if len(fields) > 2 and fields[2] else None
                    ti = int(fields[1]) if len(fields) > 1 and fields[1] else None
                except ValueError:
                    raise PhotometriaError(f"cannot read face vertex {tok!r}", "v, v/vt, v//vn or v/vt/vn with integer indices",
                                           file=path, line=no) from None
                vi = _obj_index(vi, nv, fields[0], "face index", f"{nv} vertices so far", path, no)
                ni = -1 if ni is None else _obj_index(ni, nn, fields[2], "normal index", f"{nn} normals so far", path, no)
                ti = -1 if ti is None else _obj_index(ti, nt, fields[1], "texture coordinate index", f"{nt} so far",
                                                      path, no)
                cv.append(vi)
                cn.append(ni)
                ct.append(ti)
            # Polygons become fans (v0, vk, vk+1), as trimesh and most loaders triangulate them.
            for k in range(1, len(cv) - 1):
                current[0].extend((cv[0], cv[k], cv[k + 1]))
                current[1].extend((cn[0], cn[k], cn[k + 1]))
                current[2].append(no)
                current[3].extend((ct[0], ct[k], ct[k + 1]))
        elif tag == "usemtl":
            current = groups.setdefault(rest.strip() or None, ([], [], [], []))
        elif tag == "mtllib":
            if rest.strip():
                mtllibs.append((rest.strip(), no))
        # o, g, s, l, p and anything else: not needed for shading.
    V = np.array(v_rows, dtype=np.float64).reshape(-1, 3)
    VN = np.array(vn_rows, dtype=np.float64).reshape(-1, 3)
    VT = np.array(vt_rows, dtype=np.float64).reshape(-1, 2)
    groups = {k: tuple(np.asarray(x, dtype=np.int64) for x in g) for k, g in groups.items()}
    return V, np.asarray(v_lines), VN, np.asarray(vn_lines), groups, mtllibs, VT, np.asarray(vt_lines)


def _bulk_numbers(text: str, count: int, dtype=np.int64):
    """``count`` numbers from whitespace-separated text, or None if the text is anything else."""
    with warnings.catch_warnings():
        # At the first thing that is not a number numpy stops, and warns (older numpy) or
        # raises ValueError (newer): either way the caller falls back to the slow parser.
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            a = np.fromstring(text, dtype=dtype, sep=" ")
        except ValueError:
            return None
    return a if a.size == count else None


def _parse_obj_fast(text: str):
    """The same result as :func:`_parse_obj_slow` for the common, well-formed OBJ, with the bulk of
    the numbers parsed by numpy; None whenever anything is unusual (then the slow parser runs and
    reports errors with their lines)."""
    if "\\" in text:
        return None
    v_rest, v_no, vn_rest, vn_no, vt_rest, vt_no, f_rest, f_no = [], [], [], [], [], [], [], []
    changes, mtllibs = [(-1, None)], []  # (line index, material) where usemtl switches
    for i, raw in enumerate(text.splitlines()):
        line = raw.strip()
        if not line:
            continue
        c = line[0]
        if c == "v":
            c1 = line[1:2]
            if c1 == " " or c1 == "\t":
                v_rest.append(line[2:])
                v_no.append(i)
            elif c1 == "n" and line[2:3] in (" ", "\t"):
                vn_rest.append(line[3:])
                vn_no.append(i)
            elif c1 == "t" and line[2:3] in (" ", "\t"):
                vt_rest.append(line[3:])
                vt_no.append(i)
            elif line == "v" or line == "vn" or line == "vt":
                return None  # an empty entry: an error the slow parser reports
        elif c == "f":
            if line[1:2] in (" ", "\t"):
                f_rest.append(line[2:])
                f_no.append(i)
            elif line == "f":
                return None
        elif c == "u" or c == "m":
            tag, _, rest = line.replace("\t", " ").partition(" ")
            rest = rest.split("#", 1)[0].strip()
            if tag == "usemtl":
                changes.append((i, rest or None))
            elif tag == "mtllib" and rest:
                mtllibs.append((rest, i + 1))

    def floats3(rows, n=3):
        if not rows:
            return np.zeros((0, n))
        counts = set(map(len, map(str.split, rows)))
        if len(counts) != 1:
            return None
        k = counts.pop()
        if k < n:
            return None
        a = _bulk_numbers(" ".join(rows), k * len(rows), np.float64)
        return None if a is None else a.reshape(-1, k)[:, :n]

    V, VN, VT = floats3(v_rest), floats3(vn_rest), floats3(vt_rest, 2)
    if V is None or VN is None or VT is None:
        return None
    v_no, vn_no, f_no = np.asarray(v_no), np.asarray(vn_no), np.asarray(f_no, dtype=np.int64)
    vt_no = np.asarray(vt_no)

    # Faces: find the tokens and lines from the bytes, so nothing runs per corner in Python.
    joined = "\n".join(f_rest)
    try:
        b = np.frombuffer(joined.encode("ascii"), dtype=np.uint8)
    except UnicodeEncodeError:
        return None
    n_faces = len(f_rest)
    if n_faces == 0:
        cv = cn = ct = np.zeros(0, dtype=np.int64)
        tri_line = np.zeros(0, dtype=np.int64)
        tri_group = np.zeros(0, dtype=np.int64)
    else:
        ws = (b == 32) | (b == 9) | (b == 10)
        starts = np.flatnonzero(~ws & np.concatenate([[True], ws[:-1]]))  # where each token begins
        n_tok = len(starts)
        line_of_tok = np.searchsorted(np.flatnonzero(b == 10), starts)
        per_face = np.bincount(line_of_tok, minlength=n_faces)
        if per_face.min() < 3:
            return None
        tok_of_slash = np.searchsorted(starts, np.flatnonzero(b == 47), side="right") - 1
        slashes = np.bincount(tok_of_slash, minlength=n_tok)
        s = int(slashes[0])
        if s > 2 or np.any(slashes != s):
            return None
        if s == 0:
            ints = _bulk_numbers(joined, n_tok)
            if ints is None:
                return None
            vi, ni, ti = ints, None, None
        elif s == 1:  # v/vt
            ints = _bulk_numbers(joined.replace("/", " "), 2 * n_tok)
            if ints is None:
                return None
            vi, ni, ti = ints[0::2], None, ints[1::2]
        else:  # v/vt/vn or v//vn: give an empty vt a placeholder so every corner has 3 numbers
            ints = _bulk_numbers(joined.replace("//", "/0/").replace("/", " "), 3 * n_tok)
            if ints is None:
                return None
            vi, ni, ti = ints[0::3], ints[2::3], ints[1::3]
            if np.all(ti == 0):
                ti = None
        # Resolve OBJ's 1-based and negative (relative to the vertices read so far) indices.
        line_idx = f_no[line_of_tok]

        def resolve(idx, defined_lines):
            if np.any(idx == 0):
                return None
            if idx.min() > 0:
                return idx - 1
            so_far = np.searchsorted(defined_lines, line_idx)  # entries read before each face
            out = np.where(idx > 0, idx - 1, idx + so_far)
            return None if np.any(out < 0) else out

        vi = resolve(vi, v_no)
        if vi is None:
            return None
        if ni is None:
            ni = np.full(n_tok, -1, dtype=np.int64)
        else:
            ni = resolve(ni, vn_no)
            if ni is None:
                return None
        if ti is None:
            ti = np.full(n_tok, -1, dtype=np.int64)
        else:
            no_t = ti == 0  # v//vn corners among v/vt/vn ones
            ti = resolve(np.where(no_t, 1, ti), vt_no)
            if ti is None:
                return None
            ti[no_t] = -1
        # Fans (v0, vk, vk+1) per polygon, as the slow parser makes them.
        first = np.cumsum(per_face) - per_face
        n_tri = per_face - 2
        tri_face = np.repeat(np.arange(n_faces), n_tri)
        k = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri) + 1
        c0 = first[tri_face]
        corners = np.stack([c0, c0 + k, c0 + k + 1], axis=1).ravel()
        cv, cn, ct = vi[corners], ni[corners], ti[corners]
        tri_line = f_no[tri_face] + 1
        change_lines = np.array([c[0] for c in changes])
        tri_group = np.searchsorted(change_lines, f_no[tri_face], side="right") - 1

    names: dict = {}
    for _, name in changes:
        names.setdefault(name, len(names))
    group_of_change = np.array([names[name] for _, name in changes], dtype=np.int64)
    tri_gid = group_of_change[tri_group] if len(tri_group) else tri_group
    groups = {}
    for name, gid in names.items():
        sel = np.flatnonzero(tri_gid == gid)
        corner_sel = (3 * sel[:, None] + np.arange(3)).ravel()
        groups[name] = (cv[corner_sel], cn[corner_sel], tri_line[sel], ct[corner_sel])
    return V, v_no + 1, VN, vn_no + 1, groups, mtllibs, VT, vt_no + 1


def read_obj(path: Path) -> list:
    """The parts of an OBJ file: ``(vertices, faces, normals or None, material or None, name, key, uvs or None)``
    each, one per ``usemtl`` material, checked with their lines."""
    text = read_text(path, "OBJ file")
    parsed = _parse_obj_fast(text)
    if parsed is None:
        parsed = _parse_obj_slow(path, text)
    V, v_lines, VN, vn_lines, groups, mtllibs, VT, vt_lines = parsed
    nv, nn, nt = len(V), len(VN), len(VT)
    check_vertices(V, source=path, base=1, lines=v_lines)
    check_vertices(VN, source=path, what="normal", base=1, lines=vn_lines)

    materials = None
    if mtllibs:
        materials = _load_mtllibs(path, mtllibs)
    elif any(name is not None and len(groups[name][0]) for name in groups):
        warn(f"{path}: usemtl without a mtllib; using the default material")

    out = []
    partial_normals = partial_uvs = False
    for name, (cv, cn, tri_lines, ct) in groups.items():
        if not len(cv):
            continue
        bad = cv >= nv
        if bad.any():
            c = int(np.argmax(bad))
            raise PhotometriaError(f"face index {cv[c] + 1} is out of range ({plural(nv, 'vertex', 'vertices')})",
                                   f"indices 1..{nv}", file=path, line=int(tri_lines[c // 3]))
        bad = cn >= nn
        if bad.any():
            c = int(np.argmax(bad))
            raise PhotometriaError(f"normal index {cn[c] + 1} is out of range ({plural(nn, 'normal')})",
                                   f"indices 1..{nn}", file=path, line=int(tri_lines[c // 3]))
        material = None
        if name is not None and materials is not None:
            material = materials.get(name)
            if material is None:
                warn(f"{path}: material {name!r} is not in its material library; using the default material")
        # Texture coordinates only matter (and only split vertices) where a texture uses them.
        use_t = False
        if material is not None and material.kd_texture is not None:
            has_t = ct >= 0
            if has_t.all():
                bad = ct >= nt
                if bad.any():
                    c = int(np.argmax(bad))
                    raise PhotometriaError(f"texture coordinate index {ct[c] + 1} is out of range ({nt} vt)",
                                           f"indices 1..{nt}", file=path, line=int(tri_lines[c // 3]))
                check_vertices(VT, source=path, what="texture coordinate", base=1, lines=vt_lines)
                use_t = True
            else:
                partial_uvs = True
                material = replace(material, kd_texture=None)
        has_n = cn >= 0
        PT = None
        if use_t:
            # A vertex used with two different (vt, vn) becomes two vertices; rows sort by v first,
            # which keeps the file's vertex order.
            cols = [cv, ct] + ([cn] if has_n.all() else [])
            if not has_n.all():
                partial_normals |= bool(has_n.any())
            uniq, inv = np.unique(np.stack(cols, axis=1), axis=0, return_inverse=True)
            PV, PT = V[uniq[:, 0]], VT[uniq[:, 1]]
            PN = VN[uniq[:, 2]] if len(cols) == 3 else None
            PT = np.column_stack([PT[:, 0], 1.0 - PT[:, 1]])  # OBJ's v = 0 is the bottom row: to glTF's
        elif has_n.all():
            # A vertex used with two different normals becomes two vertices; sorting by (v, vn)
            # keeps the file's vertex order.
            key = cv * max(nn, 1) + cn
            uniq, inv = np.unique(key, return_inverse=True)
            PV, PN = V[uniq // max(nn, 1)], VN[uniq % max(nn, 1)]
        else:
            partial_normals |= bool(has_n.any())
            uniq, inv = np.unique(cv, return_inverse=True)
            PV, PN = V[uniq], None
        F = inv.reshape(-1, 3).astype(np.int64)
        out.append((PV, F, PN, material, name or "", None, PT))
    if partial_normals:
        warn(f"{path}: only some faces have vertex normals (vn); computing all of them instead")
    if partial_uvs:
        warn(f"{path}: a textured material is used by faces without texture coordinates (vt); "
             "those parts are drawn untextured")
    return out


def _find_mtl(obj_path: Path, name: str) -> Optional[Path]:
    """The MTL file a ``mtllib`` line names: beside the OBJ, else by its bare file name there."""
    candidates = [obj_path.parent / name, obj_path.parent / Path(name.replace("\\", "/")).name]
    for c in candidates:
        if c.is_file():
            return c
    return None


def _load_mtllibs(obj_path: Path, mtllibs) -> Optional[dict]:
    """The materials of all named libraries that exist (None if none does: warned once here)."""
    materials: dict = {}
    found = False
    for name, _line in mtllibs:
        mtl = _find_mtl(obj_path, name)
        if mtl is None:
            warn(f"{obj_path}: material library {name!r} not found; using the default material")
            continue
        found = True
        for k, m in parse_mtl(mtl).items():
            materials.setdefault(k, m)  # the first definition of a name wins, as in most loaders
    return materials if found else None
