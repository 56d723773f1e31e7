"""A corpus of valid mesh files in every format and encoding the loaders accept (docs/scene-format.md).

Generated here, with trimesh (as users make them) and numpy (the encodings trimesh does not
write), from a few source meshes: binary and ASCII PLY (little- and big-endian, float and double
coordinates, with and without vertex normals and colours, triangles and quads), binary and ASCII
STL, glTF and GLB (indices as unsigned bytes, shorts and ints, or none; data URIs and a .bin file),
OBJ (triangles, quads, n-gons, negative indices, ``v/vt/vn`` forms). Each file must load with
exactly the source's triangles (same corners, same winding; polygons as fans), its own normals
where it has them, no warning, and render through the command line with nothing on stderr.
"""

from __future__ import annotations

import base64
import json
import struct
import warnings

import numpy as np
import pytest
import trimesh

import photometria
from photometria import cli
from photometria.io.meshes import load_mesh

from assets import asset


# ----------------------------------------------------------------------------- source meshes

def _sources():
    rng = np.random.default_rng(12)
    sphere = trimesh.creation.icosphere(subdivisions=2)
    # Irregular coordinates (not round numbers), away from the origin, mixed scale.
    lumpy = trimesh.creation.icosphere(subdivisions=1)
    lumpy = trimesh.Trimesh(lumpy.vertices * (1 + 0.2 * rng.random((len(lumpy.vertices), 1))) * [3.0, 0.5, 1.25]
                            + [10.0, -2.0, 0.375], lumpy.faces, process=False)
    return {
        "sphere": (np.asarray(sphere.vertices, float), np.asarray(sphere.faces, np.int64)),
        "box": (np.asarray(trimesh.creation.box().vertices, float), np.asarray(trimesh.creation.box().faces, np.int64)),
        "lumpy": (np.asarray(lumpy.vertices, float), np.asarray(lumpy.faces, np.int64)),
        "cylinder": (np.asarray(trimesh.creation.cylinder(radius=0.5, height=2, sections=13).vertices, float),
                     np.asarray(trimesh.creation.cylinder(radius=0.5, height=2, sections=13).faces, np.int64)),
    }


SOURCES = _sources()


def vertex_normals(V, F):
    """Area-weighted vertex normals of the source, as a file would store them (any unit field
    does; this one is smooth)."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], fn)
    return N / np.linalg.norm(N, axis=1, keepdims=True)


def prism(n=7, height=1.0):
    """A prism with two n-gon caps and n quad sides: polygons (lists of vertex indices,
    counter-clockwise seen from outside) over 2n vertices."""
    a = 2 * np.pi * np.arange(n) / n
    ring = np.column_stack([np.cos(a), np.zeros(n), -np.sin(a)])  # counter-clockwise seen from +Y
    V = np.vstack([ring, ring + [0, height, 0]])
    polys = [list(range(n, 2 * n)), list(range(n - 1, -1, -1))]  # top (facing +Y), bottom (facing −Y)
    polys += [[i, (i + 1) % n, n + (i + 1) % n, n + i] for i in range(n)]
    return V, polys


def fan(polys) -> np.ndarray:
    """Polygons as triangle fans (v0, vk, vk+1): the triangulation the loaders promise."""
    return np.array([(p[0], p[k], p[k + 1]) for p in polys for k in range(1, len(p) - 1)], dtype=np.int64)


def triangles(V, F) -> np.ndarray:
    """The triangles as corner coordinates (M, 9), each rotated to start at its smallest corner
    (winding kept), sorted: equal for the same triangles however a file numbers its vertices."""
    T = V[F]  # (M, 3, 3)
    keys = [tuple(c) for c in T.reshape(-1, 3)]
    order = np.argsort(np.argsort(np.array(keys, dtype=[("x", float), ("y", float), ("z", float)]))).reshape(-1, 3)
    first = np.argmin(order, axis=1)
    T = np.stack([np.roll(t, -f, axis=0) for t, f in zip(T, first)])
    T = T.reshape(len(T), 9)
    return T[np.lexsort(T.T[::-1])]


# ----------------------------------------------------------------------------- writers

def ply_numpy(V, F, *, endian="<", coord="f4", index="i4", count="u1", normals=None, colors=None,
              polys=None) -> bytes:
    """A binary PLY field by field (faces: triangles F, or the polygon lists ``polys``)."""
    names = {"f4": "float", "f8": "double", "i4": "int", "u4": "uint", "u1": "uchar", "i1": "char",
             "u2": "ushort", "i2": "short"}
    fields = [(c, coord) for c in "xyz"]
    if normals is not None:
        fields += [(c, coord) for c in ("nx", "ny", "nz")]
    if colors is not None:
        fields += [(c, "u1") for c in ("red", "green", "blue", "alpha")]
    rows = np.zeros(len(V), dtype=[(n, endian + t) for n, t in fields])
    for i, c in enumerate("xyz"):
        rows[c] = V[:, i]
        if normals is not None:
            rows["n" + c] = normals[:, i]
    if colors is not None:
        for i, c in enumerate(("red", "green", "blue", "alpha")):
            rows[c] = colors[:, i]
    polys = [list(f) for f in F] if polys is None else polys
    face_bytes = b"".join(np.array([len(p)], dtype=endian + count).tobytes() + np.array(p, dtype=endian + index).tobytes()
                          for p in polys)
    kind = "binary_little_endian" if endian == "<" else "binary_big_endian"
    header = f"ply\nformat {kind} 1.0\ncomment made by photometria's tests\nelement vertex {len(V)}\n"
    header += "".join(f"property {names[t]} {n}\n" for n, t in fields)
    header += f"element face {len(polys)}\nproperty list {names[count]} {names[index]} vertex_indices\nend_header\n"
    return header.encode() + rows.tobytes() + face_bytes


def ply_ascii(V, polys) -> bytes:
    """An ASCII PLY of polygons, with an edge element after the faces (read past, ignored)."""
    lines = ["ply", "format ascii 1.0", f"element vertex {len(V)}", "property double x", "property double y",
             "property double z", f"element face {len(polys)}", "property list uchar int vertex_indices",
             "element edge 1", "property int vertex1", "property int vertex2", "end_header"]
    lines += [f"{float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in V]
    lines += [f"{len(p)} " + " ".join(map(str, p)) for p in polys] + ["0 1"]
    return ("\n".join(lines) + "\n").encode()


def gltf_numpy(V, F, *, index_type, normals=None, glb=True, bin_name=None):
    """A glTF 2.0 file of one indexed (or, with index_type None, unindexed) triangle primitive.
    Returns (main file bytes, {extra file name: bytes})."""
    ctypes = {"u1": 5121, "u2": 5123, "u4": 5125}
    if index_type is None:
        P = V[F.reshape(-1)].astype(np.float32)
        Nn = None if normals is None else normals[F.reshape(-1)].astype(np.float32)
        idx = None
    else:
        P, Nn = V.astype(np.float32), (None if normals is None else normals.astype(np.float32))
        idx = F.reshape(-1).astype("<" + index_type)
    blob, views, accessors = b"", [], []

    def add(data: bytes, **accessor):
        nonlocal blob
        blob += b"\0" * (-len(blob) % 4)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob += data
        accessors.append(dict(bufferView=len(views) - 1, **accessor))
        return len(accessors) - 1

    attrs = {"POSITION": add(P.tobytes(), componentType=5126, count=len(P), type="VEC3",
                             min=P.min(axis=0).tolist(), max=P.max(axis=0).tolist())}
    if Nn is not None:
        attrs["NORMAL"] = add(Nn.tobytes(), componentType=5126, count=len(Nn), type="VEC3")
    prim = {"attributes": attrs, "mode": 4}
    if idx is not None:
        prim["indices"] = add(idx.tobytes(), componentType=ctypes[index_type], count=len(idx), type="SCALAR")
    blob += b"\0" * (-len(blob) % 4)
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [prim]}], "bufferViews": views, "accessors": accessors,
           "buffers": [{"byteLength": len(blob)}]}
    if glb:
        js = json.dumps(doc).encode()
        js += b" " * (-len(js) % 4)
        body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(blob), 0x004E4942) + blob
        return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body, {}
    if bin_name is not None:
        doc["buffers"][0]["uri"] = bin_name
        return json.dumps(doc).encode(), {bin_name: blob}
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    return json.dumps(doc).encode(), {}


def obj_text(V, polys, *, negative=False, normals=None, uvs=False, quads_note="") -> str:
    """An OBJ of polygons; ``negative``: each face refers back to the vertices just written
    (relative indices), ``normals``: ``v//vn`` (or ``v/vt/vn`` with ``uvs``)."""
    out = ["# made by photometria's tests" + quads_note]
    if not negative:
        out += [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in V]
        if normals is not None:
            out += [f"vn {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in normals]
        if uvs:
            out += [f"vt {float(0.5 + 0.5 * x)!r} {float(0.5 + 0.5 * z)!r}" for x, _, z in V]
        for p in polys:
            if normals is not None and uvs:
                out.append("f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in p))
            elif normals is not None:
                out.append("f " + " ".join(f"{i + 1}//{i + 1}" for i in p))
            else:
                out.append("f " + " ".join(str(i + 1) for i in p))
        return "\n".join(out) + "\n"
    # Relative indices: write each face's corners right before it, as exporters that stream do.
    for p in polys:
        out += [f"v {float(V[i][0])!r} {float(V[i][1])!r} {float(V[i][2])!r}" for i in p]
        out.append("f " + " ".join(str(k - len(p)) for k in range(len(p))))
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------- the corpus

def _trimesh(name, normals=False, colors=False):
    V, F = SOURCES[name]
    m = trimesh.Trimesh(V, F, process=False)
    if normals:
        m.vertex_normals = vertex_normals(V, F)  # stored, so trimesh need not compute any
    if colors:
        m.visual.vertex_colors = np.column_stack([(np.arange(len(V)) * 37) % 256, np.full(len(V), 128),
                                                  (np.arange(len(V)) * 11) % 256, np.full(len(V), 255)])
    return m


def corpus():
    """(file name, bytes, {extra files}, expected V, expected F (triangles), expected normals or
    None, precision of the stored coordinates)."""
    items = []
    for name in ("sphere", "box", "lumpy"):
        V, F = SOURCES[name]
        N = vertex_normals(V, F)
        for enc in ("binary", "ascii"):
            for normals in (False, True):
                for colors in (False, True):
                    tag = f"{name}.trimesh-{enc}{'-n' if normals else ''}{'-c' if colors else ''}.ply"
                    data = trimesh.exchange.ply.export_ply(_trimesh(name, normals, colors), encoding=enc,
                                                           vertex_normal=normals)
                    items.append((tag, data, {}, V, F, N if normals else None, "f4" if enc == "binary" else "ascii"))
        items.append((f"{name}.trimesh-binary.stl", trimesh.exchange.stl.export_stl(_trimesh(name)), {}, V, F, None, "f4"))
        items.append((f"{name}.trimesh-ascii.stl", trimesh.exchange.stl.export_stl_ascii(_trimesh(name)).encode(), {},
                      V, F, None, "ascii"))
        items.append((f"{name}.trimesh.glb", _trimesh(name).export(file_type="glb"), {}, V, F, None, "f4"))
        items.append((f"{name}.trimesh.obj", _trimesh(name).export(file_type="obj").encode(), {}, V, F, None, "ascii"))
    V, F = SOURCES["cylinder"]
    N = vertex_normals(V, F)
    for endian in ("<", ">"):
        for coord in ("f4", "f8"):
            for index, count in (("i4", "u1"), ("u4", "u1"), ("i4", "i4"), ("u2", "u1")):
                tag = f"cylinder.{'le' if endian == '<' else 'be'}-{coord}-{count}-{index}.ply"
                items.append((tag, ply_numpy(V, F, endian=endian, coord=coord, index=index, count=count), {},
                              V, F, None, coord))
        items.append((f"cylinder.{'le' if endian == '<' else 'be'}-normals-colors.ply",
                      ply_numpy(V, F, endian=endian, normals=N, colors=np.full((len(V), 4), 200)), {}, V, F, N, "f4"))
    P, polys = prism(7)
    items.append(("prism7.binary-quads-ngons.ply", ply_numpy(P, None, polys=polys), {}, P, None, None, "f4"))
    items.append(("prism7.be-int-counts-quads-ngons.ply",
                  ply_numpy(P, None, polys=polys, endian=">", count="i4", index="u4", coord="f8"), {}, P, None, None, "f8"))
    PN = P / np.linalg.norm(P, axis=1, keepdims=True)
    items.append(("prism7.le-ushort-quads-ngons.ply",
                  ply_numpy(P, None, polys=polys, count="u2", index="u2", normals=PN), {}, P, None, PN, "f4"))
    items.append(("prism7.ascii-quads-ngons.ply", ply_ascii(P, polys), {}, P, None, None, "ascii"))
    for index_type in ("u1", "u2", "u4", None):
        for glb in (True, False):
            data, extra = gltf_numpy(V, F, index_type=index_type, normals=N, glb=glb)
            tag = f"cylinder.{index_type or 'unindexed'}.{'glb' if glb else 'gltf'}"
            items.append((tag, data, extra, V, F, N, "f4"))
    data, extra = gltf_numpy(V, F, index_type="u2", glb=False, bin_name="cylinder buffer.bin")
    items.append(("cylinder.external-bin.gltf", data, extra, V, F, None, "f4"))
    for n in (4, 5, 7, 12):
        P, polys = prism(n)
        items.append((f"prism{n}.obj", obj_text(P, polys).encode(), {}, P, None, None, "exact"))
        items.append((f"prism{n}.negative.obj", obj_text(P, polys, negative=True).encode(), {}, P, None, None, "exact"))
    P, polys = prism(6)
    PN = P / np.linalg.norm(P, axis=1, keepdims=True)
    items.append(("prism6.vn.obj", obj_text(P, polys, normals=PN).encode(), {}, P, None, PN, "exact"))
    items.append(("prism6.vt-vn.obj", obj_text(P, polys, normals=PN, uvs=True).encode(), {}, P, None, PN, "exact"))
    return items


CORPUS = corpus()
_POLYS = {f"prism{n}": prism(n)[1] for n in (4, 5, 6, 7, 12)}


def _expected_faces(name, F):
    if F is not None:
        return F
    return fan(_POLYS[name.split(".")[0]])


@pytest.fixture(scope="module")
def corpus_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("corpus")
    for name, data, extra, *_ in CORPUS:
        (d / name).write_bytes(data)
        for extra_name, extra_data in extra.items():
            (d / extra_name).write_bytes(extra_data)
    return d


def test_corpus_covers_every_format_and_encoding():
    names = [c[0] for c in CORPUS]
    heads = {n: c[1][:80] for n, c in zip(names, CORPUS)}
    assert any(b"binary_little_endian" in h for h in heads.values())
    assert any(b"binary_big_endian" in h for h in heads.values())
    assert any(b"format ascii" in h for n, h in heads.items() if n.endswith(".ply"))
    assert any(n.endswith(".stl") and h.startswith(b"solid") for n, h in heads.items())
    assert any(n.endswith(".stl") and not h.startswith(b"solid") for n, h in heads.items())
    assert {n.split(".")[1] for n in names if n.endswith(".glb")} >= {"u1", "u2", "u4", "unindexed", "trimesh"}
    assert any(n.endswith(".negative.obj") for n in names) and any(n.startswith("prism12") for n in names)
    assert len(CORPUS) >= 60


@pytest.mark.parametrize("item", CORPUS, ids=[c[0] for c in CORPUS])
def test_corpus_file_loads_exactly(corpus_dir, item):
    name, _, _, V, F, N, precision = item
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a good file loads without a word
        parts = load_mesh(corpus_dir / name)
    LV = np.concatenate([p.vertices for p in parts])
    offsets = np.cumsum([0] + [len(p.vertices) for p in parts])
    LF = np.concatenate([p.faces + o for p, o in zip(parts, offsets)])
    expected_V = V.astype(np.float32).astype(np.float64) if precision == "f4" else V
    # Each loaded vertex is a source vertex: exactly, or within the digits a text file keeps.
    atol = 1e-6 * max(1.0, float(np.abs(V).max())) if precision == "ascii" else 0.0
    dist = np.linalg.norm(LV[:, None, :] - expected_V[None, :, :], axis=2)
    nearest = np.argmin(dist, axis=1)
    assert dist[np.arange(len(LV)), nearest].max() <= atol
    got, want = triangles(expected_V, nearest[LF]), triangles(expected_V, _expected_faces(name, F))
    np.testing.assert_array_equal(got, want)
    if N is None:
        assert all(p.normals is None for p in parts)
    else:
        LN = np.concatenate([p.normals for p in parts])
        # Each loaded vertex carries the normal of the source vertex at its position.
        np.testing.assert_allclose(LN, N[nearest], rtol=0, atol=2e-7 if precision != "ascii" else 1e-6)


def test_corpus_renders_through_the_command_line(corpus_dir, capfd, monkeypatch):
    """Every corpus file as a bare mesh, in a TOML scene and through ``info``: exit 0, nothing on
    stderr (no warning, no trimesh chatter), an image with the mesh in it."""
    from photometria.io.images import read_pfm
    monkeypatch.chdir(corpus_dir)
    scene_lines = ['[camera]\nposition = [0, 0, 30]\nlook_at = [0, 0, 0]\n[render]\nwidth = 12\nheight = 9\n']
    capfd.readouterr()
    for k, (name, *_rest) in enumerate(CORPUS):
        assert cli.main(["render", name, "-o", "bare.pfm", "-q", "--width", "12", "--height", "9"]) == 0, name
        assert read_pfm(corpus_dir / "bare.pfm").max() > 0, name
        assert cli.main(["info", name]) == 0, name
        scene_lines.append(f'[[objects]]\nmesh = "{name}"\ntranslate = [{(k % 8) * 2 - 7}, {(k // 8) * 2 - 7}, 0]\n')
    (corpus_dir / "all.toml").write_text("".join(scene_lines))
    assert cli.main(["render", "all.toml", "-o", "all.pfm", "-q"]) == 0
    assert len(photometria.load_scene(corpus_dir / "all.toml").objects) == len(CORPUS)
    out, err = capfd.readouterr()
    assert err == ""


def test_bunny_reexported_in_every_encoding(tmp_path):
    """The shared Stanford bunny, re-exported as binary and ASCII PLY and STL and as GLB, loads
    as the same triangles as the original."""
    original = load_mesh(asset("meshes/bunny/bun_zipper_res4.ply"))[0]
    V, F = original.vertices, original.faces
    m = trimesh.Trimesh(V, F, process=False)
    want = triangles(V.astype(np.float32).astype(np.float64), F)
    for name, data in (("b.ply", trimesh.exchange.ply.export_ply(m, encoding="binary")),
                       ("a.ply", trimesh.exchange.ply.export_ply(m, encoding="ascii")),
                       ("b.stl", trimesh.exchange.stl.export_stl(m)),
                       ("b.glb", m.export(file_type="glb"))):
        (tmp_path / name).write_bytes(data)
        (part,) = load_mesh(tmp_path / name)
        np.testing.assert_allclose(triangles(part.vertices, part.faces), want, rtol=0,
                                   atol=1e-7 if name == "a.ply" else 0.0)
