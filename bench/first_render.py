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
scene = demo_scene()
overrides = json.loads(sys.argv[1])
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
print(json.dumps({"import": t1 - t0, "scene": t2 - t1, "first": first, "first_stages": first_stages,
                  "second": second, "second_stages": second_stages, "size": [img.width, img.height],
                  "numba": numba.__version__, "threads": numba.get_num_threads(),
                  "cache_dir": numba.config.CACHE_DIR}))
"""


def run_child(cache_dir, overrides):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, json.dumps(overrides)], env=env,
                          capture_output=True, text=True)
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


def main(argv=None):
    ap = argparse.ArgumentParser(description="Time the first render of the demo scene in fresh processes.")
    ap.add_argument("--warm", type=int, default=2, help="warm-cache processes after the cold one (median)")
    ap.add_argument("--width", type=int, help="override the demo's width")
    ap.add_argument("--height", type=int, help="override the demo's height")
    ap.add_argument("--keep-cache", action="store_true", help="leave the cache folder in place (its path is printed)")
    ap.add_argument("--json-out", metavar="FILE", help="write the results as JSON")
    args = ap.parse_args(argv)
    overrides = {k: v for k, v in (("width", args.width), ("height", args.height)) if v is not None}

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
