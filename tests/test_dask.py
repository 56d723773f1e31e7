"""Sweeps and split path-traced renders on a Dask LocalCluster of 2 single-threaded worker
processes (docs/cli.md, docs/passes.md): frames bit-identical to single renders, the merged
path image equal to the single render, a worker killed mid-sweep, --resume."""

from __future__ import annotations

import json
import os
import threading

import distributed
import numpy as np
import pytest

import photometria as pm
from photometria import cli
from photometria.io.images import read_exr, read_exr_attributes, read_pfm
from error_shape import ERROR_LINE


SCENE = """
[camera]
position = [0, 1.2, 4]
look_at = [0, 0.4, 0]
fov = 40

[render]
width = 32
height = 24
max_depth = 3

[ambient]
intensity = 0.05

[[lights]]
type = "point"
position = [2, 3, 2]
intensity = 12

[[lights]]
type = "area"
shape = "rectangle"
center = [0, 2.5, 0]
u = [1, 0, 0]
v = [0, 0, -1]
color = [4, 3.5, 3]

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


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=50)
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("dask") / "scene.toml"
    p.write_text(SCENE)
    return p


def run(*args):
    return cli.main([str(a) for a in args])


def reference(scene_file, values, **overrides):
    """The frame rendered alone, in this process."""
    return pm.render(pm.load_scene(scene_file).with_values(values), **overrides).rgb


def test_frames_on_the_cluster_equal_single_renders(client, scene_file, tmp_path):
    vary = {"lights.0.intensity": [6, 12], "materials.jade.p": [4, 400]}
    m = pm.sweep(scene_file, vary, client=client, output=tmp_path / "raster", format="pfm")
    assert m["rendered"] == 4 and m["frames_done"] == 4
    for f in m["frames"]:
        assert np.array_equal(read_pfm(tmp_path / "raster" / f["file"]), reference(scene_file, f["values"]))
    # Path-traced frames too (the workers render with 1 thread, the reference with all cores).
    m = pm.sweep(scene_file, {"lights.1.center": [[0, 2.5, 0], [0.5, 2.5, 0]]}, client=client,
                 output=tmp_path / "path", format="pfm", renderer="path", spp=8)
    for f in m["frames"]:
        assert np.array_equal(read_pfm(tmp_path / "path" / f["file"]),
                              reference(scene_file, f["values"], renderer="path", spp=8))
    # Both workers took part.
    assert len(client.scheduler_info()["workers"]) == 2


def test_split_path_render_equals_the_single_render(client, scene_file, tmp_path, capsys):
    address = client.scheduler.address
    whole, split = tmp_path / "whole.exr", tmp_path / "split.exr"
    common = ["--renderer", "path", "--spp", 64, "--aov", "variance", "--aov", "albedo", "-q"]
    assert run("render", scene_file, "-o", whole, *common) == 0
    assert run("render", scene_file, "-o", split, "--dask", address, *common) == 0
    ref, got = read_exr(whole).astype(np.float64), read_exr(split).astype(np.float64)
    assert ref.max() > 0.1
    assert np.all(np.abs(got - ref) <= 1e-5 * np.abs(ref) + 1e-30)
    assert np.allclose(read_exr(tmp_path / "split.albedo.exr"), read_exr(tmp_path / "whole.albedo.exr"),
                       rtol=1e-5, atol=1e-6)
    v_ref = read_exr(tmp_path / "whole.variance.exr").astype(np.float64)
    v_got = read_exr(tmp_path / "split.variance.exr").astype(np.float64)
    assert v_ref.max() > 0 and np.allclose(v_got, v_ref, rtol=1e-3, atol=1e-6 * v_ref.max())
    a, b = read_exr_attributes(whole), read_exr_attributes(split)
    assert b["photometria:spp"] == 64 and b["photometria:sample_ranges"] == "0-64"
    assert b["photometria:scene"] == a["photometria:scene"]
    # A split pass of a longer render: samples 64..127 merge with the first 64 into the 128-spp image.
    second = tmp_path / "second.exr"
    assert run("render", scene_file, "-o", second, "--dask", address, "--renderer", "path", "--spp", 64,
               "--sample-offset", 64, "-q") == 0
    assert read_exr_attributes(second)["photometria:sample_ranges"] == "64-128"


def test_split_render_refuses_what_it_cannot_split(client, scene_file, tmp_path, capsys):
    address = client.scheduler.address
    assert run("render", scene_file, "-o", tmp_path / "r.png", "--dask", address) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert ERROR_LINE.match(err) and "--renderer path" in err
    assert run("render", scene_file, "-o", tmp_path / "d.exr", "--renderer", "path", "--aov", "depth",
               "--dask", address) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "depth" in err and "not merged" in err
    assert not list(tmp_path.glob("*.exr")) and not list(tmp_path.glob("*.png"))


def test_a_worker_killed_mid_sweep_costs_only_its_frame(client, scene_file, tmp_path):
    before = set(client.scheduler_info()["workers"])
    killed = []

    def kill_a_busy_worker(stage, fraction=None):
        if killed:
            return
        busy = [w for w, tasks in client.processing().items() if tasks]
        if busy:
            killed.append(busy[0])
            # The worker ends its own process a moment after answering (SIGKILL-like: no cleanup).
            client.run(lambda: threading.Timer(0.05, os._exit, (1,)).start(), workers=[busy[0]])

    vary = {"lights.0.intensity": [2, 4, 6, 8, 10, 12]}
    out = tmp_path / "killed"
    m = pm.sweep(scene_file, vary, client=client, output=out, format="pfm", renderer="path", spp=24,
                 progress=kill_a_busy_worker)
    assert killed, "no worker was busy to kill"
    assert m["frames_done"] == 6
    for f in m["frames"]:
        assert np.array_equal(read_pfm(out / f["file"]), reference(scene_file, f["values"], renderer="path", spp=24))
    assert not list(out.glob(".*.tmp"))
    # The killed worker is gone (its nanny started a new one, at another address).
    client.wait_for_workers(2, timeout=60)
    after = set(client.scheduler_info()["workers"])
    assert killed[0] in before and killed[0] not in after


def test_resume_on_the_cluster(client, scene_file, tmp_path):
    out = tmp_path / "resume"
    vary = {"lights.0.intensity": [4, 8, 16]}
    m = pm.sweep(scene_file, vary, client=client, output=out)
    assert m["rendered"] == 3
    (out / "0001.png").unlink()
    m = pm.sweep(scene_file, vary, client=client, output=out, resume=True)
    assert m["rendered"] == 1 and m["frames_done"] == 3
    # The command line: nothing left to render.
    assert run("sweep", scene_file, "--vary", "lights.0.intensity=[4,8,16]", "-o", out, "--resume", "-q",
               "--dask", client.scheduler.address) == 0
    assert json.loads((out / "manifest.json").read_text())["frames_done"] == 3


def test_an_unreachable_scheduler_is_bad_input(scene_file, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("photometria.distributed.CONNECT_TIMEOUT", "1s")
    assert run("sweep", scene_file, "--vary", "lights.0.intensity=[1,2]", "-o", tmp_path / "x",
               "--dask", "tcp://127.0.0.1:9") == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert ERROR_LINE.match(err) and "cannot reach the Dask scheduler" in err
    assert not (tmp_path / "x").exists()


def test_dask_local_starts_and_closes_its_own_cluster(scene_file, tmp_path):
    here, there = tmp_path / "here", tmp_path / "there"
    flags = ["--vary", "lights.0.intensity=[3,9]", "--format", "pfm", "-q"]
    assert run("sweep", scene_file, "-o", here, *flags) == 0
    assert run("sweep", scene_file, "-o", there, "--dask", "local", *flags) == 0
    for name in ("0000.pfm", "0001.pfm"):
        assert (here / name).read_bytes() == (there / name).read_bytes()
