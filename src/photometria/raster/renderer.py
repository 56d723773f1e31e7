"""The raster renderer (SPEC §5 ``raster``): z-buffer visibility, then the lecture's local models."""

from __future__ import annotations

import numpy as np

from ..shading.local import shade_points
from ..shading.records import REFLECTION_CLASSIC, REFLECTION_NORMALIZED
from .rasterize import rasterize
from ..shading.records import AREA_COLS, M_KD
from .area import shade_area_lights
from .resolve import AOV_CHANNELS, resolve
from .samples import pixel_sample_offsets
from .shade import assign_points, fill_points, point_textures
from .shadows import light_visibility


# The AOVs the raster renderer can compute (docs/aovs.md): AOV_CHANNELS, then depth.
RASTER_AOVS = AOV_CHANNELS + ("depth",)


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

    g = rasterize(cs, W, H, sample_off, state)
    tick("rasterize")

    P, N, F, NG = cs.positions, cs.normals, cs.faces, cs.face_normals
    sample_point, tri_point, vert_point, vert_material, n_points = assign_points(
        g.tri, cs.tri_shading, cs.tri_material, F, P, NG, cam.eye, cam.forward, cam.orthographic, P.shape[0])
    X = np.empty((n_points, 3))
    NS = np.empty((n_points, 3))
    NO = np.empty((n_points, 3))
    V = np.empty((n_points, 3))
    pmat = np.empty(n_points, dtype=np.int32)
    fill_points(g.tri, g.b1, g.b2, sample_point, tri_point, vert_point, vert_material, F, P, N, NG,
                cs.tri_material, cam.eye, cam.forward, cam.orthographic, X, NS, NO, V, pmat)
    if any(m.kd_texture is not None for m in cs.material_list):
        ptex = np.empty((n_points, 3))
        point_textures(g.tri, g.b1, g.b2, sample_point, tri_point, vert_point, F, cs.uvs, pmat, cs.materials,
                       cs.textures, cs.tex_info, ptex)
    else:
        ptex = np.ones((n_points, 3))  # untextured: kd as it is (and no kernel to compile)
    tick("shading points")

    if st.shadows:
        vis = light_visibility(ray_scene, X, NS, NO, cs.lights, cs.extent, threads)
    else:
        vis = np.ones((n_points, cs.lights.shape[0]))
    tick("shadows")

    reflection = REFLECTION_CLASSIC if st.reflection == "classic" else REFLECTION_NORMALIZED
    terms = np.empty((n_points, 12))
    if n_points:
        shade_points(X, NS, V, pmat, ptex, cs.materials, cs.lights, vis, reflection, cs.ambient, terms)
        shade_area_lights(cs, ray_scene, X, NS, NO, V, pmat, ptex, terms, reflection == REFLECTION_NORMALIZED, threads)
    tick("shade")

    rgb = np.empty((H, W, 3), dtype=np.float32)
    want = np.array([name in aovs for name in RASTER_AOVS], dtype=np.bool_)
    chans = tuple(np.empty((H, W, 3) if w else (1, 1, 3), dtype=np.float32) for w in want[:-1])
    depth = np.empty((H, W) if want[-1] else (1, 1), dtype=np.float32)
    background = np.asarray(st.background, dtype=np.float64)
    area_lights = cs.area_lights if cs.n_area_lights else np.zeros((1, AREA_COLS))
    albedo = cs.materials[pmat, M_KD:M_KD + 3] * ptex if n_points else np.zeros((0, 3))
    resolve(g.tri, g.b1, g.b2, sample_point, tri_point, vert_point, terms, NS, X, F, P, N, NG, cs.tri_shading,
            np.ascontiguousarray(albedo), cs.tri_light, area_lights, cs.n_area_lights > 0, cam.eye, cam.forward, cam.orthographic, background, rgb, chans, depth, want)
    tick("resolve")
    out = {name: chans[k] for k, name in enumerate(AOV_CHANNELS) if want[k]}
    if want[-1]:
        out["depth"] = depth
    return rgb, out
