"""Area lights in the raster renderer: exact unshadowed integrals times a low-noise visibility ratio.

The unshadowed diffuse and specular terms come from ``shading.area_exact`` (no noise at all).
Shadows multiply each by a ratio estimator (Heitz, Hill & McGuire 2018, "Combining analytic
direct illumination and stochastic shadows"): with N stratified points y_k on the light,
    R = Σ_k w(y_k)·V(y_k) / Σ_k w(y_k),
w the term's own integrand (so the ratio is weighted where the light matters). R is exactly 1
where the light is wholly visible and 0 where it is wholly hidden, so noise can only appear inside
penumbrae; ``area_samples`` sets N (default 64: at 16 penumbrae are visibly grainy, at 64 not).
The stratified pattern is rotated per shading point by a hash (Cranley–Patterson), so the result
is deterministic and independent of threads and of how the points are chunked.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..shading.area import emitted_cosine_at, sample_area_light
from ..shading.area_exact import area_light_terms, make_scratch
from ..shading.models import INV_PI
from ..shading.models.dispatch import diffuse_factor, has_specular, lambertian, specular_factor, specular_lobe
from ..shading.records import A_RADIANCE, A_VERT_COUNT, M_KD, M_KS, M_MODEL, M_P, M_PARAM
from ..sampling.rng import hash_uniform
from .bundles import AreaIntegrals, AreaLightSet, AreaRays, PlacedPoints
from .parallel import run_chunks


@njit(cache=True, nogil=True)
def unshadowed_area_terms(chunk, n_chunks, pts, materials, area, normalized, p_max, max_vertices, ints):
    """ints.I1[q, a], ints.D[q, a], ints.S[q, a]: the projected solid angle, diffuse and specular
    integrals of light a at point q (``area_exact.area_light_terms``), for the points ``pts`` of
    this chunk (``parallel.run_chunks``); the bundles are those of raster/bundles.py."""
    sc = make_scratch(p_max, max_vertices)
    for q in range(chunk * pts.X.shape[0] // n_chunks, (chunk + 1) * pts.X.shape[0] // n_chunks):
        _unshadowed_point(q, pts, materials, area, normalized, sc, ints)


@njit(cache=True)
def _unshadowed_point(q, pts, materials, area, normalized, sc, ints):
    """One shading point's row of I1, D and S (see unshadowed_area_terms)."""
    X, NS, V = pts.X, pts.NS, pts.V
    area_lights, area_vertices, area_tris = area.records, area.vertices, area.tris
    I1, D, S = ints.I1, ints.D, ints.S
    mat = materials[pts.pmat[q]]
    model = int(mat[M_MODEL])
    black = True
    for c in range(3):
        if mat[M_KD + c] != 0.0 or mat[M_KS + c] != 0.0:
            black = False
    if black:
        return  # reflects nothing (an area light's own surface): I1 = S = 0 as initialized
    for a in range(area_lights.shape[0]):
        d, f, s = area_light_terms(area_lights[a], area_vertices, area_tris, X[q, 0], X[q, 1], X[q, 2],
                                   NS[q, 0], NS[q, 1], NS[q, 2], V[q, 0], V[q, 1], V[q, 2],
                                   model, mat[M_P], mat[M_PARAM], mat[M_PARAM + 1], normalized, sc)
        I1[q, a] = d
        D[q, a] = f
        S[q, a] = s


@njit(cache=True, nogil=True)
def area_shadow_rays(chunk, n_chunks, pts, materials, area, ints, n_samples, normalized, eps, q_offset, rays):
    """N = ``n_samples`` rays per (point, light) toward stratified points on the light, into the
    bundle ``rays``, with the ratio weights: ``wd`` the illuminance's (cos), ``ws`` the specular
    lobe's, and ``wf`` (where it has a row per ray, i.e. some model's diffuse factor is not
    Lambert's 1) the diffuse term's own. ``q_offset``: the first point's index in the frame.

    Rays that cannot matter get tfar = 0 (Embree then reports them unoccluded) and zero weights.
    """
    X, NS, NO, V, pmat = pts.X, pts.NS, pts.NO, pts.V, pts.pmat
    area_lights, area_tris, area_tri_cdf = area.records, area.tris, area.tri_cdf
    I1, S = ints.I1, ints.S
    org, dirs, tfar, wd, ws, wf = rays.org, rays.dirs, rays.tfar, rays.wd, rays.ws, rays.wf
    own_diffuse = wf.shape[0] == wd.shape[0]
    P = X.shape[0]
    A = area_lights.shape[0]
    grid = int(math.sqrt(n_samples))
    for q in range(chunk * P // n_chunks, (chunk + 1) * P // n_chunks):
        mat = materials[pmat[q]]
        model = int(mat[M_MODEL])
        p = mat[M_P]
        c0 = mat[M_PARAM]
        c1 = mat[M_PARAM + 1]
        for a in range(A):
            base = (q * A + a) * n_samples
            active = I1[q, a] > 0.0 or S[q, a] > 0.0
            qg = q + q_offset  # the point's index in the whole image, so chunking changes nothing
            r1 = hash_uniform(qg, a, 1)
            r2 = hash_uniform(qg, a, 2)
            for k in range(n_samples):
                r = base + k
                wd[r] = 0.0
                ws[r] = 0.0
                if own_diffuse:
                    wf[r] = 0.0
                tfar[r] = 0.0
                for c in range(3):
                    org[r, c] = X[q, c]
                dirs[r, 0] = 0.0
                dirs[r, 1] = 1.0
                dirs[r, 2] = 0.0
                if not active:
                    continue
                if k < grid * grid:
                    u1 = ((k % grid) + hash_uniform(qg * n_samples + k, a, 3)) / grid
                    u2 = ((k // grid) + hash_uniform(qg * n_samples + k, a, 4)) / grid
                else:
                    u1 = hash_uniform(qg * n_samples + k, a, 5)
                    u2 = hash_uniform(qg * n_samples + k, a, 6)
                u1 = (u1 + r1) % 1.0
                u2 = (u2 + r2) % 1.0
                y0, y1, y2, m0, m1, m2, pdf = sample_area_light(area_lights[a], area_tris, area_tri_cdf, u1, u2)
                d0 = y0 - X[q, 0]
                d1 = y1 - X[q, 1]
                d2 = y2 - X[q, 2]
                dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                if dist <= 4.0 * eps:
                    continue
                u0 = d0 / dist; uu1 = d1 / dist; uu2 = d2 / dist
                cos_n = NS[q, 0] * u0 + NS[q, 1] * uu1 + NS[q, 2] * uu2
                cos_l = emitted_cosine_at(area_lights[a], m0, m1, m2, -u0, -uu1, -uu2)
                if cos_n <= 0.0 or cos_l <= 0.0:
                    continue
                jac = cos_l / (dist * dist)
                wd[r] = cos_n * jac
                if own_diffuse:
                    wf[r] = wd[r] * diffuse_factor(model, NS[q, 0], NS[q, 1], NS[q, 2], u0, uu1, uu2,
                                                   V[q, 0], V[q, 1], V[q, 2], c0, c1)
                if has_specular(model):
                    lobe = specular_lobe(model, NS[q, 0], NS[q, 1], NS[q, 2], u0, uu1, uu2,
                                         V[q, 0], V[q, 1], V[q, 2], p)
                    ws[r] = lobe * (cos_n if normalized else 1.0) * jac
                side = 1.0 if NO[q, 0] * u0 + NO[q, 1] * uu1 + NO[q, 2] * uu2 >= 0.0 else -1.0
                # The ray aims from the offset origin at y itself: a ray parallel to x → y would
                # meet a light seen at a grazing angle eps/sin(grazing) before y, inside the margin.
                o0 = X[q, 0] + side * eps * NO[q, 0]
                o1 = X[q, 1] + side * eps * NO[q, 1]
                o2 = X[q, 2] + side * eps * NO[q, 2]
                e0 = y0 - o0
                e1 = y1 - o1
                e2 = y2 - o2
                de = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
                org[r, 0] = o0
                org[r, 1] = o1
                org[r, 2] = o2
                dirs[r, 0] = e0 / de
                dirs[r, 1] = e1 / de
                dirs[r, 2] = e2 / de
                tfar[r] = max(de - 3.0 * eps, 0.0)


@njit(cache=True, nogil=True)
def add_area_terms(chunk, n_chunks, pmat, ptex, materials, area, ints, occluded, rays, n_samples, shadows,
                   normalized, terms):
    """terms[q] += the area lights' diffuse, specular and illuminance, shadowed by the ratio estimator
    over each ray's ``occluded`` answer (``ptex`` (P, 3): the kd texture colour at each point, ones
    where untextured)."""
    area_lights = area.records
    I1, D, S = ints.I1, ints.D, ints.S
    wd, ws, wf = rays.wd, rays.ws, rays.wf
    own_diffuse = wf.shape[0] == wd.shape[0]
    P = I1.shape[0]
    A = I1.shape[1]
    for q in range(chunk * P // n_chunks, (chunk + 1) * P // n_chunks):
        mat = materials[pmat[q]]
        model = int(mat[M_MODEL])
        spec_factor = specular_factor(model, not normalized, mat[M_P])
        for a in range(A):
            if I1[q, a] <= 0.0 and S[q, a] <= 0.0:
                continue
            rd = 1.0
            rs = 1.0
            rf = 1.0
            if shadows:
                base = (q * A + a) * n_samples
                nd = 0.0; dd = 0.0; ns = 0.0; ds = 0.0; nv = 0.0; nf = 0.0; df = 0.0
                for k in range(n_samples):
                    r = base + k
                    vis = 0.0 if occluded[r] else 1.0
                    nd += wd[r] * vis
                    dd += wd[r]
                    ns += ws[r] * vis
                    ds += ws[r]
                    nv += vis
                    if own_diffuse:
                        nf += wf[r] * vis
                        df += wf[r]
                fallback = nv / n_samples
                rd = nd / dd if dd > 0.0 else fallback
                rs = ns / ds if ds > 0.0 else rd
                rf = nf / df if own_diffuse and df > 0.0 else rd
            for c in range(3):
                L = area_lights[a, A_RADIANCE + c]
                E = L * I1[q, a] * rd
                terms[q, 9 + c] += E
                Ed = L * D[q, a] * rf  # E itself where the diffuse factor is Lambert's 1
                terms[q, 3 + c] += mat[M_KD + c] * ptex[q, c] * INV_PI * Ed
                terms[q, 6 + c] += mat[M_KS + c] * spec_factor * L * S[q, a] * rs


def shade_area_lights(cs, ray_scene, pts: PlacedPoints, ptex, terms, normalized: bool, threads: int):
    """Add every area light's contribution to the shading points' terms (in place).

    Points go in chunks so that the shadow-ray batch (points × lights × area_samples rays) stays
    within ``CHUNK_RAYS`` rays of memory whatever the image size.
    """
    P, A = pts.X.shape[0], cs.n_area_lights
    if P == 0 or A == 0:
        return
    step = max(1, CHUNK_RAYS // (A * cs.settings.area_samples))
    for q0 in range(0, P, step):
        q1 = min(P, q0 + step)
        _shade_area_chunk(cs, ray_scene, PlacedPoints(*(a[q0:q1] for a in pts)), ptex[q0:q1], terms[q0:q1],
                          normalized, threads, q0)


CHUNK_RAYS = 1 << 22


def _shade_area_chunk(cs, ray_scene, pts, ptex, terms, normalized, threads, q_offset):
    """``shade_area_lights`` for the points ``pts`` (a PlacedPoints) whose first is point
    ``q_offset`` of the frame."""
    st = cs.settings
    P, A = pts.X.shape[0], cs.n_area_lights
    if P == 0 or A == 0:
        return
    ints = AreaIntegrals(np.zeros((P, A)), np.zeros((P, A)), np.zeros((P, A)))
    area = AreaLightSet(cs.area_lights, cs.area_vertices, cs.area_tris, cs.area_tri_cdf)
    p_max = int(min(max(cs.materials[:, M_P].max(), 0.0), 4096.0)) if cs.materials.shape[0] else 0
    max_vertices = int(cs.area_lights[:, A_VERT_COUNT].max())
    # Chunks of points on the thread pool (serial nogil kernels compile far faster than parallel=True).
    n_chunks = max(1, min(P, 4 * threads))
    run_chunks(unshadowed_area_terms, n_chunks, threads, pts, cs.materials, area, normalized, p_max, max_vertices,
               ints)
    N = st.area_samples
    shadows = st.shadows and ray_scene is not None
    n_rays = P * A * N if shadows else 1
    org = np.zeros((n_rays, 3), dtype=np.float32)
    dirs = np.zeros((n_rays, 3), dtype=np.float32)
    tfar = np.zeros(n_rays, dtype=np.float32)
    wd = np.zeros(n_rays)
    ws = np.zeros(n_rays)
    # The diffuse term's own ratio weights, only where some material's diffuse factor is not 1.
    own_diffuse = any(not lambertian.py_func(int(m[M_MODEL]), m[M_PARAM], m[M_PARAM + 1]) for m in cs.materials)
    wf = np.zeros(n_rays if own_diffuse and n_rays > 1 else 1)
    rays = AreaRays(org, dirs, tfar, wd, ws, wf)
    occluded = np.zeros(n_rays, dtype=np.bool_)
    if shadows:
        run_chunks(area_shadow_rays, n_chunks, threads, pts, cs.materials, area, ints, N, normalized,
                   1e-5 * cs.extent, q_offset, rays)
        active = tfar > 0
        if active.any():
            occluded[active] = ray_scene.occluded(org[active], dirs[active], tfar[active], threads)
    run_chunks(add_area_terms, n_chunks, threads, pts.pmat, ptex, cs.materials, area, ints, occluded, rays, N, shadows,
               normalized, terms)
