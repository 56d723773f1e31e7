"""Shading points lit in batches: flat triangles' centroids, Gouraud vertices and, where area
lights or textures are in the scene, Phong samples too (see ``shade.py``).

Only scenes that have them pay for them (and compile these kernels): a scene of Phong-shaded
surfaces under point, spot and directional lights is lit sample by sample in ``resolve.py``.
"""

from __future__ import annotations

import numpy as np

from ..shading.local import shade_points_chunk
from ..shading.records import M_KD, REFLECTION_NORMALIZED, SHADING_GOURAUD
from ..shading.bundles import ShadingSites, Surfaces
from .area import shade_area_lights
from .bundles import GBufferArrays, PlacedPoints, PointPlaces, RasterMesh, RasterView
from .parallel import run_chunks
from .shade import assign_points, fill_points, point_textures
from .shadows import light_visibility, visibility_lights


def place_points(cs, g, phong_points: bool, threads: int = 1):
    """Number the shading points of the G-buffer ``g`` and place them: (sample_point, tri_point,
    vert_point, X, NS, NO, V, pmat, ptex) — positions, shading and offset normals, view vectors,
    materials and kd-texture colours of each point (see ``shade.py``). ``explain`` uses it too, so
    that a picked pixel's points are the very ones its frame lit."""
    placed = _place(cs, g, phong_points, threads)
    return placed[:8] + (_point_textures(cs, g, placed),)


def _place(cs, g, phong_points, threads):
    cam = cs.camera
    mesh = RasterMesh(cs.faces, cs.positions, cs.normals, cs.face_normals, cs.tri_shading, cs.tri_material,
                      cs.tri_light)
    view = RasterView(cam.eye, cam.forward, cam.orthographic, np.asarray(cs.settings.background, dtype=np.float64))
    sample_point, tri_point, vert_point, vert_material, n_points, VV = assign_points(
        g.tri, mesh, view, phong_points, bool(np.any(cs.tri_shading == SHADING_GOURAUD)), threads)
    pts = PlacedPoints(np.empty((n_points, 3)), np.empty((n_points, 3)), np.empty((n_points, 3)),
                       np.empty((n_points, 3)), np.empty(n_points, dtype=np.int32))
    fill_points(GBufferArrays(g.tri, g.b1, g.b2), PointPlaces(sample_point, tri_point, vert_point, vert_material),
                mesh, view, pts)
    return (sample_point, tri_point, vert_point) + tuple(pts) + (VV,)


def _point_textures(cs, g, placed):
    sample_point, tri_point, vert_point, X, _, _, _, pmat, _ = placed
    n_points = X.shape[0]
    if any(m.kd_texture is not None for m in cs.material_list):
        ptex = np.empty((n_points, 3))
        places = PointPlaces(sample_point, tri_point, vert_point, np.zeros(1, dtype=np.int32))
        point_textures(GBufferArrays(g.tri, g.b1, g.b2), places, cs.faces, cs.uvs, pmat,
                       Surfaces(cs.materials, cs.textures, cs.tex_info), ptex)
        return ptex
    return np.ones((n_points, 3))  # untextured: kd as it is (and no kernel to compile)


def shading_points(cs, ray_scene, g, phong_points: bool, reflection: int, threads: int, tick, reuse=None):
    """Number, place and light the shading points of the G-buffer ``g``.

    Returns (sample_point, tri_point, vert_point, terms, NS, X, albedo, VV) for ``resolve``:
    sample_point (H, W, S) is −1 for samples lit in resolve (all Phong samples unless
    ``phong_points``); terms (P, 12) are each point's ambient, diffuse, specular and illuminance;
    VV the view vectors at the vertices (``shade.assign_points``).
    ``reuse``: the session's namespace for this G-buffer's points and shadow answers
    (``frame_cache.points_cache``), or None.
    """
    st = cs.settings
    placed = reuse.placed if reuse is not None else None
    if placed is None:
        placed = _place(cs, g, phong_points, threads)
        if reuse is not None:
            reuse.placed = placed
    sample_point, tri_point, vert_point, X, NS, NO, V, pmat, VV = placed
    ptex = _point_textures(cs, g, placed)
    n_points = X.shape[0]
    tick("shading points")

    if st.shadows:
        ray_lights = visibility_lights(cs.lights)
        vis_key = (ray_scene, ray_lights.tobytes())
        if reuse is not None and reuse.vis is not None and reuse.vis_key[0] is vis_key[0] \
                and reuse.vis_key[1] == vis_key[1]:
            vis = reuse.vis
        else:
            vis = light_visibility(ray_scene, X, NS, NO, ray_lights, cs.extent, threads)
            if reuse is not None:
                reuse.vis, reuse.vis_key = vis, vis_key
    else:
        vis = np.ones((n_points, cs.lights.shape[0]))
    tick("shadows")

    terms = np.empty((n_points, 12))
    if n_points:
        run_chunks(shade_points_chunk, max(1, min(4 * threads, n_points // 4096)), threads,
                   ShadingSites(X, NS, V, pmat, ptex), cs.materials, cs.lights, np.ascontiguousarray(vis), reflection, cs.ambient, terms)
        shade_area_lights(cs, ray_scene, PlacedPoints(X, NS, NO, V, pmat), ptex, terms,
                          reflection == REFLECTION_NORMALIZED, threads)
    albedo = cs.materials[pmat, M_KD:M_KD + 3] * ptex if n_points else np.zeros((0, 3))
    if n_points == 0:
        # resolve indexes these only through points; keep them non-empty for its signature
        terms, NS, X, albedo = np.zeros((1, 12)), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3))
    return sample_point, tri_point, vert_point, terms, NS, X, np.ascontiguousarray(albedo), VV
