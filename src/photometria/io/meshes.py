"""Mesh files: ``.obj`` (with its ``.mtl``), ``.ply``, ``.stl``, ``.glb`` and ``.gltf`` (docs/scene-format.md, docs/errors.md).

:func:`load_mesh` returns one :class:`MeshPart` per material (OBJ) or per placed primitive (glTF),
with the triangles checked as docs/errors.md asks: a missing or unreadable file, a NaN or infinite
vertex, a face index out of range and a mesh with no valid triangle raise
:class:`PhotometriaError` naming the file; degenerate triangles (zero area or a repeated index)
are dropped with a warning. :func:`clean_mesh` is that check, shared with meshes built in code.

OBJ has its own small parser here rather than trimesh's: it keeps the file's vertex order and
its ``vn`` normals exactly, resolves negative (relative) indices, reports the line of a bad entry,
and reads every MTL key photometria maps (trimesh keeps colours as 8-bit and ``Ke``/``illum`` only
as strings). A well-formed OBJ is parsed in bulk by numpy (about 1.5 s for a million triangles);
anything unusual (continuation lines, inline comments, mixed face formats, errors) goes through
a line-by-line parser that gives each error its line. Polygons become triangle fans. One part is
made per ``usemtl`` material, holding only the vertices its faces use; a vertex used with two
different ``vn`` (or, in a textured part, ``vt``) becomes two vertices. PLY is read by
:mod:`photometria.io.ply` (any encoding, any polygon sizes, its own ``nx ny nz`` normals); STL
goes through trimesh with ``process=False``, and its triangles' corners are welded where they are
equal. glTF and GLB are read by :mod:`photometria.io.gltf` (node
transforms, the scene's nodes, per-primitive materials), which trimesh gets wrong in places.

Material mapping (into :class:`photometria.scene.Material`):

- MTL ``Kd`` → kd, ``Ka`` → ka, ``Ks`` → ks, ``Ns`` → p, ``Ke`` (if any channel > 0) → emission
  (nits). ``illum`` 0 or 1 → "lambert", 2 and higher → "blinn-phong". Without ``illum``, a
  material is "blinn-phong" if it has a non-zero ``Ks`` and "lambert" otherwise. Missing keys take
  Material's defaults. ``map_Kd file`` (relative to the MTL file; options such as ``-s``/``-o``
  are ignored with a warning) → ``kd_texture``, which multiplies ``Kd`` (``Kd`` defaults to 1
  then); the faces' ``vt`` become the part's ``uvs`` (repeat wrapping, v = 0 at the bottom of the
  image). A missing or unreadable texture file is an error. Other texture maps are ignored (with a warning).
- glTF ``pbrMetallicRoughness.baseColorFactor`` (linear RGB, default 1) → kd of a "lambert"
  material; with ``metallicFactor`` or ``roughnessFactor``, a "blinn-phong" approximation;
  ``emissiveFactor`` × ``KHR_materials_emissive_strength`` → emission (nits). The mapping is
  documented in :mod:`photometria.io.gltf`. ``baseColorTexture`` (with ``TEXCOORD_0`` and its
  sampler's wrap modes) → ``kd_texture``; other textures are ignored.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import PhotometriaError, warn
from ..scene.material import Material
from .mesh_data import MeshPart, check_vertices, clean_mesh, plural, warn_dropped  # noqa: F401 (re-exported)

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
        raw = _load_obj(path)
    elif ext == ".ply":
        from .ply import read_ply
        V, F, N, short = read_ply(path)
        raw = [(V, F, N, None, path.stem, None, None)]
    elif ext in (".gltf", ".glb"):
        from .gltf import gltf_mesh_parts
        raw = gltf_mesh_parts(path)
    else:
        raw = _load_with_trimesh(path, ext)
    parts, dropped = [], short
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


# --------------------------------------------------------------------------- OBJ + MTL

def _read_text(path: Path, what: str) -> str:
    try:
        data = path.read_bytes()
    except OSError as e:
        raise PhotometriaError(f"cannot read the {what}: {e.strerror or e}", f"a readable {what}", file=path) from None
    if b"\x00" in data:
        raise PhotometriaError(f"not a text {what} (binary data)", f"a text {what}", file=path)
    return data.decode("utf-8", errors="replace")


def _logical_lines(text: str):
    """(line number, stripped content) pairs, comments removed, backslash continuations joined."""
    pending, pending_no = "", 0
    for no, line in enumerate(text.splitlines(), start=1):
        hash_at = line.find("#")
        if hash_at >= 0:
            line = line[:hash_at]
        line = line.strip()
        if line.endswith("\\"):
            if not pending:
                pending_no = no
            pending += line[:-1] + " "
            continue
        if pending:
            line, no = pending + line, pending_no
            pending = ""
        if line:
            yield no, line
    if pending.strip():
        yield pending_no, pending.strip()


def _floats(tokens, count: int, path, line: int, what: str) -> list[float]:
    if len(tokens) < count:
        raise PhotometriaError(f"{what} has {len(tokens)} of {count} numbers", f"{what} with {count} numbers",
                               file=path, line=line)
    try:
        return [float(t) for t in tokens[:count]]
    except ValueError:
        raise PhotometriaError(f"cannot read {what} {' '.join(tokens[:count])!r}", "numbers", file=path, line=line) from None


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
    for no, line in _logical_lines(text):
        tag, _, rest = line.replace("\t", " ").partition(" ")
        if tag == "v":
            v_rows.append(_floats(rest.split(), 3, path, no, "vertex"))
            v_lines.append(no)
            nv += 1
        elif tag == "vn":
            vn_rows.append(_floats(rest.split(), 3, path, no, "normal"))
            vn_lines.append(no)
            nn += 1
        elif tag == "vt":
            toks = rest.split()
            uv = _floats(toks, min(2, max(len(toks), 1)), path, no, "texture coordinate")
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


def _load_obj(path: Path):
    text = _read_text(path, "OBJ file")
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


_MTL_COLOR_KEYS = {"kd": "kd", "ka": "ka", "ks": "ks", "ke": "emission"}


def parse_mtl(path) -> dict:
    """Read an MTL file into ``{name: Material}`` (mapping in the module docstring)."""
    path = Path(path)
    text = _read_text(path, "MTL file")
    entries: list[tuple[str, int, dict]] = []  # (name, line of newmtl, {key: (value, line)})
    textures: set = set()
    loaded: dict = {}  # texture file -> Texture (a file named by several materials is read once)
    for no, line in _logical_lines(text):
        toks = line.split()
        tag = toks[0].lower()
        if tag == "newmtl":
            entries.append((line.replace("\t", " ").partition(" ")[2].strip(), no, {}))
            continue
        if not entries:
            continue
        fields = entries[-1][2]
        if tag in _MTL_COLOR_KEYS:
            args = toks[1:]
            if args and args[0].lower() in ("spectral", "xyz"):
                warn(f"{path}:{no}: {toks[0]} {args[0]} is not supported; ignored")
                continue
            if len(args) == 0:
                raise PhotometriaError(f"{toks[0]} has no value", f"{toks[0]} r g b", file=path, line=no)
            vals = _floats(args, min(3, len(args)), path, no, toks[0])
            if len(vals) < 3:
                vals = [vals[0]] * 3
            fields[tag] = (tuple(vals), no)
        elif tag in ("ns", "illum"):
            fields[tag] = (_floats(toks[1:], 1, path, no, toks[0])[0], no)
        elif tag in ("d", "tr"):
            # Dissolve (opacity; Tr = 1 − d): photometria's surfaces are opaque, so say so once.
            value = _floats(toks[1:], 1, path, no, toks[0])[0]
            opacity = value if tag == "d" else 1.0 - value
            if opacity < 1.0:
                warn(f"{path}:{no}: material {entries[-1][0]!r} is partly transparent ({toks[0]} {value:g}); "
                     "photometria renders it opaque")
        elif tag == "map_kd":
            tex = _map_kd(path, no, line, loaded)
            if tex is not None:
                fields["map_kd"] = (tex, no)
        elif tag.startswith("map_") or tag in ("bump", "disp", "decal", "refl"):
            textures.add(toks[0])
    if textures:
        warn(f"{path}: texture maps other than map_Kd are ignored ({', '.join(sorted(textures))})")
    out = {}
    for name, line, fields in entries:
        out[name] = _mtl_material(path, name, line, fields)
    return out


# map_Kd options and how many values each takes (MTL spec); all are ignored with a warning.
_MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1,
                "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1}


def _map_kd(path: Path, no: int, line: str, loaded: dict):
    """The Texture of a ``map_Kd [options] file`` line (file relative to the MTL file), or None
    (with a warning) for a line without a file name. Raises PhotometriaError for a missing or
    unreadable image."""
    from ..shading.texture import load_texture

    toks = line.split()[1:]
    ignored = []
    while toks and toks[0].lower() in _MAP_OPTIONS:
        opt = toks[0]
        n = _MAP_OPTIONS[opt.lower()]
        k = 1
        # -o, -s and -t take 1 to 3 numbers
        while k <= n and k < len(toks) and _is_number(toks[k]):
            k += 1
        if opt.lower() in ("-o", "-s", "-t") and k == 1:
            break
        if k == 1 and n:
            k = 2
        ignored.append(" ".join(toks[:k]))
        toks = toks[k:]
    if ignored:
        warn(f"{path}:{no}: map_Kd options are not supported; ignored ({', '.join(ignored)})")
    if not toks:
        warn(f"{path}:{no}: map_Kd without a file name; ignored")
        return None
    name = " ".join(toks)  # file names may hold spaces
    candidates = [path.parent / name, path.parent / Path(name.replace("\\", "/")).name]
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        # A missing file is bad input (docs/errors.md), not a silently untextured material.
        what = "is a folder" if candidates[0].is_dir() else "not found"
        raise PhotometriaError(f"map_Kd texture {name!r} {what}", "an image file relative to the MTL file's folder",
                               file=path, line=no)
    if found not in loaded:
        loaded[found] = load_texture(found)
    return loaded[found]


def _is_number(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def _mtl_material(path: Path, name: str, line: int, fields: dict) -> Material:
    kw: dict = {"name": name}
    for tag, dest in _MTL_COLOR_KEYS.items():
        if tag in fields:
            kw[dest] = fields[tag][0]
    if "emission" in kw and max(kw["emission"]) <= 0:
        del kw["emission"]
    if "ns" in fields:
        kw["p"] = fields["ns"][0]
    if "map_kd" in fields:
        kw["kd_texture"] = fields["map_kd"][0]
        kw.setdefault("kd", (1.0, 1.0, 1.0))  # the texture alone, where no Kd scales it
    if "illum" in fields:
        illum = fields["illum"][0]
        kw["model"] = "lambert" if illum < 2 else "blinn-phong"
    else:
        kw["model"] = "blinn-phong" if "ks" in fields and max(fields["ks"][0]) > 0 else "lambert"
    try:
        return Material(**kw)
    except PhotometriaError as e:
        # Point at the line of the offending key where we know it.
        src = {"kd": "kd", "ka": "ka", "ks": "ks", "emission": "ke", "p": "ns"}.get(e.key or "")
        at = fields[src][1] if src in fields else line
        mtl_key = {"kd": "Kd", "ka": "Ka", "ks": "Ks", "emission": "Ke", "p": "Ns"}.get(e.key or "", e.key)
        e.message = e.message.replace(f"{e.key} =", f"{mtl_key} =", 1) if e.key else e.message
        e.key = f"material {name!r}"
        raise e.located(file=path, line=at) from None


# --------------------------------------------------------------------------- trimesh formats

def _trimesh_error(path: Path, ext: str, err: Exception) -> PhotometriaError:
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    detail = f"{type(err).__name__}: {text}" if text else type(err).__name__
    if isinstance(err, ImportError):
        # trimesh reaches for an optional text-encoding detector (charset_normalizer) when a file
        # is neither valid binary nor UTF-8 text: the file is bad, no dependency is missing.
        detail = "neither valid binary data nor readable text"
    return PhotometriaError(f"cannot read the mesh ({detail[:200]})", f"a valid {ext[1:].upper()} file", file=path)


def _load_with_trimesh(path: Path, ext: str):
    import trimesh

    # trimesh logs its own notes (e.g. "unable to use sparse matrix, falling back!" with a
    # traceback, where scipy is missing) through Python's last-resort handler, onto the user's
    # terminal: photometria reports what matters about a file itself.
    log = logging.getLogger("trimesh")
    level = log.level
    log.setLevel(logging.CRITICAL + 1)
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except PhotometriaError:
        raise
    except Exception as e:  # trimesh raises many kinds (ValueError, KeyError, struct.error, ...)
        raise _trimesh_error(path, ext, e) from None
    finally:
        log.setLevel(level)

    if not isinstance(loaded, trimesh.Trimesh) or len(getattr(loaded, "faces", ())) == 0:
        raise PhotometriaError("the mesh has no valid triangle (no faces in the file)",
                               "at least one triangle of non-zero area", file=path)
    V = np.asarray(loaded.vertices, dtype=np.float64)
    F = np.asarray(loaded.faces, dtype=np.int64)
    N = None
    if ext == ".stl":
        # STL stores three separate corners per triangle; weld exactly equal positions so that
        # smooth ("vertex"/"auto") normals can see which triangles touch. NaN is checked first
        # because it never compares equal.
        check_vertices(V, source=path)
        # (+ 0.0 turns -0.0 into 0.0, so the two zeros weld too.)
        V, inv = np.unique(V + 0.0, axis=0, return_inverse=True)
        F = inv.reshape(-1)[F]
    return [(V, F, N, None, path.stem, None, None)]
