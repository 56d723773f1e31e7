"""Sweeps in this process (docs/cli.md): --vary values, the frame plan, frames equal to single
renders, the manifest, --resume, bad input, and photometric stereo recovering known normals."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import photometria as pm
from photometria import cli
from photometria.errors import PhotometriaError
from photometria.io.images import read_pfm
from photometria.sweeps import file_sha256, parse_vary, sweep_values
from error_shape import ERROR_LINE

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

SCENE = """
[camera]
position = [0, 1.2, 4]
look_at = [0, 0.4, 0]
fov = 40

[render]
width = 32
height = 24
samples = 2

[ambient]
intensity = 0.05

[[lights]]
type = "point"
position = [2, 3, 2]
intensity = 12

[[lights]]
type = "directional"
direction = [0.3, -1, -0.4]
intensity = 0.5

[materials.jade]
model = "phong"
kd = [0.2, 0.6, 0.35]
ks = 0.3
p = 20

[[objects]]
shape = "sphere"
radius = 0.5
segments = 24
translate = [0, 0.5, 0]
material = "jade"

[[objects]]
shape = "plane"
size = 6
"""


@pytest.fixture
def scene_file(tmp_path):
    p = tmp_path / "scene.toml"
    p.write_text(SCENE)
    return p


def run(*args):
    return cli.main([str(a) for a in args])


def last_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert err, "no error printed"
    assert ERROR_LINE.match(err[-1]), err[-1]
    return err[-1]


# ------------------------------------------------------------------------------------ --vary


def test_vary_ranges_are_linear_with_both_ends():
    assert parse_vary("lights.0.intensity=0:10:6") == ("lights.0.intensity", [0, 2, 4, 6, 8, 10])
    path, values = parse_vary("materials.jade.p = 1:2:5")
    assert path == "materials.jade.p" and values == [1.0, 1.25, 1.5, 1.75, 2.0]
    assert all(isinstance(v, float) for v in values)
    # Integers where every value is one, floats otherwise.
    assert parse_vary("render.spp=1:4:4")[1] == [1, 2, 3, 4]
    assert parse_vary("x.y=0:1:3")[1] == [0.0, 0.5, 1.0]
    assert parse_vary("x.y=2:2:1")[1] == [2]
    # Vectors: component by component.
    assert parse_vary("lights.0.position=[-2,3,1]:[2,3,1]:3")[1] == [[-2, 3, 1], [0, 3, 1], [2, 3, 1]]


def test_vary_lists_are_toml_arrays():
    assert parse_vary("materials.jade.p=[4, 40, 400]")[1] == [4, 40, 400]
    assert parse_vary("lights.0.direction=[[1,2,3],[0,1,0]]")[1] == [[1, 2, 3], [0, 1, 0]]
    assert parse_vary('materials.jade.model=["phong", "lambert"]')[1] == ["phong", "lambert"]
    assert sweep_values(np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])) == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    assert sweep_values("0:1:2") == [0.0, 1.0]


@pytest.mark.parametrize("text", ["lights.0.intensity", "=1:2:3", "lights.0.intensity=", "a.b=1:2",
                                  "a.b=1:2:0", "a.b=1:2:2.5", "a.b=1:2:1", "a.b=x:2:3", "a.b=[]",
                                  "a.b=[1,2]:[1,2,3]:4", "a..b=1:2:3", "a.b=1:2:3:4"])
def test_bad_vary_is_bad_input(text):
    with pytest.raises(PhotometriaError) as e:
        parse_vary(text)
    assert e.value.key == "--vary" or "no values" in e.value.message


# ------------------------------------------------------------------------------------ frames


def render_alone(tmp_path, scene_file, name, *flags):
    out = tmp_path / name
    assert run("render", scene_file, "-o", out, "-q", *flags) == 0
    return out


def test_frames_equal_single_renders_in_order(tmp_path, scene_file, capsys):
    out = tmp_path / "frames"
    assert run("sweep", scene_file, "--vary", "lights.0.intensity=6:12:2", "--vary", "materials.jade.p=[4,40,400]",
               "-o", out, "--format", "pfm", "--aov", "depth", "-q") == 0
    m = json.loads((out / "manifest.json").read_text())
    assert m["frame_count"] == 6 and m["frames_done"] == 6 and m["format"] == "pfm" and m["aovs"] == ["depth"]
    assert m["vary"] == [{"path": "lights.0.intensity", "values": [6, 12]},
                         {"path": "materials.jade.p", "values": [4, 40, 400]}]
    # The first --vary varies slowest.
    combos = [(6, 4), (6, 40), (6, 400), (12, 4), (12, 40), (12, 400)]
    assert [f["file"] for f in m["frames"]] == [f"{i:04d}.pfm" for i in range(6)]
    assert len({f["hash"] for f in m["frames"]}) == 6
    for f, (e, p) in zip(m["frames"], combos):
        assert f["values"] == {"lights.0.intensity": e, "materials.jade.p": p} and f["done"]
        assert f["sha256"] == file_sha256(out / f["file"])
        assert f["aovs"] == {"depth": f["file"].replace(".pfm", ".depth.pfm")}
    # Each frame is bit-identical to the render of its values alone.
    for i in (0, 4, 5):
        e, p = combos[i]
        ref = render_alone(tmp_path, scene_file, f"ref{i}.pfm", "--set", f"lights.0.intensity={e}",
                           "--set", f"materials.jade.p={p}", "--aov", "depth")
        assert np.array_equal(read_pfm(out / f"{i:04d}.pfm"), read_pfm(ref))
        assert np.array_equal(read_pfm(out / f"{i:04d}.depth.pfm"), read_pfm(ref.with_name(f"ref{i}.depth.pfm")))
    # The frames differ where the values do.
    assert not np.array_equal(read_pfm(out / "0000.pfm"), read_pfm(out / "0001.pfm"))


def test_sweep_with_set_and_flags_equals_render(tmp_path, scene_file):
    out = tmp_path / "flags"
    assert run("sweep", scene_file, "--vary", "camera.fov=[30,50]", "--set", "materials.jade.kd=[0.7,0.2,0.1]",
               "--width", 20, "--height", 16, "--shading", "flat", "--exposure", 1, "-o", out, "-q") == 0
    ref = render_alone(tmp_path, scene_file, "ref.png", "--set", "camera.fov=50",
                       "--set", "materials.jade.kd=[0.7,0.2,0.1]", "--width", 20, "--height", 16,
                       "--shading", "flat", "--exposure", 1)
    assert (out / "0001.png").read_bytes() == ref.read_bytes()
    m = json.loads((out / "manifest.json").read_text())
    assert m["set"] == {"materials.jade.kd": [0.7, 0.2, 0.1]}
    assert m["render"] == {"shading": "flat", "width": 20, "height": 16, "exposure": 1.0}


def test_path_traced_frames_equal_single_renders(tmp_path, scene_file):
    out = tmp_path / "path"
    assert run("sweep", scene_file, "--vary", "lights.0.position=[-1,3,2]:[1,3,2]:2", "--renderer", "path",
               "--spp", 4, "--max-depth", 2, "-o", out, "--format", "pfm", "-q") == 0
    ref = render_alone(tmp_path, scene_file, "ref.pfm", "--set", "lights.0.position=[1,3,2]", "--renderer", "path",
                       "--spp", 4, "--max-depth", 2)
    assert np.array_equal(read_pfm(out / "0001.pfm"), read_pfm(ref))


def test_python_api_with_a_scene_built_in_code(tmp_path):
    scene = pm.Scene(camera=pm.Camera(position=(0, 0, 4)), lights=(pm.PointLight(position=(1, 2, 3), intensity=10),),
                     objects=(pm.Object(shape="sphere", params={"radius": 1, "segments": 16}),),
                     render=pm.RenderSettings(width=16, height=12))
    seen = []
    m = pm.sweep(scene, {"lights.0.intensity": [5, 20], "objects.0.radius": "0.5:1:2"}, output=tmp_path / "py",
                 format="exr", progress=lambda stage, fraction=None: seen.append((stage, fraction)))
    assert m["frame_count"] == 4 and m["rendered"] == 4 and m["scene"] == "scene built in code"
    assert seen[-1] == ("frame 4/4", 1.0)
    from photometria.io.images import read_exr
    ref = pm.render(scene.with_values({"lights.0.intensity": 20, "objects.0.radius": 0.5}))
    assert np.array_equal(read_exr(tmp_path / "py" / "0002.exr"), ref.rgb)
    assert m["frames"][2]["values"] == {"lights.0.intensity": 20, "objects.0.radius": 0.5}


# ------------------------------------------------------------------------------------ --resume


def test_resume_renders_only_what_is_missing_or_changed(tmp_path, scene_file):
    out = tmp_path / "resume"
    args = ["sweep", scene_file, "--vary", "lights.0.intensity=[4,8,16]", "-o", out, "-q"]
    assert run(*args) == 0
    first = json.loads((out / "manifest.json").read_text())
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("*.png")}

    m = pm.sweep(scene_file, {"lights.0.intensity": [4, 8, 16]}, output=out, resume=True)
    assert m["rendered"] == 0 and m["frames_done"] == 3
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.png")} == stamps

    # A frame deleted, a frame whose file changed: those two are rendered again, not the third.
    (out / "0000.png").unlink()
    (out / "0002.png").write_bytes(b"not the frame")
    m = pm.sweep(scene_file, {"lights.0.intensity": [4, 8, 16]}, output=out, resume=True)
    assert m["rendered"] == 2
    assert (out / "0001.png").stat().st_mtime_ns == stamps["0001.png"]
    assert [f["sha256"] for f in m["frames"]] == [f["sha256"] for f in first["frames"]]

    # Another value: another hash, so only that frame renders again; without --resume, all do.
    m = pm.sweep(scene_file, {"lights.0.intensity": [4, 9, 16]}, output=out, resume=True)
    assert m["rendered"] == 1 and m["frames"][1]["values"] == {"lights.0.intensity": 9}
    # Another render setting changes every frame's hash.
    m = pm.sweep(scene_file, {"lights.0.intensity": [4, 9, 16]}, output=out, resume=True, samples=1)
    assert m["rendered"] == 3
    m = pm.sweep(scene_file, {"lights.0.intensity": [4, 9, 16]}, output=out, samples=1)
    assert m["rendered"] == 3
    # --threads changes no pixel, and no hash.
    m = pm.sweep(scene_file, {"lights.0.intensity": [4, 9, 16]}, output=out, resume=True, samples=1, threads=1)
    assert m["rendered"] == 0


def test_resume_checks_the_aov_files_too(tmp_path, scene_file):
    out = tmp_path / "aovs"
    vary = {"lights.0.intensity": [4, 8]}
    m = pm.sweep(scene_file, vary, output=out, aovs=["depth"], format="pfm")
    assert m["rendered"] == 2 and all("aov_sha256" in f for f in m["frames"])
    aov = out / m["frames"][1]["aovs"]["depth"]
    aov.write_bytes(aov.read_bytes()[:-8])  # a truncated AOV file: that frame is rendered again
    m = pm.sweep(scene_file, vary, output=out, aovs=["depth"], format="pfm", resume=True)
    assert m["rendered"] == 1


def test_resume_notices_an_edited_scene_file(tmp_path, scene_file):
    out = tmp_path / "edited"
    pm.sweep(scene_file, {"lights.0.intensity": [4, 8]}, output=out)
    scene_file.write_text(SCENE.replace("kd = [0.2, 0.6, 0.35]", "kd = [0.2, 0.6, 0.36]"))
    assert pm.sweep(scene_file, {"lights.0.intensity": [4, 8]}, output=out, resume=True)["rendered"] == 2


def test_resume_notices_an_edited_mesh_file(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "mesh.toml"
    scene.write_text('[camera]\nposition = [0.3, 0.3, 3]\nlook_at = [0.3, 0.3, 0]\n[render]\nwidth = 8\nheight = 8\n'
                     '[[lights]]\ntype = "point"\nposition = [0, 0, 3]\nintensity = 5\n[[objects]]\nmesh = "tri.obj"\n')
    out = tmp_path / "m"
    pm.sweep(scene, {"lights.0.intensity": [4, 8]}, output=out)
    assert pm.sweep(scene, {"lights.0.intensity": [4, 8]}, output=out, resume=True)["rendered"] == 0
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 0.9 0\nf 1 2 3\n")
    assert pm.sweep(scene, {"lights.0.intensity": [4, 8]}, output=out, resume=True)["rendered"] == 2


# ------------------------------------------------------------------------------------ bad input


@pytest.mark.parametrize("flags, words", [
    (["--vary", "lights.7.intensity=1:2:2"], "no light 7"),
    (["--vary", "lights.0.intensity=-1:2:2"], "out of range"),
    (["--vary", "materials.jde.p=[1,2]"], 'did you mean "jade"'),
    (["--vary", "lights.0.position=[1,2]"], "lights.0.position"),
    (["--vary", "lights.0.intensity=1:2"], "--vary"),
    (["--vary", "lights.0.intensity=[1,2]", "--vary", "lights.0.intensity=[3]"], "varied twice"),
    ([], "nothing to vary"),
    (["--vary", "lights.0.intensity=[1,2]", "--format", "jpg"], "frame format"),
    (["--vary", "lights.0.intensity=[1,2]", "--width", "0"], "--width"),
    (["--vary", "lights.0.intensity=[1,2]", "--aov", "variance"], "variance"),
    (["--vary", "lights.0.intensity=[1,2]", "--set", "camera.fov=400"], "fov"),
])
def test_bad_sweeps_fail_before_any_work(tmp_path, scene_file, capsys, flags, words):
    out = tmp_path / "never"
    assert run("sweep", scene_file, "-o", out, *flags) == 2
    line = last_error(capsys)
    assert words in line, line
    assert not out.exists()


def test_output_that_is_a_file_is_refused(tmp_path, scene_file, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert run("sweep", scene_file, "--vary", "lights.0.intensity=[1,2]", "-o", f) == 2
    assert "not a folder" in last_error(capsys)


def test_missing_dask_names_the_extra(tmp_path, scene_file, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed → ImportError
    out = tmp_path / "nodask"
    assert run("sweep", scene_file, "--vary", "lights.0.intensity=[1,2]", "-o", out, "--dask", "local") == 2
    line = last_error(capsys)
    assert "photometria[dask]" in line and "--dask" in line
    assert not out.exists()
    assert run("render", scene_file, "--renderer", "path", "-o", tmp_path / "x.exr", "--dask", "local") == 2
    assert "photometria[dask]" in last_error(capsys)
    with pytest.raises(PhotometriaError, match=r"photometria\[dask\]"):
        pm.sweep(scene_file, {"lights.0.intensity": [1]}, client="local", output=out)


# ------------------------------------------------------------------------------------ stereo


def test_photometric_stereo_example_recovers_the_normals(tmp_path):
    """Three images of examples/stereo.toml under known directions give back every lit pixel's
    normal and the albedo kd = 0.8 (Woodham 1980): I_k = kd·(E/π)·(n·l_k) with E = π lux."""
    directions = [[-0.5, -0.4, -1.0], [0.5, -0.4, -1.0], [0.0, 0.6, -1.0]]
    out = tmp_path / "stereo"
    m = pm.sweep(EXAMPLES / "stereo.toml", {"lights.0.direction": directions}, output=out, format="pfm",
                 aovs=["normal"], width=64, height=64)
    images = np.stack([read_pfm(out / f["file"]) for f in m["frames"]], axis=-1)  # H×W×3 channels×3 lights
    assert np.array_equal(images[..., 0, :], images[..., 2, :])  # grey: the channels agree
    I = images[..., 0, :]
    L = -np.array([f["values"]["lights.0.direction"] for f in m["frames"]])
    L /= np.linalg.norm(L, axis=1, keepdims=True)
    lit = (I > 0).all(axis=-1)
    assert lit.sum() > 0.2 * lit.size
    g = np.linalg.solve(L, I[lit].T).T
    albedo = np.linalg.norm(g, axis=1)
    assert np.allclose(albedo, 0.8, atol=1e-4)
    n = g / albedo[:, None]
    n_true = read_pfm(out / "0000.normal.pfm")[lit]
    angle = np.degrees(np.arccos(np.clip((n * n_true).sum(axis=1), -1.0, 1.0)))
    assert angle.max() < 0.05


# ------------------------------------------------------------------------------------ guards


def test_split_samples_cover_the_range_once():
    from photometria.distributed import split_samples
    assert split_samples(64, 0, 8) == [(8 * i, 8) for i in range(8)]
    assert split_samples(10, 5, 4) == [(5, 3), (8, 3), (11, 2), (13, 2)]
    assert split_samples(3, 0, 8) == [(0, 1), (1, 1), (2, 1)]
    assert split_samples(7, 100, 1) == [(100, 7)]


def test_a_worker_that_loads_another_scene_refuses_it(tmp_path, scene_file):
    import dataclasses

    from photometria import sweeps
    from photometria.sweeps import SceneSource, plan_frames, render_frame
    sweeps._held.clear()  # a worker that has not loaded this scene yet
    source, base = SceneSource.of(path=scene_file)
    frame = plan_frames(base, {"lights.0.intensity": [5]}, {}, "png")[0]
    scene_file.write_text(SCENE.replace("intensity = 12", "intensity = 13"))  # the file changed under it
    with pytest.raises(PhotometriaError, match="differs from the one the sweep was planned with"):
        render_frame(source, frame, {}, str(tmp_path), "png")
    # And a frame planned with other settings than the worker computes is refused too.
    scene_file.write_text(SCENE)
    with pytest.raises(PhotometriaError, match="another hash"):
        render_frame(source, dataclasses.replace(frame, hash="0" * 64), {}, str(tmp_path), "png")
    assert not list(tmp_path.glob("*.png"))
