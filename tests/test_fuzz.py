"""Fuzzing the command line with bad input (docs/cli.md, docs/errors.md): whatever the scene or mesh file holds,
``photometria render`` either writes a finite image and exits 0, or writes nothing and exits 2
with one ``photometria: error: ...`` line last on stderr. Never an exception, never a hang.

Valid files are mutated with hypothesis: TOML scenes structurally (values replaced by other
types and by NaN, infinities, huge, tiny and negative numbers; keys dropped, added and renamed;
tables renamed) and as text (truncated, spliced); OBJ, ASCII PLY and STL meshes and glTF files by
token and by byte; binary PLY (both endians) and STL by value (floats, indices, polygon sizes,
counts), by byte, truncated, spliced, and through their header's text. Every case renders in-process at 16×12 into a PFM, so the radiance itself is checked for
NaN. Examples are few and small, so the file runs in well under a minute once numba's cache is
warm. A few hand-written cases at the end pin down what the fuzzing is meant to find.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import string
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import photometria as pm  # noqa: E402
from photometria import cli  # noqa: E402
from photometria.io.images import read_pfm  # noqa: E402

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

# PHOTOMETRIA_FUZZ_EXAMPLES=500 fuzzes longer (the default keeps the suite quick).
FUZZ = settings(max_examples=int(os.environ.get("PHOTOMETRIA_FUZZ_EXAMPLES", 80)), deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large])
SIZE = ["--width", "16", "--height", "12", "--quiet"]

# ----------------------------------------------------------------------------- the outcome check


def render_outcome(capsys, scene: Path, *extra) -> int:
    """Run ``photometria render SCENE -o OUT.pfm`` in-process and check docs/cli.md's contract."""
    out = scene.parent / "out.pfm"
    if out.exists():
        out.unlink()
    capsys.readouterr()
    code = cli.main(["render", str(scene), "-o", str(out), *SIZE, *extra])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    if code == 0:
        assert out.exists(), err
        rgb = read_pfm(out)
        assert rgb.shape == (12, 16, 3)
        assert np.all(np.isfinite(rgb)) and rgb.min() >= 0, "NaN, infinite or negative radiance in the output"
    else:
        assert code == 2, f"exit {code}: {err}"
        lines = err.strip().splitlines()
        assert lines and lines[-1].startswith("photometria: error: "), err
        assert re.match(r"^photometria: error: \S.*\(.*\)$", lines[-1]), lines[-1]
        assert not out.exists(), "a failed render left an output file"
        assert not list(scene.parent.glob("*.tmp*")), "a failed render left a temporary file"
    return code


# ----------------------------------------------------------------------------- TOML scenes

MESH_OBJ = """\
mtllib box.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
vn 0 0 1
vn 0 1 0
usemtl red
f 1//1 2//1 3//1
f 1//1 3//1 4//1
usemtl blue
f 1 2 6
f 1 6 5
"""
MESH_MTL = "newmtl red\nKd 0.8 0.1 0.1\nKs 0.2 0.2 0.2\nNs 30\nillum 2\nnewmtl blue\nKd 0.1 0.1 0.8\nillum 1\n"

BASE_SCENE = """\
[camera]
position = [0, 1.5, 4]
look_at = [0, 0.5, 0]
up = [0, 1, 0]
fov = 45

[render]
width = 32
height = 24
renderer = "raster"
shading = "phong"
reflection = "classic"
shadows = true
samples = 1
background = [0.05, 0.05, 0.1]
exposure = 0
tonemap = "clamp"

[ambient]
color = [1, 1, 1]
intensity = 0.1

[[lights]]
type = "point"
position = [2, 3, 2]
color = [1, 0.9, 0.8]
intensity = 20
falloff = "inverse-square"
range = 20

[[lights]]
type = "spot"
position = [-2, 3, 1]
direction = [1, -1.5, -0.5]
intensity = 30
outer_angle = 30
inner_angle = 20
exponent = 1

[[lights]]
type = "directional"
direction = [0.3, -1, -0.2]
intensity = 0.5

[[lights]]
type = "area"
shape = "rectangle"
center = [0, 2.5, 0]
u = [0.5, 0, 0]
v = [0, 0, 0.5]
intensity = 2

[materials.shiny]
model = "blinn-phong"
kd = [0.2, 0.3, 0.6]
ks = 0.4
p = 50

[materials.matte]
model = "lambert"
kd = 0.7

[materials.glow]
kd = 0.1
emission = [2, 1, 0.5]

[[objects]]
shape = "sphere"
radius = 0.5
segments = 12
translate = [0, 0.5, 0]
material = "shiny"

[[objects]]
shape = "plane"
size = 6
material = "matte"

[[objects]]
shape = "cube"
size = 0.5
rotate = [0, 30, 0]
translate = [1, 0.25, 0]
material = { model = "phong", kd = [0.6, 0.5, 0.1], ks = 0.3, p = 20 }
normals = "face"

[[objects]]
shape = "torus"
major_radius = 0.3
minor_radius = 0.1
segments = 8
translate = [-1, 0.3, 0]
material = "glow"

[[objects]]
mesh = "box.obj"
scale = 0.4
translate = [0, 0, 1]
shading = "gouraud"
"""
BASE = tomllib.loads(BASE_SCENE)

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def toml_value(v) -> str:
    """A TOML literal for v (strings as JSON strings, which TOML basic strings accept)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def to_toml(data: dict) -> str:
    """Top-level values first, then tables and arrays of tables (nested tables inline)."""
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in data.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{toml_key(k)}]")
            lines += [f"{toml_key(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for t in v:
                lines.append(f"[[{toml_key(k)}]]")
                lines += [f"{toml_key(kk)} = {toml_value(vv)}" for kk, vv in t.items()]
    return "\n".join(lines) + "\n"


def test_toml_writer_round_trips():
    assert tomllib.loads(to_toml(BASE)) == BASE


NASTY_FLOATS = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e16, 1e15, -1e15, 1e-300,
                                5e-324, -0.0, 0.0, -1.0, -1e-9, 1e-12, 0.5, 179.999, 180.0, 1e6])
NASTY_INTS = st.sampled_from([0, -1, 1, 2, 3, -(2 ** 63), 2 ** 63, 2 ** 64, 10 ** 16, 16385, 4097, 10 ** 400])
NAMES = st.sampled_from(["point", "spot", "directional", "area", "sphere", "cube", "plane", "torus", "cylinder",
                         "lambert", "phong", "blinn-phong", "shiny", "matte", "glow", "missing", "raster", "path",
                         "flat", "gouraud", "face", "vertex", "auto", "orthographic", "perspective", "polygon",
                         "disk", "rectangle", "none", "aces", "box.obj", "nothing.obj", "box.mtl", "", "Phong",
                         "\u00e9t\u00e9", "a\nb", "../box.obj"])
SCALARS = st.one_of(NASTY_FLOATS, NASTY_INTS, st.integers(-5, 40), st.floats(-1e3, 1e3), st.booleans(), NAMES,
                    st.text(string.printable, max_size=8))
VALUES = st.one_of(
    SCALARS,
    st.lists(st.one_of(NASTY_FLOATS, st.integers(-3, 3), st.floats(-10, 10)), min_size=0, max_size=4),
    st.lists(st.lists(st.floats(-2, 2), min_size=3, max_size=3), min_size=0, max_size=4),
    st.dictionaries(st.sampled_from(["kd", "ks", "p", "model", "x", "radius"]), SCALARS, max_size=3),
)
KEYS = st.one_of(st.sampled_from(["type", "shape", "mesh", "material", "radius", "segments", "size", "intensity",
                                  "color", "position", "direction", "fov", "width", "height", "kd", "ks", "p",
                                  "inner_angle", "outer_angle", "falloff", "range", "emission", "two_sided",
                                  "normals", "shading", "renderer", "spp", "max_depth", "samples", "u", "v",
                                  "normal", "vertices", "center", "scale", "rotate", "translate", "projection",
                                  "colour", "intesity", "wdith"]),
                 st.text(string.ascii_letters + "_-. ", min_size=1, max_size=6))


def _paths(node, prefix=()):
    """Every (path, value) in nested dicts and lists."""
    out = [(prefix, node)]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, prefix + (i,))
    return out


def _parent(data, path):
    for p in path[:-1]:
        data = data[p]
    return data


# Numbers a check must accept, at the edges of what is sensible, for values that reach the renderer.
EDGE_NUMBERS = st.one_of(st.sampled_from([0, 1, 2, 3, 0.0, 1e-12, 1e-9, 1e-6, 0.999999, 89.9, 90, 179.9, 1e3, 1e6]),
                         st.floats(-50, 50), st.integers(0, 12))


# Keys whose value multiplies a render's work (samples, bounces, tessellation).
COST_KEYS = {"samples", "spp", "area_samples", "max_depth", "segments"}


def _leaf(value) -> bool:
    return not isinstance(value, dict) and not (isinstance(value, list) and value and isinstance(value[0], dict))


def mutate(data: dict, draw, in_range: bool = False) -> dict:
    """One mutation of a copy of ``data``: mostly a leaf value replaced, else a key dropped, added
    or renamed. ``in_range`` replaces numbers by plausible edge values only (so that the scene
    mostly still loads and the renderers see them)."""
    data = json.loads(json.dumps(data))  # deep copy (the base has only JSON types)
    everything = [p for p, _ in _paths(data) if p]
    leaves = [p for p, v in _paths(data) if p and _leaf(v)]
    numeric = [p for p, v in _paths(data) if p and isinstance(v, (int, float)) and not isinstance(v, bool)]
    if in_range:
        path = draw(st.sampled_from(numeric))
        # A count that multiplies the work (1e6 samples per pixel) is valid but would make one
        # example render for minutes: counts get small edge values; their limits are tested in test_cli.
        cost = path[-1] in COST_KEYS
        _parent(data, path)[path[-1]] = draw(st.integers(0, 12) if cost else EDGE_NUMBERS)
        return data
    path = draw(st.sampled_from(leaves) if draw(st.integers(0, 4)) else st.sampled_from(everything))
    parent, last = _parent(data, path), path[-1]
    action = draw(st.sampled_from(["replace", "replace", "replace", "replace", "drop", "add", "rename"]))
    if action == "replace":
        parent[last] = draw(VALUES)
    elif action == "drop":
        del parent[last]
    elif action == "add":
        target = parent[last] if isinstance(parent[last], dict) else (parent if isinstance(parent, dict) else data)
        target[draw(KEYS)] = draw(VALUES)
    elif isinstance(parent, dict):  # rename a key or a table
        new = draw(KEYS | st.sampled_from(["light", "object", "material", "cameras", "Render", "ambiant"]))
        parent[new] = parent.pop(last)
    else:
        parent.reverse()
    return data


def write_scene_dir(root: Path, text: str) -> Path:
    (root / "box.obj").write_text(MESH_OBJ)
    (root / "box.mtl").write_text(MESH_MTL)
    scene = root / "scene.toml"
    scene.write_text(text)
    return scene


def test_base_scene_renders(capsys, tmp_path):
    assert render_outcome(capsys, write_scene_dir(tmp_path, BASE_SCENE)) == 0


@FUZZ
@given(st.data())
def test_fuzz_toml_structure(capsys, data):
    scene = json.loads(json.dumps(BASE))
    for _ in range(data.draw(st.integers(1, 3))):
        scene = mutate(scene, data.draw)
    try:
        text = to_toml(scene)
    except TypeError:
        return
    with tempfile.TemporaryDirectory() as d:
        render_outcome(capsys, write_scene_dir(Path(d), text))


@FUZZ
@given(st.data(), st.sampled_from(["raster", "path"]))
def test_fuzz_toml_numbers_in_range(capsys, data, renderer):
    """Edge values that pass the checks (zero sizes excepted): the renderers must cope."""
    scene = json.loads(json.dumps(BASE))
    for _ in range(data.draw(st.integers(1, 4))):
        scene = mutate(scene, data.draw, in_range=True)
    with tempfile.TemporaryDirectory() as d:
        render_outcome(capsys, write_scene_dir(Path(d), to_toml(scene)), "--renderer", renderer, "--spp", "2")


@FUZZ
@given(st.data())
def test_fuzz_toml_text(capsys, data):
    text = BASE_SCENE
    kind = data.draw(st.sampled_from(["truncate", "splice", "delete", "duplicate", "bytes"]))
    i = data.draw(st.integers(0, len(text)))
    if kind == "truncate":
        raw = text[:i].encode()
    elif kind == "splice":
        raw = (text[:i] + data.draw(st.text(string.printable + "[]{}=\"'#\u00e9", max_size=12)) + text[i:]).encode()
    elif kind == "delete":
        raw = (text[:i] + text[i + data.draw(st.integers(1, 40)):]).encode()
    elif kind == "duplicate":
        lines = text.splitlines(keepends=True)
        k = data.draw(st.integers(0, len(lines) - 1))
        raw = "".join(lines[:k + 1] + lines[k:]).encode()
    else:
        raw = text.encode()[:i] + data.draw(st.binary(min_size=1, max_size=16)) + text.encode()[i:]
    with tempfile.TemporaryDirectory() as d:
        scene = write_scene_dir(Path(d), "")
        scene.write_bytes(raw)
        render_outcome(capsys, scene)


# ----------------------------------------------------------------------------- meshes

PLY_TEXT = """\
ply
format ascii 1.0
element vertex 5
property float x
property float y
property float z
element face 3
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
0.5 0.5 1
4 0 1 2 3
3 0 1 4
3 1 2 4
"""
OBJ_TEXT = MESH_OBJ.replace("mtllib box.mtl\n", "mtllib box.mtl\nvt 0 0\n") + "f 2/1 3/1 6/1 5/1\no extra\nf -1 -2 -3\n"
TOKEN_SWAPS = st.sampled_from(["nan", "NaN", "inf", "-inf", "1e308", "1e16", "-1e16", "0", "-1", "-7", "999999",
                               "2147483648", "1.5", "", "x", "//", "1//", "/1/", "0x10", "1e", "\u00e9", "-0",
                               "3 4 5 6 7", "\\"])


def corrupt_text(text: str, data) -> bytes:
    tokens = re.split(r"(\s+)", text)
    words = [i for i, t in enumerate(tokens) if t and not t.isspace()]
    kind = data.draw(st.sampled_from(["token", "token", "token", "drop", "truncate", "garbage", "line"]))
    if kind in ("token", "drop"):
        for _ in range(data.draw(st.integers(1, 3))):
            i = data.draw(st.sampled_from(words))
            tokens[i] = data.draw(TOKEN_SWAPS) if kind == "token" else ""
        return "".join(tokens).encode()
    raw = text.encode()
    i = data.draw(st.integers(0, len(raw)))
    if kind == "truncate":
        return raw[:i]
    if kind == "garbage":
        return raw[:i] + data.draw(st.binary(min_size=1, max_size=32)) + raw[i:]
    lines = text.splitlines(keepends=True)
    k = data.draw(st.integers(0, len(lines) - 1))
    return "".join(lines[:k] + lines[k + 1:]).encode()  # a line removed


@FUZZ
@given(st.data())
def test_fuzz_obj(capsys, data):
    raw = corrupt_text(OBJ_TEXT, data)
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        (root / "box.mtl").write_bytes(corrupt_text(MESH_MTL, data) if data.draw(st.booleans()) else MESH_MTL.encode())
        mesh = root / "m.obj"
        mesh.write_bytes(raw)
        render_outcome(capsys, mesh)


@FUZZ
@given(st.data())
def test_fuzz_ply(capsys, data):
    with tempfile.TemporaryDirectory() as d:
        mesh = Path(d) / "m.ply"
        mesh.write_bytes(corrupt_text(PLY_TEXT, data))
        render_outcome(capsys, mesh, *(["--ground"] if data.draw(st.booleans()) else []))


# Binary PLY (both endians, quads and triangles) and STL (binary and ASCII): valid files first,
# then corrupted where a writer or a disk gets them wrong: a float or an index replaced, a byte
# flipped, the file cut short or spliced, the header's text (counts, types, format) changed.

PLY_V = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1)], dtype=np.float64)
PLY_POLYS = [(0, 3, 2, 1), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)]
FLOAT_SWAPS = st.sampled_from([math.nan, math.inf, -math.inf, 1e30, 3.4e38, -0.0, 1e-45, 1e16, -1e16, 0.5])
INT_SWAPS = st.sampled_from([-1, -2, 5, 6, 255, 2 ** 31 - 1, -(2 ** 31), 1_000_000, 0])


def binary_ply(endian: str, normals: bool):
    """(header text, body bytes, [(offset, numpy type) of each vertex float], [(offset, type) of
    each face index], [offset of each face's corner count])."""
    e = endian
    kind = "binary_little_endian" if e == "<" else "binary_big_endian"
    props = "".join(f"property float {c}\n" for c in ("x", "y", "z") + (("nx", "ny", "nz") if normals else ()))
    header = (f"ply\nformat {kind} 1.0\nelement vertex {len(PLY_V)}\n{props}element face {len(PLY_POLYS)}\n"
              "property list uchar int vertex_indices\nend_header\n")
    body, floats, ints, counts = b"", [], [], []
    for v in PLY_V:
        row = list(v) + ([0.0, 0.0, 1.0] if normals else [])
        for x in row:
            floats.append((len(body), e + "f4"))
            body += np.array([x], dtype=e + "f4").tobytes()
    for poly in PLY_POLYS:
        counts.append(len(body))
        body += bytes([len(poly)])
        for i in poly:
            ints.append((len(body), e + "i4"))
            body += np.array([i], dtype=e + "i4").tobytes()
    return header, body, floats, ints, counts


def binary_stl():
    """(bytes, [(offset, type) of every float]) of a binary STL of the PLY's triangles."""
    tris = [(p[0], p[k], p[k + 1]) for p in PLY_POLYS for k in range(1, len(p) - 1)]
    body, floats = b"\0" * 80 + np.array([len(tris)], dtype="<u4").tobytes(), []
    for t in tris:
        for x in [0.0, 0.0, 1.0] + [c for i in t for c in PLY_V[i]]:
            floats.append((len(body), "<f4"))
            body += np.array([x], dtype="<f4").tobytes()
        body += b"\0\0"
    return body, floats


def ascii_stl() -> str:
    tris = [(p[0], p[k], p[k + 1]) for p in PLY_POLYS for k in range(1, len(p) - 1)]
    out = "solid fuzz\n"
    for t in tris:
        out += " facet normal 0 0 1\n  outer loop\n" + "".join(
            f"   vertex {PLY_V[i][0]} {PLY_V[i][1]} {PLY_V[i][2]}\n" for i in t) + "  endloop\n endfacet\n"
    return out + "endsolid fuzz\n"


def corrupt_binary(raw: bytes, data, floats, ints=(), counts=()) -> bytes:
    raw = bytearray(raw)
    kind = data.draw(st.sampled_from(["float", "float", "int", "count", "byte", "truncate", "splice"]))
    if kind == "int" and not ints or kind == "count" and not counts:
        kind = "float"
    for _ in range(data.draw(st.integers(1, 3))):
        if kind == "float":
            at, t = data.draw(st.sampled_from(floats))
            raw[at:at + 4] = np.array([data.draw(FLOAT_SWAPS)], dtype=t).tobytes()
        elif kind == "int":
            at, t = data.draw(st.sampled_from(list(ints)))
            raw[at:at + 4] = np.array([data.draw(INT_SWAPS)], dtype=t).tobytes()
        elif kind == "count":
            raw[data.draw(st.sampled_from(list(counts)))] = data.draw(st.sampled_from([0, 1, 2, 3, 4, 5, 200, 255]))
        elif kind == "byte":
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    if kind == "truncate":
        return bytes(raw[:data.draw(st.integers(0, len(raw) - 1))])
    if kind == "splice":
        i = data.draw(st.integers(0, len(raw)))
        return bytes(raw[:i]) + data.draw(st.binary(min_size=1, max_size=24)) + bytes(raw[i:])
    return bytes(raw)


@pytest.mark.parametrize("endian", ["<", ">"])
@pytest.mark.parametrize("normals", [False, True])
def test_base_binary_ply_renders(capsys, tmp_path, endian, normals):
    header, body, *_ = binary_ply(endian, normals)
    (tmp_path / "m.ply").write_bytes(header.encode() + body)
    assert render_outcome(capsys, tmp_path / "m.ply") == 0


@FUZZ
@given(st.data(), st.sampled_from(["<", ">"]), st.booleans())
def test_fuzz_binary_ply(capsys, data, endian, normals):
    header, body, floats, ints, counts = binary_ply(endian, normals)
    base = len(header)
    if data.draw(st.integers(0, 3)) == 0:
        raw = corrupt_text(header, data) + body  # counts, types, the format line
    else:
        raw = corrupt_binary(header.encode() + body, data, [(o + base, t) for o, t in floats],
                             [(o + base, t) for o, t in ints], [o + base for o in counts])
    with tempfile.TemporaryDirectory() as d:
        mesh = Path(d) / "m.ply"
        mesh.write_bytes(raw)
        render_outcome(capsys, mesh)


def test_base_stl_renders(capsys, tmp_path):
    (tmp_path / "b.stl").write_bytes(binary_stl()[0])
    (tmp_path / "a.stl").write_text(ascii_stl())
    assert render_outcome(capsys, tmp_path / "b.stl") == 0
    assert render_outcome(capsys, tmp_path / "a.stl") == 0


@FUZZ
@given(st.data())
def test_fuzz_binary_stl(capsys, data):
    raw, floats = binary_stl()
    if data.draw(st.integers(0, 3)) == 0:  # the triangle count: 0, fewer, more, absurd
        raw = raw[:80] + np.array([data.draw(st.sampled_from([0, 1, 5, 9, 10, 2 ** 32 - 1]))], "<u4").tobytes() + raw[84:]
    raw = corrupt_binary(raw, data, floats)
    with tempfile.TemporaryDirectory() as d:
        mesh = Path(d) / "m.stl"
        mesh.write_bytes(raw)
        render_outcome(capsys, mesh)


@FUZZ
@given(st.data())
def test_fuzz_ascii_stl(capsys, data):
    with tempfile.TemporaryDirectory() as d:
        mesh = Path(d) / "m.stl"
        mesh.write_bytes(corrupt_text(ascii_stl(), data))
        render_outcome(capsys, mesh)


def test_binary_garbage_meshes(capsys, tmp_path):
    rng = np.random.default_rng(7)
    for ext in (".obj", ".ply", ".stl", ".gltf", ".glb"):
        for n in (0, 1, 80, 84, 300):
            p = tmp_path / f"g{n}{ext}"
            p.write_bytes(rng.integers(0, 256, n, dtype=np.uint8).tobytes())
            assert render_outcome(capsys, p) == 2
    # a binary PLY header with garbage after it, and a binary STL claiming more triangles than it has
    p = tmp_path / "b.ply"
    p.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                  b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" + b"\xff" * 20)
    assert render_outcome(capsys, p) == 2
    p = tmp_path / "b.stl"
    p.write_bytes(b"\x00" * 80 + (1000).to_bytes(4, "little") + b"\x00" * 100)
    assert render_outcome(capsys, p) == 2


# ----------------------------------------------------------------------------- glTF

def _gltf_doc():
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    idx = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint16)
    blob = pos.tobytes() + idx.tobytes()
    return {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [{"mesh": 0, "rotation": [0, 0.3826834, 0, 0.9238795]},
                  {"camera": 0, "translation": [0.5, 0.5, 3]},
                  {"translation": [1, 2, 2], "extensions": {"KHR_lights_punctual": {"light": 0}},
                   "children": [3]},
                  {"rotation": [-0.7071068, 0, 0, 0.7071068], "extensions": {"KHR_lights_punctual": {"light": 1}}}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.3, "znear": 0.1}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.2, 1], "metallicFactor": 0.1,
                                                "roughnessFactor": 0.5}, "emissiveFactor": [0, 0, 0]}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "intensity": 10, "color": [1, 1, 1], "range": 9},
            {"type": "spot", "intensity": 10, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}]}},
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    }


GLTF_BASE = _gltf_doc()


def test_base_gltf_renders(capsys, tmp_path):
    p = tmp_path / "s.gltf"
    p.write_text(json.dumps(GLTF_BASE))
    assert render_outcome(capsys, p) == 0


@FUZZ
@given(st.data())
def test_fuzz_gltf(capsys, data):
    doc, in_range = GLTF_BASE, data.draw(st.booleans())
    for _ in range(data.draw(st.integers(1, 3))):
        doc = mutate(doc, data.draw, in_range=in_range)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "s.gltf"
        try:
            text = json.dumps(doc)
        except (TypeError, ValueError):
            return
        if data.draw(st.integers(0, 4)) == 0:
            text = text[:data.draw(st.integers(0, len(text)))]
        p.write_text(text)
        render_outcome(capsys, p)


# ----------------------------------------------------------------------------- what the fuzzing is for

CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_F = [(1, 4, 3, 2), (5, 6, 7, 8), (1, 2, 6, 5), (2, 3, 7, 6), (3, 4, 8, 7), (4, 1, 5, 8)]  # outward, CCW


def cube_obj(flip=()):
    text = "".join(f"v {x - 0.5} {y - 0.5} {z - 0.5}\n" for x, y, z in CUBE_V)
    for i, f in enumerate(CUBE_F):
        text += "f " + " ".join(map(str, f[::-1] if i in flip else f)) + "\n"
    return text


def test_degenerate_triangles_are_dropped_with_a_warning(capsys, tmp_path):
    p = tmp_path / "d.obj"
    p.write_text(cube_obj() + "f 1 1 2\nf 1 2 1\nf 1 2 2\n" + "v 1.5 -0.5 -0.5\nf 1 2 9\n")  # repeated index; collinear
    capsys.readouterr()
    assert cli.main(["render", str(p), "-o", str(tmp_path / "d.pfm"), *SIZE]) == 0
    err = capsys.readouterr().err
    assert re.search(r"^photometria: warning: .*d\.obj: dropped 4 degenerate triangles$", err, re.M), err
    assert np.all(np.isfinite(read_pfm(tmp_path / "d.pfm")))


def test_nan_vertex_is_rejected_naming_file_and_element(capsys, tmp_path):
    p = tmp_path / "nan.obj"
    p.write_text(cube_obj().replace("v 0.5 0.5 -0.5", "v 0.5 nan -0.5"))
    capsys.readouterr()
    assert cli.main(["render", str(p), "-o", str(tmp_path / "n.pfm"), *SIZE]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith(f"photometria: error: {p}:3: ") and "vertex 3 is NaN" in last, last
    ply = tmp_path / "nan.ply"
    ply.write_text(PLY_TEXT.replace("1 1 0\n", "1 NaN 0\n"))
    assert cli.main(["render", str(ply), "-o", str(tmp_path / "n.pfm"), *SIZE]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith(f"photometria: error: {ply}: ") and "vertex 2 is NaN" in last, last
    assert not (tmp_path / "n.pfm").exists()


def test_inconsistent_winding_is_tolerated(capsys, tmp_path):
    good, mixed = tmp_path / "good.obj", tmp_path / "mixed.obj"
    good.write_text(cube_obj())
    mixed.write_text(cube_obj(flip=(0, 2, 5)))
    for normals in ("auto", "face"):
        assert render_outcome(capsys, mixed, "--normals", normals) == 0
    # Surfaces are shaded two-sided (docs/conventions.md): with face normals a flipped face looks the same.
    images = []
    for p in (good, mixed):
        out = tmp_path / f"{p.stem}.pfm"
        assert cli.main(["render", str(p), "-o", str(out), *SIZE, "--normals", "face"]) == 0
        images.append(read_pfm(out))
    np.testing.assert_allclose(images[0], images[1], atol=1e-5)


@pytest.mark.parametrize("shading, samples, aovs", [("phong", 1, ()), ("phong", 4, ()), ("phong", 1, ("diffuse",)),
                                                  ("flat", 1, ()), ("gouraud", 4, ("diffuse",))])
def test_radiance_beyond_float32_saturates_in_every_raster_path(shading, samples, aovs):
    # Phong rows (one sample, several, with an AOV), point rows (flat), the general resolve (an
    # AOV): each writes rgb itself, and each must write the largest float32 for an overflow.
    big = pm.Material(kd=(1e15, 1e15, 1e15), ks=(0.0, 0.0, 0.0))
    scene = pm.Scene(camera=pm.Camera(position=(0.0, 0.0, 3.0), look_at=(0.0, 0.0, 0.0)),
                     lights=(pm.PointLight(position=(1.0, 1.0, 2.0), color=(1e15, 1e15, 1e15), intensity=1e15),),
                     materials={"m": big}, objects=(pm.Object(shape="sphere", material="m"),),
                     render=pm.RenderSettings(width=16, height=12, shading=shading, samples=samples, shadows=False))
    rgb = pm.render(scene, aovs=aovs).rgb
    top = np.finfo(np.float32).max
    assert np.all(np.isfinite(rgb))
    assert rgb.max() == top
    assert rgb.min() == 0.0  # the black background, untouched


def test_radiance_products_within_the_limits_stay_finite(capsys, tmp_path):
    scene = tmp_path / "big.toml"
    scene.write_text('''
[camera]
position = [0, 1.5, 4]
look_at = [0, 0.5, 0]
[[lights]]
type = "point"
position = [2, 3, 2]
color = 1e15
intensity = 1e15
[materials.m]
kd = 1e15
[[objects]]
shape = "sphere"
segments = 8
material = "m"
''')
    render_outcome(capsys, scene)
