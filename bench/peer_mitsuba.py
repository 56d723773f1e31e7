"""The path-tracing peer: Mitsuba 3's own Cornell box (``mi.cornell_box()``), run in a scratch venv.

Run with a Python that has ``mitsuba`` (never a photometria dependency), e.g.

    "$PEERENV/bin/python" bench/peer_mitsuba.py --scene            # the scene as JSON (for photometria)
    "$PEERENV/bin/python" bench/peer_mitsuba.py --variant llvm_ad_rgb --spp 64 --repeat 3 --out img.npy

``--serve`` keeps one warm renderer and renders on request (JSON lines on stdin and stdout), so
that bench/path_cornell.py can time Mitsuba and photometria alternately, back to back.
``--scene`` prints the scene's shapes (type, 4×4 to_world, reflectance, radiance) and camera as
JSON so that bench/path_cornell.py can build the very same scene for photometria. A render
prints JSON ``{"variant", "spp", "seconds": [...], "samples_per_second"}`` and saves the last
image (float32 H×W×3, linear RGB) to ``--out``. The film's Gaussian filter is replaced by a box
filter, so that each pixel is the mean over its square as in photometria. ``--max-depth`` is
Mitsuba's (8 = up to 7 reflections, photometria's max_depth 7).

The llvm variant needs a recent LLVM (Debian's 14/15 abort): ``apt-get install -y libllvm19`` and
``DRJIT_LIBLLVM_PATH=/usr/lib/llvm-19/lib/libLLVM.so.1`` (or what ``dpkg -L libllvm19`` lists).
Each timing is of ``mi.render`` plus reading the image back (which waits for the JIT's kernels),
after one warm-up render of the same size so that kernel compilation is not counted.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def scene_dict(mi, spp, max_depth):
    d = mi.cornell_box()
    d["integrator"]["max_depth"] = max_depth
    d["sensor"]["film"]["rfilter"] = {"type": "box"}
    d["sensor"]["sampler"]["sample_count"] = spp
    return d


def describe(mi):
    """The shapes and camera of mi.cornell_box() as plain data."""
    d = mi.cornell_box()
    bsdfs = {k: v for k, v in d.items() if isinstance(v, dict) and v.get("type") == "diffuse"}
    shapes = []
    for name, v in d.items():
        if not isinstance(v, dict) or v.get("type") not in ("rectangle", "cube"):
            continue
        M = np.array(v["to_world"].matrix, dtype=np.float64).reshape(4, 4)
        ref = bsdfs[v["bsdf"]["id"]]["reflectance"]["value"]
        item = {"name": name, "type": v["type"], "to_world": M.tolist(), "reflectance": list(map(float, ref))}
        if "emitter" in v:
            item["radiance"] = list(map(float, v["emitter"]["radiance"]["value"]))
        shapes.append(item)
    s = d["sensor"]
    C = np.array(s["to_world"].matrix, dtype=np.float64).reshape(4, 4)
    origin = C[:3, 3]
    forward = C[:3, 2]      # Mitsuba's camera looks along its local +z
    up = C[:3, 1]
    camera = {"position": origin.tolist(), "look_at": (origin + forward).tolist(), "up": up.tolist(),
              "fov": float(s["fov"]), "fov_axis": s["fov_axis"], "width": s["film"]["width"],
              "height": s["film"]["height"]}
    return {"shapes": shapes, "camera": camera, "max_depth": d["integrator"]["max_depth"]}


def serve(mi, scene, args):
    """Renders on request, so that a benchmark can interleave them with its own: each stdin line
    ``{"spp": N, "seed": S, "out": PATH}`` renders once (timed as above) and answers
    ``{"seconds": t, "samples_per_second": r}`` on stdout; the first line out says it is ready."""
    import sys
    np.asarray(mi.render(scene, spp=args.spp, seed=args.seed + 1000))    # warm-up
    print(json.dumps({"ready": args.variant}), flush=True)
    for line in sys.stdin:
        if not line.strip():
            continue
        req = json.loads(line)
        spp = int(req.get("spp", args.spp))
        t0 = time.perf_counter()
        img = np.asarray(mi.render(scene, spp=spp, seed=int(req.get("seed", 0))), dtype=np.float32)
        sec = time.perf_counter() - t0
        if req.get("out"):
            np.save(req["out"], img[..., :3])
        h, w = img.shape[:2]
        print(json.dumps({"seconds": sec, "samples_per_second": w * h * spp / sec}), flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", action="store_true", help="print the scene as JSON and exit")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="save the last image here (.npy)")
    ap.add_argument("--serve", action="store_true",
                    help="render on request: one JSON line per render on stdin, one JSON line back")
    args = ap.parse_args()

    import mitsuba as mi
    if args.scene:
        mi.set_variant("scalar_rgb")
        print(json.dumps(describe(mi)))
        return
    mi.set_variant(args.variant)
    scene = mi.load_dict(scene_dict(mi, args.spp, args.max_depth))
    if args.serve:
        serve(mi, scene, args)
        return
    # Warm-up: compiles the kernels (llvm) and touches everything once.
    np.asarray(mi.render(scene, spp=args.spp, seed=args.seed + 1000))
    times = []
    img = None
    for r in range(args.repeat):
        t0 = time.perf_counter()
        img = np.asarray(mi.render(scene, spp=args.spp, seed=args.seed + r), dtype=np.float32)
        times.append(time.perf_counter() - t0)
    if args.out:
        np.save(args.out, img[..., :3])
    W, H = 256, 256
    best = float(np.median(times))
    print(json.dumps({"variant": args.variant, "spp": args.spp, "seconds": times,
                      "samples_per_second": W * H * args.spp / best}))


if __name__ == "__main__":
    main()
