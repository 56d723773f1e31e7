"""The path tracer (docs/renderers/path.md): an unbiased Monte Carlo solution of the rendering equation.

Kajiya (1986) writes the radiance leaving x toward v as emission plus the reflected integral

    L(x → v) = L_e(x → v) + ∫ f(l, v) L(x ← l) max(0, n·l) dω_l,

and estimates it by random walks. Each path is traced whole by one numba kernel call
(``trace_paths``): camera ray, bounces, shadow rays, calling Embree's ``rtcIntersect1`` and
``rtcOccluded1`` from inside the kernel (``embree``), so no Python and no array round trip
runs per bounce. A batch of paths (up to TARGET_PATHS: all pixels × a few samples) is cut into
chunks that worker threads trace; the kernels (``nogil``) and Embree release the GIL, so the
workers use every core without waiting for each other.

Estimator at each path vertex x (k-th surface hit, k = 1 for the camera ray's):
* emission L_e of an emitter hit by a BRDF-sampled ray, weighted by the power heuristic against
  light sampling (Veach 1995); a camera ray sees emitters (and ``background`` where it misses)
  with weight 1;
* every punctual light (point, spot, directional; delta lights, no MIS) with one shadow ray;
* one area-light sample: a light chosen ∝ its power (A_POWER), a point uniform by area,
  pdf per sr = pdf_sel·d²/(A·cos θ_l), weighted by the power heuristic against BRDF sampling;
* the ambient light as a constant environment of radiance ca (``ka`` is unused): one shadow ray
  in a cosine-weighted direction about n (pdf cos θ/π), weighted by the power heuristic against
  BRDF sampling, whose escaping rays see ca with the complementary weight (docs/lights/ambient.md);
* a BRDF-sampled continuation (``sampling.sample_mixture``: the normalized BRDF's diffuse and
  specular lobes, the mixture's pdf);
* Russian roulette from the second vertex on (after the first reflection), with survival
  probability min(0.95, max β), β the path's throughput.
``max_depth`` d is the most reflections on a path: vertices k ≤ d reflect, so d = 0 shows
emitters (and the background) only, d = 1 is direct light.

Shading follows docs/conventions.md and docs/shading.md as Phong shading does: the interpolated, renormalized vertex
normal (the face normal where ``normals = "face"``), both flipped where the geometric normal
faces away from the incoming ray; rays leave the surface 1e-5 × the scene's size off it along the
geometric normal, on the side they go to.

Random numbers come from ``rng``: pure functions of (seed, pixel, sample, bounce, dimension), so
the image does not depend on the thread count nor on how the work is cut into batches, chunks or
passes. The 2D samples (pixel position, light point, next direction, environment direction) are
each pixel's own shuffled, Owen-scrambled Sobol points (``rng.stratified2``): stratified over the
samples of a pixel, uniform each, so the estimator stays unbiased with less noise than
independent numbers; light choice, lobe choice and Russian roulette use independent hashes.
"""

from __future__ import annotations

import math
import threading
import time
from collections import namedtuple
from concurrent.futures import ThreadPoolExecutor, wait

import numpy as np
from numba import njit

from ..shading.area import emitted_cosine_at, sample_area_light
from ..shading.lights import light_arrival
from ..shading.models import brdf_normalized_terms, specular_normalization
from ..shading import records as R
from ..shading.bundles import Geometry, LightArrays, Surfaces
from ..shading.records import A_AREA, A_POWER, A_RADIANCE, M_KD, M_KD_TEXTURE, M_KS, M_MODEL, M_P, MODEL_LAMBERT
from ..shading.texture import sample_texture
from .embree import closest_hit, occluded, ray_buffer
from .rng import (D_DIR, D_ENV, D_LIGHT, D_PICK_LOBE, D_PIXEL, D_ROULETTE, pixel_key, sample_key, stratified2,
                  uniform, uniform2)
from .sampling import (INV_PI, cosine_hemisphere, lobe_probability, mixture_pdf, power_heuristic,
                       sample_mixture, to_world)

FAR = 1e30             # tfar of rays that may go to infinity (float32-safe)
ROULETTE_START = 2     # the first vertex at which Russian roulette may end a path (after its first reflection)
ROULETTE_MAX = 0.95    # the largest survival probability (bounds the path length)
TARGET_PATHS = 1 << 18  # paths per batch (a batch's paths are summed into the image together)
CHUNK_PATHS = 1 << 12   # the least paths a worker traces at once
_CHUNK_DIV = 4          # chunks per worker and batch (at least): the work balances between the threads

# Strategies for the area lights (tests use the last two to check that each alone is unbiased).
STRATEGY_MIS = 0       # light sampling and BRDF sampling, power heuristic
STRATEGY_LIGHT = 1     # light sampling only (BRDF-sampled rays that hit an emitter add nothing)
STRATEGY_BRDF = 2      # BRDF sampling only (no area-light shadow rays)
STRATEGIES = {"mis": STRATEGY_MIS, "light": STRATEGY_LIGHT, "brdf": STRATEGY_BRDF}

# The path kernel's own argument bundles (named tuples: numba passes them as structs, no copy).
PathCamera = namedtuple("PathCamera", "eye forward right up tan_half_fov orthographic half_height width height")
PathCamera.__doc__ = """The camera as the path kernel reads it: eye and unit basis (m), tan(fov/2), orthographic
half height (m), image width and height (pixels); docs/conventions.md."""
PathJob = namedtuple("PathJob", "p0 m npix pix0 s0 seed max_depth strategy rr_start eps")
PathJob.__doc__ = """Which paths a kernel call traces (paths p0 … p0 + m − 1 of a batch of npix pixels from
pixel pix0, samples from s0), with the seed, max_depth, area-light strategy, the first vertex of
Russian roulette and the ray offset eps (m)."""
PathOutput = namedtuple("PathOutput", "radiance depth normal albedo")
PathOutput.__doc__ = """Per-path results: radiance (n, 3) nits and the first hit's depth (m), normal and albedo."""
PixelSums = namedtuple("PixelSums", "count rgb_sum rgb_sq depth_sum depth_hits normal_sum albedo_sum")
PixelSums.__doc__ = """Per-pixel sums of the samples so far: their count, radiance and its square, the depth of the
hits and their count, the normals and albedos."""


# ----------------------------------------------------------------------------------------------
# One path per loop iteration: camera ray, bounces, shadow rays, all in one kernel


@njit(cache=True, inline="always")
def _pick_light(cdf, u):
    """Index of the light whose CDF interval holds u (binary search; cdf ends at 1)."""
    lo = 0
    hi = cdf.shape[0] - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if u < cdf[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True, inline="always")
def _ray_triangle(o0, o1, o2, d0, d1, d2, P, F, t):
    """(t, u, v) of the ray o + t·d on triangle t's plane (Möller & Trumbore 1997), u, v clamped to it.

    Embree found the triangle; this recomputes the hit in float64. t < 0 where the ray is
    parallel to the plane (a degenerate hit, dropped).
    """
    a = F[t, 0]
    b = F[t, 1]
    c = F[t, 2]
    e10 = P[b, 0] - P[a, 0]
    e11 = P[b, 1] - P[a, 1]
    e12 = P[b, 2] - P[a, 2]
    e20 = P[c, 0] - P[a, 0]
    e21 = P[c, 1] - P[a, 1]
    e22 = P[c, 2] - P[a, 2]
    q0 = d1 * e22 - d2 * e21
    q1 = d2 * e20 - d0 * e22
    q2 = d0 * e21 - d1 * e20
    det = e10 * q0 + e11 * q1 + e12 * q2
    if det == 0.0:
        return -1.0, 0.0, 0.0
    inv = 1.0 / det
    s0 = o0 - P[a, 0]
    s1 = o1 - P[a, 1]
    s2 = o2 - P[a, 2]
    u = (s0 * q0 + s1 * q1 + s2 * q2) * inv
    r0 = s1 * e12 - s2 * e11
    r1 = s2 * e10 - s0 * e12
    r2 = s0 * e11 - s1 * e10
    v = (d0 * r0 + d1 * r1 + d2 * r2) * inv
    th = (e20 * r0 + e21 * r1 + e22 * r2) * inv
    u = min(max(u, 0.0), 1.0)
    v = min(max(v, 0.0), 1.0 - u)
    return th, u, v


@njit(cache=True, nogil=True)
def trace_paths(scene, job, cam, geo, surf, lit, out):
    """Trace the paths job.p0 … job.p0 + job.m − 1 of a batch to their ends; returns the rays traced.

    Path p is pixel pix0 + p mod npix, sample s0 + p div npix (its random numbers: ``rng``'s
    key of (seed, pixel, sample)). Writes the path's radiance (nits) and first-hit AOVs at index
    p of ``out``'s arrays. ``scene`` is the Embree scene handle (0: nothing to hit); ``job``
    (:class:`PathJob`), ``cam`` (:class:`PathCamera`), ``geo`` (:class:`~photometria.shading.bundles.Geometry`),
    ``surf`` (:class:`~photometria.shading.bundles.Surfaces`), ``lit``
    (:class:`~photometria.shading.bundles.LightArrays`), ``out`` (:class:`PathOutput`) bundle its arrays.
    Rays go to Embree in float32; hits are recomputed and shaded in float64.
    """
    p0, m, npix, pix0, s0, seed = job.p0, job.m, job.npix, job.pix0, job.s0, job.seed
    max_depth, strategy, rr_start, eps = job.max_depth, job.strategy, job.rr_start, job.eps
    W, H, eye, fwd, right, up = cam.width, cam.height, cam.eye, cam.forward, cam.right, cam.up
    tan_half, ortho, half_h = cam.tan_half_fov, cam.orthographic, cam.half_height
    P, N, F, NG, uvs = geo.positions, geo.normals, geo.faces, geo.face_normals, geo.uvs
    tri_material, tri_light = geo.tri_material, geo.tri_light
    materials, textures, tex_info = surf.materials, surf.textures, surf.tex_info
    lights, area, area_tris, area_tri_cdf = lit.punctual, lit.area, lit.area_tris, lit.area_tri_cdf
    light_cdf, light_sel, ambient, background = lit.area_cdf, lit.area_selection, lit.ambient, lit.background
    radiance, aov_depth, aov_normal, aov_albedo = out.radiance, out.depth, out.normal, out.albedo
    buf, ib, rb, addr = ray_buffer()
    n_lights = lights.shape[0]
    use_area = light_cdf.shape[0] > 0 and strategy != 2
    use_env = max(ambient[0], max(ambient[1], ambient[2])) > 0.0
    aspect = W / H
    far32 = np.float32(FAR)
    rays = 0
    for r in range(m):
        p = p0 + r
        q = pix0 + p % npix
        sample = s0 + p // npix
        pk = pixel_key(seed, q)
        key = sample_key(pk, sample)
        # The camera ray, jittered over the pixel square (docs/conventions.md): perspective through
        # ((2(i+ξ)/W − 1)·t·W/H, (1 − 2(j+ξ')/H)·t) at distance 1; orthographic from
        # eye + x·h·W/H·right + y·h·up along forward, h the half height.
        i = q % W
        j = q // W
        ux, uy = stratified2(pk, sample, 0, D_PIXEL)
        x = 2.0 * (i + ux) / W - 1.0
        y = 1.0 - 2.0 * (j + uy) / H
        if ortho:
            x *= half_h * aspect
            y *= half_h
            o0 = np.float32(eye[0] + x * right[0] + y * up[0])
            o1 = np.float32(eye[1] + x * right[1] + y * up[1])
            o2 = np.float32(eye[2] + x * right[2] + y * up[2])
            r0 = np.float32(fwd[0])
            r1 = np.float32(fwd[1])
            r2 = np.float32(fwd[2])
        else:
            x *= tan_half * aspect
            y *= tan_half
            c0 = fwd[0] + x * right[0] + y * up[0]
            c1 = fwd[1] + x * right[1] + y * up[1]
            c2 = fwd[2] + x * right[2] + y * up[2]
            ln = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            o0 = np.float32(eye[0])
            o1 = np.float32(eye[1])
            o2 = np.float32(eye[2])
            r0 = np.float32(c0 / ln)
            r1 = np.float32(c1 / ln)
            r2 = np.float32(c2 / ln)
        L0 = 0.0
        L1 = 0.0
        L2 = 0.0
        b0 = 1.0
        b1 = 1.0
        b2 = 1.0
        pdf_prev = 0.0
        pdf_env_prev = 0.0
        aov_depth[p] = np.inf
        for d in range(3):
            aov_normal[p, d] = 0.0
            aov_albedo[p, d] = 0.0
        k = 1
        while True:
            t = closest_hit(scene, buf, ib, rb, addr, o0, o1, o2, r0, r1, r2, far32)
            rays += 1
            d0 = np.float64(r0)
            d1 = np.float64(r1)
            d2 = np.float64(r2)
            if t < 0:
                # The ray escaped: the background for a camera ray, the ambient environment otherwise.
                if k == 1:
                    L0 += background[0]
                    L1 += background[1]
                    L2 += background[2]
                elif use_env:
                    # BRDF sampling's half of the environment, against the cosine-weighted light sample.
                    wgt = 1.0
                    if strategy == 1:
                        wgt = 0.0
                    elif strategy == 0:
                        wgt = power_heuristic(pdf_prev, pdf_env_prev)
                    L0 += b0 * wgt * ambient[0]
                    L1 += b1 * wgt * ambient[1]
                    L2 += b2 * wgt * ambient[2]
                break
            th, u, v = _ray_triangle(np.float64(o0), np.float64(o1), np.float64(o2), d0, d1, d2, P, F, t)
            if th < 0.0:
                break
            dl = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            th *= dl                 # distance along the ray (its direction need not be unit)
            w0 = -d0 / dl            # toward the viewer
            w1 = -d1 / dl
            w2 = -d2 / dl
            # The hit point on the triangle's plane, in float64.
            a = F[t, 0]
            b = F[t, 1]
            c = F[t, 2]
            x0 = P[a, 0] + u * (P[b, 0] - P[a, 0]) + v * (P[c, 0] - P[a, 0])
            x1 = P[a, 1] + u * (P[b, 1] - P[a, 1]) + v * (P[c, 1] - P[a, 1])
            x2 = P[a, 2] + u * (P[b, 2] - P[a, 2]) + v * (P[c, 2] - P[a, 2])
            # Shading normal as Phong shading: interpolated and renormalized; two-sided by the
            # geometric normal against the direction toward the viewer (docs/conventions.md).
            wa = 1.0 - u - v
            n0 = wa * N[a, 0] + u * N[b, 0] + v * N[c, 0]
            n1 = wa * N[a, 1] + u * N[b, 1] + v * N[c, 1]
            n2 = wa * N[a, 2] + u * N[b, 2] + v * N[c, 2]
            g0 = NG[t, 0]
            g1 = NG[t, 1]
            g2 = NG[t, 2]
            ln = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            if ln > 0.0:
                n0 /= ln
                n1 /= ln
                n2 /= ln
            else:
                n0 = g0
                n1 = g1
                n2 = g2
            facing = g0 * w0 + g1 * w1 + g2 * w2
            # Emission (the rendering equation's L_e), toward the viewer, by the unflipped normal.
            lk = tri_light[t]
            if lk >= 0:
                ce = emitted_cosine_at(area[lk], g0, g1, g2, w0, w1, w2)
                if ce > 0.0:
                    wgt = 1.0
                    if k > 1 and light_sel[lk] > 0.0:
                        if strategy == 1:
                            wgt = 0.0
                        elif strategy == 0:
                            pdf_l = light_sel[lk] * th * th / (area[lk, A_AREA] * ce)
                            wgt = power_heuristic(pdf_prev, pdf_l)
                    L0 += b0 * wgt * area[lk, A_RADIANCE]
                    L1 += b1 * wgt * area[lk, A_RADIANCE + 1]
                    L2 += b2 * wgt * area[lk, A_RADIANCE + 2]
            if facing < 0.0:
                g0 = -g0
                g1 = -g1
                g2 = -g2
                n0 = -n0
                n1 = -n1
                n2 = -n2
            mt = tri_material[t]
            model = int(materials[mt, M_MODEL])
            kd0 = materials[mt, M_KD]
            kd1 = materials[mt, M_KD + 1]
            kd2 = materials[mt, M_KD + 2]
            tex = int(materials[mt, M_KD_TEXTURE])
            if tex >= 0:
                # A textured kd: the texture at the hit's UV times kd (the same lookup as the raster renderer).
                tu = wa * uvs[a, 0] + u * uvs[b, 0] + v * uvs[c, 0]
                tv = wa * uvs[a, 1] + u * uvs[b, 1] + v * uvs[c, 1]
                t0, t1, t2 = sample_texture(textures, tex_info, tex, tu, tv)
                kd0 *= t0
                kd1 *= t1
                kd2 *= t2
            ks0 = materials[mt, M_KS]
            ks1 = materials[mt, M_KS + 1]
            ks2 = materials[mt, M_KS + 2]
            pe = materials[mt, M_P]
            if k == 1:
                aov_depth[p] = th
                aov_normal[p, 0] = n0
                aov_normal[p, 1] = n1
                aov_normal[p, 2] = n2
                aov_albedo[p, 0] = kd0
                aov_albedo[p, 1] = kd1
                aov_albedo[p, 2] = kd2
            if k > max_depth:
                break
            ps = lobe_probability(model, kd0, kd1, kd2, ks0, ks1, ks2)
            if ps < 0.0:
                break  # black (an area light's own surface): reflects nothing
            lambert = model == MODEL_LAMBERT or ps == 0.0
            sn = specular_normalization(model, pe)
            u_pick, u_lobe = uniform2(key, k, D_PICK_LOBE)
            u_rr = uniform(key, k, D_ROULETTE)
            # Next-event estimation, punctual lights: one shadow ray each.
            for li in range(n_lights):
                lx, ly, lz, dist, e0, e1, e2 = light_arrival(lights[li], x0, x1, x2)
                cos_l = n0 * lx + n1 * ly + n2 * lz
                if cos_l <= 0.0 or max(e0, max(e1, e2)) <= 0.0:
                    continue
                f0, f1, f2 = brdf_normalized_terms(model, kd0, kd1, kd2, ks0, ks1, ks2, pe, sn,
                                                   n0, n1, n2, lx, ly, lz, w0, w1, w2)
                c0 = b0 * f0 * e0 * cos_l
                c1 = b1 * f1 * e1 * cos_l
                c2 = b2 * f2 * e2 * cos_l
                if max(c0, max(c1, c2)) <= 0.0:
                    continue
                side = eps if g0 * lx + g1 * ly + g2 * lz >= 0.0 else -eps
                rays += 1
                if not occluded(scene, buf, ib, rb, addr, np.float32(x0 + side * g0), np.float32(x1 + side * g1),
                                np.float32(x2 + side * g2), np.float32(lx), np.float32(ly), np.float32(lz),
                                np.float32(FAR if dist > FAR else max(dist - 2.0 * eps, 0.0))):
                    L0 += c0
                    L1 += c1
                    L2 += c2
            # Next-event estimation, area lights: one sample, MIS against BRDF sampling.
            if use_area:
                lk = _pick_light(light_cdf, u_pick)
                rec = area[lk]
                u1, u2 = stratified2(pk, sample, k, D_LIGHT)
                y0, y1, y2, m0, m1, m2, pdf_area = sample_area_light(rec, area_tris, area_tri_cdf, u1, u2)
                e0 = y0 - x0
                e1 = y1 - x1
                e2 = y2 - x2
                dist = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
                if dist > 0.0:
                    lx = e0 / dist
                    ly = e1 / dist
                    lz = e2 / dist
                    cos_l = n0 * lx + n1 * ly + n2 * lz
                    ce = emitted_cosine_at(rec, m0, m1, m2, -lx, -ly, -lz)
                    if cos_l > 0.0 and ce > 0.0:
                        pdf_l = light_sel[lk] * pdf_area * dist * dist / ce
                        if lambert:
                            pdf_b = cos_l * INV_PI
                            f0 = kd0 * INV_PI
                            f1 = kd1 * INV_PI
                            f2 = kd2 * INV_PI
                        else:
                            pdf_b = mixture_pdf(model, ps, pe, n0, n1, n2, w0, w1, w2, lx, ly, lz)
                            f0, f1, f2 = brdf_normalized_terms(model, kd0, kd1, kd2, ks0, ks1, ks2, pe, sn,
                                                               n0, n1, n2, lx, ly, lz, w0, w1, w2)
                        wgt = power_heuristic(pdf_l, pdf_b) if strategy == 0 else 1.0
                        sc = wgt * cos_l / pdf_l
                        c0 = b0 * f0 * rec[A_RADIANCE] * sc
                        c1 = b1 * f1 * rec[A_RADIANCE + 1] * sc
                        c2 = b2 * f2 * rec[A_RADIANCE + 2] * sc
                        if max(c0, max(c1, c2)) > 0.0:
                            side = eps if g0 * lx + g1 * ly + g2 * lz >= 0.0 else -eps
                            so0 = x0 + side * g0
                            so1 = x1 + side * g1
                            so2 = x2 + side * g2
                            e0 = y0 - so0
                            e1 = y1 - so1
                            e2 = y2 - so2
                            dd = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
                            rays += 1
                            if not occluded(scene, buf, ib, rb, addr, np.float32(so0), np.float32(so1),
                                            np.float32(so2), np.float32(e0 / dd), np.float32(e1 / dd),
                                            np.float32(e2 / dd), np.float32(max(dd - 2.0 * eps, 0.0))):
                                L0 += c0
                                L1 += c1
                                L2 += c2
            # Next-event estimation, the ambient environment: one cosine-weighted direction about
            # n (pdf cos θ/π), MIS against BRDF sampling (whose escaping rays see it too).
            if use_env and strategy != 2:
                u1, u2 = stratified2(pk, sample, k, D_ENV)
                hx, hy, hz = cosine_hemisphere(u1, u2)
                if hz > 0.0:
                    lx, ly, lz = to_world(n0, n1, n2, hx, hy, hz)
                    pdf_e = hz * INV_PI
                    if lambert:
                        # f·cos θ/pdf = kd exactly; the BRDF's pdf is the same cosine.
                        wgt = 0.5 if strategy == 0 else 1.0
                        c0 = b0 * kd0 * wgt * ambient[0]
                        c1 = b1 * kd1 * wgt * ambient[1]
                        c2 = b2 * kd2 * wgt * ambient[2]
                    else:
                        pdf_b = mixture_pdf(model, ps, pe, n0, n1, n2, w0, w1, w2, lx, ly, lz)
                        f0, f1, f2 = brdf_normalized_terms(model, kd0, kd1, kd2, ks0, ks1, ks2, pe, sn,
                                                           n0, n1, n2, lx, ly, lz, w0, w1, w2)
                        wgt = power_heuristic(pdf_e, pdf_b) if strategy == 0 else 1.0
                        sc = wgt * hz / pdf_e
                        c0 = b0 * f0 * ambient[0] * sc
                        c1 = b1 * f1 * ambient[1] * sc
                        c2 = b2 * f2 * ambient[2] * sc
                    if max(c0, max(c1, c2)) > 0.0:
                        side = eps if g0 * lx + g1 * ly + g2 * lz >= 0.0 else -eps
                        rays += 1
                        if not occluded(scene, buf, ib, rb, addr, np.float32(x0 + side * g0),
                                        np.float32(x1 + side * g1), np.float32(x2 + side * g2), np.float32(lx),
                                        np.float32(ly), np.float32(lz), far32):
                            L0 += c0
                            L1 += c1
                            L2 += c2
            # BRDF sampling: the continuation of the path.
            u1, u2 = stratified2(pk, sample, k, D_DIR)
            if lambert:
                # Cosine-weighted: pdf = cos θ/π, so f·cos θ/pdf = kd exactly.
                hx, hy, hz = cosine_hemisphere(u1, u2)
                lx, ly, lz = to_world(n0, n1, n2, hx, hy, hz)
                pdf = hz * INV_PI
                if not (hz > 0.0):
                    break
                b0 *= kd0
                b1 *= kd1
                b2 *= kd2
            else:
                lx, ly, lz, pdf, ok = sample_mixture(model, ps, pe, n0, n1, n2, w0, w1, w2, u_lobe, u1, u2)
                if not ok:
                    break
                cos_l = n0 * lx + n1 * ly + n2 * lz
                if cos_l <= 0.0:
                    break
                f0, f1, f2 = brdf_normalized_terms(model, kd0, kd1, kd2, ks0, ks1, ks2, pe, sn,
                                                   n0, n1, n2, lx, ly, lz, w0, w1, w2)
                sc = cos_l / pdf
                b0 *= f0 * sc
                b1 *= f1 * sc
                b2 *= f2 * sc
            bmax = max(b0, max(b1, b2))
            if not (bmax > 0.0) or not math.isfinite(bmax):
                break
            if k >= rr_start:
                q_surv = min(ROULETTE_MAX, bmax)
                if u_rr >= q_surv:
                    break
                b0 /= q_surv
                b1 /= q_surv
                b2 /= q_surv
            pdf_prev = pdf
            # The environment sample's pdf of this direction (for the MIS weight if it escapes).
            pdf_env_prev = max(0.0, n0 * lx + n1 * ly + n2 * lz) * INV_PI
            side = eps if g0 * lx + g1 * ly + g2 * lz >= 0.0 else -eps
            o0 = np.float32(x0 + side * g0)
            o1 = np.float32(x1 + side * g1)
            o2 = np.float32(x2 + side * g2)
            r0 = np.float32(lx)
            r1 = np.float32(ly)
            r2 = np.float32(lz)
            k += 1
        radiance[p, 0] = L0
        radiance[p, 1] = L1
        radiance[p, 2] = L2
    return rays


@njit(cache=True, nogil=True)
def accumulate(q0, q1, per_pixel, npix, pix0, out, sums):
    """Add a batch's finished paths (``out``, :class:`PathOutput`) to the sums (:class:`PixelSums`)
    of its pixels q0 … q1 − 1 (of the batch's npix, path s·npix + q), each pixel in sample order:
    the sums do not depend on the thread count.

    A non-finite path value (none should occur) counts as 0 so that no NaN reaches an image.
    """
    radiance, aov_depth, aov_normal, aov_albedo = out.radiance, out.depth, out.normal, out.albedo
    count, rgb_sum, rgb_sq, depth_sum = sums.count, sums.rgb_sum, sums.rgb_sq, sums.depth_sum
    depth_hits, normal_sum, albedo_sum = sums.depth_hits, sums.normal_sum, sums.albedo_sum
    for q in range(q0, q1):
        gq = pix0 + q
        count[gq] += per_pixel
        for s in range(per_pixel):
            p = s * npix + q
            for d in range(3):
                x = radiance[p, d]
                if not math.isfinite(x):
                    x = 0.0
                rgb_sum[gq, d] += x
                rgb_sq[gq, d] += x * x
                normal_sum[gq, d] += aov_normal[p, d]
                albedo_sum[gq, d] += aov_albedo[p, d]
            if aov_depth[p] < np.inf:
                depth_sum[gq] += aov_depth[p]
                depth_hits[gq] += 1


# ----------------------------------------------------------------------------------------------
# The driver


class _Light:
    """Area-light selection ∝ power: the CDF and the per-light probability."""

    def __init__(self, cs):
        area = cs.area_lights if cs.area_lights is not None else np.zeros((0, R.AREA_COLS))
        self.records = np.ascontiguousarray(area, dtype=np.float64)
        self.tris = np.ascontiguousarray(cs.area_tris if cs.area_tris is not None else np.zeros((0, 3, 3)))
        self.tri_cdf = np.ascontiguousarray(cs.area_tri_cdf if cs.area_tri_cdf is not None else np.zeros(0))
        power = self.records[:, A_POWER].copy() if self.records.shape[0] else np.zeros(0)
        total = float(power.sum())
        if total > 0.0:
            self.sel = power / total
            self.cdf = np.cumsum(self.sel)
            self.cdf[-1] = 1.0
            # A light of zero power is never picked: its CDF step is empty.
        else:
            self.sel = np.zeros(self.records.shape[0])
            self.cdf = np.zeros(0)


def _image(sums, H, W):
    """The image so far: per-pixel means (rgb float32) and the AOVs (float64; Image makes them float32)."""
    count, rgb_sum, rgb_sq, depth_sum, depth_hits, normal_sum, albedo_sum = sums
    n = np.maximum(count, 1).astype(np.float64)[:, None]
    rgb = (rgb_sum / n).reshape(H, W, 3).astype(np.float32)
    aovs = {"normal": (normal_sum / n).reshape(H, W, 3), "albedo": (albedo_sum / n).reshape(H, W, 3)}
    depth = np.full(count.shape[0], np.inf)
    hit = depth_hits > 0
    depth[hit] = depth_sum[hit] / depth_hits[hit]
    aovs["depth"] = depth.reshape(H, W)
    # The variance of each pixel's mean, from the sample variance (0 with fewer than 2 samples).
    var = (rgb_sq - rgb_sum * rgb_sum / n) / np.maximum(n * (n - 1.0), 1.0)
    aovs["variance"] = np.where(n > 1, np.maximum(var, 0.0), 0.0).reshape(H, W, 3)
    return rgb, aovs


class PathAccumulator:
    """Samples of a path-traced image, added a pass at a time (progressive rendering, passes).

    ``PathAccumulator(cs, ray_scene, threads, sample_offset=0)`` holds per-pixel sums; ``add(spp)``
    traces the next ``spp`` samples of every pixel (sample indices continue from
    ``sample_offset + self.spp``), ``spp`` is how many are accumulated, and ``result()`` gives the
    mean image (rgb float32 H×W×3 in nits) and the AOVs of ``render_path``. Sample j of pixel p
    depends only on (seed, p, j), so ``add(16); add(48)`` gives the image of one ``add(64)``
    (to rounding) and a pass with ``sample_offset = 16`` is the second part of it (docs/passes.md).

    ``threads`` worker threads each trace whole chunks of paths (numba kernels that release the
    GIL, and Embree, which does too); the image does not depend on their number.
    """

    def __init__(self, cs, ray_scene, threads: int, sample_offset: int = 0, strategy: str = "mis"):
        st = cs.settings
        self.cs = cs
        self.ray_scene = ray_scene
        self.threads = max(1, int(threads))
        self.sample_offset = int(sample_offset)
        self.strategy = STRATEGIES[strategy]
        self.width, self.height = st.width, st.height
        self.spp = 0
        self.paths = 0
        self.rays = 0
        self.seconds = 0.0
        cam = cs.camera
        al = _Light(cs)
        self._seed = np.uint64(st.seed)
        self._cam = PathCamera(np.asarray(cam.eye, dtype=np.float64), np.asarray(cam.forward, dtype=np.float64),
                               np.asarray(cam.right, dtype=np.float64), np.asarray(cam.up, dtype=np.float64),
                               float(cam.tan_half_fov), bool(cam.orthographic), float(cam.half_height),
                               int(st.width), int(st.height))
        if cs.n_triangles:
            self._geo = Geometry(cs.positions, cs.normals, cs.faces, cs.face_normals, cs.tri_material,
                                 cs.tri_light, np.ascontiguousarray(cs.uvs, dtype=np.float64))
            materials = cs.materials if cs.materials.shape[0] else np.zeros((1, R.MATERIAL_COLS))
        else:
            # Nothing to hit: one-element arrays the kernel never reads (every ray misses).
            self._geo = Geometry(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3), dtype=np.int32), np.zeros((1, 3)),
                                 np.zeros(1, dtype=np.int32), np.full(1, -1, dtype=np.int32), np.zeros((1, 2)))
            materials = np.zeros((1, R.MATERIAL_COLS))
        self._surf = Surfaces(materials, cs.textures, cs.tex_info)
        self._lit = LightArrays(np.ascontiguousarray(cs.lights, dtype=np.float64), al.records, al.tris, al.tri_cdf,
                                al.cdf, al.sel, np.asarray(cs.ambient, dtype=np.float64),
                                np.asarray(st.background, dtype=np.float64))
        self._eps = 1e-5 * cs.extent
        n = self.width * self.height
        self._sums = PixelSums(np.zeros(n, dtype=np.int64), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n),
                               np.zeros(n, dtype=np.int64), np.zeros((n, 3)), np.zeros((n, 3)))
        self._buffers = None   # the _Batch, kept between passes
        # The Embree scene the kernels call (0: no triangles; every ray misses).
        self._embree = ray_scene.embree() if ray_scene is not None and cs.n_triangles else None
        self._handle = self._embree.handle if self._embree is not None else 0
        self._scene_id = None  # the scene hash, once asked for

    def _layout(self, spp):
        """Batches of ``add(spp)``: whole images × several samples, or pixel chunks of one sample
        for huge images; at least 8 batches, so progress, checkpoints and Ctrl-C have something
        to act on. Independent of the thread count (the sums' order is too)."""
        npix_total = self.width * self.height
        if npix_total >= TARGET_PATHS:
            return TARGET_PATHS, 1
        return npix_total, max(1, min(-(-spp // 8), TARGET_PATHS // npix_total))

    def _batch(self, n_max):
        if self._buffers is None or self._buffers.keys.shape[0] < n_max:
            self._buffers = _Batch(n_max)
        return self._buffers

    def add(self, spp: int, progress=None, checkpoint=None) -> None:
        """Trace ``spp`` more samples of every pixel and add them to the sums.

        ``progress(stage, fraction)`` is called after every batch (fraction of this pass);
        ``checkpoint = (seconds, callback)`` calls ``callback(rgb, aovs, spp_done)`` with the image
        so far at most every ``seconds``. A KeyboardInterrupt stops the pass after the batches
        finished so far (they stay in the sums) and propagates.
        """
        spp = int(spp)
        if spp <= 0:
            return
        W, H = self.width, self.height
        npix_total = W * H
        npix, per_batch = self._layout(spp)
        n_max = npix * per_batch
        batch = self._batch(n_max)
        # Chunks of paths for the workers: several per thread, so that they finish together.
        chunk = max(CHUNK_PATHS, -(-n_max // (_CHUNK_DIV * self.threads)))
        st = self.cs.settings
        handle = self._handle
        out = PathOutput(batch.radiance, batch.depth, batch.normal, batch.albedo)
        stop = threading.Event()
        lock = threading.Lock()
        counters = [0]

        def trace_chunk(p0, m, pix0, np_chunk, s0):
            if stop.is_set():
                return
            job = PathJob(p0, m, np_chunk, pix0, s0, self._seed, st.max_depth, self.strategy, ROULETTE_START,
                          self._eps)
            rays = trace_paths(handle, job, self._cam, self._geo, self._surf, self._lit, out)
            with lock:
                counters[0] += rays

        pool = ThreadPoolExecutor(max_workers=self.threads) if self.threads > 1 else None

        def run_all(tasks):
            if pool is None:
                for f, a in tasks:
                    f(*a)
                return
            futures = [pool.submit(f, *a) for f, a in tasks]
            try:
                for fu in futures:
                    fu.result()
            except BaseException:
                stop.set()               # the workers skip the chunks not started
                for fu in futures:
                    fu.cancel()
                wait(futures)
                raise

        tick = progress or (lambda stage, fraction=None: None)
        every, callback = checkpoint if checkpoint is not None else (None, None)
        t_start = time.monotonic()
        t_check = t_start
        first = self.sample_offset + self.spp
        try:
            done = 0
            while done < spp:
                ns = min(per_batch, spp - done)
                for pix0 in range(0, npix_total, npix):
                    np_chunk = min(npix, npix_total - pix0)
                    n = np_chunk * ns
                    run_all([(trace_chunk, (p0, min(chunk, n - p0), pix0, np_chunk, first + done))
                             for p0 in range(0, n, chunk)])
                    if stop.is_set():
                        raise KeyboardInterrupt
                    # One kernel call: an interrupt never leaves a batch half added.
                    accumulate(0, np_chunk, ns, np_chunk, pix0, out, self._sums)
                    self.paths += n
                    tick("path tracing", (done * npix_total + (pix0 + np_chunk) * ns) / (spp * npix_total))
                done += ns
                self.spp = int(self._sums[0].min())
                if callback is not None and done < spp and time.monotonic() - t_check >= every:
                    callback(*self.result(), self.spp)
                    t_check = time.monotonic()
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
            self.spp = int(self._sums[0].min())
            self.rays += counters[0]
            self.seconds += time.monotonic() - t_start

    def result(self):
        """The mean image so far: (rgb float32 H×W×3 in nits, aovs dict; see ``render_path``)."""
        return _image(self._sums, self.height, self.width)

    def attributes(self, spp=None) -> dict:
        """The EXR header attributes of the samples so far (or of the first ``spp`` of them):
        ``photometria:spp``, ``:sample_offset``, ``:seed``, ``:scene`` (docs/passes.md)."""
        from ..passes import incomplete_attributes, pass_attributes, scene_hash
        if self._scene_id is None:
            self._scene_id = scene_hash(self.cs)
        count = self._sums[0]
        if spp is None and count.size and int(count.max()) != self.spp:
            # Interrupted inside a sample of a large image (its pixels go in chunks): some pixels
            # hold one sample more; the image is right per pixel, but no pass to merge.
            return incomplete_attributes(self.cs, self.spp, self.sample_offset, self._scene_id)
        return pass_attributes(self.cs, self.spp if spp is None else spp, self.sample_offset, self._scene_id)


def render_path(cs, ray_scene, threads: int, progress=None, checkpoint=None, strategy="mis", stats=None):
    """Path-trace a compiled scene; returns (rgb float32 H×W×3 in nits, aovs dict).

    Renders samples ``sample_offset`` … ``sample_offset + spp − 1`` of the settings (a
    ``PathAccumulator`` pass). AOVs, from the first surface hit and averaged over the samples:
    ``depth`` (distance along the camera ray, mean over the samples that hit, +inf where none
    does), ``normal`` (world-space shading normal, flipped toward the viewer; 0 where nothing is
    hit), ``albedo`` (kd), and ``variance`` (per channel, the variance of the pixel's mean, nits²;
    its square root is the standard error). There is no ambient/diffuse/specular split nor
    ``illuminance`` here.

    ``progress(stage, fraction)`` is called after every batch. ``checkpoint = (seconds, callback)``
    calls ``callback(rgb, aovs, spp_done)`` with the image so far at most every ``seconds``.
    A KeyboardInterrupt (Ctrl-C) stops the render and returns the mean of the samples of the
    batches finished so far (it propagates if none has); ``stats["spp"]`` tells how many.
    ``strategy`` "mis" | "light" | "brdf" picks how lights are sampled (tests); ``stats`` (a
    dict) receives ``spp``, ``interrupted``, ``paths``, ``rays``, ``seconds`` and ``attributes``
    (the pass's EXR header attributes, ``PathAccumulator.attributes``).
    """
    acc = PathAccumulator(cs, ray_scene, threads, sample_offset=cs.settings.sample_offset, strategy=strategy)
    interrupted = False
    try:
        acc.add(cs.settings.spp, progress=progress, checkpoint=checkpoint)
    except KeyboardInterrupt:
        # Keep what finished: whole batches only (a pixel's mean is over its own sample count).
        if acc.spp == 0:
            raise
        interrupted = True
    if stats is not None:
        stats.update(spp=acc.spp, interrupted=interrupted, paths=acc.paths, rays=acc.rays, seconds=acc.seconds,
                     attributes=acc.attributes())
    return acc.result()


class _Batch:
    """What each path of a batch brings back, indexed by the path's number in the batch."""

    def __init__(self, n):
        self.keys = np.empty(n, dtype=np.uint64)
        self.radiance = np.empty((n, 3))
        self.depth = np.empty(n)
        self.normal = np.empty((n, 3))
        self.albedo = np.empty((n, 3))
