"""The TOML scene loader (SPEC §6, §9): every table, its defaults, and each bad input's message."""

import math
import os
import warnings

import pytest

from photometria import (AmbientLight, AreaLight, Camera, DirectionalLight, Material, PhotometriaError,
                         PhotometriaWarning, PointLight, RenderSettings, Scene, SpotLight)
from photometria.demo import demo_scene, demo_toml
from photometria.io.scene_toml import load_scene, parse_scene

FULL = '''\
# every table of a scene file
[camera]
position = [1, 2, 3]
look_at = [0, 0.5, 0]

[render]
width = 320
height = 200
renderer = "raster"
shading = "gouraud"
reflection = "classic"
shadows = false
samples = 4
background = 0.1
exposure = -1
tonemap = "aces"
threads = 2

[ambient]
color = [0.2, 0.3, 0.4]
intensity = 0.5

[[lights]]
type = "point"
position = [0, 4, 0]
intensity = 12

[[lights]]
type = "spot"
position = [0, 5, 0]
direction = [0, -2, 0]
color = [1, 0.5, 0.25]
intensity = 30
outer_angle = 30
falloff = [1, 0, 0.5]
range = 10
exponent = 2

[[lights]]
type = "directional"
direction = [1, -1, 0]
intensity = 3

[[lights]]
type = "area"
shape = "disk"
center = [0, 3, 0]
normal = [0, -1, 0]
radius = 0.5
intensity = 4
two_sided = true

[materials.matte]

[materials.shiny]
model = "phong"
kd = [0.5, 0.1, 0.1]
ks = 0.4
p = 64

[materials."glow lamp"]
kd = 0
emission = [5, 5, 4]
two_sided = true

[[objects]]
shape = "sphere"
radius = 2
segments = 32
translate = [0, 2, 0]
material = "shiny"

[[objects]]
shape = "plane"
size = 20
material = { model = "blinn-phong", kd = 0.6 }
shading = "flat"

[[objects]]
shape = "torus"
minor_radius = 0.1
rotate = [90, 0, 0]
scale = 2
material = "glow lamp"
normals = "vertex"
name = "ring"

[[objects]]
shape = "cube"
material = "matte"
'''


def parse(text, name="scene.toml"):
    return parse_scene(text, name)


def error(text, name="scene.toml") -> PhotometriaError:
    with pytest.raises(PhotometriaError) as info:
        parse_scene(text, name)
    e = info.value
    assert "\n" not in str(e)
    assert e.file == name
    return e


def line_of(text, needle, nth=1) -> int:
    """The 1-based line of the nth line containing needle."""
    hits = [i for i, line in enumerate(text.splitlines(), 1) if needle in line]
    return hits[nth - 1]


# ------------------------------------------------------------------------------------------------
# A valid scene
# ------------------------------------------------------------------------------------------------

def test_full_scene_parses_every_table(tmp_path):
    path = tmp_path / "full.toml"
    path.write_text(FULL)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = load_scene(path)
    assert isinstance(s, Scene)
    assert s.source == str(path) and s.base_dir == tmp_path
    assert s.camera == Camera(position=(1, 2, 3), look_at=(0, 0.5, 0))
    assert s.camera.fov == 45 and s.camera.up == (0, 1, 0)
    r = s.render
    assert (r.width, r.height, r.shading, r.shadows, r.samples) == (320, 200, "gouraud", False, 4)
    assert r.background == (0.1, 0.1, 0.1) and r.exposure == -1 and r.tonemap == "aces" and r.threads == 2
    assert r.spp == 64 and r.seed == 0 and r.max_depth == 8
    assert s.ambient == AmbientLight(color=(0.2, 0.3, 0.4), intensity=0.5)

    point, spot, sun, area = s.lights
    assert isinstance(point, PointLight) and point.intensity == 12 and point.color == (1, 1, 1)
    assert point.falloff == "inverse-square" and point.range is None
    assert isinstance(spot, SpotLight) and spot.direction == (0, -2, 0) and spot.color == (1, 0.5, 0.25)
    assert spot.outer_angle == 30 and spot.inner_angle == 30  # inner defaults to outer: a hard edge
    assert spot.falloff == (1, 0, 0.5) and spot.range == 10 and spot.exponent == 2
    assert isinstance(sun, DirectionalLight) and sun.direction == (1, -1, 0) and sun.intensity == 3
    assert isinstance(area, AreaLight) and area.shape == "disk" and area.radius == 0.5 and area.two_sided

    m = s.materials["matte"]
    assert m == Material(name="matte")
    assert (m.model, m.kd, m.ka, m.ks, m.p, m.emission) == ("lambert", (0.8,) * 3, (0.8,) * 3, (0.2,) * 3, 32, None)
    shiny = s.materials["shiny"]
    assert shiny.model == "phong" and shiny.kd == (0.5, 0.1, 0.1) and shiny.ka == shiny.kd
    assert shiny.ks == (0.4,) * 3 and shiny.p == 64 and shiny.name == "shiny"
    glow = s.materials["glow lamp"]
    assert glow.kd == (0, 0, 0) and glow.emission == (5, 5, 4) and glow.two_sided and glow.is_emitter

    sphere, plane, torus, cube = s.objects
    assert sphere.shape == "sphere" and sphere.params == {"radius": 2, "segments": 32}
    assert sphere.translate == (0, 2, 0) and sphere.material == "shiny"
    assert s.material_of(sphere) is shiny
    assert plane.params == {"size": 20, "segments": 1} and plane.shading == "flat"
    assert plane.material == Material(model="blinn-phong", kd=0.6)
    assert torus.params == {"major_radius": 1, "minor_radius": 0.1, "segments": 64}
    assert torus.rotate == (90, 0, 0) and torus.scale == (2, 2, 2) and torus.normals == "vertex"
    assert torus.name == "ring" and torus.crease_angle == 60
    assert cube.params == {"size": 1} and cube.normals == "auto" and cube.shading is None


def test_camera_table_may_be_missing():
    s = parse('[[objects]]\nshape = "cube"\n')
    assert s.camera == Camera() and s.render == RenderSettings() and s.ambient is None and s.lights == ()
    assert s.objects[0].material is None


def test_empty_file_is_an_empty_scene():
    s = parse("")
    assert s.objects == () and s.lights == () and s.materials == {}


def test_mesh_path_resolves_against_the_scene_folder(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "s.toml"
    scene.write_text('[[objects]]\nmesh = "meshes/m.obj"\nmaterial = {kd = 0.5}\nnormals = "face"\n')
    s = load_scene(str(scene))
    assert s.objects[0].mesh == "meshes/m.obj"
    assert s.resolve(s.objects[0].mesh) == tmp_path / "meshes" / "m.obj"


def test_other_toml_spellings_give_the_same_scene():
    dotted = '[materials]\nred = {kd = [1, 0, 0]}\n[[objects]]\nshape = "cube"\nmaterial.kd = 0.5\n'
    s = parse(dotted)
    assert s.materials["red"].kd == (1, 0, 0) and s.objects[0].material.kd == (0.5,) * 3
    inline = 'lights = [{type = "point", intensity = 2}, {type = "directional"}]\n'
    assert [type(x) for x in parse(inline).lights] == [PointLight, DirectionalLight]


def test_demo_scene_loads_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = demo_scene()
        # Rendered normalized or path traced, its materials are still energy-conserving.
        parse(demo_toml().replace('reflection = "classic"', 'reflection = "normalized"'))
    assert (s.render.width, s.render.height) == (640, 480)
    assert {type(x) for x in s.lights} == {PointLight, SpotLight, DirectionalLight}
    assert s.ambient is not None and s.render.shadows
    assert {s.material_of(o).model for o in s.objects} == {"lambert", "phong", "blinn-phong"}
    assert {o.shape for o in s.objects} >= {"sphere", "plane", "torus", "cube"}
    spot = next(x for x in s.lights if isinstance(x, SpotLight))
    assert spot.inner_angle < spot.outer_angle  # a soft cone
    assert s.camera.position[1] > s.camera.look_at[1]  # looking down


# ------------------------------------------------------------------------------------------------
# Files
# ------------------------------------------------------------------------------------------------

def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(PhotometriaError) as info:
        load_scene(path)
    e = info.value
    assert e.file == str(path) and e.line is None
    assert str(e) == f"{path}: no such file (an existing scene file)"


def test_directory_is_not_a_scene(tmp_path):
    with pytest.raises(PhotometriaError, match="is a directory"):
        load_scene(tmp_path)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs file permissions")
def test_unreadable_file(tmp_path):
    path = tmp_path / "locked.toml"
    path.write_text("")
    path.chmod(0)
    with pytest.raises(PhotometriaError, match="cannot be read") as info:
        load_scene(path)
    assert info.value.file == str(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'[camera]\n# caf\xe9\nfov = 40\n')
    with pytest.raises(PhotometriaError, match="UTF-8") as info:
        load_scene(path)
    assert info.value.line == 2


def test_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[camera]\nfov = 40\n")
    assert load_scene(path).camera.fov == 40


@pytest.mark.parametrize("text, line", [
    ("[camera]\nfov = 40\nposition = [1, 2\n", 3),
    ("[camera]\nfov == 40\n", 2),
    ("[render]\nwidth = 10\nwidth = 20\n", 3),
    ('[camera]\nfov = "unterminated\n', 2),
])
def test_toml_syntax_error_has_its_line(text, line):
    e = error(text)
    assert e.line == line
    assert str(e).startswith(f"scene.toml:{line}: TOML syntax error: ")
    assert "(at line" not in str(e)


# ------------------------------------------------------------------------------------------------
# Keys and types
# ------------------------------------------------------------------------------------------------

def test_unknown_key_with_did_you_mean():
    text = '[[lights]]\ntype = "point"\n\n[[lights]]\ntype = "spot"\nintesity = 5\n'
    e = error(text)
    assert e.line == 6 and e.key == "lights[2].intesity"
    assert str(e).startswith('scene.toml:6: lights[2].intesity is not a key of a spot light, '
                             'did you mean "intensity"? (one of type, position, direction, ')


@pytest.mark.parametrize("text, key, hint", [
    ("[camera]\nfvo = 40\n", "camera.fvo", '"fov"'),
    ("[render]\nwidht = 40\n", "render.widht", '"width"'),
    ("[ambient]\ncolour = 1\n", "ambient.colour", '"color"'),
    ("[materials.m]\nkdd = 1\n", "materials.m.kdd", '"kd"'),
    ('[[objects]]\nshape = "cube"\ntranslat = [0, 0, 0]\n', "objects[1].translat", '"translate"'),
    ('[[objects]]\nshape = "cube"\nmaterial = {kd = 0.5, kss = 0.1}\n', "objects[1].material.kss", '"ks"'),
    ('[[lights]]\ntype = "point"\ndirection = [0, -1, 0]\n', "lights[1].direction", None),
])
def test_unknown_keys_in_every_table(text, key, hint):
    e = error(text)
    assert e.key == key and e.line == text.count("\n")
    assert str(e).startswith(f"scene.toml:{e.line}: {key} is not a key of ")
    if hint:
        assert f"did you mean {hint}?" in str(e)


def test_unknown_top_level_table():
    e = error('[camera]\nfov = 30\n\n[camra]\nfov = 40\n')
    assert e.line == 4 and e.key == "camra"
    assert str(e).startswith('scene.toml:4: camra is not a table of a scene file, did you mean "camera"?')


def test_top_level_key_that_belongs_in_a_table():
    e = error("width = 800\n[camera]\n")
    assert e.line == 1 and "put it under [render]" in str(e)


@pytest.mark.parametrize("text, line, key", [
    ("camera = 5\n", 1, "camera"),
    ("[[camera]]\nfov = 40\n", 1, "camera"),
    ("[lights]\ntype = \"point\"\n", 1, "lights"),
    ("[[materials]]\nkd = 1\n", 1, "materials"),
    ("[materials]\nshiny = 3\n", 2, "materials.shiny"),
    ("objects = 1\n", 1, "objects"),
])
def test_tables_of_the_wrong_kind(text, line, key):
    e = error(text)
    assert (e.line, e.key) == (line, key)


def test_unknown_light_type():
    e = error('[[lights]]\ntype = "spto"\n')
    assert (e.line, e.key) == (2, "lights[1].type")
    assert 'did you mean "spot"?' in str(e)
    assert '"point" | "spot" | "directional" | "area"' in str(e)


def test_light_type_is_required():
    e = error('[camera]\n\n[[lights]]\nintensity = 5\n')
    assert (e.line, e.key) == (3, "lights[1]") and "has no type" in str(e)


def test_light_type_must_be_a_string():
    e = error('[[lights]]\ntype = 1\n')
    assert (e.line, e.key) == (2, "lights[1].type") and "not a string" in str(e)


def test_unknown_material_name():
    text = '[materials.shiny]\nmodel = "phong"\n\n[[objects]]\nshape = "cube"\n\n[[objects]]\nshape = "sphere"\nmaterial = "shinny"\n'
    e = error(text)
    assert (e.line, e.key) == (9, "objects[2].material")
    assert str(e).startswith('scene.toml:9: objects[2].material = "shinny" is not a defined material, '
                             'did you mean "shiny"?')


def test_material_of_the_wrong_type():
    e = error('[[objects]]\nshape = "cube"\nmaterial = 3\n')
    assert (e.line, e.key) == (3, "objects[1].material")


@pytest.mark.parametrize("text, line, key, words", [
    ('[[objects]]\nshape = "sphere"\nsize = 2\n', 3, "objects[1].size", 'a size of shape "cube", not "sphere"'),
    ('[[objects]]\nshape = "plane"\nsegments = 4\nheight = 1\n', 4, "objects[1].height", 'not "plane"'),
    ('[[objects]]\nmesh = "m.obj"\nradius = 2\n', 3, "objects[1].radius", "has no shape"),
    ('[[objects]]\nshape = "sphear"\n', 2, "objects[1].shape", 'did you mean "sphere"?'),
    ('[[objects]]\nmaterial = {kd = 1}\n', 1, "objects[1].shape", "exactly one of shape, mesh"),
    ('[[objects]]\nshape = "cube"\nmesh = "m.obj"\n', 3, "objects[1].mesh", "exactly one of shape, mesh"),
    ('[[objects]]\nshape = "sphere"\nsegments = 2\n', 3, "objects[1].segments", "out of range"),
    ('[[objects]]\nshape = "sphere"\nsegments = 8.5\n', 3, "objects[1].segments", "not an integer"),
    ('[[objects]]\nshape = "sphere"\nradius = 0\n', 3, "objects[1].radius", "out of range"),
    ('[[objects]]\nshape = "cube"\nscale = [1, 0, 1]\n', 3, "objects[1].scale", "zero factor"),
    ('[[objects]]\nshape = "cube"\nnormals = "smooth"\n', 3, "objects[1].normals", '"face" | "vertex" | "auto"'),
])
def test_object_shape_and_size_errors(text, line, key, words):
    e = error(text)
    assert (e.line, e.key) == (line, key) and words in str(e)


def test_mesh_file_must_exist(tmp_path):
    e = error('[[objects]]\nmesh = "missing.obj"\n', str(tmp_path / "s.toml"))
    assert (e.line, e.key) == (2, "objects[1].mesh") and "no such file" in str(e)
    e = error('[[objects]]\nmesh = "model.fbx"\n')
    assert e.line == 2 and ".obj, .ply, .stl, .glb, .gltf" in str(e)
    e = error('[[objects]]\nmesh = 3\n')
    assert e.line == 2 and "not a file name" in str(e)


def test_area_light_keys_follow_its_shape():
    e = error('[[lights]]\ntype = "area"\ncenter = [0, 2, 0]\nradius = 1\n')
    assert (e.line, e.key) == (4, "lights[1].radius") and 'of shape "disk", not "rectangle"' in str(e)
    e = error('[[lights]]\ntype = "area"\nshape = "polygon"\n')
    assert (e.line, e.key) == (1, "lights[1].vertices") and "at least 3 vertices" in str(e)
    e = error('[[lights]]\ntype = "area"\nshape = "polygon"\nvertices = 5\n')
    assert (e.line, e.key) == (4, "lights[1].vertices")
    e = error('[[lights]]\ntype = "area"\nu = [1, 0, 0]\nv = [2, 0, 0]\n')
    assert e.line == 4 and "parallel" in str(e)


# ------------------------------------------------------------------------------------------------
# Ranges (SPEC §9)
# ------------------------------------------------------------------------------------------------

def test_negative_intensity_message_is_exact():
    text = '[camera]\nfov = 40\n\n[[lights]]\ntype = "point"\n\n[[lights]]\ntype = "spot"\nintensity = -1\n'
    e = error(text)
    assert str(e) == "scene.toml:9: lights[2].intensity = -1 is out of range (a number >= 0)"
    assert e.key == "lights[2].intensity" and e.line == 9


@pytest.mark.parametrize("table, key, value, words", [
    ("[materials.m]", "p", "-1", "out of range"),
    ("[materials.m]", "kd", "[0.5, -0.1, 0]", "negative component"),
    ("[materials.m]", "ks", "[1, 2]", "not a colour"),
    ("[materials.m]", "model", '"phong-blinn"', "unknown model"),
    ('[[lights]]\ntype = "directional"', "direction", "[0, 0, 0]", "zero length"),
    ('[[lights]]\ntype = "spot"', "direction", "[0, 0, 0]", "zero length"),
    ('[[lights]]\ntype = "spot"', "outer_angle", "200", "out of range"),
    ('[[lights]]\ntype = "point"', "falloff", '"quadratic"', "unknown falloff"),
    ('[[lights]]\ntype = "point"', "falloff", "[0, 0, 0]", "divides by zero"),
    ('[[lights]]\ntype = "point"', "range", "0", "out of range"),
    ("[ambient]", "intensity", "-0.5", "out of range"),
    ("[camera]", "fov", "0", "out of range"),
    ("[camera]", "fov", "180", "out of range"),
    ("[camera]", "fov", "-10", "out of range"),
    ("[camera]", "up", "[0, 0, 0]", "zero length"),
    ("[camera]", "projection", '"ortho"', 'did you mean "orthographic"?'),
    ("[render]", "width", "0", "out of range"),
    ("[render]", "width", "16385", "out of range"),
    ("[render]", "height", "0", "out of range"),
    ("[render]", "height", "16385", "out of range"),
    ("[render]", "width", "640.5", "not an integer"),
    ("[render]", "spp", "0", "out of range"),
    ("[render]", "renderer", '"rasterizer"', 'did you mean "raster"?'),
    ("[render]", "tonemap", '"filmic"', "unknown tonemap"),
])
def test_out_of_range_values(table, key, value, words):
    text = f"# header\n{table}\n{key} = {value}\n"
    e = error(text)
    assert e.line == text.count("\n") and e.key.endswith("." + key)
    assert words in str(e)
    assert str(e).startswith(f"scene.toml:{e.line}: ")


def test_width_limits_are_inclusive():
    s = parse("[render]\nwidth = 16384\nheight = 1\n")
    assert (s.render.width, s.render.height) == (16384, 1)


def test_inner_angle_above_outer():
    e = error('[[lights]]\ntype = "spot"\nouter_angle = 20\ninner_angle = 30\n')
    assert (e.line, e.key) == (4, "lights[1].inner_angle")
    assert str(e) == ("scene.toml:4: lights[1].inner_angle = 30 exceeds outer_angle = 20 "
                      "(inner_angle <= outer_angle)")
    e = error('[[lights]]\ntype = "spot"\ninner_angle = 50\n')  # outer defaults to 45
    assert e.line == 3


def test_camera_looking_at_itself():
    e = error("[camera]\nposition = [1, 1, 1]\nlook_at = [1, 1, 1]\n")
    assert (e.line, e.key) == (3, "camera.look_at")


@pytest.mark.parametrize("value, words", [
    ("1e16", "too large"),
    ("-2e15", "too large"),
    ("nan", "not a finite number"),
    ("+nan", "not a finite number"),
    ("inf", "not a finite number"),
    ("-inf", "not a finite number"),
    ("123456789012345678901234567890", "too large"),
])
def test_numbers_that_are_not_finite_or_too_large(value, words):
    for table, key in [('[[lights]]\ntype = "point"', "intensity"), ("[render]", "width"),
                       ("[camera]", "fov"), ("[materials.m]", "p")]:
        e = error(f"{table}\n{key} = {value}\n")
        assert e.line == table.count("\n") + 2 and words in str(e), str(e)
    e = error(f'[[objects]]\nshape = "cube"\ntranslate = [0, {value}, 0]\n')
    assert e.line == 3 and e.key == "objects[1].translate" and words in str(e)


@pytest.mark.parametrize("table, key, value, words", [
    ("[camera]", "fov", '"45"', "not a number"),
    ("[camera]", "position", '"origin"', "not a 3-vector"),
    ("[camera]", "position", "{x = 1, y = 2, z = 3}", "not a 3-vector"),
    ("[camera]", "look_at", "[0, 1]", "not a 3-vector"),
    ("[camera]", "look_at", '[0, "a", 1]', "not a number"),
    ("[render]", "shadows", '"yes"', "not a boolean"),
    ("[render]", "width", "true", "not an integer"),
    ("[render]", "shading", "1", "not a string"),
    ("[ambient]", "color", '"white"', "not a colour"),
    ("[ambient]", "intensity", "1979-05-27", "not a number"),
    ('[[lights]]\ntype = "spot"', "inner_angle", "[10]", "not a number"),
])
def test_wrong_types(table, key, value, words):
    e = error(f"{table}\n{key} = {value}\n")
    assert e.line == table.count("\n") + 2 and e.key.endswith(key) and words in str(e), str(e)


# ------------------------------------------------------------------------------------------------
# The locator: lines survive multi-line values, comments and strings
# ------------------------------------------------------------------------------------------------

TRICKY = r'''# [[lights]] in a comment is not a table
[camera]
position = [
    0, 1,   # [ a bracket in a comment
    5,
]
look_at = [0, 0, 0]

[[lights]]
type = "point"    # first
color = [1, 1, 1]  # "]" [

[[objects]]
shape = "cube"
name = """a name with
[[lights]]
intensity = -5
in it \""" still"""
translate = ['[', "\"", """
    0 """]

[[lights]]
type = "directional"
intensity = -5
'''


def test_lines_after_multiline_values_and_tricky_strings():
    e = error(TRICKY)  # the string's [[lights]] is no table, its "intensity =" no key
    assert (e.key, e.line) == ("lights[2].intensity", len(TRICKY.splitlines()))
    good = TRICKY[: TRICKY.rindex("intensity = -5")] + "intensity = 5\n"
    e = error(good)
    assert e.key == "objects[1].translate" and e.line == line_of(TRICKY, "translate =")


def test_multiline_model_string_is_still_checked():
    text = '[materials.m]\nmodel = """\nphong\n"""\n'  # "phong\n": the newline is part of it
    e = error(text)
    assert (e.line, e.key) == (2, "materials.m.model")


def test_quoted_and_dotted_keys_are_located():
    text = '[materials."my mat"]\nkd = 0.5\np = -2\n'
    e = error(text)
    assert (e.line, e.key) == (3, 'materials."my mat".p')
    text = '[[objects]]\nshape = "cube"\nmaterial.kd = 0.5\nmaterial.p = -2\n'
    e = error(text)
    assert (e.line, e.key) == (4, "objects[1].material.p")
    text = '[materials]\na = {kd = 0.5}\nb = {kd = 0.5, p = -2}\n'
    e = error(text)
    assert (e.line, e.key) == (3, "materials.b.p")


def test_inline_array_of_lights_falls_back_to_its_key_line():
    text = 'lights = [\n  {type = "point"},\n  {type = "point", intensity = -1},\n]\n'
    e = error(text)
    assert (e.line, e.key) == (1, "lights[2].intensity")


def test_errors_name_the_nth_object():
    text = '[[objects]]\nshape = "cube"\n\n[[objects]]\nshape = "cube"\n\n[[objects]]\nshape = "cube"\nsize = -1\n'
    e = error(text)
    assert (e.line, e.key) == (9, "objects[3].size")
    assert str(e) == "scene.toml:9: objects[3].size = -1 is out of range (a number > 0)"


def test_messages_use_the_path_as_given(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[camera]\nfov = 0\n")
    with pytest.raises(PhotometriaError) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}:2: camera.fov = 0 is out of range")


# ------------------------------------------------------------------------------------------------
# Warnings
# ------------------------------------------------------------------------------------------------

SHINY = '[materials.shiny]\nmodel = "phong"\nkd = [0.9, 0.2, 0.2]\nks = 0.3\n'


def test_energy_warning_under_normalized_reflection():
    with pytest.warns(PhotometriaWarning) as record:
        parse('[render]\nreflection = "normalized"\n\n' + SHINY)
    msgs = [str(w.message) for w in record]
    assert msgs == ["scene.toml:4: materials.shiny: kd + ks > 1 is not energy-conserving under normalized reflection"]


def test_energy_warning_for_the_path_tracer_and_inline_materials():
    text = '[render]\nrenderer = "path"\n[[objects]]\nshape = "cube"\nmaterial = {kd = 1.2}\n'
    with pytest.warns(PhotometriaWarning, match=r"objects\[1\]\.material: kd > 1 is not energy-conserving"):
        parse(text)


def test_no_energy_warning_for_classic_reflection():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse(SHINY)
        parse('[render]\nreflection = "normalized"\n[materials.m]\nmodel = "phong"\nkd = 0.6\nks = 0.4\n')


@pytest.mark.parametrize("text, words", [
    ("[materials.m]\nks = 0.5\n", 'ks does nothing for model = "lambert"'),
    ("[materials.m]\np = 3\nks = 0.5\n", "ks and p do nothing"),
    ("[materials.m]\ntwo_sided = true\n", "two_sided does nothing without emission"),
    ('[camera]\nprojection = "orthographic"\nfov = 30\n', "fov does nothing"),
    ("[camera]\nheight = 3\n", "height does nothing"),
    ('[[objects]]\nshape = "cube"\nnormals = "face"\ncrease_angle = 30\n', "crease_angle does nothing"),
    ('[[objects]]\nshape = "cube"\nnormals = "face"\nnormal_weighting = "area"\n', "normal_weighting does nothing"),
])
def test_keys_that_do_nothing_warn(text, words):
    with pytest.warns(PhotometriaWarning, match=words) as record:
        parse(text)
    assert len(record) == 1
    # on the line of the idle key, named by its table
    assert str(record[0].message).startswith(f"scene.toml:{text.count(chr(10))}: ")


def test_large_but_allowed_numbers():
    s = parse("[render]\nseed = 1000000000000000\n[materials.m]\nkd = 1e-300\n")
    assert s.render.seed == 10**15 and math.isclose(s.materials["m"].kd[0], 1e-300)
