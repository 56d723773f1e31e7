"""Explain this pixel: the terms of the local model at one pixel, per light (docs/sessions.md).

``explain_pixel`` runs the raster renderer's own stages — visibility, the numbering of shading
points, their positions and normals, the shadow rays, ``shade_point`` and the resolve — for the
shading points that one pixel's centre sample uses (one for Phong shading, the triangle's centroid
for flat, three vertices for Gouraud), once per light with the other lights dark. So every term is
computed by the code that computed the image, and the terms add up to the pixel's value.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .errors import PhotometriaError
from .raster.area import _shade_area_chunk
from .raster.rasterize import rasterize
from .raster.bundles import FrameBuffers, GBufferArrays, PlacedPoints, RasterMesh, RasterView, ShadingPoints
from .raster.resolve import AOV_CHANNELS, resolve
from .raster.points import place_points
from .sampling.pixel import pixel_sample_offsets
from .raster.shade import gouraud_side
from .raster.shadows import light_visibility
from .shading.lights import light_arrival
from .shading.local import shade_points
from .shading.models import all_params
from .shading.records import (A_CENTER, A_RADIANCE, AREA_COLS, L_RGB, L_TYPE, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT,
                              M_KD, REFLECTION_CLASSIC, REFLECTION_NORMALIZED, SHADING_FLAT, SHADING_PHONG)
from .geometry.transforms import unit

__all__ = ["explain_pixel"]

_CH = {name: 3 * k for k, name in enumerate(AOV_CHANNELS)}
_LIGHT_TYPES = {LIGHT_POINT: "point", LIGHT_SPOT: "spot", LIGHT_DIRECTIONAL: "directional"}


def _key_value(value):
    """A Material key's value as pick reports it: a colour as a list, a number as a float."""
    return _vec(value) if isinstance(value, (tuple, list, np.ndarray)) else float(value)


def _vec(a) -> list:
    return [float(c) for c in a]


class _Pixel:
    """The centre sample of pixel (x, y) and the shading points it reads, renumbered 0..k−1."""

    def __init__(self, cs, x, y):
        st = cs.settings
        W, H = st.width, st.height
        cam = cs.camera
        g = rasterize(cs, W, H, pixel_sample_offsets(1))
        self.t = int(g.tri[y, x, 0])
        if self.t < 0:
            return
        P, F, NG = cs.positions, cs.faces, cs.face_normals
        # The whole frame's numbering, so that each point keeps the index the image used (the
        # soft-shadow samples of area lights are hashed by it).
        sample_point, tri_point, vert_point, X, NS, NO, V, pmat, ptex = place_points(cs, g, True)
        t = self.t
        self.mode = int(cs.tri_shading[t])
        self.g_tri = np.array([[[t]]], dtype=g.tri.dtype)
        self.g_b1 = np.ascontiguousarray(g.b1[y:y + 1, x:x + 1, :1])
        self.g_b2 = np.ascontiguousarray(g.b2[y:y + 1, x:x + 1, :1])
        self.sample_point = np.full((1, 1, 1), -1, dtype=np.int64)
        self.tri_point = np.full(F.shape[0], -1, dtype=np.int64)
        self.vert_point = np.full((P.shape[0], 2), -1, dtype=np.int64)
        if self.mode == SHADING_PHONG:
            glob = [int(sample_point[y, x, 0])]
            self.sample_point[0, 0, 0] = 0
        elif self.mode == SHADING_FLAT:
            glob = [int(tri_point[t])]
            self.tri_point[t] = 0
        else:
            glob = []
            for c in range(3):
                side = gouraud_side(P, F, NG, t, c, cam.eye, cam.forward, cam.orthographic)
                k = int(F[t, c])
                glob.append(int(vert_point[k, side]))
                self.vert_point[k, side] = c
        self.q = glob
        self.X, self.NS, self.NO, self.V = X[glob].copy(), NS[glob].copy(), NO[glob].copy(), V[glob].copy()
        self.pmat, self.ptex = pmat[glob].copy(), ptex[glob].copy()
        b1, b2 = float(self.g_b1[0, 0, 0]), float(self.g_b2[0, 0, 0])
        self.bary = (1.0 - b1 - b2, b1, b2)

    def resolve(self, cs, terms):
        """(rgb, channels) of the pixel for the given per-point terms."""
        rgb = np.zeros((1, 1, 3), dtype=np.float32)
        chans = tuple(np.zeros((1, 1, 3), dtype=np.float32) for _ in AOV_CHANNELS)
        depth = np.zeros((1, 1), dtype=np.float32)
        want = np.ones(len(AOV_CHANNELS) + 1, dtype=np.bool_)
        area = cs.area_lights if cs.n_area_lights else np.zeros((1, AREA_COLS))
        albedo = np.ascontiguousarray(cs.materials[self.pmat, M_KD:M_KD + 3] * self.ptex)
        pts = ShadingPoints(self.sample_point, self.tri_point, self.vert_point, terms, self.NS, self.X, albedo,
                            np.zeros((1, 3)))
        mesh = RasterMesh(cs.faces, cs.positions, cs.normals, cs.face_normals, cs.tri_shading, cs.tri_material,
                          cs.tri_light)
        view = RasterView(cs.camera.eye, cs.camera.forward, cs.camera.orthographic,
                          np.asarray(cs.settings.background, dtype=np.float64))
        resolve(GBufferArrays(self.g_tri, self.g_b1, self.g_b2), mesh, pts, area, cs.n_area_lights > 0, view,
                FrameBuffers(rgb, chans, depth, want))
        flat = np.concatenate([c[0, 0] for c in chans]).astype(np.float64)
        return rgb[0, 0].astype(np.float64), flat, float(depth[0, 0])


def _area_terms(cs, ray_scene, px, normalized, threads, only, shadows):
    """Per-point terms (k, 12) of area light ``only`` alone (the others dark)."""
    lights = cs.area_lights.copy()
    for a in range(lights.shape[0]):
        if a != only:
            lights[a, A_RADIANCE:A_RADIANCE + 3] = 0.0
    one = dataclasses.replace(cs, area_lights=lights, settings=dataclasses.replace(cs.settings, shadows=shadows))
    terms = np.zeros((len(px.q), 12))
    shade_area_lights_at(one, ray_scene if shadows else None, px, terms, normalized, threads)
    return terms


def explain_pixel(cs, ray_scene, threads: int, x: int, y: int, scene=None) -> dict:
    """pick's dict for pixel (x, y) of the compiled scene; ``scene`` (the Scene it was compiled
    from) numbers the lights as the scene does (``lights.N``)."""
    st = cs.settings
    from .scene import AreaLight
    scene_lights = list(scene.lights) if scene is not None else []
    punctual_index = [i for i, l in enumerate(scene_lights) if not isinstance(l, AreaLight)]
    area_index = [i for i, l in enumerate(scene_lights) if isinstance(l, AreaLight)]
    if not (0 <= x < st.width and 0 <= y < st.height):
        raise PhotometriaError(f"pixel ({x}, {y}) is outside the {st.width}×{st.height} image",
                               f"0 ≤ x < {st.width}, 0 ≤ y < {st.height}", key="pick")
    px = _Pixel(cs, x, y)
    if px.t < 0:
        return {"background": _vec(st.background), "pixel": [x, y]}
    reflection = REFLECTION_CLASSIC if st.reflection == "classic" else REFLECTION_NORMALIZED
    normalized = reflection == REFLECTION_NORMALIZED
    k = len(px.q)
    L = cs.lights.shape[0]

    # The whole pixel, every light on: what the image shows.
    vis = light_visibility(ray_scene, px.X, px.NS, px.NO, cs.lights, cs.extent, threads) if st.shadows \
        else np.ones((k, L))
    terms = np.zeros((k, 12))
    shade_points(px.X, px.NS, px.V, px.pmat, px.ptex, cs.materials, cs.lights, vis, reflection, cs.ambient, terms)
    shade_area_lights_at(cs, ray_scene, px, terms, normalized, threads)
    rgb, chans, depth = px.resolve(cs, terms)

    # The ambient term alone (no lights), then each light alone with the ambient light dark.
    no_lights = np.zeros((0, cs.lights.shape[1]))
    t_amb = np.zeros((k, 12))
    shade_points(px.X, px.NS, px.V, px.pmat, px.ptex, cs.materials, no_lights, np.ones((k, 0)), reflection,
                 cs.ambient, t_amb)
    _, ch_amb, _ = px.resolve(cs, t_amb)
    zero_ca = np.zeros(3)

    # The pixel's own surface point and normal (the interpolated ones; flat: the face's).
    b0, b1, b2 = px.bary
    F, P, N = cs.faces, cs.positions, cs.normals
    t = px.t
    position = b0 * P[F[t, 0]] + b1 * P[F[t, 1]] + b2 * P[F[t, 2]]
    if px.mode == SHADING_FLAT or px.mode == SHADING_PHONG:
        n, v = px.NS[0], px.V[0]
        where = px.X[0]
    else:
        n = unit(b0 * px.NS[0] + b1 * px.NS[1] + b2 * px.NS[2])
        v = unit(px.V[0] * b0 + px.V[1] * b1 + px.V[2] * b2)
        where = position

    entries = []
    for i in range(L):
        rec = cs.lights[i]
        lights = cs.lights.copy()
        for j in range(L):
            if j != i:
                lights[j, L_RGB:L_RGB + 3] = 0.0
        ti = np.zeros((k, 12))
        shade_points(px.X, px.NS, px.V, px.pmat, px.ptex, cs.materials, lights, vis, reflection, zero_ca, ti)
        _, ch, _ = px.resolve(cs, ti)
        lx, ly, lz, dist, e0, e1, e2 = light_arrival(rec, where[0], where[1], where[2])
        visible = float(np.mean(vis[:, i])) if k else 1.0
        entries.append(_entry(_LIGHT_TYPES.get(int(rec[L_TYPE]), "point"),
                              punctual_index[i] if i < len(punctual_index) else i, n, v, (lx, ly, lz),
                              np.array([e0, e1, e2]) * visible, visible, ch))
    for a in range(cs.n_area_lights):
        ta = _area_terms(cs, ray_scene, px, normalized, threads, a, st.shadows)
        _, ch, _ = px.resolve(cs, ta)
        free = _area_terms(cs, ray_scene, px, normalized, threads, a, False) if st.shadows else ta
        _, ch_free, _ = px.resolve(cs, free)
        lum = ch[_CH["illuminance"]:_CH["illuminance"] + 3].sum()
        lum_free = ch_free[_CH["illuminance"]:_CH["illuminance"] + 3].sum()
        visible = float(lum / lum_free) if lum_free > 0 else (1.0 if lum == 0 else 0.0)
        l = unit(cs.area_lights[a, A_CENTER:A_CENTER + 3] - where)
        # [[lights]] area lights are the first records, then emitting objects (index None).
        index = area_index[a] if a < len(area_index) else None
        e = _entry("area" if index is not None else "emitter", index, n, v, l,
                   ch[_CH["illuminance"]:_CH["illuminance"] + 3], visible, ch)
        entries.append(e)

    material = cs.material_list[int(px.pmat[0])]
    model = st.model or material.model
    return {
        "pixel": [x, y],
        "position": _vec(position),
        "n": _vec(n),
        "v": _vec(v),
        "depth": depth,
        "shading": {0: "flat", 1: "gouraud", 2: "phong"}[px.mode],
        "shading_points": [_vec(p) for p in px.X],
        "reflection": st.reflection,
        # Every model's keys (ks, p, roughness, …), as the model registry lists them.
        "material": {"name": material.name, "model": model, "ka": _vec(material.ka), "kd": _vec(material.kd),
                     **{key: _key_value(getattr(material, key)) for key in all_params()}},
        "ambient": _vec(ch_amb[_CH["ambient"]:_CH["ambient"] + 3]),
        "emission": _vec(chans[_CH["emission"]:_CH["emission"] + 3]),
        "lights": entries,
        "radiance": _vec(rgb),
    }


def shade_area_lights_at(cs, ray_scene, px, terms, normalized, threads):
    """Every area light's terms at the pixel's points, each seeded by its index in the frame."""
    if not cs.n_area_lights:
        return
    for j, q in enumerate(px.q):
        pts = PlacedPoints(px.X[j:j + 1], px.NS[j:j + 1], px.NO[j:j + 1], px.V[j:j + 1], px.pmat[j:j + 1])
        _shade_area_chunk(cs, ray_scene, pts, px.ptex[j:j + 1], terms[j:j + 1], normalized, threads, q)


def _entry(kind, index, n, v, l, E, visible, ch) -> dict:
    l = np.asarray(l, dtype=np.float64)
    n_dot_l = float(np.dot(n, l))
    r = 2.0 * n_dot_l * np.asarray(n) - l
    hv = np.asarray(v) + l
    h = unit(hv) if float(np.linalg.norm(hv)) > 0 else np.zeros(3)
    return {"index": index, "type": kind, "l": _vec(l), "r": _vec(r), "h": _vec(h), "n_dot_l": n_dot_l,
            "E": _vec(E), "visible": visible,
            "diffuse": _vec(ch[_CH["diffuse"]:_CH["diffuse"] + 3]),
            "specular": _vec(ch[_CH["specular"]:_CH["specular"] + 3]),
            "illuminance": _vec(ch[_CH["illuminance"]:_CH["illuminance"] + 3])}
