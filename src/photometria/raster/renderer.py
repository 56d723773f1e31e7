"""The raster renderer (docs/renderers/raster.md): z-buffer visibility, then the lecture's local models."""

from __future__ import annotations

import threading

import numpy as np

from ..sampling.pixel import pixel_sample_offsets
from ..shading.models import RASTER_ROWS_CODES
from ..shading.records import AREA_COLS, M_KD, M_MODEL, REFLECTION_CLASSIC, REFLECTION_NORMALIZED, SHADING_PHONG
from .parallel import run_chunks
from .rasterize import rasterize
from .phong import shade_phong_rows
from .resolve import AOV_CHANNELS

# The AOVs the raster renderer can compute (docs/aovs.md): AOV_CHANNELS, then depth.
RASTER_AOVS = AOV_CHANNELS + ("depth",)

# Rows per chunk of the shading pass aim at this many samples: the chunk's shadow rays then fit
# in a few MB of scratch, and there are enough chunks to keep every thread busy.
CHUNK_SAMPLES = 1 << 15


def render_raster(cs, ray_scene, threads: int, progress=None, aovs=frozenset(), state=None):
    """Render a compiled scene; returns (rgb float32 H×W×3, {name: float32 array}).

    ``aovs``: the names of the AOVs to compute (of RASTER_AOVS; others are ignored), each
    H×W×3 (``depth`` H×W); nothing is computed or written for an AOV not named.
    ``state``: a ``types.SimpleNamespace`` owned by the caller (a session) where the renderer
    keeps the buffers it reuses from one frame to the next (z-buffer, scratch); None for a
    one-off render. The returned arrays are always fresh (never reused by a later frame).
    """
    st = cs.settings
    W, H = st.width, st.height
    cam = cs.camera
    tick = progress or (lambda stage: None)
    sample_off = pixel_sample_offsets(st.samples)
    S = sample_off.shape[0]

    g = rasterize(cs, W, H, sample_off, state, threads)
    tick("rasterize")

    # Flat and Gouraud triangles are lit at shading points (centroids, vertices); so are Phong
    # samples where area lights or textures need the batched work of area.py / point_textures.
    textured = any(m.kd_texture is not None for m in cs.material_list)
    phong_points = textured or cs.n_area_lights > 0
    needs_points = (phong_points or bool(np.any(cs.tri_shading != SHADING_PHONG))
                    or not bool(np.isin(cs.materials[:, M_MODEL], RASTER_ROWS_CODES).all()))
    reflection = REFLECTION_CLASSIC if st.reflection == "classic" else REFLECTION_NORMALIZED
    if needs_points:
        from .points import shading_points
        sample_point, tri_point, vert_point, terms, NS, X, albedo = shading_points(
            cs, ray_scene, g, phong_points, reflection, threads, tick)
    else:
        sample_point = np.full((1, 1, 1), -1, dtype=np.int64)
        tri_point = np.zeros(1, dtype=np.int64)
        vert_point = np.zeros((1, 2), dtype=np.int64)
        terms = np.zeros((1, 12))
        NS = X = albedo = np.zeros((1, 3))
        tick("shading points")
        tick("shadows")

    rgb = np.empty((H, W, 3), dtype=np.float32)
    want = np.array([name in aovs for name in RASTER_AOVS], dtype=np.bool_)
    chans = tuple(np.empty((H, W, 3) if w else (1, 1, 3), dtype=np.float32) for w in want[:-1])
    depth = np.empty((H, W) if want[-1] else (1, 1), dtype=np.float32)
    background = np.asarray(st.background, dtype=np.float64)
    area_lights = cs.area_lights if cs.n_area_lights else np.zeros((1, AREA_COLS))
    L = cs.lights.shape[0]
    inline_shadows = bool(st.shadows and ray_scene is not None and L > 0)
    eps = 1e-5 * cs.extent
    rows = max(1, min(H, CHUNK_SAMPLES // max(W * S, 1)))
    n_chunks = (H + rows - 1) // rows
    scratch = _thread_scratch(state)
    no_rays = (np.zeros(0, dtype=np.bool_), np.zeros(0, dtype=np.int64))
    args = (g.tri, g.b1, g.b2, cs.faces, cs.positions, cs.normals, cs.face_normals, cs.tri_shading)

    def chunk(c, _n):
        j0, j1 = c * rows, min(H, (c + 1) * rows)
        occluded, ray_index = no_rays
        if inline_shadows:
            from .shadows import phong_shadow_rays
            org, dirs, tfar, index = _rays(scratch, (j1 - j0) * W * S * L)
            n = phong_shadow_rays(j0, j1, *args, cs.lights, cam.eye, cam.forward, cam.orthographic, eps,
                                  sample_point, org, dirs, tfar, index)
            if n:
                occluded = ray_scene.occluded(org[:n], dirs[:n], tfar[:n], 1)
                ray_index = index[:n]
        if not needs_points:
            shade_phong_rows(j0, j1, *args[:7], cs.tri_material, cs.materials, cs.lights, reflection, cs.ambient,
                             occluded, ray_index, inline_shadows, cam.eye, cam.forward, cam.orthographic,
                             background, rgb, chans, depth, want)
            return
        from .resolve import shade_resolve
        shade_resolve(j0, j1, *args, cs.tri_material, cs.materials, cs.lights, reflection, cs.ambient, occluded,
                      ray_index, inline_shadows, sample_point, tri_point, vert_point, terms, NS, X, albedo,
                      cs.tri_light, area_lights, cs.n_area_lights > 0, cam.eye, cam.forward, cam.orthographic,
                      background, rgb, chans, depth, want)

    run_chunks(chunk, n_chunks, threads)
    tick("shade")
    tick("resolve")
    out = {name: chans[k] for k, name in enumerate(AOV_CHANNELS) if want[k]}
    if want[-1]:
        out["depth"] = depth
    return rgb, out


def _thread_scratch(state):
    """Per-thread shadow-ray buffers, kept in the caller's state between frames."""
    if state is None:
        return {}
    held = getattr(state, "ray_scratch", None)
    if held is None:
        held = state.ray_scratch = {}
    return held


def _rays(scratch, n):
    key = threading.get_ident()
    held = scratch.get(key)
    if held is None or held[0].shape[0] < n:
        n = max(n, 1)
        held = (np.empty((n, 3), dtype=np.float32), np.empty((n, 3), dtype=np.float32),
                np.empty(n, dtype=np.float32), np.empty(n, dtype=np.int64))
        scratch[key] = held
    return held
