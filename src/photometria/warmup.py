"""Compile photometria's kernels ahead of time by rendering small scenes that use every feature
(docs/compilation.md).

numba compiles a kernel the first time it is called with a given set of argument types, and its
cache keeps the machine code for later processes. Rendering, through the public API, tiny
versions of the scenes users render (the demo in each shading mode and reflection form, with
AOVs, ``pick`` and a session's ``set``; textures; area lights of each shape and emissive objects;
the path tracer; the viewer's image encoder) calls every kernel with the argument types a real
render uses, whatever the kernels are called or however they are split: a new kernel is
covered as soon as a render path reaches it.

The wheel build runs it into the package's cache (setup.py, photometria.kernel_cache); run it by
hand to fill numba's cache of a source checkout::

    python -m photometria.warmup          # prints each case and its time on stderr
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
import warnings

import numpy as np

# Small enough to render in milliseconds once compiled; the kernels' argument types do not
# depend on the image size.
WIDTH, HEIGHT = 48, 36


def _demo():
    from .demo import demo_scene
    return demo_scene()


def _with(scene, **changes):
    from dataclasses import replace
    return replace(scene, **changes)


def area_scene():
    """The demo under one area light of each shape and an emissive object."""
    from .scene import AreaLight, Material, Object
    scene = _demo()
    lights = scene.lights + (
        AreaLight(shape="rectangle", center=(0.0, 3.0, 0.5), u=(1.0, 0.0, 0.0), v=(0.0, 0.0, 0.6), intensity=3.0),
        AreaLight(shape="disk", center=(-1.5, 2.5, 1.0), normal=(0.3, -1.0, 0.0), radius=0.3, intensity=4.0,
                  two_sided=True),
        AreaLight(shape="polygon", vertices=((1.0, 2.8, -0.5), (2.0, 2.8, -0.5), (1.5, 2.8, 0.5)), intensity=2.0),
    )
    glow = Object(shape="sphere", params={"radius": 0.15, "segments": 8}, translate=(0.0, 1.6, 1.2),
                  material=Material(model="phong", kd=0.2, ks=0.3, p=10, emission=(2.0, 1.8, 1.5)))
    return _with(scene, lights=lights, objects=scene.objects + (glow,))


def _textured_scene():
    """The demo with a textured quad (per-vertex uvs, a kd texture) and a mesh without normals."""
    from .scene import Material, Object
    from .shading.texture import Texture
    scene = _demo()
    rgb = np.linspace(0.1, 0.9, 4 * 4 * 3, dtype=np.float32).reshape(4, 4, 3)
    quad = Object(vertices=np.array([[-1, 0.01, 1], [1, 0.01, 1], [1, 0.01, -1], [-1, 0.01, -1]], float),
                  faces=np.array([[0, 1, 2], [0, 2, 3]]), uvs=np.array([[0, 1], [1, 1], [1, 0], [0, 0]], float),
                  material=Material(model="blinn-phong", kd=0.8, ks=0.2, p=20, kd_texture=Texture(rgb)))
    tetra = Object(vertices=np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]], float) + [1.0, 0.0, 1.5],
                   faces=np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]), normals="vertex")
    return _with(scene, objects=scene.objects + (quad, tetra))


def _gltf_scene(folder):
    """A glTF file written to ``folder`` and read back: its arrays come from the file's buffers
    (read-only views, another argument type for numba than arrays built in Python). A textured
    quad with normals and uvs, a triangle without normals, a camera and a point light."""
    import base64
    import io
    import json
    from pathlib import Path

    from . import load_scene
    quad_p = np.array([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], np.float32)
    quad_n = np.tile(np.array([0, 1, 0], np.float32), (4, 1))
    quad_uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    quad_i = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    tri_p = np.array([[-0.5, 0.2, 0], [0.5, 0.2, 0], [0, 0.9, 0]], np.float32)
    tri_i = np.array([0, 1, 2], np.uint32)
    blobs, views, accessors = [], [], []
    for arr, kind in ((quad_p, "VEC3"), (quad_n, "VEC3"), (quad_uv, "VEC2"), (quad_i, "SCALAR"),
                      (tri_p, "VEC3"), (tri_i, "SCALAR")):
        offset = sum(len(b) for b in blobs)
        data = arr.tobytes()
        blobs.append(data + b"\0" * (-len(data) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data)})
        acc = {"bufferView": len(views) - 1, "count": len(arr), "type": kind,
               "componentType": {np.float32: 5126, np.uint16: 5123, np.uint32: 5125}[arr.dtype.type]}
        if kind == "VEC3":
            acc.update(min=arr.min(axis=0).tolist(), max=arr.max(axis=0).tolist())
        accessors.append(acc)
    buffer = b"".join(blobs)
    material = {"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.4, 1.0]}}
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2, 3]}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 30.0}]}},
        "nodes": [{"mesh": 0}, {"mesh": 1}, {"camera": 0, "translation": [0.0, 1.0, 4.0]},
                  {"translation": [0.5, 3.0, 2.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3,
                                    "material": 0}]},
                   {"primitives": [{"attributes": {"POSITION": 4}, "indices": 5, "material": 1}]}],
        "materials": [material, {"pbrMetallicRoughness": {"baseColorFactor": [0.3, 0.5, 0.7, 1.0]}}],
        "buffers": [{"byteLength": len(buffer),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(buffer).decode()}],
        "bufferViews": views, "accessors": accessors,
    }
    try:
        from PIL import Image as PILImage
        png = io.BytesIO()
        PILImage.fromarray(np.arange(4 * 4 * 3, dtype=np.uint8).reshape(4, 4, 3) * 5).save(png, format="PNG")
        doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(png.getvalue()).decode()}]
        doc["samplers"] = [{}]
        doc["textures"] = [{"source": 0, "sampler": 0}]
        material["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    except ImportError:  # no Pillow in the build environment: the quad is untextured
        pass
    path = Path(folder) / "warmup.gltf"
    path.write_text(json.dumps(doc), encoding="utf-8")
    return load_scene(path)


def _gltf(**overrides):
    import tempfile
    with tempfile.TemporaryDirectory(prefix="photometria-warmup-") as folder:
        scene = _gltf_scene(folder)
        _render(scene, **overrides)
        _render(scene, shading="gouraud", **overrides)
        _render(scene, shading="flat", **overrides)


def _render(scene, **overrides):
    from . import render
    overrides.setdefault("width", WIDTH)
    overrides.setdefault("height", HEIGHT)
    return render(scene, **overrides)


def _session(scene, **overrides):
    """A render session's frames, a ``set`` of a material and a light, and ``pick`` on a few pixels."""
    from .session import Renderer
    overrides.setdefault("width", WIDTH)
    overrides.setdefault("height", HEIGHT)
    r = Renderer(scene, **overrides)
    r.render()
    r.set("render.shading", "gouraud")
    r.render()
    r.set("render.shading", "phong")
    r.set("lights.0.intensity", 60)
    r.render()
    for x, y in ((WIDTH // 2, HEIGHT // 2), (WIDTH // 4, HEIGHT - 2), (2, 2)):
        r.pick(x, y)
    # A Phong frame without shadows keeps a z-buffer without barycentrics; a Gouraud frame of it
    # fills them (raster/barycentrics.fill_barycentrics).
    from .scene import Camera, Object, PointLight, Scene
    plain = Scene(camera=Camera(position=(0.0, 0.0, 3.0), look_at=(0.0, 0.0, 0.0)),
                  lights=(PointLight(position=(1.0, 1.0, 2.0)),), objects=(Object(shape="sphere"),))
    r = Renderer(plain, width=overrides["width"], height=overrides["height"], shadows=False)
    r.render()
    r.set("render.shading", "gouraud")
    r.render()


def cases():
    """(name, function) pairs, each rendering one kind of scene; together they reach every kernel."""
    from .aovs import aovs_of
    from .scene.objects import SHADINGS
    from .scene.settings import REFLECTIONS

    out = []
    for shading in SHADINGS:
        for reflection in REFLECTIONS:
            out.append((f"raster {shading} {reflection}",
                        lambda s=shading, r=reflection: _render(_demo(), shading=s, reflection=r)))
    out += [
        ("raster without shadows", lambda: _render(_demo(), shadows=False)),
        ("raster 4 samples per pixel", lambda: _render(_demo(), samples=4)),
        ("raster AOVs", lambda: _render(_demo(), aovs=aovs_of("raster"))),
        ("raster textures and computed normals", lambda: _render(_textured_scene(), aovs=aovs_of("raster"))),
        ("session set and pick", lambda: _session(_demo())),
        ("raster glTF file", lambda: _gltf(aovs=aovs_of("raster"))),
    ]
    for shading in SHADINGS:
        for reflection in REFLECTIONS:
            out.append((f"area lights {shading} {reflection}",
                        lambda s=shading, r=reflection: _render(area_scene(), shading=s, reflection=r,
                                                                area_samples=4)))
    out += [
        # Oren-Nayar goes through the batched shading points, not the fused Phong rows.
        ("raster oren-nayar", lambda: _render(_demo(), model="oren-nayar", aovs=aovs_of("raster"))),
        ("area lights oren-nayar", lambda: _render(area_scene(), model="oren-nayar", area_samples=4)),
        ("path tracer oren-nayar", lambda: _render(_demo(), model="oren-nayar", renderer="path", spp=2,
                                                   max_depth=2)),
        ("area lights without shadows", lambda: _render(area_scene(), shadows=False)),
        ("area lights AOVs", lambda: _render(area_scene(), area_samples=4, aovs=aovs_of("raster"))),
        ("area lights session and pick", lambda: _session(area_scene(), area_samples=4)),
        ("path tracer", lambda: _render(_demo(), renderer="path", spp=2, max_depth=3)),
        ("path tracer area lights and AOVs", lambda: _render(area_scene(), renderer="path", spp=2, max_depth=3,
                                                             aovs=aovs_of("path"))),
        ("path tracer textures", lambda: _render(_textured_scene(), renderer="path", spp=2, max_depth=3)),
        ("path tracer glTF file", lambda: _gltf(renderer="path", spp=2, max_depth=2)),
        ("path tracer session", lambda: _session(_demo(), renderer="path", spp=2, max_depth=2)),
        ("viewer encoder", _viewer_encode),
    ]
    return out


def _viewer_encode():
    from .viewer.display import EXACT, encode_rgb, encode_rgba
    rgb = _render(_demo()).rgb
    for method in EXACT:
        encode_rgba(rgb, method)
        encode_rgb(rgb, method, 1.0)


def run(selected=None, stream=sys.stderr) -> int:
    """Run the cases (all, or those whose name contains one of ``selected``); returns how many
    failed. A failure is reported and the others still run: their kernels are cached all the same."""
    failed = 0
    t_all = time.perf_counter()
    for name, fn in cases():
        if selected and not any(s in name for s in selected):
            continue
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fn()
        except Exception:
            failed += 1
            print(f"photometria.warmup: {name}: failed:\n{traceback.format_exc()}", file=stream)
            continue
        print(f"photometria.warmup: {name}: {time.perf_counter() - t0:.1f} s", file=stream, flush=True)
    print(f"photometria.warmup: {time.perf_counter() - t_all:.1f} s in all, {failed} failed", file=stream)
    return failed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m photometria.warmup",
                                 description="Compile photometria's kernels into numba's cache by rendering small scenes.")
    ap.add_argument("only", nargs="*", help="run only the cases whose name contains one of these words")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    args = ap.parse_args(argv)
    if args.list:
        for name, _ in cases():
            print(name)
        return 0
    return 1 if run(args.only) else 0


if __name__ == "__main__":
    sys.exit(main())
