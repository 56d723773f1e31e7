"""photometria's raster renderer against the OpenGL/llvmpipe peer, back to back, on bench/scenes.py.

For each case of ``scenes.CASES`` this script

1. builds a photometria Scene in Python from the very data the peer draws (``scenes.build_mesh``,
   ``CAMERA``, ``LIGHTS``, ``AMBIENT``, ``MATERIAL``, ``RENDER`` plus width/height/shading),
2. times ``photometria.render`` (one warm-up render first, so numba compilation is excluded, then
   the median of ``--repeats`` renders, wall time around the call; before each, the session's kept
   z-buffer and shadow answers are dropped, so every frame is drawn whole), with ``shadows = false`` as
   ``scenes.RENDER`` asks and again with shadows on (the docs' default, an extra column),
3. runs the peer right after it (``peer_llvmpipe.py --json --case K --save DIR`` under the
   interpreter of ``--peer-python`` / ``$PEER_PYTHON``, since moderngl is not a photometria
   dependency; imported directly when this interpreter has moderngl and no peer interpreter is
   named),
4. compares the two images (relative difference Σ|a−b| / Σb per pixel, over pixels both cover).

Steps 2 and 3 (without the shadows column) are repeated ``--rounds`` times (3), back to back:
the ratio reported is the median of the rounds' ratios, each of two medians taken seconds apart,
since this machine's speed drifts by tens of percent over a minute; every round's ratio is
printed too.

Then it prints photometria's per-stage times for the first case (1M triangles, 1920×1080, Phong):
``render(progress=...)`` calls back after rasterize, shading points, shadows, shade and resolve;
``compile_scene`` and the ``RayScene`` (Embree) construction that ``render`` does before
rasterizing are timed by wrapping them in the module that implements ``render``
(``photometria.rendering``) for the duration of the run (the package's files are not changed),
and again on their own. Usage (from the repository root, photometria's venv active):

    python bench/raster_vs_llvmpipe.py --peer-python "$PEERENV"/bin/python
    PEER_PYTHON="$PEERENV"/bin/python python bench/raster_vs_llvmpipe.py --case 0 --repeats 3

Not part of the photometria package; see bench/README.md.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

import scenes  # noqa: E402
import peer_llvmpipe  # noqa: E402  (numpy only at import; moderngl is imported when it renders)

import importlib  # noqa: E402

import photometria as pm  # noqa: E402
import photometria.compile  # noqa: E402
import photometria.trace.rays  # noqa: E402


def _render_module():
    """The module implementing ``pm.render``: ``photometria.rendering`` (older trees:
    ``photometria.render``, whose import rebound the package attribute ``pm.render`` from the
    function to the submodule after the first render)."""
    for name in ("photometria.rendering", "photometria.render"):
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError:
            continue
    raise SystemExit("cannot find the module implementing photometria.render")


RENDER_MODULE = _render_module()
try:
    import photometria.session as _session
    COMPILE_MODULE = _session if hasattr(_session, "compile_scene") else RENDER_MODULE
except ImportError:
    COMPILE_MODULE = RENDER_MODULE
# The function pm.render forwards to (taken from its module, which works in both layouts).
render = RENDER_MODULE.render

STAGES = ("rasterize", "shading points", "shadows", "shade", "resolve")
DEFAULT_PEER_ENVS = tuple(p for p in (os.environ.get("PEERENV"),) if p)  # the peer venv of bench/README.md


# ---------------------------------------------------------------------------------------------
# The scene, in photometria's classes


def make_scene(mesh, width, height, shading, shadows=False):
    """A photometria Scene drawing ``mesh`` = (V, F, N) exactly as the peer does."""
    V, F, N = mesh
    cam = {k: v for k, v in scenes.CAMERA.items() if k not in ("near", "far")}  # GL clip planes only
    lights = []
    for spec in scenes.LIGHTS:
        spec = dict(spec)
        kind = spec.pop("type")
        lights.append({"directional": pm.DirectionalLight, "point": pm.PointLight, "spot": pm.SpotLight}[kind](**spec))
    settings = dict(scenes.RENDER, width=width, height=height, shading=shading, shadows=shadows)
    obj = pm.Object(vertices=V, faces=F, vertex_normals=N, material=pm.Material(**scenes.MATERIAL))
    return pm.Scene(camera=pm.Camera(**cam), lights=lights, ambient=pm.AmbientLight(**scenes.AMBIENT),
                    objects=[obj], render=pm.RenderSettings(**settings))


# ---------------------------------------------------------------------------------------------
# Timing photometria, with its stages


class _Probe:
    """Wraps RENDER_MODULE.compile_scene and photometria.trace.rays.RayScene to time them."""

    def __init__(self):
        self.marks = []

    def mark(self, name, fraction=None):
        # render(progress=) calls progress(stage) when a stage ends; a call with a fraction
        # (the path tracer's share done) is a report within a stage, not an end.
        if fraction is None:
            self.marks.append((name, time.perf_counter()))

    @contextlib.contextmanager
    def installed(self):
        # compile_scene is called from the render session's module (older trees: from render's).
        mod_render, mod_rays = COMPILE_MODULE, photometria.trace.rays
        real_compile, real_rayscene = mod_render.compile_scene, mod_rays.RayScene
        probe = self

        def compile_scene(*a, **k):
            probe.mark("<compile")
            try:
                return real_compile(*a, **k)
            finally:
                probe.mark("compile_scene")

        class RayScene(real_rayscene):
            def __init__(self, *a, **k):
                probe.mark("<rayscene")
                super().__init__(*a, **k)
                probe.mark("RayScene")

        mod_render.compile_scene, mod_rays.RayScene = compile_scene, RayScene
        try:
            yield self
        finally:
            mod_render.compile_scene, mod_rays.RayScene = real_compile, real_rayscene


def forget_kept_layers():
    """Make the next render() draw its frame from scratch, as llvmpipe does every frame: a render
    session keeps the z-buffer, shading points and shadow answers while nothing they depend on
    changes (photometria.raster.frame_cache; older trees keep nothing)."""
    try:
        from photometria.raster.frame_cache import forget
    except ImportError:
        return
    held = getattr(getattr(RENDER_MODULE, "_last", None), "session", None)
    if held is not None:
        forget(held[1]._raster_state)


def timed_render(scene, probe):
    """(seconds, Image, {stage: seconds}) of one render() call, a whole frame drawn."""
    probe.marks = []
    gc.collect()
    forget_kept_layers()
    probe.mark("start")
    img = render(scene, progress=probe.mark, aovs=("depth",))  # the image and its coverage, as the peer draws
    probe.mark("end")
    order = [name for name, _ in probe.marks]
    t = {name: ts for name, ts in probe.marks}
    stages = {}
    stages["settings"] = t.get("<compile", t["start"]) - t["start"]
    if "compile_scene" in t:
        stages["compile_scene"] = t["compile_scene"] - t["<compile"]
    prev = t.get("compile_scene", t["start"])
    if "RayScene" in t:
        stages["between"] = t["<rayscene"] - prev
        stages["RayScene"] = t["RayScene"] - t["<rayscene"]
        prev = t["RayScene"]
    for name in order:
        if name in STAGES:
            stages[name] = t[name] - prev
            prev = t[name]
    stages["Image()"] = t["end"] - prev
    return t["end"] - t["start"], img, stages


def time_photometria(scene, repeats, warmup, keep_frames=False):
    """(median seconds, the last Image, {stage: median seconds}, every frame's seconds).

    Like the peer, which draws every frame into the same framebuffer, each frame's image is
    dropped when the next one is drawn (a viewer's or an animation's loop), unless
    ``keep_frames``: then every image is held until the end, and each frame's outputs need new
    memory (raster/outputs.py)."""
    probe = _Probe()
    with probe.installed():
        for _ in range(warmup):
            timed_render(scene, probe)
        runs = []
        for _ in range(repeats):
            if runs and not keep_frames:
                runs[-1] = runs[-1][:1] + (None,) + runs[-1][2:]
            runs.append(timed_render(scene, probe))
    secs = [r[0] for r in runs]
    stage_names = list(runs[-1][2])
    stages = {k: statistics.median(r[2].get(k, 0.0) for r in runs) for k in stage_names}
    return statistics.median(secs), runs[-1][1], stages, secs


def time_alone(fn, repeats):
    out = []
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


# ---------------------------------------------------------------------------------------------
# The peer


def find_peer_python(arg):
    """(interpreter path or None for in-process, how it was chosen)."""
    if arg:
        return arg, "--peer-python"
    if os.environ.get("PEER_PYTHON"):
        return os.environ["PEER_PYTHON"], "$PEER_PYTHON"
    try:
        import moderngl  # noqa: F401
        return None, "moderngl importable here: in-process"
    except ImportError:
        pass
    for env in DEFAULT_PEER_ENVS:
        py = os.path.join(env, "bin", "python")
        if os.path.exists(py):
            return py, f"found {py} (pass --peer-python or set PEER_PYTHON to choose)"
    raise SystemExit("no peer interpreter: pass --peer-python PY or set PEER_PYTHON to a Python with "
                     "moderngl (bench/README.md says how to make one)")


def run_peer(peer_python, case_index, frames, warmup, outdir, lp_threads, meshes):
    """{'ms': median ms/frame, 'renderer': ..., 'image': float32 H×W×3}."""
    mesh_name, w, h, shading = scenes.CASES[case_index]
    if peer_python is None:
        os.environ.setdefault("LP_NUM_THREADS", str(lp_threads))
        v, f, n = meshes[mesh_name]
        sec, img = peer_llvmpipe.render_llvmpipe(v, f, n, w, h, scenes.CAMERA, scenes.LIGHTS, scenes.MATERIAL,
                                                 shading=shading, frames=frames, ambient=scenes.AMBIENT,
                                                 warmup=warmup)
        info = peer_llvmpipe.renderer_info()
        return {"ms": sec * 1e3, "ms_min": min(peer_llvmpipe.render_llvmpipe.last_times) * 1e3,
                "renderer": info["renderer"], "LP_NUM_THREADS": info["LP_NUM_THREADS"], "image": img}
    env = dict(os.environ)
    env.setdefault("LP_NUM_THREADS", str(lp_threads))
    cmd = [peer_python, os.path.join(HERE, "peer_llvmpipe.py"), "--json", "--case", str(case_index),
           "--frames", str(frames), "--warmup", str(warmup), "--save", outdir]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"peer failed ({' '.join(cmd)}):\n{proc.stderr[-4000:]}")
    rows = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    if len(rows) != 1:
        raise SystemExit(f"peer printed {len(rows)} results:\n{proc.stdout}\n{proc.stderr[-2000:]}")
    row = rows[0]
    row["image"] = peer_llvmpipe.read_pfm(row["image"])
    return row


# ---------------------------------------------------------------------------------------------
# Image comparison


def compare(ours, peer, ours_cover):
    """Relative difference per pixel over pixels both cover: (median, 99th pct, max, n both, n only one)."""
    peer_cover = peer.sum(-1) > 0     # ambient > 0: every pixel the peer draws is > 0, background 0
    both = ours_cover & peer_cover
    a = ours[both].astype(np.float64)
    b = peer[both].astype(np.float64)
    rel = np.abs(a - b).sum(-1) / np.maximum(b.sum(-1), 1e-6)
    if rel.size == 0:
        return float("nan"), float("nan"), float("nan"), 0, int((ours_cover ^ peer_cover).sum())
    return (float(np.median(rel)), float(np.percentile(rel, 99)), float(rel.max()), int(both.sum()),
            int((ours_cover ^ peer_cover).sum()))


def write_pfm(path, img):
    peer_llvmpipe.write_pfm(path, img)


# ---------------------------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--peer-python", help="interpreter with moderngl for the peer (default $PEER_PYTHON)")
    ap.add_argument("--repeats", type=int, default=5, help="timed renders/frames per case (median)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed renders/frames first")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds of (photometria, peer) per case, back to back; the ratio is the median "
                         "of the rounds' ratios")
    ap.add_argument("--case", type=int, action="append", metavar="K", help="only case K of scenes.CASES (repeatable)")
    ap.add_argument("--no-shadows-column", action="store_true", help="skip the shadows-on timing")
    ap.add_argument("--threads", type=int, default=None,
                    help="photometria's threads (default all cores); also LP_NUM_THREADS unless that is set")
    ap.add_argument("--save", metavar="DIR", help="write both images of each case as PFM")
    ap.add_argument("--json-out", metavar="FILE", help="write the results as JSON")
    ap.add_argument("--no-demo", action="store_true", help="skip the demo scene's 640×480 frame time")
    ap.add_argument("--keep-frames", action="store_true",
                    help="hold every frame's image until the end (each frame's outputs then need new "
                         "memory); by default each is dropped when the next is drawn, as the peer "
                         "draws every frame into one framebuffer")
    args = ap.parse_args(argv)

    peer_python, how = find_peer_python(args.peer_python)
    threads = RENDER_MODULE.thread_count(args.threads)
    lp_threads = int(os.environ.get("LP_NUM_THREADS", threads))
    cases = args.case if args.case else list(range(len(scenes.CASES)))
    tmp = tempfile.mkdtemp(prefix="raster_vs_llvmpipe-")
    print(f"# photometria {pm.__version__}: {threads} thread(s) of {os.cpu_count()} cores | peer: {how} | "
          f"LP_NUM_THREADS={lp_threads} | median of {args.repeats} after {args.warmup} warm-up, "
          f"{args.rounds} round(s) | "
          f"{'every frame held' if args.keep_frames else 'each frame dropped when the next is drawn'} | "
          f"load average {os.getloadavg()[0]:.1f}", flush=True)

    meshes, results = {}, []
    breakdown = None
    try:
        for k in cases:
            mesh_name, w, h, shading = scenes.CASES[k]
            if mesh_name not in meshes:
                meshes[mesh_name] = scenes.build_mesh(mesh_name)
            mesh = meshes[mesh_name]
            scene = make_scene(mesh, w, h, shading, shadows=False)
            # Rounds of (photometria, peer), back to back: the machine's speed drifts over a
            # minute, and a ratio of two timings taken seconds apart cancels most of it.
            rounds = []
            for _ in range(args.rounds):
                img = None  # the last round's image holds memory this round's frames would reuse
                sec, img, stages, secs = time_photometria(scene, args.repeats, args.warmup, args.keep_frames)
                peer = run_peer(peer_python, k, args.repeats, args.warmup, tmp, lp_threads, meshes)
                rounds.append((sec, secs, stages, peer))
            round_ratios = [r[0] * 1e3 / r[3]["ms"] for r in rounds]
            secs = [x for r in rounds for x in r[1]]
            stages = {n: statistics.median(r[2].get(n, 0.0) for r in rounds) for n in rounds[-1][2]}
            row = {"case": k, "mesh": mesh_name, "triangles": int(mesh[1].shape[0]), "width": w, "height": h,
                   "shading": shading, "photometria_ms": statistics.median(r[0] for r in rounds) * 1e3,
                   "photometria_runs_ms": [s * 1e3 for s in secs], "round_ratios": round_ratios,
                   "stages_ms": {n: v * 1e3 for n, v in stages.items()}}
            ours = img.rgb
            ours_cover = np.isfinite(img.aovs["depth"])
            del img
            if not args.no_shadows_column:
                scene_sh = make_scene(mesh, w, h, shading, shadows=True)
                sec_sh, img_sh, stages_sh, _ = time_photometria(scene_sh, args.repeats, args.warmup, args.keep_frames)
                row["photometria_shadows_ms"] = sec_sh * 1e3
                row["stages_shadows_ms"] = {n: v * 1e3 for n, v in stages_sh.items()}
                # On a convex sphere shadows change only pixels near a light's terminator, where a
                # flat facet shades with a smooth normal that still faces the light while the
                # neighbouring facets occlude it (the "shadow terminator" of faceted meshes).
                diff = np.abs(img_sh.rgb - ours).sum(-1)
                row["shadows_max_abs_diff"] = float(diff.max())
                row["shadows_pixels_changed"] = int((diff > 1e-6 * np.maximum(ours.sum(-1), 1e-6)).sum())
                del img_sh
            peer = rounds[-1][3]
            row["llvmpipe_ms"] = statistics.median(r[3]["ms"] for r in rounds)
            row["peer_renderer"] = peer["renderer"]
            # The median of the rounds' ratios (each photometria's median over llvmpipe's).
            row["ratio"] = statistics.median(round_ratios)
            # The fastest frame of each: on a machine shared with other jobs, the least disturbed.
            row["llvmpipe_min_ms"] = min(r[3].get("ms_min", r[3]["ms"]) for r in rounds)
            row["ratio_min"] = min(row["photometria_runs_ms"]) / row["llvmpipe_min_ms"]
            if "photometria_shadows_ms" in row:
                row["ratio_shadows"] = row["photometria_shadows_ms"] / row["llvmpipe_ms"]
            med, p99, mx, n_both, n_one = compare(ours, peer["image"], ours_cover)
            row.update(rel_diff_median=med, rel_diff_p99=p99, rel_diff_max=mx, pixels_both=n_both,
                       pixels_one_only=n_one)
            if args.save:
                os.makedirs(args.save, exist_ok=True)
                stem = os.path.join(args.save, f"{mesh_name}_{w}x{h}_{shading}")
                write_pfm(stem + "_photometria.pfm", ours)
                write_pfm(stem + "_llvmpipe.pfm", peer["image"])
            results.append(row)
            sh = (f"  shadows {row['photometria_shadows_ms']:8.1f} ms ({row['ratio_shadows']:.1f}x)"
                  if "photometria_shadows_ms" in row else "")
            print(f"case {k}: {mesh_name} {w}x{h} {shading}: photometria {row['photometria_ms']:8.1f} ms "
                  f"(min {min(row['photometria_runs_ms']):.0f}), "
                  f"llvmpipe {row['llvmpipe_ms']:7.1f} ms (min {row['llvmpipe_min_ms']:.0f}), ratio {row['ratio']:.2f}x "
                  f"(of the minima {row['ratio_min']:.2f}x; rounds {', '.join(f'{x:.2f}' for x in round_ratios)})"
                  f"{sh}; rel diff median {med:.1e}, p99 {p99:.1e}", flush=True)
            if k == 0:
                breakdown = (row, mesh)
            del ours, peer
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    # ---- the table
    print()
    print("| case | photometria ms | llvmpipe ms | ratio | ratio of the minima | photometria + shadows ms | ratio | "
          "rel. diff median / p99 (pixels both cover) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for r in results:
        tris = f"{r['triangles'] / 1e6:.0f}M" if r["triangles"] >= 500_000 else f"{r['triangles'] / 1e3:.0f}k"
        sh = (f"{r['photometria_shadows_ms']:.0f} | {r['ratio_shadows']:.1f}"
              if "photometria_shadows_ms" in r else "– | –")
        print(f"| {tris} tris, {r['width']}×{r['height']}, {r['shading']} | {r['photometria_ms']:.0f} | "
              f"{r['llvmpipe_ms']:.1f} | {r['ratio']:.2f} | {r['ratio_min']:.2f} | {sh} | {r['rel_diff_median']:.1e} / "
              f"{r['rel_diff_p99']:.1e} ({r['pixels_both']:,} px; {r['pixels_one_only']} px one side only) |")
    if results:
        print(f"\npeer: {results[0]['peer_renderer']}")
        if any("shadows_max_abs_diff" in r for r in results):
            print("photometria shadows on vs off (terminator self-shadowing of the facets): " +
                  ", ".join(f"case {r['case']} {r['shadows_pixels_changed']:,} px differ (max Σ|Δ| "
                            f"{r['shadows_max_abs_diff']:.1e})" for r in results if "shadows_max_abs_diff" in r))

    # ---- stage breakdown of case 0
    if breakdown is not None:
        row, mesh = breakdown
        print(f"\n## Stage breakdown: {row['mesh']} ({row['triangles']:,} tris) {row['width']}x{row['height']} "
              f"{row['shading']} (median of {args.repeats} renders, ms)")
        cols = [("shadows off", row["stages_ms"], row["photometria_ms"])]
        if "stages_shadows_ms" in row:
            cols.append(("shadows on", row["stages_shadows_ms"], row["photometria_shadows_ms"]))
        names = list(dict.fromkeys(n for _, st, _ in cols for n in st))
        print("| stage | " + " | ".join(c[0] for c in cols) + " |")
        print("| --- |" + " ---: |" * len(cols))
        for n in names:
            print(f"| {n} | " + " | ".join(f"{st.get(n, 0.0):.0f}" for _, st, _ in cols) + " |")
        print("| sum of stages | " + " | ".join(f"{sum(st.values()):.0f}" for _, st, _ in cols) + " |")
        print("| render() wall (median) | " + " | ".join(f"{tot:.0f}" for _, _, tot in cols) + " |")

        # compile_scene and RayScene on their own, and what compile_scene spends its time on.
        scene = make_scene(mesh, row["width"], row["height"], row["shading"])
        settings = scene.render
        cs = photometria.compile.compile_scene(scene, settings)
        t_compile = time_alone(lambda: photometria.compile.compile_scene(scene, settings), args.repeats)
        t_ray = time_alone(lambda: photometria.trace.rays.RayScene(cs.positions, cs.faces), args.repeats)
        t_obj = time_alone(lambda: pm.Object(vertices=mesh[0], faces=mesh[1], vertex_normals=mesh[2],
                                             material=pm.Material(**scenes.MATERIAL)), args.repeats)
        import photometria.geometry.build as build
        import photometria.io.meshes as meshes_mod
        obj = scene.objects[0]
        t_build = time_alone(lambda: build.build_object(obj, scene), args.repeats)
        t_clean = time_alone(lambda: meshes_mod.clean_mesh(obj.vertices, obj.faces, obj.vertex_normals,
                                                           key="vertices"), args.repeats)
        print(f"\non their own (median of {args.repeats}, ms): compile_scene {t_compile * 1e3:.0f} "
              f"(of which build_object {t_build * 1e3:.0f}, of which clean_mesh {t_clean * 1e3:.0f}); "
              f"RayScene (Embree BVH of {cs.n_triangles:,} tris) {t_ray * 1e3:.0f}; "
              f"pm.Object(...) construction, outside render() {t_obj * 1e3:.0f}")
        row["alone_ms"] = {"compile_scene": t_compile * 1e3, "build_object": t_build * 1e3,
                           "clean_mesh": t_clean * 1e3, "RayScene": t_ray * 1e3, "Object": t_obj * 1e3}

    # The viewer's case: the demo scene (shadows on, three lights, six objects) at 640×480.
    demo = None
    if not args.no_demo:
        from photometria.demo import demo_scene
        scene = demo_scene().with_render(width=640, height=480)
        sec, _, _, secs = time_photometria(scene, args.repeats, args.warmup, args.keep_frames)
        demo = {"ms": sec * 1e3, "min_ms": min(secs) * 1e3, "fps": 1.0 / sec}
        print(f"\ndemo scene 640x480 (shadows on): {demo['ms']:.1f} ms/frame (min {demo['min_ms']:.1f}), "
              f"{demo['fps']:.1f} frames/s; load average {os.getloadavg()[0]:.1f}")

    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump({"threads": threads, "cpu_count": os.cpu_count(), "LP_NUM_THREADS": lp_threads,
                       "repeats": args.repeats, "warmup": args.warmup, "results": results, "demo": demo},
                      fh, indent=1)


if __name__ == "__main__":
    main()
