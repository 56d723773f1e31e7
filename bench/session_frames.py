"""What a render session's change costs, against a plain frame of the same session, in one process.

For the demo scene (and optionally another TOML scene) it times, back to back and interleaved
so that the machine's load drifts alike for all of them:

* ``frame``      — ``r.render()`` of the same scene drawn whole: the layers the session keeps
  (z-buffer, shading points, shadow answers; ``photometria.raster.frame_cache``) dropped first,
  the cost of a frame after a camera move;
* ``kept frame`` — ``r.render()`` again with nothing changed (every kept layer reused);
* ``set + frame`` for a material, a light, the ambient light, the camera and a render key —
  ``r.set(PATH, value)`` then ``r.render()``: the goal is a ratio ≤ 1 to ``frame`` (re-shading,
  no geometry rebuilt);
* ``object``     — a change of an object's transform (rebuilds that object's triangles and the BVH);
* ``render()``   — ``photometria.render(scene)`` (the one-call form, defaults: no AOVs) and
  ``render(scene, aovs=())``: the same cost by construction, printed to show it;
* ``pick``       — ``r.pick(x, y)`` of the image's centre.

Usage (repository root, photometria's venv active):

    python bench/session_frames.py [--scene FILE.toml] [--width 640 --height 480] [--repeats 7]

It prints medians in ms and each ratio to ``frame``. Not part of the photometria package.
"""

from __future__ import annotations

import argparse
import statistics
import time

import photometria as pm
from photometria.io.load import load_any


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=None, help="a scene file (default: the built-in demo)")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()

    scene = load_any(args.scene).with_render(width=args.width, height=args.height)
    r = pm.Renderer(scene)
    r.render()  # compile kernels, build geometry and the BVH
    material = next(iter(scene.materials), None)
    changes = []
    if material is not None:
        p0 = scene.materials[material].p
        changes.append(("material", f"materials.{material}.p", (p0, p0 * 2)))
    if scene.lights:
        i0 = scene.lights[0].intensity
        changes.append(("light", "lights.0.intensity", (i0, i0 * 1.5)))
    changes.append(("ambient", "ambient.intensity", (0.05, 0.1)))
    cam = list(scene.camera.position)
    moved = [cam[0] + 0.1, cam[1], cam[2]]
    changes.append(("camera", "camera.position", (cam, moved)))
    changes.append(("render key", "render.reflection", ("classic", "normalized")))
    if scene.objects:
        t0 = list(scene.objects[0].translate)
        changes.append(("object", "objects.0.translate", (t0, [t0[0] + 0.01, t0[1], t0[2]])))

    try:
        from photometria.raster.frame_cache import forget
    except ImportError:  # a tree that keeps nothing between frames
        def forget(state):
            pass
    names = ["frame", "kept frame"] + [c[0] for c in changes] + ["render()", "render(aovs=())", "pick"]
    times = {name: [] for name in names}
    for k in range(args.repeats):
        forget(r._raster_state)
        t = time.perf_counter(); r.render(); times["frame"].append(time.perf_counter() - t)
        t = time.perf_counter(); r.render(); times["kept frame"].append(time.perf_counter() - t)
        for name, path, values in changes:
            t = time.perf_counter()
            r.set(path, values[(k + 1) % 2])
            r.render()
            times[name].append(time.perf_counter() - t)
        t = time.perf_counter(); pm.render(scene); times["render()"].append(time.perf_counter() - t)
        t = time.perf_counter(); pm.render(scene, aovs=()); times["render(aovs=())"].append(time.perf_counter() - t)
        t = time.perf_counter(); r.pick(args.width // 2, args.height // 2); times["pick"].append(time.perf_counter() - t)

    base = statistics.median(times["frame"])
    print(f"{args.scene or 'built-in demo'} at {args.width}×{args.height}, median of {args.repeats}:")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"  {name:16s} {m * 1e3:8.1f} ms   ×{m / base:5.2f} of a frame")


if __name__ == "__main__":
    main()
