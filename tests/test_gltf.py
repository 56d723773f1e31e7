"""glTF 2.0 scenes (docs/conventions.md, docs/lights/point.md, docs/scene-format.md, docs/errors.md): nodes, cameras, KHR_lights_punctual lights with their
units, materials, geometry, the .glb container and bad input.

Files are written here, in tmp_path (JSON with base64 data-URI buffers); the Khronos validator's
KHR_lights_punctual test files are read from the shared assets (tests/assets.py), never copied.
"""

from __future__ import annotations

import base64
import json
import math
import re
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import photometria as pm
from photometria import PhotometriaError, PhotometriaWarning, cli
from photometria.geometry.build import build_object
from photometria.io.bare_mesh import auto_camera, mesh_scene
from photometria.io.gltf import read_gltf
from photometria.io.gltf_scene import gltf_lights, image_size
from photometria.io.gltf_scene import load_gltf_scene
from photometria.io.meshes import load_mesh

from assets import asset
from error_shape import ERROR_LINE

VALIDATOR = "gltf/lights_punctual/validator"
S = math.sqrt(0.5)
DOWN = [-S, 0.0, 0.0, S]  # rotation −90° about X: the node's −Z turns to −Y (looking/pointing down)



# ----------------------------------------------------------------------------- writing glTF files

class Gltf:
    """A small glTF document under construction, its binary data in one buffer."""

    def __init__(self):
        self.doc = {"asset": {"version": "2.0"}}
        self.blob = bytearray()

    def _list(self, name):
        return self.doc.setdefault(name, [])

    def accessor(self, data, ctype=5126, kind="VEC3", normalized=False):
        dtype = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32,
                 5126: np.float32}[ctype]
        arr = np.asarray(data, dtype=dtype)
        self.blob += b"\x00" * (-len(self.blob) % 4)
        views = self._list("bufferViews")
        views.append({"buffer": 0, "byteOffset": len(self.blob), "byteLength": arr.nbytes})
        self.blob += arr.tobytes()
        count = arr.shape[0] if kind != "SCALAR" else arr.size
        acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": int(count), "type": kind}
        if normalized:
            acc["normalized"] = True
        if kind == "VEC3" and ctype == 5126:
            acc["min"] = arr.min(axis=0).tolist()
            acc["max"] = arr.max(axis=0).tolist()
        self._list("accessors").append(acc)
        return len(self._list("accessors")) - 1

    def mesh(self, positions, indices=None, normals=None, material=None, mode=None, name=None):
        attributes = {"POSITION": self.accessor(positions)}
        if normals is not None:
            attributes["NORMAL"] = self.accessor(normals)
        prim = {"attributes": attributes}
        if indices is not None:
            prim["indices"] = self.accessor(np.asarray(indices).reshape(-1), ctype=5123, kind="SCALAR")
        if material is not None:
            prim["material"] = material
        if mode is not None:
            prim["mode"] = mode
        mesh = {"primitives": [prim]}
        if name:
            mesh["name"] = name
        self._list("meshes").append(mesh)
        return len(self._list("meshes")) - 1

    def material(self, **fields):
        self._list("materials").append(fields)
        return len(self._list("materials")) - 1

    def node(self, **fields):
        self._list("nodes").append(fields)
        return len(self._list("nodes")) - 1

    def camera(self, **fields):
        self._list("cameras").append(fields)
        return len(self._list("cameras")) - 1

    def light(self, **fields):
        ext = self.doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})
        ext["lights"].append(fields)
        self.doc["extensionsUsed"] = ["KHR_lights_punctual"]
        return len(ext["lights"]) - 1

    def light_node(self, light, **fields):
        return self.node(extensions={"KHR_lights_punctual": {"light": light}}, **fields)

    def scene(self, *roots):
        self.doc["scene"] = 0
        self.doc["scenes"] = [{"nodes": list(roots)}]

    def finish(self):
        doc = json.loads(json.dumps(self.doc))
        if self.blob:
            doc["buffers"] = [{"byteLength": len(self.blob)}]
        return doc, bytes(self.blob)

    def write(self, path):
        doc, blob = self.finish()
        if blob:
            doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        Path(path).write_text(json.dumps(doc))
        return Path(path)

    def write_glb(self, path):
        doc, blob = self.finish()
        return write_glb(path, doc, blob)


def write_glb(path, doc, blob=b""):
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    body = struct.pack("<I4s", len(js), b"JSON") + js
    if blob:
        blob = blob + b"\x00" * (-len(blob) % 4)
        body += struct.pack("<I4s", len(blob), b"BIN\x00") + blob
    Path(path).write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
    return Path(path)


QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)  # in z = 0, facing +Z
QUAD_IDX = [0, 1, 2, 0, 2, 3]


def plane_gltf(size=2.0, base=0.5):
    """A square of side ``size`` in y = 0 facing +Y, a lambert material of base colour ``base``."""
    g = Gltf()
    h = size / 2
    pos = [[-h, 0, h], [h, 0, h], [h, 0, -h], [-h, 0, -h]]
    mat = g.material(name="floor", pbrMetallicRoughness={"baseColorFactor": [base, base, base, 1]})
    mesh = g.mesh(pos, QUAD_IDX, normals=[[0, 1, 0]] * 4, material=mat)
    return g, g.node(mesh=mesh, name="floor")


def quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a good file loads without a warning
        return fn(*args, **kw)


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    return code, capsys.readouterr().err


# ----------------------------------------------------------------------------- the Khronos validator files

def test_validator_light_valid():
    path = asset(f"{VALIDATOR}/light_valid.gltf")
    (spot,) = quiet(gltf_lights, path)
    assert isinstance(spot, pm.SpotLight)
    assert spot.color == (0.75, 0.3, 1.0) and spot.intensity == 2.45 and spot.range == 10
    assert spot.inner_angle == pytest.approx(math.degrees(0.2)) and spot.outer_angle == pytest.approx(math.degrees(1.0))
    assert spot.position == (0, 0, 0) and spot.direction == (0, 0, -1) and spot.falloff == "inverse-square"
    # No node places it, so the scene has no light (and nothing to light: a background).
    with pytest.warns(PhotometriaWarning, match="not placed by any node"):
        scene = load_gltf_scene(path)
    assert scene.lights == () and scene.objects == ()


def test_validator_node_valid():
    scene = quiet(load_gltf_scene, asset(f"{VALIDATOR}/node_valid.gltf"))
    assert scene.lights == (pm.PointLight(position=(0, 0, 0), color=(1, 1, 1), intensity=1.0),)
    assert scene.lights[0].range is None


@pytest.mark.parametrize("name, fragments", [
    ("light_spot_invalid_angles.gltf", ["/extensions/KHR_lights_punctual/lights/0/spot",
                                        "innerConeAngle 0.2 exceeds outerConeAngle 0.1"]),
    ("light_spot_light_without_spot_object.gltf", ["/extensions/KHR_lights_punctual/lights/0", 'without a "spot"']),
    ("light_unknown_type.gltf", ['type = "spherical" is not a light type', '"point"']),
    ("node_unresolved_light_no_root_ext.gltf", ["/nodes/0/extensions/KHR_lights_punctual", "no /extensions/KHR_lights_punctual/lights"]),
])
def test_validator_invalid_files(capsys, tmp_path, name, fragments):
    path = asset(f"{VALIDATOR}/{name}")
    with pytest.raises(PhotometriaError) as e:
        load_gltf_scene(path)
    assert e.value.file == str(path)
    for f in fragments:
        assert f in str(e.value)
    code, err = run_cli(capsys, "render", str(path), "-o", str(tmp_path / "x.png"), "--quiet")
    last = err.strip().splitlines()[-1]
    assert code == 2 and ERROR_LINE.match(last) and name in last
    assert not (tmp_path / "x.png").exists()


def test_validator_directional_with_range_warns():
    path = asset(f"{VALIDATOR}/light_directional_light_with_range.gltf")
    (light,) = quiet(gltf_lights, path)  # the definitions alone: no error, nothing to warn about
    assert isinstance(light, pm.DirectionalLight) and light.intensity == 1
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_gltf_scene(path)
    said = [str(w.message) for w in caught]
    assert any("directional light has no range; range ignored" in m for m in said), said


# ----------------------------------------------------------------------------- nodes and geometry

def test_node_hierarchy_trs_and_matrix(tmp_path):
    g = Gltf()
    mesh = g.mesh(QUAD, QUAD_IDX, normals=[[0, 0, 1]] * 4)
    # child: rotate 90° about Y, scale 2; parent: translate (1, 2, 3); a sibling placed by a matrix
    child = g.node(mesh=mesh, rotation=[0, S, 0, S], scale=[2, 2, 2])
    M = np.eye(4)
    M[:3, 3] = (0, 0, -5)
    M[:3, :3] = np.diag([1, 3, 1])
    sibling = g.node(mesh=mesh, matrix=M.T.reshape(-1).tolist())  # column-major
    parent = g.node(translation=[1, 2, 3], children=[child, sibling])
    g.scene(parent)
    path = g.write(tmp_path / "h.gltf")
    a, b = quiet(load_mesh, path)
    # (x, y, 0) -> scale 2 -> Ry(90°): (0, 2y, -2x) -> + (1, 2, 3)
    np.testing.assert_allclose(a.vertices, [[1, 2, 3], [1, 2, 1], [1, 4, 1], [1, 4, 3]], atol=1e-12)
    np.testing.assert_allclose(a.normals, np.tile([1, 0, 0], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(b.vertices, QUAD * [1, 3, 1] + [1, 2, -2], atol=1e-12)
    scene = quiet(load_gltf_scene, path)
    assert len(scene.objects) == 2 and all(o.normals == "auto" for o in scene.objects)


def test_mirrored_node_keeps_triangles_facing_their_normals(tmp_path):
    g = Gltf()
    g.scene(g.node(mesh=g.mesh(QUAD, QUAD_IDX, normals=[[0, 0, 1]] * 4), scale=[1, 1, -1]))
    (part,) = quiet(load_mesh, g.write(tmp_path / "m.gltf"))
    a, b, c = part.vertices[part.faces[0]]
    n = np.cross(b - a, c - a)
    assert n[2] < 0 and np.allclose(part.normals, [0, 0, -1])


def test_file_without_scenes_shows_its_root_nodes(tmp_path):
    g = Gltf()
    mesh = g.mesh(QUAD, QUAD_IDX)
    g.node(mesh=mesh, translation=[5, 0, 0])
    g.node(children=[0])  # node 1 is the only root
    (part,) = quiet(load_mesh, g.write(tmp_path / "ns.gltf"))
    assert part.vertices[:, 0].min() == 5


def test_camera_nodes_with_meshes_keep_their_geometry(tmp_path):
    # trimesh dropped a mesh on a camera node and failed on meshes below one
    g = Gltf()
    mesh = g.mesh(QUAD, QUAD_IDX)
    cam = g.camera(type="perspective", perspective={"yfov": 0.8, "znear": 0.1})
    below = g.node(mesh=mesh, translation=[0, 0, -10])
    g.scene(g.node(camera=cam, mesh=mesh, children=[below], translation=[0, 0, 5]))
    path = g.write(tmp_path / "c.gltf")
    parts = quiet(load_mesh, path)
    assert sorted(p.vertices[0, 2] for p in parts) == [-5, 5]
    scene = quiet(load_gltf_scene, path)
    assert scene.camera.position == (0, 0, 5) and len(scene.objects) == 2


def test_strips_fans_and_unindexed_triangles(tmp_path):
    g = Gltf()
    strip = g.mesh([[0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0]], mode=5)
    fan = g.mesh(QUAD, mode=6)
    soup = g.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    g.scene(g.node(mesh=strip), g.node(mesh=fan), g.node(mesh=soup))
    a, b, c = quiet(load_mesh, g.write(tmp_path / "s.gltf"))
    for part in (a, b, c):
        v = part.vertices[part.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        assert np.all(n[:, 2] < 0) if part is a else np.all(n[:, 2] > 0)
    assert len(a.faces) == 2 and len(b.faces) == 2 and len(c.faces) == 1


def test_quantized_sparse_and_strided_accessors(tmp_path):
    g = Gltf()
    # positions as normalized unsigned shorts (KHR_mesh_quantization), normals from a sparse accessor
    pos = g.accessor((QUAD * 65535).astype(np.uint16), ctype=5123, normalized=True)
    idx = g.accessor(np.array(QUAD_IDX, dtype=np.uint8), ctype=5121, kind="SCALAR")
    sp_i = g.accessor(np.array([0, 1, 2, 3], dtype=np.uint8), ctype=5121, kind="SCALAR")
    sp_v = g.accessor(np.tile([0, 0, 1], (4, 1)), ctype=5126)
    g._list("accessors").append({"componentType": 5126, "count": 4, "type": "VEC3",
                                 "sparse": {"count": 4, "indices": {"bufferView": g.doc["accessors"][sp_i]["bufferView"], "componentType": 5121},
                                            "values": {"bufferView": g.doc["accessors"][sp_v]["bufferView"]}}})
    nrm = len(g.doc["accessors"]) - 1
    g._list("meshes").append({"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx}]})
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    g.scene(g.node(mesh=0))
    (part,) = quiet(load_mesh, g.write(tmp_path / "q.gltf"))
    np.testing.assert_allclose(part.vertices, QUAD)
    np.testing.assert_allclose(part.normals, np.tile([0, 0, 1], (4, 1)))


@pytest.mark.parametrize("glb", [False, True])
def test_gltf_and_glb_agree(tmp_path, glb):
    g, floor = plane_gltf()
    g.scene(floor)
    path = g.write_glb(tmp_path / "p.glb") if glb else g.write(tmp_path / "p.gltf")
    doc = read_gltf(path)
    assert (doc.bin is not None) == glb
    (part,) = quiet(load_mesh, path)
    assert part.vertices.shape == (4, 3) and part.material.kd == (0.5, 0.5, 0.5)


def test_zero_scale_nodes_are_hidden(tmp_path):
    g = Gltf()
    mesh = g.mesh(QUAD, QUAD_IDX)
    g.scene(g.node(mesh=mesh), g.node(mesh=mesh, scale=[0, 0, 0]))
    with pytest.warns(PhotometriaWarning, match="zero scale"):
        parts = load_mesh(g.write(tmp_path / "z.gltf"))
    assert len(parts) == 1


# ----------------------------------------------------------------------------- cameras

def test_perspective_camera_and_image_size(tmp_path):
    g, floor = plane_gltf()
    cam = g.camera(type="perspective", perspective={"yfov": 0.6, "aspectRatio": 2.0, "znear": 0.1})
    # a camera 4 m up the +Z axis, turned 90° about Y: it looks along −X with +Y up
    g.scene(floor, g.node(camera=cam, translation=[0, 1, 4], rotation=[0, S, 0, S]))
    path = g.write(tmp_path / "cam.gltf")
    scene = quiet(load_gltf_scene, path)
    c = scene.camera
    assert c.projection == "perspective" and c.fov == pytest.approx(math.degrees(0.6))
    f, r, u = c.basis()
    np.testing.assert_allclose(c.position, [0, 1, 4])
    np.testing.assert_allclose(f, [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(u, [0, 1, 0], atol=1e-12)
    assert (scene.render.width, scene.render.height) == (640, 320)  # from aspectRatio
    s2 = load_gltf_scene(path, width=100, height=100)  # the flags override the aspect ratio...
    assert (s2.render.width, s2.render.height) == (100, 100) and s2.camera.fov == c.fov  # ...keeping yfov
    assert (load_gltf_scene(path, width=300).render.height, load_gltf_scene(path, height=50).render.width) == (150, 100)


def test_image_size_rules():
    assert image_size(None, None, None) == (640, 480)
    assert image_size(None, None, 1.0) == (640, 640)
    assert image_size(200, None, None) == (200, 480)
    assert image_size(None, 10, 1e-9) == (1, 10)


def test_orthographic_camera(tmp_path):
    g, floor = plane_gltf()
    cam = g.camera(type="orthographic", orthographic={"xmag": 3.0, "ymag": 1.5, "znear": 0.1, "zfar": 100})
    g.scene(floor, g.node(camera=cam, translation=[0, 5, 0], rotation=DOWN))
    scene = quiet(load_gltf_scene, g.write(tmp_path / "ortho.gltf"))
    c = scene.camera
    assert c.projection == "orthographic" and c.height == 3.0
    assert (scene.render.width, scene.render.height) == (640, 320)
    f, _, u = c.basis()
    np.testing.assert_allclose(f, [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(u, [0, 0, -1], atol=1e-12)


def test_first_camera_in_node_order(tmp_path):
    g = Gltf()
    wide = g.camera(type="perspective", perspective={"yfov": 1.2, "znear": 0.1})
    narrow = g.camera(type="perspective", perspective={"yfov": 0.3, "znear": 0.1})
    a = g.node(camera=narrow, translation=[0, 0, 9])   # node 0: first in node order
    b = g.node(camera=wide, translation=[0, 0, 3])     # node 1, but first in the scene's list
    g.scene(b, a)
    with pytest.warns(PhotometriaWarning, match="2 camera nodes; using the first, node 0"):
        scene = load_gltf_scene(g.write(tmp_path / "two.gltf"))
    assert scene.camera.fov == pytest.approx(math.degrees(0.3)) and scene.camera.position == (0, 0, 9)


def test_no_camera_and_no_lights_take_the_bare_mesh_defaults(tmp_path):
    g, floor = plane_gltf()
    g.scene(floor)
    path = g.write(tmp_path / "bare.gltf")
    scene = quiet(load_gltf_scene, path, width=320, height=240)
    rig = mesh_scene(path, width=320, height=240)
    assert scene.lights == rig.lights and scene.ambient == rig.ambient
    assert scene.camera == auto_camera(np.zeros(3), math.sqrt(2), 320, 240)
    with_ground = quiet(load_gltf_scene, path, ground=True)
    assert len(with_ground.objects) == 2 and with_ground.objects[1].shape == "plane"


# ----------------------------------------------------------------------------- lights

def test_lights_placed_by_their_nodes(tmp_path):
    g = Gltf()
    point = g.light(type="point", color=[1, 0.5, 0.25], intensity=40, range=7.5)
    spot = g.light(type="spot", intensity=12, spot={"outerConeAngle": 0.5})
    spot_default = g.light(type="spot", spot={})
    sun = g.light(type="directional", intensity=3)
    rig = g.node(translation=[0, 10, 0], children=[
        g.light_node(point, translation=[1, 0, 0]),
        g.light_node(spot, translation=[0, -2, 0], rotation=DOWN),
        g.light_node(spot_default),
        g.light_node(sun, rotation=[0, S, 0, S]),   # −Z turned 90° about Y: travels along −X
    ])
    g.scene(rig)
    p, s, s0, d = quiet(load_gltf_scene, g.write(tmp_path / "lights.gltf")).lights
    assert p == pm.PointLight(position=(1, 10, 0), color=(1, 0.5, 0.25), intensity=40, range=7.5)
    assert s.position == (0, 8, 0) and np.allclose(s.direction, [0, -1, 0])
    assert s.intensity == 12 and s.inner_angle == 0 and s.outer_angle == pytest.approx(math.degrees(0.5))
    assert s0.inner_angle == 0 and s0.outer_angle == pytest.approx(45) and s0.direction == (0, 0, -1)
    assert isinstance(d, pm.DirectionalLight) and np.allclose(d.direction, [-1, 0, 0]) and d.intensity == 3


def test_light_units_end_to_end(tmp_path):
    """A lambert floor (kd = 0.5) under a point light of 40 cd 2 m above with range 4, a spot of
    40 cd at the same place pointing down and a 3 lx sun straight down, seen straight down by a
    tiny orthographic camera: L = kd/π · (40/2²·(1 − (2/4)⁴) + 40/2² + 3) (docs/lights/point.md, docs/models/lambert.md)."""
    g, floor = plane_gltf(base=0.5)
    point = g.light(type="point", intensity=40, range=4)
    spot = g.light(type="spot", intensity=40, spot={"innerConeAngle": 0.1, "outerConeAngle": 0.3})
    sun = g.light(type="directional", intensity=3)
    cam = g.camera(type="orthographic", orthographic={"xmag": 0.005, "ymag": 0.005, "znear": 0.1})
    g.scene(floor, g.light_node(point, translation=[0, 2, 0]), g.light_node(spot, translation=[0, 2, 0], rotation=DOWN),
            g.light_node(sun, rotation=DOWN), g.node(camera=cam, translation=[0, 5, 0], rotation=DOWN))
    scene = quiet(load_gltf_scene, g.write(tmp_path / "units.gltf"))
    assert scene.ambient is None
    image = pm.render(scene, width=9, height=9)
    expected = 0.5 / math.pi * (10 * (1 - (2 / 4) ** 4) + 10 + 3)
    np.testing.assert_allclose(image.rgb, expected, rtol=1e-4)


def test_lights_without_geometry_render_the_background(capsys, tmp_path):
    g = Gltf()
    g.scene(g.light_node(g.light(type="point")))
    path = g.write(tmp_path / "only_lights.gltf")
    out = tmp_path / "bg.pfm"
    code, err = run_cli(capsys, "render", str(path), "-o", str(out), "--width", "8", "--height", "6", "--quiet")
    assert code == 0, err
    from photometria.io.images import read_pfm
    assert np.all(read_pfm(out) == 0)


def test_bad_light_values(tmp_path):
    for light, fragment in [({"type": "point", "intensity": -1}, "intensity = -1 is out of range"),
                            ({"type": "point", "color": [1, 2]}, "color = [1, 2] is not 3 numbers"),
                            ({"type": "spot", "spot": {"outerConeAngle": 2.0}}, "outerConeAngle = 2.0 is out of range"),
                            ({"type": "point", "range": 0}, "range = 0 is out of range"),
                            ({"type": "pointy"}, 'did you mean "point"')]:
        g = Gltf()
        g.light(**light)
        with pytest.raises(PhotometriaError, match=re.escape(fragment)):
            load_gltf_scene(g.write(tmp_path / "bad.gltf"))


# ----------------------------------------------------------------------------- materials

def test_material_mapping(tmp_path):
    g = Gltf()
    plain = g.material(name="plain", pbrMetallicRoughness={"baseColorFactor": [0.2, 0.4, 0.6, 1]})
    plastic = g.material(name="plastic", pbrMetallicRoughness={"baseColorFactor": [0.2, 0.4, 0.6, 1],
                                                               "metallicFactor": 0.0, "roughnessFactor": 0.5})
    gold = g.material(name="gold", pbrMetallicRoughness={"baseColorFactor": [1.0, 0.8, 0.3, 1], "roughnessFactor": 0.0})
    lamp = g.material(name="lamp", emissiveFactor=[1, 0.5, 0], doubleSided=True,
                      extensions={"KHR_materials_emissive_strength": {"emissiveStrength": 10}})
    g.doc["extensionsUsed"] = ["KHR_materials_emissive_strength"]
    meshes = [g.mesh(QUAD, QUAD_IDX, material=m) for m in (plain, plastic, gold, lamp)] + [g.mesh(QUAD, QUAD_IDX)]
    g.scene(*[g.node(mesh=m) for m in meshes])
    a, b, c, d, e = (p.material for p in quiet(load_mesh, g.write(tmp_path / "m.gltf")))
    assert a == pm.Material(model="lambert", kd=(0.2, 0.4, 0.6), name="plain")
    assert b.model == "blinn-phong" and b.kd == pytest.approx((0.2, 0.4, 0.6)) and b.ks == pytest.approx((0.04,) * 3)
    assert b.p == pytest.approx(2 / 0.5 ** 4 - 2) and b.ka == pytest.approx((0.24, 0.44, 0.64))
    assert c.kd == (0, 0, 0) and c.ks == pytest.approx((1.0, 0.8, 0.3)) and c.p == 1e4  # metallic 1 by default
    assert d.emission == (10, 5, 0) and d.two_sided and d.model == "lambert" and d.kd == (1, 1, 1)
    assert e is None  # no material: photometria's default


def test_missing_normals_mean_flat_shading(tmp_path):
    g = Gltf()
    g.scene(g.node(mesh=g.mesh(QUAD, QUAD_IDX)))
    scene = quiet(load_gltf_scene, g.write(tmp_path / "flat.gltf"))
    assert scene.objects[0].normals == "face" and scene.objects[0].vertex_normals is None


def test_textures_are_ignored_with_a_warning(tmp_path):
    g, floor = plane_gltf()
    g.doc["materials"][0]["normalTexture"] = {"index": 0}
    g.scene(floor)
    with pytest.warns(PhotometriaWarning, match="textures are ignored"):
        load_mesh(g.write(tmp_path / "t.gltf"))


def test_asset_sphere_materials():
    (s,) = quiet(load_mesh, asset("gltf/simple/Sphere/01_sphere.gltf"))
    assert s.material.model == "lambert" and s.material.kd == (1, 1, 1)  # pbrMetallicRoughness: {}
    (m,) = quiet(load_mesh, asset("gltf/simple/MetallicSphere/01_metallic_sphere.gltf"))
    assert m.material.model == "blinn-phong" and m.material.kd == (0, 0, 0) and m.material.p == 1e4
    scene = quiet(load_gltf_scene, asset("gltf/simple/Box/Box.gltf"))
    assert scene.objects[0].material.kd == pytest.approx((0.8, 0, 0))


# ----------------------------------------------------------------------------- command line and TOML

def test_render_gltf_end_to_end(capsys, tmp_path):
    g, floor = plane_gltf()
    mat = g.material(name="red", pbrMetallicRoughness={"baseColorFactor": [0.8, 0.1, 0.1, 1], "metallicFactor": 0,
                                                       "roughnessFactor": 0.4})
    box = g.mesh([[-.3, 0, -.3], [.3, 0, -.3], [0, .6, 0]], [0, 2, 1], material=mat)
    cam = g.camera(type="perspective", perspective={"yfov": 0.7, "aspectRatio": 1.5, "znear": 0.1})
    g.scene(floor, g.node(mesh=box), g.node(camera=cam, translation=[0, 1, 3], rotation=[-0.15, 0, 0, 0.989]),
            g.light_node(g.light(type="point", intensity=20), translation=[1, 2, 1]))
    path = g.write(tmp_path / "scene.gltf")
    out = tmp_path / "x.png"
    code, err = run_cli(capsys, "render", str(path), "-o", str(out), "--width", "24", "--height", "16", "--quiet")
    assert code == 0, err
    from photometria.io.images import read_png
    img = read_png(out)
    assert img.shape[:2] == (16, 24) and img.max() > 0
    code, _ = run_cli(capsys, "info", str(path))
    assert code == 0
    glb = g.write_glb(tmp_path / "scene.glb")
    code, err = run_cli(capsys, "render", str(glb), "-o", str(tmp_path / "y.png"), "--width", "24", "--height", "16", "--quiet")
    assert code == 0, err


def test_gltf_as_an_object_of_a_toml_scene(tmp_path):
    g, floor = plane_gltf(base=0.25)
    g.scene(floor)
    g.write_glb(tmp_path / "floor.glb")
    (tmp_path / "s.toml").write_text("""
[camera]
position = [0, 3, 3]
look_at = [0, 0, 0]
[[lights]]
type = "directional"
direction = [0, -1, 0]
intensity = 2
[[objects]]
mesh = "floor.glb"
translate = [0, -0.5, 0]
scale = 2
""")
    scene = quiet(pm.load_scene, tmp_path / "s.toml")
    (mesh,) = build_object(scene.objects[0], scene)
    assert mesh.material.kd == (0.25, 0.25, 0.25)  # the glTF's own material
    np.testing.assert_allclose(mesh.positions[:, 1], -0.5)
    assert np.ptp(mesh.positions[:, 0]) == pytest.approx(4)
    image = pm.render(scene, width=16, height=12)
    np.testing.assert_allclose(image.rgb[6, 8], 0.25 * 2 / math.pi, rtol=1e-4)


# ----------------------------------------------------------------------------- bad input

def _doc_with(**changes):
    g = Gltf()
    g.scene(g.node(mesh=g.mesh(QUAD, QUAD_IDX)))
    doc, blob = g.finish()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    for path, value in changes.items():
        keys = path.split(".")
        target = doc
        for k in keys[:-1]:
            target = target[int(k)] if isinstance(target, list) else target[k]
        last = keys[-1]
        if value is KeyError:
            del target[int(last) if isinstance(target, list) else last]
        elif isinstance(target, list):
            target[int(last)] = value
        else:
            target[last] = value
    return doc


@pytest.mark.parametrize("changes, fragments", [
    ({"asset": KeyError}, ["bad.gltf: asset is missing", "glTF 2.0"]),
    ({"asset.version": "1.0"}, ["version = \"1.0\" is not a glTF 2.x version"]),
    ({"nodes.0.mesh": 4}, ["/nodes/0: mesh = 4 refers to meshes[4]"]),
    ({"nodes.0.children": [0]}, ["its own child"]),
    ({"nodes.0.rotation": [0, 0, 0, 0]}, ["zero quaternion"]),
    ({"nodes.0.translation": [0, float("nan"), 0]}, ["translation[1] = NaN is not a finite number"]),
    ({"nodes.0.matrix": [1] * 16}, ["not an affine transform"]),
    ({"accessors.0.count": 400}, ["/accessors/0", "needs 4800 bytes"]),
    ({"accessors.1.componentType": 5126}, ["/meshes/0/primitives/0/indices", "componentType 5126"]),
    ({"accessors.0.type": "VEC2"}, ["/accessors/0: type = \"VEC2\", but /meshes/0/primitives/0/attributes/POSITION needs VEC3"]),
    ({"buffers.0.byteLength": 10000}, ["/buffers/0", "holds 60 bytes, but its byteLength is 10000"]),
    ({"buffers.0.uri": "data:application/octet-stream;base64,@@@"}, ["invalid base64"]),
    ({"buffers.0.uri": "missing.bin"}, ["/buffers/0/uri", "missing.bin", "cannot be read"]),
    ({"buffers.0.uri": "https://example.com/x.bin"}, ["not a relative file name"]),
    ({"scene": 3}, ["scene = 3 refers to scenes[3]"]),
    ({"extensionsRequired": ["KHR_draco_mesh_compression"]}, ["KHR_draco_mesh_compression", "cannot decode"]),
    ({"meshes.0.primitives": []}, ["/meshes/0: primitives is missing or empty"]),
    ({"cameras": [{"type": "perspective", "perspective": {"yfov": 4}}], "nodes.0.camera": 0}, ["yfov = 4 is out of range"]),
    ({"cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 0}}], "nodes.0.camera": 0}, ["ymag = 0 is out of range"]),
])
def test_bad_gltf(capsys, tmp_path, changes, fragments):
    path = tmp_path / "bad.gltf"
    path.write_text(json.dumps(_doc_with(**changes)))
    with pytest.raises(PhotometriaError) as e:
        load_gltf_scene(path)
    for f in fragments:
        assert f in str(e.value), str(e.value)
    assert e.value.file == str(path)
    code, err = run_cli(capsys, "render", str(path), "-o", str(tmp_path / "x.png"), "--quiet")
    assert code == 2 and ERROR_LINE.match(err.strip().splitlines()[-1]), err
    assert not (tmp_path / "x.png").exists()


def test_nan_vertex_names_the_file_and_the_accessor(tmp_path):
    g = Gltf()
    g.scene(g.node(mesh=g.mesh([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [0, 1, 2])))
    path = g.write(tmp_path / "nan.gltf")
    with pytest.raises(PhotometriaError, match="vertex 2 is NaN") as e:
        load_mesh(path)
    assert e.value.file == str(path) and e.value.key == "/meshes/0/primitives/0/attributes/POSITION"


def test_index_out_of_range(tmp_path):
    g = Gltf()
    g.scene(g.node(mesh=g.mesh(QUAD, [0, 1, 7])))
    with pytest.raises(PhotometriaError, match="refers to vertex 7, but POSITION has 4"):
        load_mesh(g.write(tmp_path / "idx.gltf"))


def test_bad_containers(tmp_path):
    cases = {"trunc.glb": b"glTF\x02\x00\x00\x00", "magic.glb": b"NOPE" + b"\x00" * 30,
             "v1.glb": struct.pack("<4sII", b"glTF", 1, 40) + b"\x00" * 28,
             "short.glb": struct.pack("<4sII", b"glTF", 2, 999) + b"\x00" * 20,
             "syntax.gltf": b'{"asset": {"version": "2.0"},\n  "nodes": [}',
             "deep.gltf": b"[" * 100000 + b"]" * 100000,
             "list.gltf": b"[1, 2]", "latin1.gltf": b'{"asset": "\xe9"}'}
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(PhotometriaError) as e:
            load_gltf_scene(tmp_path / name)
        assert e.value.file == str(tmp_path / name), name
    with pytest.raises(PhotometriaError) as e:
        load_gltf_scene(tmp_path / "syntax.gltf")
    assert e.value.line == 2 and "invalid glTF JSON" in str(e.value)


def test_unknown_required_extension_warns(tmp_path):
    path = tmp_path / "ext.gltf"
    path.write_text(json.dumps(_doc_with(extensionsRequired=["KHR_materials_transmission"])))
    with pytest.warns(PhotometriaWarning, match="requires KHR_materials_transmission, which photometria ignores"):
        load_gltf_scene(path)
