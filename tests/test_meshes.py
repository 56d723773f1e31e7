"""Mesh files: OBJ/MTL, PLY, STL, glTF/GLB loading, material mapping and bad input (docs/scene-format.md, docs/errors.md)."""

import base64
import json
import math
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

from photometria import PhotometriaError, PhotometriaWarning
from photometria.geometry.normals import face_normals
from photometria.io.meshes import MeshPart, clean_mesh, load_mesh, parse_mtl

from assets import asset




def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def quiet_load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a good file loads without any warning
        return load_mesh(path)


QUAD_OBJ = """# a unit square and a triangle above it
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
f 1 2 3 4
f 1 2 5
"""


# ----------------------------------------------------------------------------- OBJ

def test_obj_triangulates_and_keeps_vertex_order(tmp_path):
    (part,) = quiet_load(write(tmp_path, "q.obj", QUAD_OBJ))
    assert isinstance(part, MeshPart)
    assert part.vertices.dtype == np.float64 and part.faces.dtype == np.int64
    np.testing.assert_array_equal(part.vertices, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1]])
    np.testing.assert_array_equal(part.faces, [[0, 1, 2], [0, 2, 3], [0, 1, 4]])
    assert part.normals is None and part.material is None


def test_obj_negative_indices_and_slashes(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf -3/1 -2/1 -1/1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n"
    (part,) = quiet_load(write(tmp_path, "n.obj", text))
    np.testing.assert_array_equal(part.faces, [[0, 1, 2], [3, 4, 5]])


def test_obj_vertex_normals_are_kept_and_split_where_a_vertex_has_two(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 2\nvn 1 0 0\n"
            "f 1//1 2//1 3//1\nf 1//2 4//2 3//2\n")
    (part,) = quiet_load(write(tmp_path, "vn.obj", text))
    # Vertex 1 and 3 appear with two normals each -> 6 vertices, sorted by (v, vn).
    assert part.vertices.shape == (6, 3)
    np.testing.assert_allclose(np.linalg.norm(part.normals, axis=1), 1)
    for f in part.faces:
        for k in f:
            assert np.allclose(part.normals[k], part.normals[f[0]])
    np.testing.assert_array_equal(part.vertices[part.faces], [[[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                                              [[0, 0, 0], [0, 0, 1], [0, 1, 0]]])


OBJ_VARIANTS = [
    QUAD_OBJ,
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf -3/1 -2/1 -1/1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3/-1 -2/1 -1/1\n",
    "v 0 0 0 1\nv 1 0 0 1\nv 1 1 0 1\nv 0 1 0 1\nvn 0 0 1\nvt 0 0\n"
    "usemtl a\nf 1/1/1 2/1/1 3/1/1 4/1/1\nusemtl b\nf 1//1 3//1 4//1\nusemtl a\nf -4//-1 -3//-1 -1//-1\n",
    "  v 0 0 0\n\tv 1 0 0\nv 0 1 0\nv 0 0 1\n# comment\ng grp\ns 1\nf\t1 2 3\nf 1 3 4\nf 1 2 3 4\n",
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nf 1/1 2/2 3/1\n",
]


@pytest.mark.parametrize("text", OBJ_VARIANTS)
def test_obj_fast_parser_agrees_with_the_line_by_line_one(text):
    from photometria.io.obj import _parse_obj_fast, _parse_obj_slow

    fast = _parse_obj_fast(text)
    slow = _parse_obj_slow(Path("x.obj"), text)
    assert fast is not None
    for a, b in zip(fast[:4], slow[:4]):
        np.testing.assert_array_equal(a, b)
    assert list(fast[4]) == list(slow[4]) and fast[5] == slow[5]
    for name in fast[4]:
        for a, b in zip(fast[4][name], slow[4][name]):
            np.testing.assert_array_equal(a, b)


def test_obj_comments_and_continuations(tmp_path):
    text = "v 0 0 0 # origin\nv 1 0 \\\n 0\nv 0 1 0\nf 1 2 \\\n 3 # one triangle\n"
    (part,) = quiet_load(write(tmp_path, "c.obj", text))
    np.testing.assert_array_equal(part.vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(part.faces, [[0, 1, 2]])


def test_obj_partial_normals_are_ignored_with_a_warning(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2 4 3\n"
    with pytest.warns(PhotometriaWarning, match="only some faces"):
        (part,) = load_mesh(write(tmp_path, "p.obj", text))
    assert part.normals is None


MTL = """newmtl matte
Kd 0.5 0.25 0.125
Ka 0.1 0.1 0.1
illum 1

newmtl shiny
Kd 0.2 0.3 0.4
Ks 0.5 0.5 0.5
Ns 64
illum 2

newmtl lamp
Kd 0.7
Ke 10 8 6
illum 2
Ks 0 0 0

newmtl noillum
Kd 1 1 1
Ks 0.3 0.3 0.3

newmtl dark
Kd 0.1 0.1 0.1
Ke 0 0 0
illum 0
"""


def test_mtl_mapping(tmp_path):
    mats = parse_mtl(write(tmp_path, "a.mtl", MTL))
    m = mats["matte"]
    assert m.model == "lambert" and m.kd == (0.5, 0.25, 0.125) and m.ka == (0.1, 0.1, 0.1) and m.emission is None
    s = mats["shiny"]
    assert s.model == "blinn-phong" and s.ks == (0.5, 0.5, 0.5) and s.p == 64 and s.kd == (0.2, 0.3, 0.4)
    lamp = mats["lamp"]
    assert lamp.emission == (10, 8, 6) and lamp.is_emitter and lamp.kd == (0.7, 0.7, 0.7)
    assert mats["noillum"].model == "blinn-phong"
    assert mats["dark"].model == "lambert" and mats["dark"].emission is None
    assert m.name == "matte"


def test_obj_parts_per_material(tmp_path):
    write(tmp_path, "a.mtl", MTL)
    text = ("mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
            "usemtl shiny\nf 1 2 3\nusemtl lamp\nf 2 4 3\nusemtl shiny\nf 1 4 2\n")
    parts = quiet_load(write(tmp_path, "m.obj", text))
    assert [p.name for p in parts] == ["shiny", "lamp"]
    assert [len(p.faces) for p in parts] == [2, 1]
    assert parts[0].material.model == "blinn-phong" and parts[1].material.emission == (10, 8, 6)
    assert parts[1].vertices.shape == (3, 3)  # each part holds only the vertices it uses


def test_obj_missing_mtl_warns_and_uses_no_material(tmp_path):
    text = "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n"
    with pytest.warns(PhotometriaWarning, match="nowhere.mtl"):
        (part,) = load_mesh(write(tmp_path, "m.obj", text))
    assert part.material is None


def test_obj_unknown_material_warns(tmp_path):
    write(tmp_path, "a.mtl", MTL)
    with pytest.warns(PhotometriaWarning, match="'nope'"):
        (part,) = load_mesh(write(tmp_path, "m.obj", "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nope\nf 1 2 3\n"))
    assert part.material is None


def test_mtl_bad_value_names_file_and_line(tmp_path):
    write(tmp_path, "a.mtl", "newmtl x\nKd 0.5 0.5 0.5\nKs 1 -1 0\n")
    with pytest.raises(PhotometriaError) as e:
        load_mesh(write(tmp_path, "m.obj", "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n"))
    assert e.value.file.endswith("a.mtl") and e.value.line == 3


# ----------------------------------------------------------------------------- bad input

def test_nan_vertex_names_file_and_line(tmp_path):
    p = write(tmp_path, "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(PhotometriaError, match="vertex 2 is NaN") as e:
        load_mesh(p)
    assert e.value.file == str(p) and e.value.line == 2
    assert str(p) in str(e.value)
    with pytest.raises(PhotometriaError, match="vertex 1 is infinite"):
        load_mesh(write(tmp_path, "inf.obj", "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))


def test_face_index_out_of_range(tmp_path):
    p = write(tmp_path, "oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n")
    with pytest.raises(PhotometriaError, match="out of range") as e:
        load_mesh(p)
    assert e.value.file == str(p) and e.value.line == 5
    with pytest.raises(PhotometriaError, match="out of range"):
        load_mesh(write(tmp_path, "neg.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n"))
    with pytest.raises(PhotometriaError, match="index 0"):
        load_mesh(write(tmp_path, "zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"))


def test_degenerate_triangles_are_dropped_with_a_warning(tmp_path):
    text = QUAD_OBJ + "f 1 1 2\nf 1 2 2\nv 2 0 0\nf 1 2 6\n"  # repeated indices, collinear
    p = write(tmp_path, "deg.obj", text)
    with pytest.warns(PhotometriaWarning, match="deg.obj: dropped 3 degenerate triangles"):
        (part,) = load_mesh(p)
    assert len(part.faces) == 3


def test_no_valid_triangle(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(PhotometriaError, match="no valid triangle") as e:
            load_mesh(write(tmp_path, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"))
    assert e.value.file.endswith("flat.obj")
    with pytest.raises(PhotometriaError, match="no valid triangle"):
        load_mesh(write(tmp_path, "points.obj", "v 0 0 0\nv 1 0 0\n"))


def test_missing_unknown_and_unreadable_files(tmp_path):
    with pytest.raises(PhotometriaError, match="not found") as e:
        load_mesh(tmp_path / "nothere.obj")
    assert e.value.file.endswith("nothere.obj")
    with pytest.raises(PhotometriaError, match="unknown mesh format"):
        load_mesh(write(tmp_path, "m.fbx", "x"))
    (tmp_path / "bin.obj").write_bytes(b"\x00\x01\x02garbage")
    with pytest.raises(PhotometriaError, match="binary"):
        load_mesh(tmp_path / "bin.obj")
    with pytest.raises(PhotometriaError, match="cannot read vertex") as e:
        load_mesh(write(tmp_path, "bad.obj", "v 0 0 zero\n"))
    assert e.value.line == 1
    with pytest.raises(PhotometriaError, match="no end_header") as e:
        load_mesh(write(tmp_path, "bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nbroken\n"))
    assert e.value.file.endswith("bad.ply")
    with pytest.raises(PhotometriaError, match="invalid glTF JSON") as e:
        load_mesh(write(tmp_path, "bad.gltf", '{"asset": \n'))
    assert e.value.line is not None
    with pytest.raises(PhotometriaError):
        load_mesh(write(tmp_path, "bad.stl", "garbage"))


def test_clean_mesh():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [2, 0, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 1, 4]])
    V2, F2, N2, dropped = clean_mesh(V, F)
    assert dropped == 1 and N2 is None
    np.testing.assert_array_equal(V2, V[:3])  # unused vertices go, the order stays
    np.testing.assert_array_equal(F2, [[0, 1, 2]])
    with pytest.raises(PhotometriaError, match="face 0 refers to vertex -1"):
        clean_mesh(V, [[0, 1, -1]])
    with pytest.raises(PhotometriaError, match="normal 1 is NaN"):
        clean_mesh(V, F, np.array([[0, 0, 1], [np.nan, 0, 0], [0, 0, 1], [0, 0, 1], [0, 0, 1]]))
    with pytest.raises(PhotometriaError, match="beyond"):
        clean_mesh(V * 1e16, F)


# ----------------------------------------------------------------------------- PLY, STL

PLY = """ply
format ascii 1.0
comment a square and a triangle
element vertex 5
property float x
property float y
property float z
{normals}element face 2
property list uchar int vertex_indices
end_header
{rows}4 0 1 2 3
3 0 1 4
"""


def test_ply_with_and_without_normals(tmp_path):
    pts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1)]
    rows = "".join(f"{x} {y} {z}\n" for x, y, z in pts)
    (part,) = quiet_load(write(tmp_path, "a.ply", PLY.format(normals="", rows=rows)))
    assert part.normals is None and len(part.faces) == 3
    np.testing.assert_array_equal(part.vertices, pts)
    rows = "".join(f"{x} {y} {z} 0 0 2\n" for x, y, z in pts)
    props = "property float nx\nproperty float ny\nproperty float nz\n"
    (part,) = quiet_load(write(tmp_path, "b.ply", PLY.format(normals=props, rows=rows)))
    np.testing.assert_allclose(part.normals, np.tile([0, 0, 1], (5, 1)))


def test_ply_index_out_of_range_and_nan(tmp_path):
    rows = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n"
    bad = PLY.format(normals="", rows=rows).replace("3 0 1 4", "3 0 1 9")
    with pytest.raises(PhotometriaError, match="out of range") as e:
        load_mesh(write(tmp_path, "a.ply", bad))
    assert e.value.file.endswith("a.ply")
    with pytest.raises(PhotometriaError, match="NaN"):
        load_mesh(write(tmp_path, "b.ply", PLY.format(normals="", rows=rows.replace("1 1 0", "1 nan 0"))))


def binary_ply(path, V, F, normals=None, colors=None, endian="<"):
    """A binary PLY written field by field with numpy (as scanners, MeshLab, Open3D and trimesh
    write them by default): float x y z [nx ny nz] [uchar red green blue], uchar-int face lists."""
    fields = [("x", "f4"), ("y", "f4"), ("z", "f4")]
    if normals is not None:
        fields += [("nx", "f4"), ("ny", "f4"), ("nz", "f4")]
    if colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    rows = np.zeros(len(V), dtype=[(n, endian + t) for n, t in fields])
    for i, n in enumerate("xyz"):
        rows[n] = V[:, i]
        if normals is not None:
            rows["n" + n] = normals[:, i]
    if colors is not None:
        for i, n in enumerate(("red", "green", "blue")):
            rows[n] = colors[:, i]
    faces = np.zeros(len(F), dtype=[("n", "u1"), ("i", endian + "i4", (3,))])
    faces["n"], faces["i"] = 3, F
    kind = "binary_little_endian" if endian == "<" else "binary_big_endian"
    types = {"f4": "float", "u1": "uchar"}
    header = f"ply\nformat {kind} 1.0\nelement vertex {len(V)}\n"
    header += "".join(f"property {types[t]} {n}\n" for n, t in fields)
    header += f"element face {len(F)}\nproperty list uchar int vertex_indices\nend_header\n"
    path.write_bytes(header.encode() + rows.tobytes() + faces.tobytes())
    return path


TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


@pytest.mark.parametrize("endian", ["<", ">"])
@pytest.mark.parametrize("extra", ["plain", "normals", "colors", "both"])
def test_binary_ply(tmp_path, endian, extra):
    """Regression: every binary PLY crashed reading its normals (a numpy record array, not a dict)."""
    N = TETRA_V - 0.25
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    C = np.array([[255, 0, 0], [0, 255, 0], [0, 0, 255], [9, 9, 9]])
    p = binary_ply(tmp_path / "t.ply", TETRA_V, TETRA_F, normals=N if extra in ("normals", "both") else None,
                   colors=C if extra in ("colors", "both") else None, endian=endian)
    (part,) = quiet_load(p)
    np.testing.assert_array_equal(part.vertices, TETRA_V)
    np.testing.assert_array_equal(part.faces, TETRA_F)
    if extra in ("normals", "both"):
        np.testing.assert_allclose(part.normals, N, atol=1e-7)
    else:
        assert part.normals is None


def test_binary_ply_through_toml_cli_and_load_scene(tmp_path, capfd):
    from photometria import load_scene
    from photometria.cli import main
    p = binary_ply(tmp_path / "t.ply", TETRA_V, TETRA_F, normals=TETRA_V - 0.25)
    (tmp_path / "s.toml").write_text('[camera]\nposition = [2, 2, 3]\nlook_at = [0, 0, 0]\n'
                                     '[render]\nwidth = 16\nheight = 12\n[[objects]]\nmesh = "t.ply"\n')
    assert len(load_scene(tmp_path / "s.toml").objects) == 1
    assert len(load_scene(p).objects) >= 1
    capfd.readouterr()
    assert main(["info", str(p)]) == 0
    assert main(["render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "o.png"), "-q"]) == 0
    assert main(["render", str(p), "-o", str(tmp_path / "p.png"), "-q", "--width", "16", "--height", "12"]) == 0
    assert capfd.readouterr().err == ""  # no traceback, and no chatter from trimesh


def test_stl_is_welded(tmp_path):
    text = "solid t\n"
    for tri in (((0, 0, 0), (1, 0, 0), (1, 1, 0)), ((0, 0, 0), (1, 1, 0), (0, 1, 0))):
        text += "facet normal 0 0 1\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in tri)
        text += "endloop\nendfacet\n"
    text += "endsolid t\n"
    (part,) = quiet_load(write(tmp_path, "t.stl", text))
    assert part.vertices.shape == (4, 3) and part.faces.shape == (2, 3) and part.normals is None
    np.testing.assert_allclose(face_normals(part.vertices, part.faces), [[0, 0, 1], [0, 0, 1]])


# ----------------------------------------------------------------------------- glTF / GLB

def gltf_doc(with_normals=True, mirror=False):
    """A quad (2 triangles) in z = 0 under a parent node translated by (1, 2, 3) and a child
    rotated 90° about Y and scaled by 2; a material with baseColorFactor (0.2, 0.4, 0.6)."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    nrm = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    idx = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint16)
    blob = pos.tobytes() + nrm.tobytes() + idx.tobytes()
    attributes = {"POSITION": 0}
    if with_normals:
        attributes["NORMAL"] = 1
    s = math.sin(math.pi / 4)
    child = {"mesh": 0, "rotation": [0, s, 0, s], "scale": [-2 if mirror else 2, 2, 2]}
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"translation": [1, 2, 3], "children": [1]}, child],
        "meshes": [{"name": "quad", "primitives": [{"attributes": attributes, "indices": 2, "material": 0}]}],
        "materials": [{"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0]},
                       "emissiveFactor": [0.5, 0.0, 0.0],
                       "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}],
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 96, "byteLength": 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                      {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    }
    return doc, blob


def write_gltf(tmp_path, name="q.gltf", **kw):
    doc, blob = gltf_doc(**kw)
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    return write(tmp_path, name, json.dumps(doc))


def write_glb(tmp_path, name="q.glb", **kw):
    doc, blob = gltf_doc(**kw)
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    blob += b"\x00" * (-len(blob) % 4)
    body = struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(blob), b"BIN\x00") + blob
    p = tmp_path / name
    p.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
    return p


@pytest.mark.parametrize("writer", [write_gltf, write_glb])
def test_gltf_node_transforms_normals_and_material(tmp_path, writer):
    (part,) = quiet_load(writer(tmp_path))
    # (x, y, 0) -> scale 2 -> Ry(90): (0, 2y, -2x) -> + (1, 2, 3)
    expected = np.array([[1, 2, 3], [1, 2, 1], [1, 4, 1], [1, 4, 3]], dtype=float)
    np.testing.assert_allclose(np.sort(part.vertices, axis=0), np.sort(expected, axis=0), atol=1e-6)
    np.testing.assert_allclose(part.normals, np.tile([1, 0, 0], (4, 1)), atol=1e-6)  # +Z turned to +X
    np.testing.assert_allclose(face_normals(part.vertices, part.faces), np.tile([1, 0, 0], (2, 1)), atol=1e-6)
    m = part.material
    assert m.model == "lambert"
    np.testing.assert_allclose(m.kd, [0.2, 0.4, 0.6], rtol=1e-6)  # the file's float factor, not 8-bit
    np.testing.assert_allclose(m.emission, [2.0, 0, 0])


def test_gltf_without_normals_and_mirrored_node(tmp_path):
    (part,) = quiet_load(write_gltf(tmp_path, with_normals=False, mirror=True))
    assert part.normals is None
    # The mirror (x -> -2x) reverses the winding; the loader turns the triangles back, so they
    # face where the quad's normal goes (inverse transpose: +Z stays +Z, then Ry(90) gives +X).
    np.testing.assert_allclose(face_normals(part.vertices, part.faces), np.tile([1, 0, 0], (2, 1)), atol=1e-6)
    assert part.vertices[:, 2].min() == pytest.approx(3.0)  # x -> -2x before the turn: z = 3 + 2x


# ----------------------------------------------------------------------------- shared assets

def test_asset_box_gltf():
    (part,) = quiet_load(asset("gltf/simple/Box/Box.gltf"))
    assert part.faces.shape == (12, 3) and part.normals is not None
    np.testing.assert_allclose(part.material.kd, [0.8, 0, 0], rtol=1e-6)
    # Its node matrix turns the box's +Z up to +Y; normals and winding still agree.
    fn = face_normals(part.vertices, part.faces)
    assert np.all(np.einsum("ij,ikj->ik", fn, part.normals[part.faces]) > 0.99)


def test_asset_cornell_boxes():
    parts = quiet_load(asset("scenes/cornell_box/mcguire/CornellBox-Original.obj"))
    by = {p.name: p for p in parts}
    assert sum(len(p.faces) for p in parts) == 36 and len(parts) == 8
    assert by["light"].material.emission == (17.0, 12.0, 4.0)
    assert by["leftWall"].material.kd == (0.63, 0.065, 0.05) and by["leftWall"].material.model == "blinn-phong"
    parts = quiet_load(asset("scenes/cornell_box/cornell_measured_mm/cornell_box.obj"))  # negative indices
    assert sum(len(p.faces) for p in parts) == 36


def test_asset_meshes():
    (s,) = quiet_load(asset("meshes/suzanne/suzanne.obj"))
    assert len(s.faces) == 968 and s.normals is not None
    (t,) = quiet_load(asset("meshes/teapot/teapot.obj"))
    assert len(t.faces) == 6320 and t.normals is None
    (b,) = quiet_load(asset("meshes/bunny/bun_zipper_res4.ply"))
    assert len(b.faces) == 948


def test_mtl_transparency_is_rendered_opaque_with_a_warning(tmp_path):
    from photometria.errors import PhotometriaWarning
    from photometria.io.meshes import parse_mtl
    mtl = tmp_path / "m.mtl"
    mtl.write_text("newmtl glass\nKd 0.2 0.3 0.4\nd 0.25\nnewmtl solid\nKd 1 1 1\nd 1\nTr 0\n")
    with pytest.warns(PhotometriaWarning, match=r"m\.mtl:3: material 'glass' is partly transparent"):
        mats = parse_mtl(mtl)
    assert mats["glass"].kd == (0.2, 0.3, 0.4) and mats["solid"].kd == (1.0, 1.0, 1.0)


def _binary_ply(tmp_path, name, item_type, items, comment=""):
    import struct
    head = (f"ply\nformat binary_little_endian 1.0\n{comment}element vertex 3\nproperty float x\n"
            f"property float y\nproperty float z\nelement face 1\nproperty list uchar {item_type} vertex_indices\n"
            "end_header\n").encode()
    body = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B", 3)
    body += struct.pack("<3f" if item_type == "float" else "<3i", *items)
    path = tmp_path / name
    path.write_bytes(head + body)
    return path


def test_binary_ply_float_indices_must_be_whole(tmp_path):
    from photometria.io.meshes import load_mesh
    bad = _binary_ply(tmp_path, "bad.ply", "float", (0, 1.5, float("nan")))
    with pytest.raises(PhotometriaError, match="not a whole number"):
        load_mesh(bad)
    good = load_mesh(_binary_ply(tmp_path, "good.ply", "float", (0, 1, 2)))
    assert good[0].faces.tolist() == [[0, 1, 2]]


def test_ply_end_header_inside_a_comment(tmp_path):
    from photometria.io.meshes import load_mesh
    parts = load_mesh(_binary_ply(tmp_path, "c.ply", "int", (0, 1, 2), comment="comment no end_header here\n"))
    assert parts[0].faces.tolist() == [[0, 1, 2]] and parts[0].vertices.shape == (3, 3)


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
@pytest.mark.parametrize("second", ["property float x", "property list uchar int x"])
def test_ply_property_named_twice_is_an_error(tmp_path, fmt, second):
    from photometria.io.meshes import load_mesh
    path = tmp_path / "twice.ply"
    path.write_bytes(f"ply\nformat {fmt} 1.0\nelement vertex 1\nproperty float x\n{second}\nproperty float z\n"
                     "end_header\n".encode() + b"\0" * 12)
    with pytest.raises(PhotometriaError, match="two properties named 'x'") as e:
        load_mesh(path)
    assert e.value.line == 5
