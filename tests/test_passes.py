"""Passes of the path tracer (docs/passes.md): sample offsets, EXR header attributes, merging.

Sample j of pixel p depends only on (seed, p, j), so a render cut into passes of disjoint sample
ranges and merged by spp is the single render, up to the rounding of the float32 EXR files (the
per-pixel sums themselves are in the same order). The variance AOV merges by the pooled formula
and so equals the single render's too.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import photometria as pm
from photometria import cli
from photometria.compile import compile_scene
from photometria.io.images import read_exr, read_exr_attributes
from photometria.passes import scene_hash
from photometria.trace.path import PathAccumulator, render_path
from photometria.trace.rays import RayScene
from error_shape import ERROR_LINE

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """The Cornell box example at 24×20 as a scene file the command line renders."""
    d = tmp_path_factory.mktemp("passes")
    text = (EXAMPLES / "cornell.toml").read_text()
    scene = d / "cornell.toml"
    scene.write_text(text)
    for p in EXAMPLES.iterdir():      # meshes the example may name
        if p.suffix in (".obj", ".mtl", ".ply", ".stl", ".glb", ".gltf"):
            (d / p.name).write_bytes(p.read_bytes())
    return d, scene


def run(*args):
    return cli.main([str(a) for a in args])


def render_cli(box, name, *flags):
    d, scene = box
    out = d / name
    assert run("render", scene, "-o", out, "--width", 24, "--height", 20, "--max-depth", 4, "--aov", "variance",
               "--aov", "normal", "--aov", "albedo", "-q", *flags) == 0
    return out


def test_passes_merged_equal_the_single_render(box, capsys):
    d, _ = box
    whole = render_cli(box, "whole.exr", "--spp", 64)
    a = render_cli(box, "a.exr", "--spp", 16, "--threads", 1)
    b = render_cli(box, "b.exr", "--spp", 48, "--sample-offset", 16, "--threads", 2, "--exposure", 2)
    out = d / "merged.exr"
    assert run("merge", a, b, "-o", out, "-q") == 0
    ref = read_exr(whole).astype(np.float64)
    got = read_exr(out).astype(np.float64)
    assert ref.max() > 0.1
    assert np.all(np.abs(got - ref) <= 1e-5 * np.abs(ref) + 1e-30)
    # The AOVs: normal and albedo are sample means; variance by the pooled formula.
    for name in ("normal", "albedo"):
        assert np.allclose(read_exr(d / f"merged.{name}.exr"), read_exr(d / f"whole.{name}.exr"), rtol=1e-5, atol=1e-6)
    v_ref = read_exr(d / "whole.variance.exr").astype(np.float64)
    v_got = read_exr(d / "merged.variance.exr").astype(np.float64)
    assert v_ref.max() > 0
    assert np.allclose(v_got, v_ref, rtol=1e-3, atol=1e-6 * v_ref.max())
    attrs = read_exr_attributes(out)
    assert attrs["photometria:spp"] == 64 and attrs["photometria:sample_offset"] == 0
    assert attrs["photometria:scene"] == read_exr_attributes(whole)["photometria:scene"]
    assert attrs["photometria:sample_ranges"] == "0-64"


def test_exr_header_attributes(box):
    out = render_cli(box, "attrs.exr", "--spp", 4, "--sample-offset", 8, "--seed", 12345678901234)
    attrs = read_exr_attributes(out)
    assert attrs["photometria:spp"] == 4
    assert attrs["photometria:sample_offset"] == 8
    assert attrs["photometria:seed"] == "12345678901234"
    assert re.fullmatch(r"[0-9a-f]{64}", attrs["photometria:scene"])
    assert attrs["photometria:sample_ranges"] == "8-12"
    # The AOV files carry them too.
    assert read_exr_attributes(out.with_name("attrs.variance.exr")) == attrs


def test_scene_hash_ignores_pass_and_output_keys_only():
    scene = pm.load_scene(EXAMPLES / "cornell.toml").with_render(width=8, height=8)

    def h(sc=scene, **kw):
        return scene_hash(compile_scene(sc, sc.render.with_overrides(**kw)))

    base = h()
    assert h(spp=3, sample_offset=100, threads=1, exposure=2.0, tonemap="aces", seed=9) == base
    assert h(max_depth=2) != base
    assert h(width=9) != base
    assert h(background=(0.1, 0.1, 0.1)) != base
    cam = scene.camera
    other = dataclasses.replace(scene, camera=dataclasses.replace(cam, fov=cam.fov * 0.5))
    assert h(other) != base


def test_accumulator_passes_continue_the_sample_index():
    scene = pm.load_scene(EXAMPLES / "cornell.toml").with_render(width=12, height=10, max_depth=3)
    cs = compile_scene(scene, scene.render.with_overrides(spp=20))
    rs = RayScene(cs.positions, cs.faces)
    whole = PathAccumulator(cs, rs, 2)
    whole.add(20)
    parts = PathAccumulator(cs, rs, 1)
    parts.add(1)
    parts.add(7)
    parts.add(12)
    assert parts.spp == whole.spp == 20
    a, a_aovs = whole.result()
    b, b_aovs = parts.result()
    assert np.array_equal(a, b)
    for k in a_aovs:
        assert np.array_equal(a_aovs[k], b_aovs[k]), k
    # An offset pass is the tail of the longer one: the sums of 0..19 are 0..7 plus 8..19.
    head = PathAccumulator(cs, rs, 2)
    head.add(8)
    tail = PathAccumulator(cs, rs, 2, sample_offset=8)
    tail.add(12)
    merged = (8 * head.result()[0].astype(np.float64) + 12 * tail.result()[0]) / 20
    assert np.allclose(merged, a, rtol=1e-5, atol=1e-7)
    # and render_path with sample_offset is that pass
    cs2 = compile_scene(scene, scene.render.with_overrides(spp=12, sample_offset=8))
    rgb, _ = render_path(cs2, rs, 1)
    assert np.array_equal(rgb, tail.result()[0])


def test_merge_of_a_gap_then_its_filling(box):
    d, _ = box
    whole = render_cli(box, "g_whole.exr", "--spp", 12)
    p1 = render_cli(box, "g1.exr", "--spp", 4)
    p3 = render_cli(box, "g3.exr", "--spp", 4, "--sample-offset", 8)
    p2 = render_cli(box, "g2.exr", "--spp", 4, "--sample-offset", 4)
    gap = d / "gap.exr"
    assert run("merge", p1, p3, "-o", gap, "-q") == 0
    assert read_exr_attributes(gap)["photometria:sample_ranges"] == "0-4,8-12"
    assert read_exr_attributes(gap)["photometria:spp"] == 8
    full = d / "full.exr"
    assert run("merge", gap, p2, "-o", full, "-q") == 0
    assert read_exr_attributes(full)["photometria:sample_ranges"] == "0-12"
    ref = read_exr(whole).astype(np.float64)
    assert np.all(np.abs(read_exr(full) - ref) <= 1e-5 * np.abs(ref) + 1e-30)
    # A pass that overlaps the merged one is refused.
    assert run("merge", full, p2, "-o", d / "no.exr", "-q") == 2


def _refused(capsys, *args, what):
    capsys.readouterr()
    code = run("merge", *args)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert ERROR_LINE.match(err[-1]), err
    assert what in err[-1], err[-1]
    return err[-1]


def test_merge_refusals(box, capsys):
    d, scene = box
    a = render_cli(box, "r_a.exr", "--spp", 4)
    b = render_cli(box, "r_b.exr", "--spp", 4, "--sample-offset", 2)          # samples 2..5 overlap 0..3
    seed = render_cli(box, "r_seed.exr", "--spp", 4, "--sample-offset", 4, "--seed", 5)
    other = render_cli(box, "r_other.exr", "--spp", 4, "--sample-offset", 4, "--max-depth", 2)
    small = d / "r_small.exr"
    assert run("render", scene, "-o", small, "--width", 12, "--height", 20, "--max-depth", 4, "--spp", 4,
               "--sample-offset", 4, "-q") == 0
    raster = d / "r_raster.exr"
    assert run("render", scene, "-o", raster, "--width", 24, "--height", 20, "--renderer", "raster", "-q") == 0
    out = d / "r_out.exr"
    _refused(capsys, a, b, "-o", out, what="samples 2-3 are in")
    _refused(capsys, a, seed, "-o", out, what="seed 5")
    _refused(capsys, a, other, "-o", out, what="another scene")
    _refused(capsys, a, small, "-o", out, what="size 12×20")
    _refused(capsys, a, raster, "-o", out, what="not a photometria path-traced pass")
    _refused(capsys, a, d / "missing.exr", "-o", out, what="no such file")
    _refused(capsys, a, "-o", d / "r_out.png", what=".exr")
    assert not out.exists()
    assert not any(p.name.startswith(".r_out") for p in d.iterdir())   # no temporaries left


def test_sample_offset_flag_is_checked(box, capsys):
    d, scene = box
    capsys.readouterr()
    assert run("render", scene, "-o", d / "x.exr", "--sample-offset", -1, "-q") == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--sample-offset" in err and ERROR_LINE.match(err)


def test_progressive_passes_of_a_session_equal_one_render_and_restart_on_a_change():
    from photometria.rendering import render
    scene = pm.load_scene(EXAMPLES / "cornell.toml").with_render(width=12, height=10, max_depth=3)
    r = pm.Renderer(scene, threads=2)
    r.render_pass(3)
    img = r.render_pass(5)
    assert r.spp_done == 8
    assert np.array_equal(img.rgb, render(scene, spp=8, threads=1).rgb)
    assert img.attributes["photometria:spp"] == 8 and img.attributes["photometria:sample_ranges"] == "0-8"
    r.set("lights.0.intensity", 2.0)
    assert r.spp_done == 0
    img = r.render_pass(2)
    assert r.spp_done == 2
    brighter = render(scene.with_values({"lights.0.intensity": 2.0}), spp=2)
    assert np.array_equal(img.rgb, brighter.rgb)
    assert not np.array_equal(img.rgb, render(scene, spp=2).rgb)


def test_an_image_interrupted_inside_a_sample_is_no_pass(tmp_path, capsys):
    """Images of more than TARGET_PATHS pixels trace a sample in pixel chunks: stopped between
    two, some pixels hold one sample more. Its header says so, and merge refuses it."""
    from photometria.io.images import write_exr
    from photometria.trace.path import TARGET_PATHS
    W = 513
    H = -(-TARGET_PATHS // W)
    scene = pm.Scene(render=pm.RenderSettings(width=W, height=H, renderer="path", spp=2, background=(0.5, 0.5, 0.5)))
    cs = compile_scene(scene, scene.render)
    acc = PathAccumulator(cs, None, 1)

    def stop(stage, fraction):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        acc.add(2, progress=stop)
    attrs = acc.attributes()
    assert "photometria:spp" not in attrs and "photometria:incomplete" in attrs
    a = tmp_path / "a.exr"
    write_exr(a, acc.result()[0], attrs)
    whole = PathAccumulator(cs, None, 1, sample_offset=4)
    whole.add(1)
    b = tmp_path / "b.exr"
    write_exr(b, whole.result()[0], whole.attributes())
    _refused(capsys, b, a, "-o", tmp_path / "out.exr", what="interrupted render")
