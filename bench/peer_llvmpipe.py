"""The OpenGL peer of photometria's rasterizer: Mesa llvmpipe through moderngl, headless (EGL).

``render_llvmpipe`` draws a triangle mesh with photometria's *classic* Blinn-Phong (docs/models/blinn-phong.md),

    L = ka·ca + Σ c_i·[kd·max(0, n·l_i) + ks·max(0, n·h_i)^p],   c_i = E_i/π,

with directional lights (E = color·intensity, l = −direction) and inverse-square point lights
(E = color·intensity/d²), a light with n·l ≤ 0 giving nothing. Shading is "phong" (normals and
positions interpolated perspective-correct, lit per fragment), "gouraud" (lit per vertex, colours
interpolated perspective-correct) or "flat" (one colour per triangle, lit at its centroid with its
face normal: the mesh is unindexed, each triangle's three vertices carrying its centroid and face
normal, the way OpenGL programs usually draw flat shading; "flat-gs" gives the same image from the
indexed mesh through a geometry shader, slower on llvmpipe). Depth test and back-face culling are on; the camera is
docs/conventions.md's (vertical fov, look_at, up), so the pixel centres are exactly photometria's.

Two-sided shading (docs/conventions.md): the phong fragment shader flips n on back faces (gl_FrontFacing) and
the flat shaders turn the face normal toward the eye. With back-face culling on, no back
face reaches them, and since n_geom·(eye − x) is the same for every x of a triangle's plane, no
flip can ever apply to a drawn triangle (Gouraud's vertex shader, which cannot see the triangle,
does not flip).

Frame time is measured around clear + draw + ``ctx.finish()``, after warm-up frames; the image is
read back once, after the timed frames, and is not part of the time.

Usage: ``python bench/peer_llvmpipe.py`` prints the benchmark cases of bench/scenes.py
(``--help`` for options; ``--json --case K --save DIR`` is what bench/raster_vs_llvmpipe.py runs). Needs moderngl, glcontext, numpy, trimesh and Mesa's EGL + llvmpipe;
see bench/README.md. This file is our own code; it is not part of the photometria package.
"""

from __future__ import annotations

import math
import os
import statistics
import time

# llvmpipe reads these when its screen is created: before the first context of the process.
os.environ.setdefault("LP_NUM_THREADS", "2")

import numpy as np  # noqa: E402

SHADINGS = ("phong", "gouraud", "flat", "flat-gs")

# ---------------------------------------------------------------------------------------------
# Camera (docs/conventions.md), built with numpy; matrices are row-major here and transposed for GLSL.


def _normalize(v):
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    if not n > 0:
        raise ValueError(f"zero-length vector {v}")
    return v / n


def view_matrix(position, look_at, up=(0.0, 1.0, 0.0)):
    """World → eye: f = normalize(look_at − position), r = normalize(f × up), u = r × f; eye looks down −z."""
    e = np.asarray(position, dtype=np.float64)
    f = _normalize(np.asarray(look_at, dtype=np.float64) - e)
    r = _normalize(np.cross(f, up))
    u = np.cross(r, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = r, u, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def projection_matrix(fov_deg, aspect, near, far):
    """OpenGL perspective: x_ndc = (x/−z)/(t·aspect), y_ndc = (y/−z)/t, t = tan(fov/2).

    With viewport W×H, pixel (i, j-from-top) has its centre at x_ndc = 2(i+½)/W − 1,
    y_ndc = 1 − 2(j+½)/H, i.e. at image-plane point (x_ndc·t·W/H, y_ndc·t): docs/conventions.md's mapping.
    """
    t = math.tan(math.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = 1.0 / (t * aspect)
    m[1, 1] = 1.0 / t
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


# ---------------------------------------------------------------------------------------------
# Shaders. N_DIR / N_POINT are compile-time constants, so the light loops unroll.

_LIGHTING = """
uniform vec3 eye;
uniform vec3 kd;
uniform vec3 ks;
uniform float p;
uniform vec3 ambient;          // ka·ca
#if N_DIR > 0
uniform vec3 dir_l[N_DIR];     // unit vector toward the light, −direction
uniform vec3 dir_c[N_DIR];     // c = E/π = color·intensity/π
#endif
#if N_POINT > 0
uniform vec3 pt_pos[N_POINT];
uniform vec3 pt_c[N_POINT];    // color·intensity/π; c = that / d²
#endif

vec3 blinn_phong(vec3 n, vec3 v, vec3 l, vec3 c) {
    float ndl = dot(n, l);
    if (ndl <= 0.0) return vec3(0.0);
    vec3 hs = v + l;
    float hl = length(hs);
    float spec = 0.0;
    if (hl > 0.0) {
        float ndh = dot(n, hs) / hl;
        if (ndh > 0.0) spec = pow(ndh, p);
    }
    return c * (kd * ndl + ks * spec);
}

vec3 shade(vec3 x, vec3 n) {
    vec3 v = normalize(eye - x);
    vec3 L = ambient;
#if N_DIR > 0
    for (int i = 0; i < N_DIR; ++i) L += blinn_phong(n, v, dir_l[i], dir_c[i]);
#endif
#if N_POINT > 0
    for (int i = 0; i < N_POINT; ++i) {
        vec3 d = pt_pos[i] - x;
        float d2 = dot(d, d);
        L += blinn_phong(n, v, d * inversesqrt(d2), pt_c[i] / d2);
    }
#endif
    return L;
}
"""

_HEADER = "#version 330 core\n#define N_DIR {n_dir}\n#define N_POINT {n_point}\n"

_PHONG_VS = """
uniform mat4 mvp;
in vec3 in_pos;
in vec3 in_nrm;
out vec3 w_pos;
out vec3 w_nrm;
void main() {
    w_pos = in_pos;
    w_nrm = in_nrm;
    gl_Position = mvp * vec4(in_pos, 1.0);
}
"""

_PHONG_FS = _LIGHTING + """
in vec3 w_pos;
in vec3 w_nrm;
out vec4 frag;
void main() {
    vec3 n = normalize(w_nrm);
    if (!gl_FrontFacing) n = -n;
    frag = vec4(shade(w_pos, n), 1.0);
}
"""

_GOURAUD_VS = _LIGHTING + """
uniform mat4 mvp;
in vec3 in_pos;
in vec3 in_nrm;
out vec3 color;
void main() {
    color = shade(in_pos, normalize(in_nrm));
    gl_Position = mvp * vec4(in_pos, 1.0);
}
"""

_GOURAUD_FS = """
in vec3 color;
out vec4 frag;
void main() { frag = vec4(color, 1.0); }
"""

# Flat, as OpenGL programs usually draw it: the mesh is unindexed (three vertices of its own per
# triangle), each carrying its triangle's centroid and face normal, so every vertex of a triangle
# computes the same colour, lit at the centroid with the face normal turned toward the eye.
_FLAT_VS = _LIGHTING + """
uniform mat4 mvp;
in vec3 in_pos;
in vec3 in_cen;
in vec3 in_fn;
flat out vec3 color;
void main() {
    vec3 n = in_fn;
    if (dot(n, eye - in_cen) < 0.0) n = -n;
    color = shade(in_cen, n);
    gl_Position = mvp * vec4(in_pos, 1.0);
}
"""

# Flat, the other way ("flat-gs"): the indexed mesh through a geometry shader that lights each
# triangle once at its centroid. Same image; slower on llvmpipe (about 1.5x here).
_FLAT_GS_VS = """
in vec3 in_pos;
out vec3 g_pos;
void main() { g_pos = in_pos; gl_Position = vec4(in_pos, 1.0); }
"""

_FLAT_GS = _LIGHTING + """
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
uniform mat4 mvp;
in vec3 g_pos[];
flat out vec3 color;
void main() {
    vec3 c = (g_pos[0] + g_pos[1] + g_pos[2]) / 3.0;
    vec3 g = cross(g_pos[1] - g_pos[0], g_pos[2] - g_pos[0]);
    float g2 = dot(g, g);
    if (!(g2 > 0.0)) return;                  // degenerate: draw nothing
    vec3 n = g * inversesqrt(g2);
    if (dot(n, eye - c) < 0.0) n = -n;
    vec3 col = shade(c, n);
    for (int k = 0; k < 3; ++k) {
        color = col;
        gl_Position = mvp * vec4(g_pos[k], 1.0);
        EmitVertex();
    }
    EndPrimitive();
}
"""

_FLAT_FS = """
flat in vec3 color;
out vec4 frag;
void main() { frag = vec4(color, 1.0); }
"""


def _sources(shading, n_dir, n_point):
    h = _HEADER.format(n_dir=n_dir, n_point=n_point)
    if shading == "phong":
        return {"vertex_shader": h + _PHONG_VS, "fragment_shader": h + _PHONG_FS}
    if shading == "gouraud":
        return {"vertex_shader": h + _GOURAUD_VS, "fragment_shader": h + _GOURAUD_FS}
    if shading == "flat":
        return {"vertex_shader": h + _FLAT_VS, "fragment_shader": h + _FLAT_FS}
    if shading == "flat-gs":
        return {"vertex_shader": h + _FLAT_GS_VS, "geometry_shader": h + _FLAT_GS,
                "fragment_shader": h + _FLAT_FS}
    raise ValueError(f"shading = {shading!r} (expected one of {SHADINGS})")


# ---------------------------------------------------------------------------------------------
# Scene data → uniforms


def _rgb(value, name):
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.repeat(a, 3)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {value!r} is not a colour (a number or 3 numbers)")
    return a


def _lights(lights, ambient):
    """Split photometria-style light dicts into (dir_l, dir_c, pt_pos, pt_c, ca)."""
    dir_l, dir_c, pt_pos, pt_c = [], [], [], []
    ca = np.zeros(3)
    if ambient is not None:
        if isinstance(ambient, dict):
            ca = ca + _rgb(ambient.get("color", 1.0), "ambient color") * float(ambient.get("intensity", 1.0))
        else:
            ca = ca + _rgb(ambient, "ambient")
    for light in lights:
        kind = light.get("type", "point")
        e = _rgb(light.get("color", 1.0), "color") * float(light.get("intensity", 1.0))
        if kind == "directional":
            dir_l.append(-_normalize(light["direction"]))
            dir_c.append(e / math.pi)
        elif kind == "point":
            if light.get("falloff", "inverse-square") != "inverse-square" or light.get("range") is not None:
                raise ValueError("the peer draws inverse-square point lights only")
            pt_pos.append(np.asarray(light["position"], dtype=np.float64))
            pt_c.append(e / math.pi)
        elif kind == "ambient":
            ca = ca + e
        else:
            raise ValueError(f"the peer has no {kind!r} light (directional, point, ambient only)")
    return dir_l, dir_c, pt_pos, pt_c, ca


def _set(prog, name, value):
    """Write a uniform if the compiler kept it (GLSL drops unused uniforms and attributes)."""
    member = prog.get(name, None)
    if member is not None:
        member.write(np.ascontiguousarray(value, dtype=np.float32).tobytes())


# ---------------------------------------------------------------------------------------------
# Context

_CTX = None


def context():
    """The process's standalone EGL context (created once)."""
    global _CTX
    if _CTX is None:
        import moderngl

        _CTX = moderngl.create_standalone_context(backend="egl")
    return _CTX


def renderer_info():
    """GL_RENDERER, GL_VERSION and llvmpipe's thread count of the context the peer uses."""
    info = context().info
    return {"renderer": info["GL_RENDERER"], "version": info["GL_VERSION"],
            "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS")}


def render_llvmpipe(vertices, faces, normals, width, height, camera, lights, material,
                    shading="phong", frames=5, *, ambient=None, warmup=1, float_target=True,
                    require_llvmpipe=True):
    """Draw the mesh ``frames`` times; return (median seconds per frame, image float32 H×W×3).

    vertices N×3 and normals N×3 (world space; normals need not be unit), faces M×3 indices,
    counter-clockwise seen from outside. ``camera``: dict with position, look_at, up
    (default +Y), fov (vertical, degrees, default 45), near/far (clip planes, default 0.1/100).
    ``lights``: dicts {type: "directional", direction, color, intensity (lux)} and {type: "point",
    position, color, intensity (cd)}, {type: "ambient", color, intensity (nits)} too.
    ``material``: dict kd, ks, p, ka (ka defaults to kd, as in photometria). ``ambient``: a dict
    {color, intensity} or a radiance, added to any ambient entry of ``lights``.
    The image is linear radiance, row 0 at the top, background 0; with ``float_target`` the
    framebuffer is RGBA32F (unclamped), else RGBA8 (clamped to [0, 1] and quantized).
    """
    import moderngl

    if shading not in SHADINGS:
        raise ValueError(f"shading = {shading!r} (expected one of {SHADINGS})")
    if frames < 1 or warmup < 0:
        raise ValueError("frames must be >= 1 and warmup >= 0")
    width, height = int(width), int(height)

    ctx = context()
    if require_llvmpipe and "llvmpipe" not in ctx.info["GL_RENDERER"]:
        raise RuntimeError(f"EGL gave {ctx.info['GL_RENDERER']!r}, not llvmpipe "
                           "(LIBGL_ALWAYS_SOFTWARE=1 asks Mesa for it)")

    pos = np.ascontiguousarray(vertices, dtype=np.float32)
    nrm = np.ascontiguousarray(normals, dtype=np.float32)
    idx = np.ascontiguousarray(faces, dtype=np.uint32)
    if pos.ndim != 2 or pos.shape[1] != 3 or nrm.shape != pos.shape or idx.ndim != 2 or idx.shape[1] != 3:
        raise ValueError("vertices and normals must be N×3, faces M×3")
    if idx.size and int(idx.max()) >= len(pos):
        raise ValueError("a face index is out of range")

    dir_l, dir_c, pt_pos, pt_c, ca = _lights(lights, ambient)
    kd = _rgb(material.get("kd", 0.8), "kd")
    ka = _rgb(material.get("ka", kd), "ka")
    ks = _rgb(material.get("ks", 0.2), "ks")
    p = float(material.get("p", 32.0))

    eye = np.asarray(camera["position"], dtype=np.float64)
    view = view_matrix(eye, camera.get("look_at", (0.0, 0.0, 0.0)), camera.get("up", (0.0, 1.0, 0.0)))
    proj = projection_matrix(float(camera.get("fov", 45.0)), width / height,
                             float(camera.get("near", 0.1)), float(camera.get("far", 100.0)))
    mvp = proj @ view

    resources = []
    try:
        prog = ctx.program(**_sources(shading, len(dir_l), len(pt_pos)))
        resources.append(prog)
        _set(prog, "mvp", mvp.T)            # GLSL matrices are column-major
        _set(prog, "eye", eye)
        _set(prog, "kd", kd)
        _set(prog, "ks", ks)
        _set(prog, "p", p)
        _set(prog, "ambient", ka * ca)
        if dir_l:
            _set(prog, "dir_l", np.array(dir_l))
            _set(prog, "dir_c", np.array(dir_c))
        if pt_pos:
            _set(prog, "pt_pos", np.array(pt_pos))
            _set(prog, "pt_c", np.array(pt_c))

        if shading == "flat":
            # Unindexed: per triangle-vertex (position, centroid, face normal); degenerate
            # triangles (no face normal) are left out.
            tri = pos.astype(np.float64)[idx]
            g = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            gl = np.linalg.norm(g, axis=1)
            keep = gl > 0
            tri, g = tri[keep], g[keep] / gl[keep, None]
            cen = np.repeat(tri.mean(axis=1), 3, axis=0)
            attrs = [("in_pos", tri.reshape(-1, 3)), ("in_cen", cen), ("in_fn", np.repeat(g, 3, axis=0))]
            ibo = None
        else:
            attrs = [("in_pos", pos), ("in_nrm", nrm)]
            ibo = ctx.buffer(idx.tobytes())
            resources.append(ibo)
        # One interleaved buffer. Bind only the attributes the linker kept (GLSL drops unused
        # ones, e.g. in_nrm under "flat-gs", and naming a dropped one in vertex_array raises):
        # the others become padding in the format.
        vbo = ctx.buffer(np.hstack([a for _, a in attrs]).astype(np.float32).tobytes())
        resources.append(vbo)
        kept = [name for name, _ in attrs if prog.get(name, None) is not None]
        fmt = " ".join("3f" if prog.get(name, None) is not None else "12x" for name, _ in attrs)
        if ibo is None:
            vao = ctx.vertex_array(prog, [(vbo, fmt, *kept)])
        else:
            vao = ctx.vertex_array(prog, [(vbo, fmt, *kept)], index_buffer=ibo, index_element_size=4)
        resources.append(vao)

        color = ctx.texture((width, height), 4, dtype="f4" if float_target else "f1")
        depth = ctx.depth_renderbuffer((width, height))
        fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        resources += [fbo, color, depth]

        fbo.use()
        ctx.viewport = (0, 0, width, height)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.front_face = "ccw"
        ctx.cull_face = "back"

        times = []
        for k in range(warmup + frames):
            t0 = time.perf_counter()
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            vao.render(moderngl.TRIANGLES)
            ctx.finish()
            dt = time.perf_counter() - t0
            if k >= warmup:
                times.append(dt)

        data = fbo.read(components=4, dtype="f4" if float_target else "f1")
        img = np.frombuffer(data, dtype=np.float32 if float_target else np.uint8).reshape(height, width, 4)
        img = img[::-1, :, :3].astype(np.float32)   # GL's row 0 is the bottom
        if not float_target:
            img /= 255.0
        render_llvmpipe.last_times = times  # every timed frame, for callers that want more than the median
        return statistics.median(times), np.ascontiguousarray(img)
    finally:
        for r in reversed(resources):
            r.release()


# ---------------------------------------------------------------------------------------------
# Reference check: the analytic unit sphere, shaded in numpy with the same formulas.


def reference_sphere(width, height, camera, lights, material, ambient=None, radius=1.0, center=(0, 0, 0)):
    """Per-pixel (Phong shading) classic Blinn-Phong of an exact sphere, docs/conventions.md pixel centres."""
    eye = np.asarray(camera["position"], dtype=np.float64)
    f = _normalize(np.asarray(camera.get("look_at", (0, 0, 0)), dtype=np.float64) - eye)
    r = _normalize(np.cross(f, camera.get("up", (0, 1, 0))))
    u = np.cross(r, f)
    t = math.tan(math.radians(camera.get("fov", 45.0)) / 2)
    i = (2 * (np.arange(width) + 0.5) / width - 1) * t * width / height
    j = (1 - 2 * (np.arange(height) + 0.5) / height) * t
    d = f + i[None, :, None] * r + j[:, None, None] * u
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    oc = eye - np.asarray(center, dtype=np.float64)
    b = d @ oc
    disc = b * b - (oc @ oc - radius * radius)
    hit = disc >= 0
    s = -b - np.sqrt(np.where(hit, disc, 0.0))
    x = eye + s[..., None] * d
    n = (x - center) / radius
    v = -d
    dir_l, dir_c, pt_pos, pt_c, ca = _lights(lights, ambient)
    kd = _rgb(material.get("kd", 0.8), "kd")
    ka = _rgb(material.get("ka", kd), "ka")
    ks = _rgb(material.get("ks", 0.2), "ks")
    p = float(material.get("p", 32.0))

    def term(l, c):
        ndl = np.sum(n * l, axis=-1)
        hs = v + l
        hn = hs / np.maximum(np.linalg.norm(hs, axis=-1, keepdims=True), 1e-300)
        ndh = np.sum(n * hn, axis=-1)
        spec = np.where(ndh > 0, np.maximum(ndh, 0) ** p, 0.0)
        out = c * (kd * ndl[..., None] + ks * spec[..., None])
        return np.where((ndl > 0)[..., None], out, 0.0)

    L = np.broadcast_to(ka * ca, x.shape).copy()
    for l, c in zip(dir_l, dir_c):
        L += term(l, c)
    for q, c in zip(pt_pos, pt_c):
        dv = q - x
        d2 = np.sum(dv * dv, axis=-1, keepdims=True)
        L += term(dv / np.sqrt(d2), c / d2)
    return np.where(hit[..., None], L, 0.0).astype(np.float32)


def write_pfm(path, img):
    """Write an H×W×3 float32 image as PFM (little-endian, bottom row first)."""
    img = np.ascontiguousarray(img[::-1], dtype="<f4")
    with open(path, "wb") as fh:
        fh.write(b"PF\n%d %d\n-1.0\n" % (img.shape[1], img.shape[0]))
        fh.write(img.tobytes())


def read_pfm(path):
    """Read a PFM written by :func:`write_pfm` (colour, either byte order) as float32 H×W×3, row 0 at the top."""
    with open(path, "rb") as fh:
        if fh.readline().strip() != b"PF":
            raise ValueError(f"{path}: not a colour PFM")
        w, h = (int(x) for x in fh.readline().split())
        scale = float(fh.readline())
        data = np.frombuffer(fh.read(), dtype="<f4" if scale < 0 else ">f4", count=w * h * 3)
    return np.ascontiguousarray(data.reshape(h, w, 3)[::-1], dtype=np.float32)


def main(argv=None):
    import argparse
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import scenes

    ap = argparse.ArgumentParser(description="Time the OpenGL/llvmpipe peer on bench/scenes.py's cases.")
    ap.add_argument("--frames", type=int, default=5, help="timed frames per case (median reported)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed frames first")
    ap.add_argument("--rgba8", action="store_true", help="RGBA8 framebuffer instead of RGBA32F")
    ap.add_argument("--check", action="store_true",
                    help="compare each phong image with a numpy render of the exact sphere")
    ap.add_argument("--flat-gs", action="store_true",
                    help="also time flat shading through a geometry shader")
    ap.add_argument("--save", metavar="DIR", help="write each image as DIR/<mesh>_<W>x<H>_<shading>.pfm")
    ap.add_argument("--case", type=int, action="append", metavar="K",
                    help="only case K of scenes.CASES (0-based; repeatable); default all")
    ap.add_argument("--json", action="store_true",
                    help="machine-readable: one JSON object per case on stdout (mesh, width, height, "
                         "shading, triangles, ms, frames, warmup, target, renderer, image), nothing else")
    args = ap.parse_args(argv)

    info = renderer_info()
    if not args.json:
        print(f"# {info['renderer']} | {info['version']} | LP_NUM_THREADS={info['LP_NUM_THREADS']} | "
              f"{'RGBA8' if args.rgba8 else 'RGBA32F'} | median of {args.frames} after {args.warmup} warm-up")
    meshes = {}
    cases = list(scenes.CASES)
    if args.case:
        cases = [cases[k] for k in args.case]
    if args.flat_gs:
        cases += [(m, w, h, "flat-gs") for m, w, h, s in cases if s == "flat"]
    for mesh, w, h, shading in cases:
        if mesh not in meshes:
            meshes[mesh] = scenes.build_mesh(mesh)
        v, fcs, nrm = meshes[mesh]
        sec, img = render_llvmpipe(v, fcs, nrm, w, h, scenes.CAMERA, scenes.LIGHTS, scenes.MATERIAL,
                                   shading=shading, frames=args.frames, ambient=scenes.AMBIENT,
                                   warmup=args.warmup, float_target=not args.rgba8)
        path = None
        if args.save:
            os.makedirs(args.save, exist_ok=True)
            path = os.path.join(args.save, f"{mesh}_{w}x{h}_{shading}.pfm")
            write_pfm(path, img)
        if args.json:
            import json
            print(json.dumps({"mesh": mesh, "width": w, "height": h, "shading": shading, "triangles": len(fcs),
                              "ms": sec * 1e3, "ms_min": min(render_llvmpipe.last_times) * 1e3,
                              "frames": args.frames, "warmup": args.warmup,
                              "target": "RGBA8" if args.rgba8 else "RGBA32F", "renderer": info["renderer"],
                              "LP_NUM_THREADS": info["LP_NUM_THREADS"], "image": path}), flush=True)
            continue
        line = f"{mesh:11s} {len(fcs):>9,d} tris  {w}x{h}  {shading:8s} {sec * 1e3:8.1f} ms/frame"
        if args.check and shading == "phong":
            ref = reference_sphere(w, h, scenes.CAMERA, scenes.LIGHTS, scenes.MATERIAL, scenes.AMBIENT)
            both = (img.sum(-1) > 0) & (ref.sum(-1) > 0)
            rel = np.abs(img[both] - ref[both]).sum(-1) / np.maximum(ref[both].sum(-1), 1e-6)
            line += (f"  | vs exact sphere: coverage {both.sum()}/{(ref.sum(-1) > 0).sum()} px, "
                     f"median rel err {np.median(rel):.2e}, 99th pct {np.percentile(rel, 99):.2e}")
        print(line, flush=True)


if __name__ == "__main__":
    main()
