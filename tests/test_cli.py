"""The command line (docs/cli.md) and what it does with bad input (docs/errors.md).

Most tests call ``photometria.cli.main([...])`` in this process (the numba kernels are then
compiled or loaded once); a few run ``python -m photometria`` to see the real exit status and
streams. Images are tiny (32×24) so that the whole file runs in seconds.
"""

from __future__ import annotations

import functools
import importlib
import io
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import photometria
from photometria import cli, progress
from photometria.io.images import read_exr, read_pfm, read_png
from error_shape import ERROR_LINE

SIZE = ["--width", "32", "--height", "24"]

# photometria: error: FILE[:LINE]: what is wrong (what was expected) -- FILE[:LINE] only where
# the problem is in a file; a bad flag has no file.

SCENE = """\
[camera]
position = [0, 1.5, 4]
look_at = [0, 0.5, 0]

[render]
width = 64
height = 48

[[lights]]
type = "point"
position = [2, 3, 2]
intensity = 20

[[objects]]
shape = "sphere"
radius = 0.5
segments = 16
translate = [0, 0.5, 0]

[[objects]]
shape = "plane"
"""

CUBE_OBJ = """\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
"""

TRIANGLE_PLY = """\
ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
3 0 1 2
"""

TRIANGLE_STL = """\
solid t
 facet normal 0 0 1
  outer loop
   vertex 0 0 0
   vertex 1 0 0
   vertex 0 1 0
  endloop
 endfacet
endsolid t
"""


# ------------------------------------------------------------------ helpers

@pytest.fixture
def here(tmp_path, monkeypatch):
    """A scratch folder that is also the working directory."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def files(folder) -> set:
    """Every file and folder under ``folder`` (temporaries included), relative to it."""
    return {os.path.relpath(os.path.join(d, n), folder)
            for d, dirs, names in os.walk(folder) for n in dirs + names}


def run(capsys, *argv):
    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def assert_error(rc, err, *fragments, file=None, line=None):
    """Exit 2, no traceback, and the error as one line, last on stderr, in the docs/cli.md format."""
    assert rc == 2, err
    assert "Traceback" not in err
    lines = err.rstrip("\n").split("\n")
    last = lines[-1]
    m = ERROR_LINE.match(last)
    assert m, f"not a photometria error line: {last!r}"
    for before in lines[:-1]:  # only warnings may come before the error
        assert before.startswith("photometria: warning:"), before
    if file is not None:
        assert m.group("file") is not None and m.group("file").endswith(str(file)), last
    if line is not None:
        assert m.group("line") == str(line), last
    for f in fragments:
        assert f in last, f"{f!r} not in {last!r}"
    return last


def render_error(capsys, here, *argv, **where):
    """Render with argv (tiny size appended), expect a clean error and no new file at all."""
    before = files(here)
    rc, out, err = run(capsys, "render", *SIZE, *argv)
    last = assert_error(rc, err, **{k: v for k, v in where.items() if k in ("file", "line")})
    for f in where.get("says", ()):
        assert f in last, f"{f!r} not in {last!r}"
    assert files(here) == before, "an output or temporary file was left behind"
    return last


# ------------------------------------------------------------------ rendering

def test_demo_renders(capsys, here):
    rc, out, err = run(capsys, "render", *SIZE)
    assert rc == 0, err
    img = read_png(here / "demo.png")
    assert img.shape == (24, 32, 3) and img.dtype == np.uint8
    assert img.max() > 50 and len(np.unique(img.reshape(-1, 3), axis=0)) > 20
    assert "wrote demo.png" in err.strip().splitlines()[-1]


def test_python_m_photometria_and_version(here):
    r = subprocess.run([sys.executable, "-m", "photometria", "--version"], capture_output=True, text=True)
    assert r.returncode == 0
    assert r.stdout.strip() == f"photometria {photometria.__version__}"
    r = subprocess.run([sys.executable, "-m", "photometria", "render", "-o", "d.png", "--quiet", *SIZE],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "" and r.stdout == ""  # --quiet: no summary; not a terminal: no bar
    assert read_png(here / "d.png").shape == (24, 32, 3)


def test_subprocess_error_has_exit_2_and_one_line(here):
    r = subprocess.run([sys.executable, "-m", "photometria", "render", "missing.toml"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert ERROR_LINE.match(r.stderr.strip()) and r.stderr.startswith("photometria: error: missing.toml: ")


def test_every_render_flag(capsys, here):
    rc, out, err = run(capsys, "render", "-o", "all.png", "--renderer", "raster", "--shading", "gouraud",
                       "--model", "blinn-phong", "--normals", "face", "--reflection", "normalized",
                       "--spp", "4", "--max-depth", "2", "--seed", "7", "--samples", "4", "--no-shadows",
                       "--exposure", "1.5", "--tonemap", "reinhard", "--aov", "depth", "--aov", "normal",
                       "--threads", "1", "--quiet", *SIZE)
    assert rc == 0, err
    assert err == ""
    assert {"all.png", "all.depth.png", "all.normal.png"} <= files(here)


def test_flags_override_the_scene_file(capsys, here):
    (here / "s.toml").write_text(SCENE)
    assert run(capsys, "render", "s.toml", "-q")[0] == 0
    assert read_png(here / "s.png").shape == (48, 64, 3)  # the file's size
    assert run(capsys, "render", "s.toml", "-o", "w.png", "--width", "40", "-q")[0] == 0
    assert read_png(here / "w.png").shape == (48, 40, 3)  # --width wins, height from the file


def test_aov_written_beside_the_output(capsys, here):
    rc, out, err = run(capsys, "render", "-o", "out.png", "--aov", "diffuse", *SIZE)
    assert rc == 0, err
    assert files(here) == {"out.png", "out.diffuse.png"}
    assert read_png(here / "out.diffuse.png").shape == (24, 32, 3)


@pytest.mark.parametrize("ext,reader", [(".exr", read_exr), (".pfm", read_pfm)])
def test_float_outputs_hold_radiance_unchanged_by_exposure(capsys, here, ext, reader):
    assert run(capsys, "render", "-o", f"a{ext}", "--aov", "depth", "-q", *SIZE)[0] == 0
    assert run(capsys, "render", "-o", f"b{ext}", "--exposure", "3", "--tonemap", "aces", "-q", *SIZE)[0] == 0
    a, b = reader(here / f"a{ext}"), reader(here / f"b{ext}")
    assert a.shape == (24, 32, 3) and a.dtype == np.float32
    assert np.isfinite(a).all() and a.max() > 0
    np.testing.assert_array_equal(a, b)  # --exposure and --tonemap shape the PNG only
    depth = reader(here / f"a.depth{ext}")
    assert depth.shape == (24, 32)
    assert not np.isnan(depth).any() and np.isfinite(depth).any()


def test_float_outputs_agree(capsys, here):
    assert run(capsys, "render", "-o", "x.exr", "-q", *SIZE)[0] == 0
    assert run(capsys, "render", "-o", "x.pfm", "-q", *SIZE)[0] == 0
    np.testing.assert_array_equal(read_exr(here / "x.exr"), read_pfm(here / "x.pfm"))


@pytest.mark.parametrize("name,text", [("cube.obj", CUBE_OBJ), ("tri.ply", TRIANGLE_PLY),
                                       ("tri.stl", TRIANGLE_STL)])
def test_bare_mesh_with_and_without_ground(capsys, here, name, text):
    (here / name).write_text(text)
    stem = name.split(".")[0]
    rc, out, err = run(capsys, "render", name, *SIZE)
    assert rc == 0, err
    bare = read_png(here / f"{stem}.png")
    assert bare.shape == (24, 32, 3) and bare.max() > 50
    rc, out, err = run(capsys, "render", name, "--ground", "-o", "g.png", *SIZE)
    assert rc == 0, err
    ground = read_png(here / "g.png")
    # The ground fills the lower part of the frame, which is background without it.
    assert ground[-1].mean() > bare[-1].mean() + 10


def test_bare_mesh_camera_frames_the_mesh(capsys, here):
    (here / "cube.obj").write_text(CUBE_OBJ)
    assert run(capsys, "render", "cube.obj", "--width", "64", "--height", "64", "-q")[0] == 0
    img = read_png(here / "cube.png").astype(int).sum(axis=2)
    rows, cols = np.nonzero(img > 0)
    # Inside the frame, not touching its edges, and covering a good part of it.
    assert rows.min() > 0 and cols.min() > 0 and rows.max() < 63 and cols.max() < 63
    assert (rows.max() - rows.min()) > 20 and (cols.max() - cols.min()) > 20


def test_degenerate_triangles_warn_once(capsys, here):
    (here / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n")
    rc, out, err = run(capsys, "render", "m.obj", *SIZE)
    assert rc == 0, err
    assert err.count("degenerate") == 1, err
    assert err.startswith("photometria: warning: ")


# ------------------------------------------------------------------ info

def test_info_summarizes_demo(capsys, here):
    rc, out, err = run(capsys, "info")
    assert rc == 0, err
    for word in ("triangles:", "lights: 3", "materials:", "bounds:", "cd", "lx"):
        assert word in out
    assert files(here) == set()


def test_info_scene_file(capsys, here):
    (here / "s.toml").write_text(SCENE)
    rc, out, err = run(capsys, "info", "s.toml")
    assert rc == 0, err
    assert "s.toml" in out and "64×48" in out
    assert "lights: 1" in out and "point at [2, 3, 2], 20 cd" in out
    assert "materials: 1" in out and "(default)" in out  # one default material, listed once
    tris = int(re.search(r"triangles: (\d+)", out).group(1))
    assert tris > 100
    assert re.search(r"bounds: \[-5, 0, -5\] to \[5, 1, 5\] m", out)


def test_info_bad_scene_is_an_error(capsys, here):
    (here / "s.toml").write_text("[camera]\nfov = 0\n")
    rc, out, err = run(capsys, "info", "s.toml")
    assert_error(rc, err, "camera.fov", file="s.toml", line=2)
    assert out == ""


# ------------------------------------------------------------------ bad input (docs/errors.md)

def test_missing_scene(capsys, here):
    render_error(capsys, here, "nope.toml", file="nope.toml", says=["no such file"])
    render_error(capsys, here, "nope.obj", file="nope.obj", says=["no such file"])


def test_folder_as_scene(capsys, here):
    (here / "d.toml").mkdir()
    render_error(capsys, here, "d.toml", file="d.toml", says=["folder"])


BAD_SCENES = [
    # (name, text, line, fragments)
    ("syntax", "[camera]\nposition = [0, 1, 4\n", 2, ["TOML syntax error"]),
    ("unknown key", "[camera]\npositon = [0, 1, 4]\n", 2, ["positon", 'did you mean "position"']),
    ("unknown table", "[lihgts]\n", 1, ['did you mean "lights"']),
    ("unknown light type", '[[lights]]\ntype = "pointy"\n', 2, ["pointy", 'did you mean "point"']),
    ("unknown shape", '[[objects]]\nshape = "sphear"\n', 2, ['did you mean "sphere"']),
    ("negative intensity", '[[lights]]\ntype = "point"\nposition = [0, 1, 0]\nintensity = -1\n', 4,
     ["intensity"]),
    ("p < 0", '[materials.m]\nmodel = "phong"\np = -1\n', 3, ["p = -1"]),
    ("zero direction", '[[lights]]\ntype = "directional"\ndirection = [0, 0, 0]\n', 3, ["zero length"]),
    ("inner > outer", '[[lights]]\ntype = "spot"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\n'
     'inner_angle = 40\nouter_angle = 30\n', 5, ["inner_angle"]),
    ("fov 0", "[camera]\nfov = 0\n", 2, ["camera.fov"]),
    ("fov 180", "[camera]\nfov = 180\n", 2, ["camera.fov"]),
    ("width 0", "[render]\nwidth = 0\n", 2, ["render.width"]),
    ("width 16385", "[render]\nwidth = 16385\n", 2, ["render.width", "16384"]),
    ("1e16", '[[lights]]\ntype = "point"\nposition = [1e16, 0, 0]\n', 3, ["position"]),
    ("nan", "[camera]\nfov = nan\n", 2, ["not a finite number"]),
    ("string for a number", '[render]\nwidth = "wide"\n', 2, ["render.width"]),
]


@pytest.mark.parametrize("name,text,line,fragments", BAD_SCENES, ids=[c[0] for c in BAD_SCENES])
def test_bad_scene_file(capsys, here, name, text, line, fragments):
    (here / "s.toml").write_text(text)
    render_error(capsys, here, "s.toml", file="s.toml", line=line, says=fragments)


def test_not_utf8_scene(capsys, here):
    (here / "s.toml").write_bytes(b"\xff\xfe[camera]\n")
    render_error(capsys, here, "s.toml", file="s.toml", says=["UTF-8"])


BAD_MESHES = [
    # (file, contents, fragments) -- each as a bare mesh and inside a scene file
    ("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", ["NaN"]),
    ("nan.ply", TRIANGLE_PLY.replace("1 0 0\n", "nan 0 0\n"), ["NaN"]),
    ("inf.obj", "v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n", ["1e+15"]),
    ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", ["out of range"]),
    ("range.ply", TRIANGLE_PLY.replace("3 0 1 2", "3 0 1 7"), ["out of range"]),
    ("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", ["no valid triangle"]),
    ("empty.obj", "", ["the file is empty"]),
    ("empty.ply", "", ["the file is empty"]),
    ("empty.stl", b"", ["the file is empty"]),
    ("nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", ["no valid triangle"]),
    ("garbage.ply", b"garbage\x00\x01\x02 not a mesh", ["not a PLY file"]),
    ("garbage.stl", bytes(range(256)) + bytes(range(44)), []),
    ("garbage.obj", "v 0 0 0\nv 1 0 zz\nv 0 1 0\nf 1 2 3\n", ["vertex"]),
]


def _write(path, contents):
    if isinstance(contents, bytes):
        path.write_bytes(contents)
    else:
        path.write_text(contents)


@pytest.mark.parametrize("name,contents,fragments", BAD_MESHES, ids=[c[0] for c in BAD_MESHES])
def test_bad_bare_mesh(capsys, here, name, contents, fragments):
    _write(here / name, contents)
    render_error(capsys, here, name, file=name, says=fragments)
    rc, out, err = run(capsys, "render", name, "--ground", *SIZE)
    assert_error(rc, err, *fragments, file=name)


@pytest.mark.parametrize("name,contents,fragments", BAD_MESHES[:6], ids=[c[0] for c in BAD_MESHES[:6]])
def test_bad_mesh_in_scene(capsys, here, name, contents, fragments):
    _write(here / name, contents)
    (here / "s.toml").write_text(SCENE + f'\n[[objects]]\nmesh = "{name}"\n')
    render_error(capsys, here, "s.toml", file=name, says=fragments)


def test_missing_mesh_in_scene(capsys, here):
    (here / "s.toml").write_text(SCENE + '\n[[objects]]\nmesh = "gone.obj"\n')
    line = SCENE.count("\n") + 3
    render_error(capsys, here, "s.toml", file="s.toml", line=line, says=["gone.obj"])


def test_unreadable_mesh(capsys, here):
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        pytest.skip("root reads every file")
    (here / "m.obj").write_text(CUBE_OBJ)
    os.chmod(here / "m.obj", 0)
    try:
        render_error(capsys, here, "m.obj", file="m.obj")
    finally:
        os.chmod(here / "m.obj", 0o644)


BAD_FLAGS = [
    (["--shading", "gourad"], ["--shading", 'did you mean "gouraud"']),
    (["--renderer", "rasta"], ["--renderer", 'did you mean "raster"']),
    (["--model", "phng"], ["--model", 'did you mean "phong"']),
    (["--normals", "fase"], ["--normals", 'did you mean "face"']),
    (["--reflection", "normalised"], ["--reflection", 'did you mean "normalized"']),
    (["--tonemap", "ace"], ["--tonemap"]),
    (["--width", "0"], ["--width: 0 is out of range (an integer in 1..16384)"]),
    (["--width", "16385"], ["--width: 16385 is out of range", "16384"]),
    (["--width", "100000"], ["--width: 100000"]),
    (["--height", "-1"], ["--height: -1"]),
    (["--width", "abc"], ["--width: 'abc' is not an integer (an integer, e.g. --width 640)"]),
    (["--width", "1e16"], ["--width: "]),
    (["--exposure", "nan"], ["--exposure: nan", "finite"]),
    (["--exposure", "inf"], ["--exposure: inf"]),
    (["--exposure", "1e16"], ["--exposure: "]),
    (["--exposure", "x"], ["--exposure: 'x' is not a number (a number, e.g. --exposure"]),
    (["--threads", "0"], ["--threads: 0"]),
    (["--spp", "0"], ["--spp: 0 is out of range (an integer in 1..1048576)"]),
    (["--samples", "0"], ["--samples: 0"]),
    (["--max-depth", "-1"], ["--max-depth: -1"]),
    (["--seed", "-1"], ["--seed: -1"]),
    (["--checkpoint", "0"], ["--checkpoint: 0 is out of range"]),
    (["--renderer", "path", "--aov", "illuminance"], ["--aov: 'illuminance' is not produced by the path renderer"]),
    (["--aov", "difuse"], ["--aov: ", 'did you mean "diffuse"']),
    (["--aov", "bogus"], ["--aov: ", "bogus"]),
    (["--shadows"], ['did you mean "--no-shadows"']),
    (["--exposure"], ["--exposure: no value given"]),
    (["--set", "lights.0.intensity=-1"], ["--set lights.0.intensity = -1 is out of range"]),
    (["--set", "nonsense"], ["--set: 'nonsense' is not PATH=VALUE"]),
    (["extra.toml", "more.toml"], ["unexpected argument"]),
]


@pytest.mark.parametrize("argv,fragments", BAD_FLAGS, ids=[" ".join(a) for a, _ in BAD_FLAGS])
def test_bad_flag(capsys, here, argv, fragments):
    last = render_error(capsys, here, *argv, says=fragments)
    if argv[0].startswith("--") and "did you mean" not in fragments[0]:
        # One shape for every flag error: "--flag: what is wrong (what was expected)" ("--set
        # PATH = VALUE is ..." names the path as a scene file's error names its key).
        assert re.match(r"^photometria: error: (--[a-z-]+:|--set \S+ =) \S.* \(.+\)$", last), last


def test_unknown_command_and_no_command(capsys, here):
    rc, out, err = run(capsys, "rendr")
    assert_error(rc, err, 'did you mean "render"')
    rc = cli.main([])
    out, err = capsys.readouterr()
    assert_error(rc, err, "no command")
    assert err.count("\n") == 1, err  # one line: no usage dump before it
    assert "render, info" in err and "--help" in err


def test_unknown_output_format(capsys, here):
    render_error(capsys, here, "-o", "x.jpg", file="x.jpg", says=[".png, .exr or .pfm"])
    render_error(capsys, here, "-o", "x", file="x", says=["(no extension)"])
    render_error(capsys, here, "--aov", "diffuse", "-o", "x.tiff", file="x.tiff")


def test_unwritable_output(capsys, here):
    render_error(capsys, here, "-o", "no/such/folder/x.png", file="x.png", says=["does not exist"])
    (here / "afile").write_text("")
    render_error(capsys, here, "-o", "afile/x.png", file="x.png", says=["not a folder"])
    (here / "d.png").mkdir()
    render_error(capsys, here, "-o", "d.png", file="d.png", says=["folder"])
    # An AOV path that cannot be written stops the render before the main image is written.
    (here / "out.depth.png").mkdir()
    render_error(capsys, here, "-o", "out.png", "--aov", "depth", file="out.depth.png")


def test_read_only_folder(capsys, here):
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    ro = here / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    try:
        render_error(capsys, here, "-o", "ro/x.png", file="x.png", says=["not writable"])
    finally:
        os.chmod(ro, 0o755)


def test_failed_write_leaves_no_file(capsys, here, monkeypatch):
    """A write that fails half-way (a full disk) leaves neither the output nor a temporary."""
    from photometria.io import images

    real = images.WRITERS[".png"]
    calls = []

    def flaky(path, data):
        calls.append(path)
        if len(calls) == 2:  # the first file (the image) is fine, the AOV hits a full disk
            with open(path, "wb") as f:
                f.write(b"\x89PNG half")
            raise OSError(28, "No space left on device")
        real(path, data)

    monkeypatch.setitem(images.WRITERS, ".png", flaky)
    render_error(capsys, here, "-o", "out.png", "--aov", "diffuse", file="out.diffuse.png",
                 says=["No space left on device"])
    assert len(calls) == 2


def test_existing_output_kept_on_error(capsys, here):
    (here / "out.png").write_bytes(b"old")
    (here / "s.toml").write_text("[camera]\nfov = 0\n")
    rc, out, err = run(capsys, "render", "s.toml", "-o", "out.png")
    assert_error(rc, err, file="s.toml")
    assert (here / "out.png").read_bytes() == b"old"


def test_out_of_memory_is_a_clear_error(capsys, here, monkeypatch):
    render_module = importlib.import_module("photometria.rendering")  # where the function lives

    def no_memory(*a, **k):
        raise MemoryError()

    monkeypatch.setattr(render_module, "render", no_memory)
    render_error(capsys, here, file="built-in demo scene", says=["out of memory"])
    (here / "s.toml").write_text(SCENE)
    render_error(capsys, here, "s.toml", file="s.toml", says=["out of memory"])


def test_not_yet_supported_features_are_clear(capsys, here):
    """Area lights, emitters and the path tracer: a render or one clear line, never a crash."""
    scenes = {
        "area.toml": '[[lights]]\ntype = "area"\nshape = "rectangle"\ncenter = [0, 2, 0]\n'
                     'u = [1, 0, 0]\nv = [0, 0, 1]\n[[objects]]\nshape = "sphere"\n',
        "emit.toml": '[[objects]]\nshape = "cube"\nmaterial = { kd = 0.5, emission = 1 }\n',
    }
    for name, text in scenes.items():
        (here / name).write_text(text)
        before = files(here)
        rc, out, err = run(capsys, "render", name, "-o", "x.png", *SIZE)
        if rc == 0:
            assert (here / "x.png").exists()
            (here / "x.png").unlink()
            rc, out, err = run(capsys, "info", name)
            assert rc == 0, err
            assert ("area rectangle at [0, 2, 0], 1 × 1 m, facing [0, -1, 0]" in out if name == "area.toml"
                    else "emission [1, 1, 1] nits" in out)
        else:
            assert_error(rc, err, file=name)
            assert files(here) == before
    rc, out, err = run(capsys, "render", "--renderer", "path", "--spp", "1", "-o", "p.png", *SIZE)
    if rc != 0:
        assert_error(rc, err, "--renderer path")
        assert not (here / "p.png").exists()


# ------------------------------------------------------------------ progress bar

class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_on_a_terminal():
    stream = FakeTTY()
    p = progress.Progress(stages=("a", "b", "c", "d"), delay=0, stream=stream)
    p("a")
    p("b")
    text = stream.getvalue()
    assert "\r[" in text and "50%" in text and "#" * 15 + "-" * 15 in text
    assert " c " in text  # names the stage now running
    p("c")
    p("d")
    assert "100% done" in stream.getvalue()
    p.close()
    assert stream.getvalue().endswith("\r\x1b[K")  # erased, the next line starts clean


def test_progress_fraction_and_time_left():
    stream = FakeTTY()
    p = progress.Progress(delay=0, stream=stream)
    p("samples", 0.25)
    assert "25% samples" in stream.getvalue() and "s left" in stream.getvalue()
    p("samples", float("nan"))  # ignored, not drawn as garbage
    assert "nan" not in stream.getvalue()
    p.close()


def test_progress_silent_off_a_terminal_quiet_or_quick():
    for stream, kw in ((io.StringIO(), {"delay": 0}),              # not a terminal
                       (FakeTTY(), {"delay": 0, "enabled": False}),  # --quiet
                       (FakeTTY(), {"delay": 60})):                 # a quick render
        p = progress.Progress(stages=("a", "b"), stream=stream, **kw)
        p("a")
        p("b")
        p.close()
        assert stream.getvalue() == ""


def test_progress_survives_a_closed_terminal():
    stream = FakeTTY()
    p = progress.Progress(stages=("a", "b"), delay=0, stream=stream)
    stream.close()
    p("a")  # must not raise
    p.close()


def test_cli_progress_bar_only_on_a_terminal(capsys, here, monkeypatch):
    # No delay, so that even a tiny render would draw the bar if it were going to.
    monkeypatch.setattr(progress, "Progress", functools.partial(progress.Progress, delay=0))
    rc, out, err = run(capsys, "render", *SIZE)
    assert rc == 0
    assert "\r" not in err and "[#" not in err and "\x1b" not in err

    tty = FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert cli.main(["render", "-o", "t.png", *SIZE]) == 0
    text = tty.getvalue()
    assert "100% done" in text and "\r\x1b[K" in text
    assert text.rstrip("\n").split("\r\x1b[K")[-1].startswith("photometria: wrote t.png")

    tty = FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert cli.main(["render", "-o", "q.png", "--quiet", *SIZE]) == 0
    assert tty.getvalue() == ""


def test_ascii_only_stdout_does_not_crash(here):
    env = dict(os.environ, PYTHONIOENCODING="ascii")
    r = subprocess.run([sys.executable, "-m", "photometria", "info"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "triangles:" in r.stdout


# ------------------------------------------------------------------ Ctrl-C

class _CtrlC:
    """A progress callback that presses Ctrl-C once ``after`` path-tracing reports have come."""

    def __init__(self, *a, after=2, **k):
        self.calls, self.after = 0, after

    def __call__(self, stage, fraction=None):
        if stage == "path tracing":
            self.calls += 1
            if self.calls == self.after:
                raise KeyboardInterrupt

    def close(self):
        pass


def test_ctrl_c_in_the_path_tracer_writes_the_samples_done_and_says_so(capsys, here, monkeypatch):
    monkeypatch.setattr(progress, "Progress", _CtrlC)
    rc, out, err = run(capsys, "render", "--renderer", "path", "--spp", "16", "-o", "p.exr", "-q", *SIZE)
    assert rc == 130, err
    m = re.fullmatch(r"photometria: interrupted: wrote p\.exr with (\d+) of 16 samples per pixel \(32×24, .* s\)\n", err)
    assert m, err
    assert 1 <= int(m.group(1)) < 16
    assert read_exr(here / "p.exr").shape == (24, 32, 3)


def test_ctrl_c_elsewhere_writes_nothing(capsys, here, monkeypatch):
    render_module = importlib.import_module("photometria.rendering")

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(render_module, "render", interrupted)
    rc, out, err = run(capsys, "render", "-o", "x.png", *SIZE)
    assert rc == 130 and err == "photometria: interrupted: nothing written\n"
    assert files(here) == set()


def test_python_render_interrupted_warns_with_the_sample_count():
    from photometria.rendering import render
    scene = photometria.load_scene(None)
    with pytest.warns(photometria.PhotometriaWarning, match=r"interrupted: the image holds \d+ of 16 samples"):
        image = render(scene, renderer="path", spp=16, width=32, height=24, progress=_CtrlC())
    assert image.interrupted and 1 <= image.spp < 16
    image = render(scene, renderer="path", spp=2, width=8, height=6)
    assert not image.interrupted and image.spp == 2


# ------------------------------------------------------------------ what a new user ran into (issue 12)

def _gltf_triangle(uri_image=None, mode=4):
    """A one-triangle glTF (as JSON text) with TEXCOORD_0 and, if given, a baseColorTexture image uri."""
    import base64
    import json
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    uv = np.array([[0, 0], [1, 0], [0, 1]], np.float32).tobytes()
    blob = pos + uv
    prim = {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "mode": mode}
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [prim]}],
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                          "min": [0, 0, 0], "max": [1, 1, 0]},
                         {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}]}
    if uri_image is not None:
        prim["material"] = 0
        doc.update(materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                   textures=[{"source": 0}], images=[{"uri": uri_image}])
    return json.dumps(doc)


def test_mesh_path_that_is_a_folder(capsys, here):
    (here / "m.obj").mkdir()
    (here / "s.toml").write_text('[[objects]]\nmesh = "m.obj"\n')
    render_error(capsys, here, "s.toml", file="s.toml", line=2, says=['mesh = "m.obj": is a folder'])
    render_error(capsys, here, "m.obj", file="m.obj", says=["folder"])


def test_corrupt_texture_names_the_file_not_a_python_object(capsys, here):
    (here / "t.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")
    (here / "m.mtl").write_text("newmtl a\nmap_Kd t.png\n")
    (here / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                "usemtl a\nf 1/1 2/2 3/3\n")
    last = render_error(capsys, here, "m.obj", file="t.png", says=["cannot read the texture image"])
    assert "0x" not in last and "BytesIO" not in last and "object at" not in last
    import base64
    (here / "g.gltf").write_text(_gltf_triangle("data:image/png;base64," + base64.b64encode(b"garbage").decode()))
    last = render_error(capsys, here, "g.gltf", file="g.gltf", says=["/images/0", "cannot read the texture image"])
    assert "0x" not in last and "BytesIO" not in last


def test_missing_texture_is_an_error(capsys, here):
    (here / "m.mtl").write_text("newmtl a\nKd 1 1 1\nmap_Kd gone.png\n")
    (here / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                "usemtl a\nf 1/1 2/2 3/3\n")
    render_error(capsys, here, "m.obj", file="m.mtl", line=3, says=["map_Kd texture 'gone.png' not found"])
    (here / "g.gltf").write_text(_gltf_triangle("gone.png"))
    render_error(capsys, here, "g.gltf", file="g.gltf", says=['/images/0: uri = "gone.png": texture image not found'])


def test_points_only_gltf_is_one_line(capsys, here):
    (here / "p.gltf").write_text(_gltf_triangle(mode=0))
    before = files(here)
    rc, out, err = run(capsys, "render", "p.gltf", *SIZE)
    assert_error(rc, err, "no triangle primitives", "skipped 1 point", file="p.gltf")
    assert err.count("\n") == 1, err
    assert files(here) == before


@pytest.mark.parametrize("name,text", [("empty.toml", ""), ("lights.toml", '[[lights]]\ntype = "point"\n'
                                        'position = [0, 1, 0]\n'),
                                       ("nomesh.gltf", '{"asset": {"version": "2.0"}, "scene": 0, '
                                        '"scenes": [{"nodes": [0]}], "nodes": [{"name": "empty"}]}')])
def test_scene_without_objects_warns_and_renders_the_background(capsys, here, name, text):
    """Decided: not an error (an empty scene is a valid scene, three.js and Mitsuba render one),
    but one warning line naming the file, and the background in the image."""
    (here / name).write_text(text)
    rc, out, err = run(capsys, "render", name, "-o", "e.pfm", *SIZE)
    assert rc == 0, err
    assert err.splitlines()[0] == f"photometria: warning: {name}: the scene has no objects; " \
                                  "the image shows only the background"
    assert np.all(read_pfm(here / "e.pfm") == 0)
    if name == "empty.toml":  # a background colour shows
        (here / name).write_text("[render]\nbackground = [0.25, 0.5, 1]\n")
        rc, out, err = run(capsys, "render", name, "-o", "b.pfm", "-q", *SIZE)
        assert rc == 0 and "no objects" in err
        np.testing.assert_allclose(read_pfm(here / "b.pfm"), np.broadcast_to([0.25, 0.5, 1], (24, 32, 3)))


def test_empty_and_garbage_files(capsys, here):
    for name in ("e.glb", "e.gltf"):
        (here / name).write_bytes(b"")
        render_error(capsys, here, name, file=name, says=["the file is empty"])
    rng = np.random.default_rng(1)
    for name in ("g.glb", "g.gltf", "g.toml", "g.obj", "g.ply", "g.stl"):
        (here / name).write_bytes(rng.integers(0, 256, 700, dtype=np.uint8).tobytes())
        render_error(capsys, here, name, file=name)


# ------------------------------------------------------------------ the README's commands

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _readme():
    with open(os.path.join(REPO, "README.md"), encoding="utf-8") as f:
        return f.read()


def _shell_lines(text):
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            for command in line.split("#")[0].split("&&"):
                if command.strip():
                    yield command.strip()


def test_readme_renders_are_ignored_by_git():
    """Renders of the README's commands land in the repository's root: .gitignore covers them."""
    import fnmatch
    import shlex
    with open(os.path.join(REPO, ".gitignore"), encoding="utf-8") as f:
        root_patterns = [p.strip()[1:] for p in f if p.strip().startswith("/") and "/" not in p.strip()[1:]]
    outputs = []
    for command in list(_shell_lines(_readme())) + [m for m in re.findall(r"`(photometria render [^`]*)`", _readme())]:
        if not command.startswith("photometria render") or "[" in command:
            continue  # other commands (sweep lines continue with a backslash, which shlex refuses)
        words = shlex.split(command)
        if "-o" in words:
            outputs.append(words[words.index("-o") + 1])
        else:
            scene = next((w for w in words[2:] if not w.startswith("-")), None)
            outputs.append((os.path.splitext(os.path.basename(scene))[0] if scene else "demo") + ".png")
    assert len(outputs) >= 4, outputs
    for out in outputs:
        assert "/" not in out and any(fnmatch.fnmatch(out, p) for p in root_patterns), (out, root_patterns)


def test_ci_runs_the_readme_test_command_verbatim():
    commands = [c for c in re.findall(r"```sh\n(.*?)\n```", _readme(), flags=re.S) if "pytest" in c]
    assert len(commands) == 1
    with open(os.path.join(REPO, ".ci", "run"), encoding="utf-8") as f:
        assert commands[0] in f.read().splitlines()


def test_readme_cornell_sample_count_is_the_files():
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    m = re.search(r"\(`examples/cornell\.toml`,\s*(\d+)×(\d+), (\d+) samples per pixel\)", _readme())
    assert m, "the README no longer describes examples/cornell.toml"
    with open(os.path.join(REPO, "examples", "cornell.toml"), "rb") as f:
        render = tomllib.load(f)["render"]
    assert (render["width"], render["height"], render["spp"]) == tuple(int(g) for g in m.groups())
