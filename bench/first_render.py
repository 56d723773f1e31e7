"""How long the first render of the demo scene takes in a fresh process, numba compilation included.

Each measurement is a new Python process (this interpreter, photometria importable) with
``NUMBA_CACHE_DIR`` pointing at a folder made for this run:

* **cold** — the folder is empty, so every ``@njit(cache=True)`` kernel is compiled;
* **warm** — the same folder again, after the cold run filled it, so the kernels load from the cache.

It also reports each process's CPU seconds (compilation runs on one thread, so on a machine
shared with other jobs the CPU time is close to the wall time a quiet machine would take) and
the load average when it ended.

The child reports the time to ``import photometria``, to build the demo scene
(``photometria.demo.demo_scene()``), the first ``render`` (with its per-stage times from
``progress=``, so one sees which stage's kernels cost most to compile or load), and a second
render in the same process (nothing left to compile: the steady state). The parent adds the
process's whole wall time, interpreter start-up included. Usage (from the repository root,
photometria's venv active):

    python bench/first_render.py                 # 1 cold + 2 warm processes, the demo's 640×480
    python bench/first_render.py --warm 3 --width 1920 --height 1080 --keep-cache

Not part of the photometria package; see bench/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import photometria
from photometria.demo import demo_scene
render = photometria.render  # the function, kept before any render can rebind the attribute
t1 = time.perf_counter()
overrides = json.loads(sys.argv[1])
feature = sys.argv[2] if len(sys.argv) > 2 else "demo"
scene = demo_scene()
if feature == "area":  # the demo under a rectangle, a disk, a polygon and an emissive sphere
    from dataclasses import replace
    from photometria import AreaLight, Material, Object
    scene = replace(scene, lights=scene.lights + (
        AreaLight(shape="rectangle", center=(0.0, 3.0, 0.5), u=(1.0, 0.0, 0.0), v=(0.0, 0.0, 0.6), intensity=3.0),
        AreaLight(shape="disk", center=(-1.5, 2.5, 1.0), normal=(0.3, -1.0, 0.0), radius=0.3, intensity=4.0),
        AreaLight(shape="polygon", vertices=((1.0, 2.8, -0.5), (2.0, 2.8, -0.5), (1.5, 2.8, 0.5)), intensity=2.0)),
        objects=scene.objects + (Object(shape="sphere", params={"radius": 0.15, "segments": 8}, translate=(0.0, 1.6, 1.2),
                                        material=Material(kd=0.2, emission=(2.0, 1.8, 1.5))),))
# Smaller frames for the slower renderers: what is timed here is the compilation, not the frame.
if feature == "area":
    overrides = dict({"width": 160, "height": 120, "area_samples": 16}, **overrides)
if feature == "path":
    overrides = dict({"width": 320, "height": 240}, **overrides, renderer="path", spp=4)
t2 = time.perf_counter()

def timed():
    marks = [("start", time.perf_counter())]

    def progress(stage, fraction=None):
        if fraction is None:  # a stage has ended (a fraction is a report within a stage)
            marks.append((stage, time.perf_counter()))

    img = render(scene, progress=progress, **overrides)
    marks.append(("Image()", time.perf_counter()))
    stages = {marks[i][0]: marks[i][1] - marks[i - 1][1] for i in range(1, len(marks))}
    return marks[-1][1] - marks[0][1], stages, img

first, first_stages, img = timed()
second, second_stages, _ = timed()
import numba
try:
    from photometria.kernel_cache import prebuilt_dir
    prebuilt = str(prebuilt_dir())
except ImportError:  # a tree from before the prebuilt cache
    prebuilt = "None"
print(json.dumps({"feature": feature, "prebuilt": prebuilt, "import": t1 - t0, "scene": t2 - t1, "first": first, "first_stages": first_stages,
                  "second": second, "second_stages": second_stages, "size": [img.width, img.height],
                  "numba": numba.__version__, "threads": numba.get_num_threads(),
                  "cache_dir": numba.config.CACHE_DIR}))
"""


def run_child(cache_dir, overrides, python=sys.executable, feature="demo", prebuilt=False, cwd=None):
    """One fresh process. ``cache_dir``: its NUMBA_CACHE_DIR (None: numba's default places);
    ``prebuilt``: whether an installed wheel's prebuilt kernels may be used."""
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    if not prebuilt:
        env["PHOTOMETRIA_PREBUILT_KERNELS"] = "0"
    else:
        env.pop("PHOTOMETRIA_PREBUILT_KERNELS", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([python, "-c", CHILD, json.dumps(overrides), feature], env=env,
                          capture_output=True, text=True, cwd=cwd)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"child failed:\n{proc.stderr[-4000:]}")
    row = json.loads(proc.stdout.strip().splitlines()[-1])
    row["process"] = wall
    # CPU seconds of the whole process (all threads): compilation is single-threaded, so on a
    # machine shared with other jobs this is close to what the wall time would be on a quiet one.
    row["process_cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    row["load"] = os.getloadavg()[0]
    return row


def cache_size(path):
    n = size = 0
    for root, _, files in os.walk(path):
        for f in files:
            n += 1
            size += os.path.getsize(os.path.join(root, f))
    return n, size


def _tree(ref, dest):
    """The repository's working tree (``ref`` None, without ignored files such as .venv/ and
    build/) or the commit ``ref``, copied into ``dest``."""
    root = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                          check=True, cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    os.makedirs(dest)
    if ref is not None:
        archive = subprocess.run(["git", "archive", ref], capture_output=True, check=True, cwd=root).stdout
        subprocess.run(["tar", "-x", "-C", dest], input=archive, check=True)
        return dest
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           capture_output=True, check=True, cwd=root).stdout.decode().split("\0")
    for f in filter(None, files):
        if os.path.isfile(os.path.join(root, f)):
            os.makedirs(os.path.dirname(os.path.join(dest, f)), exist_ok=True)
            shutil.copy2(os.path.join(root, f), os.path.join(dest, f))
    return dest


def _timed(cmd, cwd, env=None):
    """(wall s, CPU s of the process and its children, completed process)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, shell=isinstance(cmd, str))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{cmd} failed:\n{(proc.stdout + proc.stderr)[-4000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), proc


def fresh_install(label, ref, work, overrides):
    """The README's install command in a new virtual environment, then its render command, then
    the first demo, area-light and path-traced renders (each a new process), with the installed
    package's kernel cache and, for comparison, with an empty one."""
    tree = _tree(ref, os.path.join(work, label))
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "NUMBA_CACHE_DIR", "PYTHONPATH")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep) if "/.venv/" not in p + "/")
    venv = os.path.join(tree, ".venv")
    row = {"label": label, "ref": ref or "working tree"}
    row["install"], row["install_cpu"], _ = _timed(
        "python3 -m venv .venv && . .venv/bin/activate && pip install -q .", tree, env)
    run_env = dict(env, PATH=os.path.join(venv, "bin") + os.pathsep + env["PATH"])
    row["readme_render"], row["readme_render_cpu"], _ = _timed(
        [os.path.join(venv, "bin", "photometria"), "render", "-o", os.path.join(work, f"{label}-demo.png")],
        work, run_env)
    python = os.path.join(venv, "bin", "python")
    for feature in ("demo", "area", "path"):
        # numba's default places (for a tree without a prebuilt cache: __pycache__ in the
        # installed package, which the README's render has just filled for the demo's kernels)
        row[f"after_install_{feature}"] = run_child(None, overrides, python, feature, prebuilt=True, cwd=work)
    for feature in ("demo", "area", "path"):
        cold = tempfile.mkdtemp(prefix="photometria-numba-cold-", dir=work)
        row[f"cold_{feature}"] = run_child(cold, overrides, python, feature, prebuilt=False, cwd=work)
    return row


def main_fresh_install(args, overrides):
    work = tempfile.mkdtemp(prefix="photometria-fresh-install-")
    rows = []
    try:
        if args.baseline:
            rows.append(fresh_install("baseline", args.baseline, work, overrides))
        rows.append(fresh_install("tree", None, work, overrides))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"# fresh installs (the README's `pip install .` in a new venv), numba {rows[-1]['cold_demo']['numba']}, "
          f"{rows[-1]['cold_demo']['threads']} thread(s); load average at the end {os.getloadavg()[0]:.1f}")
    print()
    print("| s (CPU s) | " + " | ".join(f"{r['label']} ({r['ref']})" for r in rows) + " |")
    print("| --- |" + " ---: |" * len(rows))

    def cell(r, key):
        v = r[key]
        return f"{v['process']:.2f} ({v['process_cpu']:.2f})" if isinstance(v, dict) else f"{v:.1f} ({r[key + '_cpu']:.1f})"

    for key, name in (("install", "`pip install .`"),
                      ("readme_render", "then `photometria render -o demo.png`, whole process"),
                      ("after_install_demo", "then the demo, first render, whole process"),
                      ("after_install_area", "then the demo + area lights (160×120, 16 area samples), whole process"),
                      ("after_install_path", "then the demo path-traced (320×240, 4 spp), whole process"),
                      ("cold_demo", "empty numba cache: the demo"),
                      ("cold_area", "empty numba cache: area lights"),
                      ("cold_path", "empty numba cache: the path tracer")):
        print(f"| {name} | " + " | ".join(cell(r, key) for r in rows) + " |")
    print()
    print("first render() minus second render() in the same process (compiling or loading kernels), s:")
    print("| | " + " | ".join(r["label"] for r in rows) + " |")
    print("| --- |" + " ---: |" * len(rows))
    for key in ("after_install_demo", "after_install_area", "after_install_path", "cold_demo", "cold_area",
                "cold_path"):
        print(f"| {key} | " + " | ".join(f"{r[key]['first'] - r[key]['second']:.2f}" for r in rows) + " |")
    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump(rows, fh, indent=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description="Time the first render of the demo scene in fresh processes.")
    ap.add_argument("--warm", type=int, default=2, help="warm-cache processes after the cold one (median)")
    ap.add_argument("--width", type=int, help="override the demo's width")
    ap.add_argument("--height", type=int, help="override the demo's height")
    ap.add_argument("--keep-cache", action="store_true", help="leave the cache folder in place (its path is printed)")
    ap.add_argument("--json-out", metavar="FILE", help="write the results as JSON")
    ap.add_argument("--fresh-install", action="store_true",
                    help="install the working tree as the README says into a new venv and time that and the "
                         "first renders after it (demo, area lights, path tracer), against an empty cache too")
    ap.add_argument("--baseline", metavar="REF",
                    help="with --fresh-install: do the same for commit REF first (e.g. main), for a same-run comparison")
    args = ap.parse_args(argv)
    overrides = {k: v for k, v in (("width", args.width), ("height", args.height)) if v is not None}
    if args.fresh_install:
        return main_fresh_install(args, overrides)

    cache = tempfile.mkdtemp(prefix="photometria-numba-cache-")
    try:
        cold = run_child(cache, overrides)
        n_files, n_bytes = cache_size(cache)
        warm = [run_child(cache, overrides) for _ in range(args.warm)]
    finally:
        if not args.keep_cache:
            shutil.rmtree(cache, ignore_errors=True)

    w, h = cold["size"]
    print(f"# demo scene {w}x{h}, numba {cold['numba']}, {cold['threads']} thread(s); "
          f"NUMBA_CACHE_DIR={cache}{' (kept)' if args.keep_cache else ' (removed)'}; "
          f"cold run left {n_files} cache files, {n_bytes / 1e6:.1f} MB")

    def med(key):
        return statistics.median(r[key] for r in warm) if warm else float("nan")

    print()
    print(f"| s | cold cache | warm cache (median of {len(warm)}) |")
    print("| --- | ---: | ---: |")
    for key, label in (("process", "whole process (interpreter start-up included)"),
                       ("process_cpu", "whole process, CPU seconds (all threads)"),
                       ("load", "load average (1 min) when it ended"),
                       ("import", "import photometria"), ("scene", "demo_scene()"),
                       ("first", "first render()"), ("second", "second render(), same process")):
        print(f"| {label} | {cold[key]:.2f} | {med(key):.2f} |")
    print()
    print("first render() by stage (s):")
    print("| stage | cold cache | warm cache | second render |")
    print("| --- | ---: | ---: | ---: |")
    for stage in cold["first_stages"]:
        wv = statistics.median(r["first_stages"].get(stage, 0.0) for r in warm) if warm else float("nan")
        print(f"| {stage} | {cold['first_stages'][stage]:.2f} | {wv:.2f} | "
              f"{cold['second_stages'].get(stage, 0.0):.3f} |")
    print("\n(the first stage's time includes settings, compile_scene and the Embree scene, which render() does "
          "before rasterizing)")
    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump({"cold": cold, "warm": warm, "cache_files": n_files, "cache_bytes": n_bytes}, fh, indent=1)


if __name__ == "__main__":
    main()
