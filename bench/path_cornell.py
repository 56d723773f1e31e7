"""Path tracer benchmark: Cornell boxes at 256×256, samples per second and noise (RMSE) per spp.

Two scenes:

* ``measured`` — examples/cornell.toml, the Cornell box at its measured size (photometria only);
* ``mitsuba`` — Mitsuba 3's own ``mi.cornell_box()``, rebuilt triangle for triangle from the
  scene Mitsuba describes (bench/peer_mitsuba.py --scene), so that both renderers draw the same
  thing and can be compared at equal noise.

For each spp (64 and 256 by default) the image is rendered in ``--repeat`` rounds (after a
warm-up render that compiles the numba kernels); its RMSE (linear radiance, over all pixels and
channels) is taken against a long reference render (``--ref-spp``, 4096 by default, another
seed) cached under bench/ (``path_cornell_ref_*.npy``). Efficiency is 1/(RMSE²·seconds): the
higher, the less time to a given noise. Each round renders photometria at ``--threads``, then
at 1 thread (the scaling; also its CPU time, which stays flat when the threads add no work), then
each Mitsuba variant, back to back, with the round number as seed.

Mitsuba, when ``--mitsuba-python`` names a Python that has it (bench/peer_mitsuba.py says how to
set one up), runs as a warm server (peer_mitsuba.py --serve) that renders the ``mitsuba`` scene
when asked, so its renders interleave with photometria's on a machine whose load drifts; its
images are measured against the same reference. The summary prints, per spp, photometria's
samples per second at equal noise as a ratio to Mitsuba's (the median of the per-round ratios
of 1/(RMSE²·s)), the plain samples-per-second ratio, both RMSEs at equal spp, and the mean of
each image against the reference's (bias). Without Mitsuba the script prints the figures of
shared/PEERS.md, labelled as such.

    python bench/path_cornell.py                                   # both scenes, photometria only
    python bench/path_cornell.py --mitsuba-python "$MITSUBA_ENV"/bin/python
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PEERS = {"llvm_ad_rgb": 3.4e6, "scalar_rgb": 1.1e6}   # shared/PEERS.md, Msamples/s on the 2-core machine


def parse():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", choices=("measured", "mitsuba", "both"), default="both")
    ap.add_argument("--spp", type=int, nargs="+", default=[64, 256])
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--max-depth", type=int, default=7, help="photometria's (Mitsuba's max_depth 8 = 7 here)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--mitsuba-python", default=None, help="a Python with mitsuba installed")
    ap.add_argument("--mitsuba-variants", nargs="+", default=["llvm_ad_rgb", "scalar_rgb"])
    ap.add_argument("--no-scaling", action="store_true", help="skip the 1-thread renders")
    ap.add_argument("--json", default=None, help="also write the results here")
    return ap.parse_args()


# ----------------------------------------------------------------------------------------------
# Scenes


def mitsuba_description(python):
    """mi.cornell_box() as plain data: from the peer if there is one, else the copy beside this file."""
    cached = HERE / "mitsuba_cornell_box.json"
    if python:
        out = subprocess.run([python, str(HERE / "peer_mitsuba.py"), "--scene"], check=True,
                             capture_output=True, text=True).stdout
        desc = json.loads(out)
        cached.write_text(json.dumps(desc, indent=1) + "\n")
        return desc
    return json.loads(cached.read_text())


def mitsuba_scene(desc, pm, np):
    """photometria's Scene of Mitsuba's Cornell box: rectangles [-1, 1]² (normal +z) and cubes
    [-1, 1]³ through their to_world matrices, one-sided emitter, diffuse materials."""
    rect = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    rect_faces = np.array([[0, 1, 2], [0, 2, 3]])
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    cube_faces = np.array([f for a, b, c, d in quads for f in ((a, b, c), (a, c, d))])
    objects = []
    for s in desc["shapes"]:
        M = np.array(s["to_world"])
        V, F = (rect, rect_faces) if s["type"] == "rectangle" else (cube, cube_faces)
        P = V @ M[:3, :3].T + M[:3, 3]
        if s["type"] == "rectangle":
            # Wind the triangles so that their normal is Mitsuba's, the transformed +z.
            n = np.linalg.inv(M[:3, :3]).T @ np.array([0.0, 0.0, 1.0])
            g = np.cross(P[1] - P[0], P[2] - P[0])
            if g @ n < 0:
                F = F[:, ::-1]
        mat = pm.Material(kd=tuple(s["reflectance"]), emission=tuple(s["radiance"]) if "radiance" in s else None,
                          name=s["name"])
        objects.append(pm.Object(vertices=P, faces=F, normals="face", material=mat, name=s["name"]))
    c = desc["camera"]
    camera = pm.Camera(position=tuple(c["position"]), look_at=tuple(c["look_at"]), up=tuple(c["up"]), fov=c["fov"])
    return pm.Scene(camera=camera, objects=tuple(objects),
                    render=pm.RenderSettings(width=c["width"], height=c["height"], renderer="path"))


# ----------------------------------------------------------------------------------------------
# Measuring


def rmse(a, b, np):
    return float(np.sqrt(np.mean((np.asarray(a, np.float64) - np.asarray(b, np.float64)) ** 2)))


def reference(name, scene, args, render, np):
    path = HERE / f"path_cornell_ref_{name}_{args.ref_spp}spp_d{args.max_depth}.npy"
    if path.exists():
        return np.load(path)
    print(f"[{name}] rendering the reference, {args.ref_spp} spp (cached in {path.name}) ...", flush=True)
    t0 = time.perf_counter()
    img = render(scene, spp=args.ref_spp, max_depth=args.max_depth, seed=987654321, threads=args.threads)
    print(f"[{name}] reference: {time.perf_counter() - t0:.1f} s", flush=True)
    np.save(path, img.rgb)
    return img.rgb


class Photometria:
    """photometria's path tracer on one scene: ``render(spp, seed, threads)`` → (rgb, wall s, CPU s, stats)."""

    def __init__(self, scene, args, render):
        from photometria.compile import compile_scene
        from photometria.trace.rays import RayScene
        self.scene, self.args = scene, args
        render(scene, spp=1, max_depth=args.max_depth, threads=args.threads)      # compile the kernels
        cs = compile_scene(scene, scene.render.with_overrides(max_depth=args.max_depth))
        self.rays = RayScene(cs.positions, cs.faces)

    def render(self, spp, seed, threads):
        from photometria.compile import compile_scene
        from photometria.trace.path import render_path
        st = self.scene.render.with_overrides(spp=spp, max_depth=self.args.max_depth, seed=seed, threads=threads)
        cs = compile_scene(self.scene, st)
        stats = {}
        c0, t0 = time.process_time(), time.perf_counter()
        rgb, _aovs = render_path(cs, self.rays, threads, stats=stats)
        return rgb, time.perf_counter() - t0, time.process_time() - c0, stats


class MitsubaServer:
    """A warm Mitsuba renderer in the peer's Python (bench/peer_mitsuba.py --serve)."""

    def __init__(self, args, variant, spp):
        env = dict(os.environ)
        if "DRJIT_LIBLLVM_PATH" not in env:
            for cand in ("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1", "/usr/lib/llvm-19/lib/libLLVM.so.1"):
                if Path(cand).exists():
                    env["DRJIT_LIBLLVM_PATH"] = cand
                    break
        self.variant = variant
        self.tmp = tempfile.TemporaryDirectory()
        cmd = [args.mitsuba_python, str(HERE / "peer_mitsuba.py"), "--serve", "--variant", variant, "--spp", str(spp),
               "--max-depth", str(args.max_depth + 1)]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"mitsuba {variant} did not start")

    def render(self, spp, seed, np):
        out = Path(self.tmp.name) / "img.npy"
        self.proc.stdin.write(json.dumps({"spp": spp, "seed": seed, "out": str(out)}) + "\n")
        self.proc.stdin.flush()
        r = json.loads(self.proc.stdout.readline())
        return np.load(out), r["seconds"]

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()
        self.tmp.cleanup()


def control_speedup(threads):
    """Wall-clock speed-up of a trivially parallel numba loop from 1 to ``threads`` threads, now:
    what the machine's load leaves for any threaded code (about ``threads`` on an idle machine)."""
    import threading
    import numpy as np
    from numba import njit

    @njit(nogil=True, cache=False)
    def spin(n, out):
        s = 0.0
        for r in range(n):
            s += np.sqrt(r * 1.0001)
        out[0] = s

    def run(nt, n=40_000_000):
        outs = [np.zeros(1) for _ in range(nt)]
        ths = [threading.Thread(target=spin, args=(n // nt, outs[i])) for i in range(nt)]
        t0 = time.perf_counter()
        for t in ths:
            t.start()
        for t in ths:
            t.join()
        return time.perf_counter() - t0

    run(1, 10)
    return run(1) / run(threads)


def _schedstat():
    """Per thread of this process: (seconds running, seconds waiting for a CPU) from Linux's
    /proc/self/task/*/schedstat; {} elsewhere."""
    out = {}
    base = "/proc/self/task"
    if not os.path.isdir(base):
        return out
    for tid in os.listdir(base):
        try:
            with open(f"{base}/{tid}/schedstat") as f:
                run, wait, _ = f.read().split()
            out[tid] = (int(run) / 1e9, int(wait) / 1e9)
        except (OSError, ValueError):
            pass
    return out


def scheduled(fn):
    """Run ``fn()`` and watch its threads: returns (its result, [(running s, waiting s, blocked s)]
    per thread that worked for more than a tenth of the time). A thread that is neither running
    nor waiting for a CPU is blocked (a lock, I/O): parallel code that scales has none."""
    import threading
    samples, done = [], threading.Event()

    def watch():
        while not done.is_set():
            samples.append((time.perf_counter(), _schedstat()))
            time.sleep(0.02)

    w = threading.Thread(target=watch)
    w.start()
    try:
        result = fn()
    finally:
        done.set()
        w.join()
    first, last = {}, {}
    for t, snap in samples:
        for tid, v in snap.items():
            first.setdefault(tid, (t, v))
            last[tid] = (t, v)
    rows = []
    for tid, (t0, (r0, q0)) in first.items():
        t1, (r1, q1) = last[tid]
        run, wait = r1 - r0, q1 - q0
        if str(tid) != str(w.native_id) and run > 0.1 * max(t1 - t0, 1e-9):
            rows.append((run, wait, max(0.0, (t1 - t0) - run - wait)))
    return result, rows


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def row(renderer, name, spp, seconds, errors, ref, npix, np, rays_per_sample=None, extra=None):
    sec = median(seconds)
    e = median(errors)
    r = {"renderer": renderer, "scene": name, "spp": spp, "seconds": sec, "samples_per_second": npix * spp / sec,
         "rays_per_sample": rays_per_sample, "rmse": e, "rel_rmse": e / float(np.mean(ref)),
         "efficiency": 1.0 / (e * e * sec)}
    r.update(extra or {})
    return r


def bench(name, scene, ref, args, render, np):
    """Rounds of back-to-back renders: photometria at ``--threads``, at 1 thread (scaling), then
    each Mitsuba variant (mitsuba scene, with ``--mitsuba-python``), seed = round. Medians over
    the rounds; the ratios are medians of the per-round ratios (the load of a shared machine
    drifts between rounds, not much within one)."""
    pm_ = Photometria(scene, args, render)
    npix = scene.render.width * scene.render.height
    rows, summary = [], []
    variants = args.mitsuba_variants if (name == "mitsuba" and args.mitsuba_python) else []
    for spp in args.spp:
        servers = [MitsubaServer(args, v, spp) for v in variants]
        p_sec, p_err, p_cpu, s1_sec, s1_cpu, p_mean, control, sched = [], [], [], [], [], [], [], []
        m_mean = {v: [] for v in variants}
        m_sec = {v: [] for v in variants}
        m_err = {v: [] for v in variants}
        ratios = {v: [] for v in variants}
        sps_ratios = {v: [] for v in variants}
        stats = {}
        try:
            for r in range(args.repeat):
                (rgb, sec, cpu, stats), workers = scheduled(lambda: pm_.render(spp, r, args.threads))
                if workers:
                    sched.append(workers)
                p_sec.append(sec)
                p_cpu.append(cpu)
                p_err.append(rmse(rgb, ref, np))
                p_mean.append(float(np.mean(rgb, dtype=np.float64)))
                if args.threads > 1 and not args.no_scaling:
                    _rgb1, sec1, cpu1, _ = pm_.render(spp, r, 1)
                    s1_sec.append(sec1)
                    s1_cpu.append(cpu1)
                    control.append(control_speedup(args.threads))
                for srv in servers:
                    img, msec = srv.render(spp, r, np)
                    e = rmse(img, ref, np)
                    m_sec[srv.variant].append(msec)
                    m_err[srv.variant].append(e)
                    m_mean[srv.variant].append(float(np.mean(img, dtype=np.float64)))
                    ratios[srv.variant].append((e * e * msec) / (p_err[-1] ** 2 * sec))
                    sps_ratios[srv.variant].append(msec / sec)
        finally:
            for srv in servers:
                srv.close()
        rows.append(row("photometria", name, spp, p_sec, p_err, ref, npix, np, stats["rays"] / stats["paths"]))
        if s1_sec:
            rows.append(row("photometria, 1 thread", name, spp, s1_sec, p_err, ref, npix, np,
                            stats["rays"] / stats["paths"]))
            summary.append(f"[{name} {spp} spp] 1 → {args.threads} threads: wall-clock speed-up "
                           f"{median([a / b for a, b in zip(s1_sec, p_sec)]):.2f}×, CPU time "
                           f"{median(p_cpu) / median(s1_cpu):.2f}× the 1-thread render's "
                           f"(1.00 = no parallel overhead); in the same rounds a trivially parallel "
                           f"numba loop scales {median(control):.2f}× (what the machine's load leaves)")
        ref_mean = float(np.mean(ref, dtype=np.float64))
        means = f"photometria {median(p_mean) / ref_mean - 1:+.2%}" + "".join(
            f", mitsuba {v} {median(m_mean[v]) / ref_mean - 1:+.2%}" for v in variants)
        summary.append(f"[{name} {spp} spp] image mean against the reference's ({ref_mean:.5f}): {means}")
        if sched and s1_cpu:
            # On an idle machine the render would take about as long as its busiest worker runs.
            busiest = [max(w[0] for w in ws) for ws in sched]
            blocked = median([sum(w[2] for w in ws) / max(sum(w[0] + w[1] + w[2] for w in ws), 1e-9) for ws in sched])
            waiting = median([sum(w[1] for w in ws) / max(sum(w[0] + w[1] + w[2] for w in ws), 1e-9) for ws in sched])
            summary.append(f"[{name} {spp} spp] {args.threads} threads, from the scheduler: the working threads "
                           f"waited for a CPU {waiting:.0%} of their time and were blocked {blocked:.0%}; the "
                           f"1-thread render's CPU time over the busiest thread's running time, the speed-up an "
                           f"idle machine would give: {median([c / b for c, b in zip(s1_cpu, busiest)]):.2f}×")
        for v in variants:
            rows.append(row(f"mitsuba {v}", name, spp, m_sec[v], m_err[v], ref, npix, np))
            summary.append(f"[{name} {spp} spp] photometria / mitsuba {v}: {median(ratios[v]):.2f}× the samples per "
                           f"second at equal noise (1/(RMSE²·s), median of {args.repeat} back-to-back pairs; "
                           f"samples per second {median(sps_ratios[v]):.2f}×, RMSE at equal spp "
                           f"{median(p_err):.4f} vs {median(m_err[v]):.4f})")
    return rows, summary


def show(rows):
    print(f"{'renderer':24s} {'scene':9s} {'spp':>5s} {'s':>7s} {'Msamples/s':>10s} {'rays/smp':>8s} "
          f"{'RMSE':>8s} {'rel RMSE':>8s} {'1/(RMSE²·s)':>11s}")
    for r in rows:
        rps = f"{r['rays_per_sample']:.2f}" if r.get("rays_per_sample") else "-"
        print(f"{r['renderer']:24s} {r['scene']:9s} {r['spp']:5d} {r['seconds']:7.2f} "
              f"{r['samples_per_second'] / 1e6:10.2f} {rps:>8s} {r['rmse']:8.4f} {r['rel_rmse']:8.4f} "
              f"{r['efficiency']:11.1f}")


def main():
    args = parse()
    sys.path.insert(0, str(ROOT / "src"))
    import numpy as np
    import photometria as pm
    from photometria.rendering import render

    rows, summary = [], []
    scenes = ("measured", "mitsuba") if args.scene == "both" else (args.scene,)
    for name in scenes:
        if name == "measured":
            scene = pm.load_scene(ROOT / "examples" / "cornell.toml")
        else:
            scene = mitsuba_scene(mitsuba_description(args.mitsuba_python), pm, np)
        ref = reference(name, scene, args, render, np)
        r, s = bench(name, scene, ref, args, render, np)
        rows += r
        summary += s
    print(f"\n256×256, photometria max_depth {args.max_depth} (= Mitsuba max_depth {args.max_depth + 1}), "
          f"{args.threads} threads, median of {args.repeat}; RMSE against {args.ref_spp} spp of photometria")
    show(rows)
    print()
    for line in summary:
        print(line)
    if not args.mitsuba_python:
        print("\nMitsuba 3.9.1 not run here; shared/PEERS.md's figures for mi.cornell_box() on the 2-core "
              "machine (not measured in this run):")
        for v, s in PEERS.items():
            print(f"  mitsuba {v:12s} {s / 1e6:.1f} Msamples/s (PEERS.md)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
