"""Sweep benchmark: a 64-frame sweep on a Dask LocalCluster against the same frames in one process.

The frames: examples/cornell.toml path-traced (default 64×64, 32 spp, max_depth 4), the light's
intensity swept over 64 values. Run back to back in one script, on one machine:

* ``one process, 1 thread``   — ``photometria.sweep(..., threads=1)``: one core, the unit of work a
  Dask worker does;
* ``one process, all cores``  — ``photometria.sweep(...)``: the path tracer's own threads;
* ``LocalCluster``            — ``photometria.sweep(..., client=Client(LocalCluster(N workers × 1
  thread)))``: frames spread over worker processes, each frame on one core. The cluster's start
  (processes, imports, numba's cached kernels) is timed apart, and the sweep is timed after a
  warm-up sweep of one frame per worker, as the in-process runs are timed after a warm-up frame.

Every run writes its frames to a scratch folder; the LocalCluster frames are checked to be
bit-identical to the in-process ones. Prints the times, the CPU seconds (this process; each
worker process) and the speed-ups, and the load average: on a shared machine the wall-clock
ratio measures the other users as much as the cluster, the CPU seconds do not.

    python bench/sweep_dask.py                      # 64 frames, 2 workers
    python bench/sweep_dask.py --frames 16 --raster # raster frames instead (Dask overhead shows)
"""

from __future__ import annotations

import argparse
import hashlib
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def parse():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=64)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--size", type=int, default=64, help="image width and height")
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--max-depth", type=int, default=4)
    ap.add_argument("--raster", action="store_true", help="raster frames (samples=4) instead of path-traced")
    return ap.parse_args()


def digests(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.glob("*.pfm"))}


def main():
    args = parse()
    import distributed

    import photometria as pm
    scene = ROOT / "examples" / "cornell.toml"
    values = [round(0.5 + 1.5 * i / max(1, args.frames - 1), 6) for i in range(args.frames)]
    vary = {"lights.0.intensity": values}
    settings = dict(width=args.size, height=args.size, format="pfm")
    if args.raster:
        settings.update(renderer="raster", samples=4)
    else:
        settings.update(renderer="path", spp=args.spp, max_depth=args.max_depth)
    kind = "raster, 4 samples" if args.raster else f"path-traced, {args.spp} spp, max_depth {args.max_depth}"
    print(f"{args.frames} frames of examples/cornell.toml, {args.size}×{args.size}, {kind}; "
          f"{os.cpu_count()} cores, {args.workers} workers × 1 thread")

    load0 = f"{os.getloadavg()[0]:.2f}"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        pm.sweep(scene, {"lights.0.intensity": [1.0]}, output=tmp / "warm", **settings)  # kernels compiled or loaded
        times, cpu = {}, {}
        t0, c0 = time.perf_counter(), time.process_time()
        pm.sweep(scene, vary, output=tmp / "one", threads=1, **settings)
        times["one process, 1 thread"] = time.perf_counter() - t0
        cpu["one process, 1 thread"] = time.process_time() - c0
        t0, c0 = time.perf_counter(), time.process_time()
        pm.sweep(scene, vary, output=tmp / "all", **settings)
        times["one process, all cores"] = time.perf_counter() - t0
        cpu["one process, all cores"] = time.process_time() - c0

        t0 = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=40)
        client = distributed.Client(cluster)
        start = time.perf_counter() - t0
        try:
            t0 = time.perf_counter()
            pm.sweep(scene, {"lights.0.intensity": [1.0 + i for i in range(args.workers)]}, client=client,
                     output=tmp / "warm-dask", **settings)
            warm = time.perf_counter() - t0
            c0 = client.run(time.process_time)
            t0 = time.perf_counter()
            pm.sweep(scene, vary, client=client, output=tmp / "dask", **settings)
            times["LocalCluster"] = time.perf_counter() - t0
            c1 = client.run(time.process_time)
            worker_cpu = [c1[w] - c0[w] for w in c0 if w in c1]
            cpu["LocalCluster"] = sum(worker_cpu)
        finally:
            client.close()
            cluster.close()
        same = digests(tmp / "dask") == digests(tmp / "one") == digests(tmp / "all")

    width = max(len(k) for k in times)
    for k, t in times.items():
        print(f"  {k:<{width}}  {t:7.2f} s  {args.frames / t:6.2f} frames/s   CPU {cpu[k]:6.2f} s")
    print(f"  LocalCluster start {start:.2f} s, warm-up sweep (first frame per worker) {warm:.2f} s")
    base1, base_all, dask = times["one process, 1 thread"], times["one process, all cores"], times["LocalCluster"]
    print(f"speed-up of the LocalCluster: {base1 / dask:.2f}× against one process on 1 thread, "
          f"{base_all / dask:.2f}× against one process on all cores "
          f"({(base1 + 0) / (dask + start + warm):.2f}× and {base_all / (dask + start + warm):.2f}× "
          f"with the cluster's start and warm-up)")
    print(f"frames bit-identical across the three runs: {same}")
    # On a machine that other work keeps busy the wall clock says little about parallelism; the
    # CPU seconds say what each worker did. With a free core per worker, the sweep would take
    # about as long as its busiest worker's CPU time.
    print(f"CPU per worker: {', '.join(f'{c:.2f} s' for c in worker_cpu)}; with a free core per worker the "
          f"speed-up would be about {cpu['one process, 1 thread'] / max(worker_cpu):.2f}× against one process on "
          f"1 thread (its CPU time over the busiest worker's)")
    print(f"load average before / after: {load0} / {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
