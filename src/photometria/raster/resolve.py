"""From the G-buffer to pixels: shading and the box filter in one pass over the image.

A Phong sample is lit right here, at its own interpolated position and renormalized normal, with
the visibility of each light found by the shadow rays of its rows just before (``shadows.py``):
nothing per sample is stored in between. Samples of flat and Gouraud triangles (and Phong
samples in a scene with area lights or textures, which need the batched work of ``area.py``)
read the terms of their shading points instead: a flat sample its triangle's, a Gouraud sample
the perspective-correct interpolation of its three vertex points (the colours, not the normals,
are interpolated — that is the difference from Phong shading). Only the AOVs asked for are
accumulated and written.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..shading.area import emitted_cosine_at
from ..shading.local import shade_sample
from ..shading.records import A_RADIANCE, LIGHT_COLS, M_KD, MATERIAL_COLS, SHADING_FLAT, SHADING_PHONG
from .bundles import Lighting, ShadowMask
from .outputs import saturate
from .shade import gouraud_side, phong_point, vertex_side

# Indices of the resolve output channels; the renderer names them. ``want`` has one flag per
# channel and one more for depth.
AOV_CHANNELS = ("ambient", "diffuse", "specular", "illuminance", "normal", "albedo", "emission")
N_CHANNELS = 3 * len(AOV_CHANNELS)


@njit(cache=True, nogil=True)
def _distance_and_emission(x0, x1, x2, t, tri_light, area_lights, has_emitters, NG, eye, fwd, ortho, acc):
    """The distance along the camera ray to x; adds an emitter's radiance toward the eye into acc."""
    d0 = x0 - eye[0]
    d1 = x1 - eye[1]
    d2 = x2 - eye[2]
    if ortho:
        dist = d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2]
        w0 = -fwd[0]; w1 = -fwd[1]; w2 = -fwd[2]
    else:
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        w0 = -d0 / dist; w1 = -d1 / dist; w2 = -d2 / dist
    if has_emitters:
        emitter = tri_light[t]
        # One-sidedness by the triangle's own geometric normal (an emitting mesh has many).
        if emitter >= 0 and emitted_cosine_at(area_lights[emitter], NG[t, 0], NG[t, 1], NG[t, 2], w0, w1, w2) > 0.0:
            for d in range(3):
                acc[18 + d] += area_lights[emitter, A_RADIANCE + d]
    return dist


@njit(cache=True, nogil=True, inline="always")
def _point_radiance(q, terms, NS, albedo, want_aovs, acc):
    """Shading point q's radiance toward the eye (ambient + diffuse + specular, RGB); adds its AOV
    channels to ``acc`` when they are wanted. A Phong sample's own point and a flat triangle's."""
    if want_aovs:
        for k in range(12):
            acc[k] += terms[q, k]
        for d in range(3):
            acc[12 + d] += NS[q, d]
            acc[15 + d] += albedo[q, d]
    return (terms[q, 0] + terms[q, 3] + terms[q, 6], terms[q, 1] + terms[q, 4] + terms[q, 7],
            terms[q, 2] + terms[q, 5] + terms[q, 8])


@njit(cache=True, nogil=True)
def shade_resolve(j0, j1, gb, mesh, lit, shadow, pts, view, out):
    """Rows j0 … j1−1 of the frame buffers ``out`` (:class:`~.bundles.FrameBuffers`): ``rgb``
    (H, W, 3), the AOVs ``chans`` (in AOV_CHANNELS order) and ``depth`` (H, W: mean distance along
    the camera ray over samples that hit, +inf if none); ``want`` says which AOVs to write (the
    others may be 1×1 placeholders). ``gb``, ``mesh``, ``lit``, ``shadow``, ``pts``, ``view``: the
    G-buffer, triangles, lighting, shadow mask, shading points and view of :mod:`.bundles`.

    Phong samples with sample_point < 0 (or ``sample_point`` a 1×1×1 placeholder) are lit here
    by ``shade_sample``; where ``shadow.known``, light l is hidden from sample s of pixel (i, j)
    where vis[l, j, i·S + s] == 0 (``shadows.trace_phong_shadows``). Other samples read ``terms`` (P, 12) of their shading points, and ``NS``, ``X``,
    ``albedo`` (P, 3) for the AOVs. An emitter seen from its emitting side adds its radiance (the
    ``emission`` AOV). ``VV`` (V, 3): the view vector at each vertex (``shade.assign_points``), or
    a 1×3 placeholder to compute a Gouraud corner's side here.
    """
    # The bundles' fields as locals, so the loops below index plain arrays.
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2
    F, P, N, NG = mesh.faces, mesh.positions, mesh.normals, mesh.face_normals
    tri_shading, tri_material, tri_light = mesh.tri_shading, mesh.tri_material, mesh.tri_light
    materials, lights, reflection, ca = lit.materials, lit.punctual, lit.reflection, lit.ambient
    area_lights, has_emitters = lit.area, lit.has_emitters
    vis, has_vis = shadow.vis, shadow.known
    sample_point, tri_point, vert_point = pts.sample_point, pts.tri_point, pts.vert_point
    terms, NS, X, albedo, VV = pts.terms, pts.NS, pts.X, pts.albedo, pts.VV
    eye, fwd, ortho, background = view.eye, view.forward, view.orthographic, view.background
    rgb, chans, depth, want = out.rgb, out.chans, out.depth, out.want
    H, W, S = g_tri.shape
    L = lights.shape[0]
    inv_s = 1.0 / S
    want_aovs = False
    for c in range(7):
        if want[c]:
            want_aovs = True
    want_depth = want[7]
    # The full (H, W, S) table, not the (1, 1, 1) stand-in (which an image one pixel high would match).
    per_sample_points = sample_point.shape[0] == H and sample_point.shape[1] == W and sample_point.shape[2] == S
    vertex_views = VV.shape[0] == P.shape[0] and P.shape[0] > 1
    wv = np.ones(max(L, 1))  # one sample's visibility of each light
    acc = np.zeros(21)
    for j in range(j0, j1):
        for i in range(W):
            if want_aovs or has_emitters:
                for k in range(21):
                    acc[k] = 0.0
            c0 = c1 = c2 = 0.0  # ambient + diffuse + specular
            miss = 0
            dsum = 0.0
            for s in range(S):
                t = g_tri[j, i, s]
                if t < 0:
                    miss += 1
                    continue
                mode = tri_shading[t]
                b1 = g_b1[j, i, s]
                b2 = g_b2[j, i, s]
                b0 = 1.0 - b1 - b2
                a = F[t, 0]
                b = F[t, 1]
                c = F[t, 2]
                x0 = b0 * P[a, 0] + b1 * P[b, 0] + b2 * P[c, 0]
                x1 = b0 * P[a, 1] + b1 * P[b, 1] + b2 * P[c, 1]
                x2 = b0 * P[a, 2] + b1 * P[b, 2] + b2 * P[c, 2]
                if mode == SHADING_PHONG:
                    q = sample_point[j, i, s] if per_sample_points else -1
                    if q >= 0:
                        r0, r1, r2 = _point_radiance(q, terms, NS, albedo, want_aovs, acc)
                        c0 += r0
                        c1 += r1
                        c2 += r2
                        x0 = X[q, 0]
                        x1 = X[q, 1]
                        x2 = X[q, 2]
                    else:
                        # Lit here, at the sample's own point (the same one its shadow rays left from).
                        x0, x1, x2, n0, n1, n2, v0, v1, v2, sgn = phong_point(t, b1, b2, F, P, N, NG, eye, fwd,
                                                                              ortho)
                        if has_vis:
                            for li in range(L):
                                wv[li] = vis[li, j, i * S + s]
                        m = tri_material[t]
                        sh = shade_sample(materials, m, 1.0, 1.0, 1.0, lights, wv, 0, reflection, ca,
                                          x0, x1, x2, n0, n1, n2, v0, v1, v2)
                        c0 += sh[0] + sh[3] + sh[6]
                        c1 += sh[1] + sh[4] + sh[7]
                        c2 += sh[2] + sh[5] + sh[8]
                        if want_aovs:
                            for k in range(12):
                                acc[k] += sh[k]
                            acc[12] += n0
                            acc[13] += n1
                            acc[14] += n2
                            for d in range(3):
                                acc[15 + d] += materials[m, M_KD + d]
                elif mode == SHADING_FLAT:
                    r0, r1, r2 = _point_radiance(tri_point[t], terms, NS, albedo, want_aovs, acc)
                    c0 += r0
                    c1 += r1
                    c2 += r2
                else:
                    if vertex_views:
                        qa = vert_point[a, vertex_side(NG, t, VV, a)]
                        qb = vert_point[b, vertex_side(NG, t, VV, b)]
                        qc = vert_point[c, vertex_side(NG, t, VV, c)]
                    else:
                        qa = vert_point[a, gouraud_side(P, F, NG, t, 0, eye, fwd, ortho)]
                        qb = vert_point[b, gouraud_side(P, F, NG, t, 1, eye, fwd, ortho)]
                        qc = vert_point[c, gouraud_side(P, F, NG, t, 2, eye, fwd, ortho)]
                    for k in range(9):
                        g = b0 * terms[qa, k] + b1 * terms[qb, k] + b2 * terms[qc, k]
                        if k % 3 == 0:
                            c0 += g
                        elif k % 3 == 1:
                            c1 += g
                        else:
                            c2 += g
                        if want_aovs:
                            acc[k] += g
                    if want_aovs:
                        for k in range(9, 12):
                            acc[k] += b0 * terms[qa, k] + b1 * terms[qb, k] + b2 * terms[qc, k]
                        for d in range(3):
                            acc[15 + d] += b0 * albedo[qa, d] + b1 * albedo[qb, d] + b2 * albedo[qc, d]
                        n0 = b0 * NS[qa, 0] + b1 * NS[qb, 0] + b2 * NS[qc, 0]
                        n1 = b0 * NS[qa, 1] + b1 * NS[qb, 1] + b2 * NS[qc, 1]
                        n2 = b0 * NS[qa, 2] + b1 * NS[qb, 2] + b2 * NS[qc, 2]
                        ln = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
                        if ln > 0.0:
                            acc[12] += n0 / ln
                            acc[13] += n1 / ln
                            acc[14] += n2 / ln
                if has_emitters or want_depth:
                    dsum += _distance_and_emission(x0, x1, x2, t, tri_light, area_lights, has_emitters, NG,
                                                   eye, fwd, ortho, acc)
            if has_emitters:
                c0 += acc[18]
                c1 += acc[19]
                c2 += acc[20]
            rgb[j, i, 0] = saturate((c0 + miss * background[0]) * inv_s)
            rgb[j, i, 1] = saturate((c1 + miss * background[1]) * inv_s)
            rgb[j, i, 2] = saturate((c2 + miss * background[2]) * inv_s)
            if want_depth:
                hits = S - miss
                depth[j, i] = dsum / hits if hits > 0 else np.inf
            if want_aovs:
                for c in range(7):
                    if want[c]:
                        o = chans[c]
                        for d in range(3):
                            o[j, i, d] = acc[3 * c + d] * inv_s


def resolve(gb, mesh, pts, area_lights, has_emitters, view, out):
    """``shade_resolve`` of the whole G-buffer ``gb`` from shading-point terms only (every Phong
    sample has its point in ``pts.sample_point``): the form ``explain`` uses for one pixel."""
    n_tris = mesh.faces.shape[0]
    mesh = mesh._replace(tri_material=np.zeros(max(n_tris, 1), np.int32))
    lit = Lighting(np.zeros((1, MATERIAL_COLS)), np.zeros((0, LIGHT_COLS)), 0, np.zeros(3), area_lights, has_emitters)
    shadow = ShadowMask(np.ones((1, 1, 1), np.uint8), False)
    shade_resolve(0, gb.tri.shape[0], gb, mesh, lit, shadow, pts._replace(VV=np.zeros((1, 3))), view, out)
