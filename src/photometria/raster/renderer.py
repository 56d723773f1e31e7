"""The raster renderer (docs/renderers/raster.md): z-buffer visibility, then the lecture's local models."""

from __future__ import annotations

import numpy as np

from ..sampling.pixel import pixel_sample_offsets
from ..shading.models import RASTER_ROWS_CODES
from ..shading.records import AREA_COLS, M_MODEL, REFLECTION_CLASSIC, REFLECTION_NORMALIZED, SHADING_PHONG
from .bundles import (FrameBuffers, GBufferArrays, Lighting, RasterMesh, RasterView, ScreenSamples, ShadingPoints,
                      ShadowMask)
from .frame_cache import keep_gbuffer, phong_visibility, points_cache, reused_gbuffer, view_key
from .outputs import Outputs
from .parallel import run_chunks
from .rasterize import rasterize
from .phong import shade_phong_rows
from .resolve import AOV_CHANNELS

# The AOVs the raster renderer can compute (docs/aovs.md): AOV_CHANNELS, then depth.
RASTER_AOVS = AOV_CHANNELS + ("depth",)

# Rows per chunk of the shading pass aim at this many samples at least: a chunk's rows of samples
# stay in the caches between its shadow rays and its shading, and there are enough chunks to keep
# every thread busy. Larger frames are cut into CHUNKS_PER_THREAD chunks a thread: each chunk
# is a Python call of a numba kernel (about 10 µs to dispatch), and a 1080p frame in chunks of
# 2^15 samples spent 3% of its time on them.
CHUNK_SAMPLES = 1 << 15
CHUNKS_PER_THREAD = 8


def render_raster(cs, ray_scene, threads: int, progress=None, aovs=frozenset(), state=None):
    """Render a compiled scene; returns (rgb float32 H×W×3, {name: float32 array}).

    ``aovs``: the names of the AOVs to compute (of RASTER_AOVS; others are ignored), each
    H×W×3 (``depth`` H×W); nothing is computed or written for an AOV not named.
    ``state``: a ``types.SimpleNamespace`` owned by the caller (a session) where the renderer
    keeps what the next frame may reuse (``frame_cache.py``): the z-buffer, the shading points
    and the shadow rays' answers, each for as long as what it depends on stays the same; None
    for a one-off render. The returned arrays are always fresh (never reused by a later frame).
    """
    st = cs.settings
    W, H = st.width, st.height
    cam = cs.camera
    tick = progress or (lambda stage: None)
    sample_off = pixel_sample_offsets(st.samples)
    S = sample_off.shape[0]

    # Flat and Gouraud triangles are lit at shading points (centroids, vertices); so are Phong
    # samples where area lights or textures need the batched work of area.py / point_textures.
    textured = any(m.kd_texture is not None for m in cs.material_list)
    phong_points = textured or cs.n_area_lights > 0
    needs_points = (phong_points or bool(np.any(cs.tri_shading != SHADING_PHONG))
                    or not bool(np.isin(cs.materials[:, M_MODEL], RASTER_ROWS_CODES).all()))
    L = cs.lights.shape[0]
    inline_shadows = bool(st.shadows and ray_scene is not None and L > 0)
    # Whether kernels other than the Phong rows (which work them out as they shade, from the
    # triangles' screen corners: barycentrics.py) read the samples' barycentrics from the
    # G-buffer: the rasterizer then writes them as it draws, instead of a pass of their own.
    read_b = needs_points or inline_shadows

    view = view_key(cs, W, H, sample_off)
    g = reused_gbuffer(state, view)
    if g is None:
        keep_gbuffer(state, None, None)  # the kept buffers are redrawn: nothing is kept until they are
        g = rasterize(cs, W, H, sample_off, state, threads, barycentrics=read_b)
        keep_gbuffer(state, view, g)
    tick("rasterize")
    reflection = REFLECTION_CLASSIC if st.reflection == "classic" else REFLECTION_NORMALIZED
    if needs_points:
        from .points import shading_points
        sample_point, tri_point, vert_point, terms, NS, X, albedo, VV = shading_points(
            cs, ray_scene, g, phong_points, reflection, threads, tick, reuse=points_cache(state, cs, view, phong_points))
    else:
        sample_point = np.full((1, 1, 1), -1, dtype=np.int64)
        tri_point = np.zeros(1, dtype=np.int64)
        vert_point = np.zeros((1, 2), dtype=np.int64)
        terms = np.zeros((1, 12))
        NS = X = albedo = VV = np.zeros((1, 3))
        tick("shading points")
        tick("shadows")

    outputs = Outputs(state)
    rgb = outputs.array((H, W, 3))
    want = np.array([name in aovs for name in RASTER_AOVS], dtype=np.bool_)
    chans = tuple(outputs.array((H, W, 3) if w else (1, 1, 3)) for w in want[:-1])
    depth = outputs.array((H, W) if want[-1] else (1, 1))
    background = np.asarray(st.background, dtype=np.float64)
    area_lights = cs.area_lights if cs.n_area_lights else np.zeros((1, AREA_COLS))
    eps = 1e-5 * cs.extent
    if inline_shadows:
        from .shadows import trace_phong_shadows, visibility_lights
        ray_lights = visibility_lights(cs.lights)
        vis, trace, commit = phong_visibility(state, cs, view, phong_points, ray_scene, ray_lights, (L, H, W * S))
        handle = ray_scene.embree().handle if trace.any() else 0
        occ = ray_scene.embree().occluders() if handle else None
    else:
        vis, trace, commit = np.ones((1, 1, 1), dtype=np.uint8), np.zeros(max(L, 1), dtype=np.bool_), None
    rows = max(1, min(H, max(CHUNK_SAMPLES // max(W * S, 1), -(-H // (CHUNKS_PER_THREAD * threads)))))
    n_chunks = (H + rows - 1) // rows

    # A kept G-buffer drawn without them fills them on first read (GBuffer.b1).
    gb = GBufferArrays(g.tri, g.b1, g.b2) if read_b else GBufferArrays(g.tri, g.raw_b1, g.raw_b2)
    screen = ScreenSamples(g.screen, g.clipped, g.sample_off, read_b)
    mesh = RasterMesh(cs.faces, cs.positions, cs.normals, cs.face_normals, cs.tri_shading, cs.tri_material,
                      cs.tri_light)
    lit = Lighting(cs.materials, cs.lights, reflection, cs.ambient, area_lights, cs.n_area_lights > 0)
    shadow = ShadowMask(vis, inline_shadows)
    rview = RasterView(cam.eye, cam.forward, cam.orthographic, background)
    out = FrameBuffers(rgb, chans, depth, want)
    if needs_points:
        from .resolve import shade_resolve
        pts = ShadingPoints(sample_point, tri_point, vert_point, terms, NS, X, albedo, VV)
        # Every sample reads shading points (no Phong sample lit in resolve), and nothing but the
        # colour and depth is asked for: the gathering alone, row by row (point_rows.py).
        only_points = ((phong_points or not bool(np.any(cs.tri_shading == SHADING_PHONG)))
                       and not want[:-1].any() and cs.n_area_lights == 0)
        if only_points:
            from .point_rows import resolve_point_rows

    def chunk(c, _n):
        j0, j1 = c * rows, min(H, (c + 1) * rows)
        outputs.fill_rows(j0, j1)
        if inline_shadows and handle:
            trace_phong_shadows(j0, j1, gb, mesh, ray_lights, trace, rview, eps, sample_point, handle, occ, vis)
        if not needs_points:
            shade_phong_rows(j0, j1, gb, g.span, screen, mesh, lit, shadow, rview, out)
        elif only_points:
            resolve_point_rows(j0, j1, gb, g.span, mesh, pts, rview, out)
        else:
            shade_resolve(j0, j1, gb, mesh, lit, shadow, pts, rview, out)

    run_chunks(chunk, n_chunks, threads)
    outputs.done()
    if commit is not None:
        commit()
    tick("shade")
    tick("resolve")
    out = {name: chans[k] for k, name in enumerate(AOV_CHANNELS) if want[k]}
    if want[-1]:
        out["depth"] = depth
    return rgb, out
