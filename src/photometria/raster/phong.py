"""The common frame, fast: every surface Phong-shaded (per pixel), point, spot and directional lights.

``shade_phong_rows`` does what ``resolve.shade_resolve`` does for such a scene, row by row and
light by light over arrays of the row's samples (structure of arrays), so that the compiler can
turn the per-light loop into SIMD code: the light's record is read into scalars before the
loop, branches become selects, and the specular power of a whole exponent is raised by
repeated squaring one bit at a time over all samples (the same multiplications, in the same
order, as ``models.positive_power``; any other exponent goes through pow, sample by sample).
The formulas are those of ``shading/`` (``arrival``, the lobes' bases, the classic and
normalized sums of ``shade_sample``), called with scalars.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..shading.lights import arrival
from ..shading.models import INV_PI, blinn_phong_base, phong_base, specular_normalization
from ..shading.records import (L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT, L_FALLOFF, L_HARD_EDGE, L_KC, L_KL,
                               L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE, M_KA, M_KD, M_KS, M_MODEL, M_P,
                               MODEL_BLINN_PHONG, MODEL_LAMBERT, MODEL_PHONG, REFLECTION_CLASSIC)
from .shade import phong_point

MAX_WHOLE_EXPONENT = 4096.0  # as models.positive_power


@njit(cache=True, nogil=True)
def shade_phong_rows(j0, j1, g_tri, g_b1, g_b2, F, P, N, NG, tri_material, materials, lights, reflection, ca,
                     vis, has_vis, eye, fwd, ortho, background, rgb, chans, depth, want):
    """Rows j0 … j1−1 of ``rgb``, ``chans`` and ``depth`` as ``resolve.shade_resolve`` computes them
    for a scene whose triangles are all Phong-shaded, without area lights or textures (same
    arguments, less the shading points; ``vis`` (L, H, W·S) is the shadow rays' answer,
    ``shadows.trace_phong_shadows``)."""
    H, W, S = g_tri.shape
    L = lights.shape[0]
    n_max = W * S
    inv_s = 1.0 / S
    normalized = reflection != REFLECTION_CLASSIC
    want_aovs = False
    for c in range(7):
        if want[c]:
            want_aovs = True
    want_depth = want[7]
    # The row's samples, structure of arrays.
    pix = np.empty(n_max, dtype=np.int64)
    X0 = np.empty(n_max); X1 = np.empty(n_max); X2 = np.empty(n_max)
    N0 = np.empty(n_max); N1 = np.empty(n_max); N2 = np.empty(n_max)
    V0 = np.empty(n_max); V1 = np.empty(n_max); V2 = np.empty(n_max)
    KD0 = np.empty(n_max); KD1 = np.empty(n_max); KD2 = np.empty(n_max)
    KS0 = np.empty(n_max); KS1 = np.empty(n_max); KS2 = np.empty(n_max)
    PE = np.empty(n_max)          # the exponent p
    PW = np.empty(n_max, dtype=np.int64)  # p as a whole number, −1 where it is not one
    MODEL = np.empty(n_max, dtype=np.int64)
    SF = np.empty(n_max)          # the specular factor: 1/π (classic) or the normalization
    W_V = np.empty(n_max)         # the light's visibility at the sample
    BASE = np.empty(n_max)
    LOBE = np.empty(n_max)
    PB = np.empty(n_max)
    EC0 = np.empty(n_max); EC1 = np.empty(n_max); EC2 = np.empty(n_max)   # E·w·cos
    ES0 = np.empty(n_max); ES1 = np.empty(n_max); ES2 = np.empty(n_max)   # E·w (·cos if normalized)
    # Per-sample sums: ambient, diffuse, specular, illuminance (×3).
    T = np.zeros((12, n_max))
    acc = np.zeros((W, 21))
    hits = np.zeros(W, dtype=np.int64)
    dsum = np.zeros(W)
    for j in range(j0, j1):
        n = 0
        for i in range(W):
            hits[i] = 0
            for s in range(S):
                if g_tri[j, i, s] >= 0:
                    pix[n] = i * S + s
                    n += 1
        if n == 0:
            for i in range(W):
                for d in range(3):
                    rgb[j, i, d] = (S * background[d]) * inv_s
                if want_depth:
                    depth[j, i] = np.inf
            if want_aovs:
                for c in range(7):
                    if want[c]:
                        o = chans[c]
                        for i in range(W):
                            for d in range(3):
                                o[j, i, d] = 0.0
            continue
        p_bits = 0
        for k in range(n):
            i = pix[k] // S
            s = pix[k] - i * S
            t = g_tri[j, i, s]
            hits[i] += 1
            x0, x1, x2, n0, n1, n2, v0, v1, v2, sgn = phong_point(t, g_b1[j, i, s], g_b2[j, i, s], F, P, N, NG,
                                                                  eye, fwd, ortho)
            X0[k] = x0; X1[k] = x1; X2[k] = x2
            N0[k] = n0; N1[k] = n1; N2[k] = n2
            V0[k] = v0; V1[k] = v1; V2[k] = v2
            m = tri_material[t]
            model = int(materials[m, M_MODEL])
            p = materials[m, M_P]
            MODEL[k] = model
            PE[k] = p
            whole = -1
            if p >= 0.0 and p <= MAX_WHOLE_EXPONENT and int(p) == p:
                whole = int(p)
                while (whole >> p_bits) > 0:
                    p_bits += 1
            PW[k] = whole
            SF[k] = specular_normalization(model, p) if normalized else INV_PI
            T[0, k] = materials[m, M_KA] * ca[0]  # no textures here
            T[1, k] = materials[m, M_KA + 1] * ca[1]
            T[2, k] = materials[m, M_KA + 2] * ca[2]
            for c in range(3, 12):
                T[c, k] = 0.0
            KD0[k] = materials[m, M_KD] * 1.0
            KD1[k] = materials[m, M_KD + 1] * 1.0
            KD2[k] = materials[m, M_KD + 2] * 1.0
            has_spec = model != MODEL_LAMBERT
            KS0[k] = materials[m, M_KS] if has_spec else 0.0
            KS1[k] = materials[m, M_KS + 1] if has_spec else 0.0
            KS2[k] = materials[m, M_KS + 2] if has_spec else 0.0
            if want_aovs:
                acc[i, 12] += n0
                acc[i, 13] += n1
                acc[i, 14] += n2
                for d in range(3):
                    acc[i, 15 + d] += materials[m, M_KD + d]
            if want_depth:
                e0 = x0 - eye[0]
                e1 = x1 - eye[1]
                e2 = x2 - eye[2]
                dsum[i] += (e0 * fwd[0] + e1 * fwd[1] + e2 * fwd[2]) if ortho else math.sqrt(
                    e0 * e0 + e1 * e1 + e2 * e2)
        for li in range(L):
            kind = lights[li, L_TYPE]
            q0 = lights[li, L_POS]; q1 = lights[li, L_POS + 1]; q2 = lights[li, L_POS + 2]
            a0 = lights[li, L_DIR]; a1 = lights[li, L_DIR + 1]; a2 = lights[li, L_DIR + 2]
            c0 = lights[li, L_RGB]; c1 = lights[li, L_RGB + 1]; c2 = lights[li, L_RGB + 2]
            falloff = lights[li, L_FALLOFF]
            kc = lights[li, L_KC]; kl = lights[li, L_KL]; kq = lights[li, L_KQ]
            rng = lights[li, L_RANGE]
            cos_outer = lights[li, L_COS_OUTER]; cos_inner = lights[li, L_COS_INNER]
            hard = lights[li, L_HARD_EDGE]; ex = lights[li, L_EXPONENT]
            if has_vis:
                for k in range(n):
                    W_V[k] = vis[li, j, pix[k]]
            else:
                for k in range(n):
                    W_V[k] = 1.0
            # The light's arrival, n·l and the lobe's base at every sample: no calls, no
            # branches the compiler cannot turn into selects (but pow for a spot's exponent).
            for k in range(n):
                lx, ly, lz, dist, e0, e1, e2 = arrival(kind, q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl,
                                                       kq, rng, cos_outer, cos_inner, hard, ex, X0[k], X1[k], X2[k])
                n0 = N0[k]; n1 = N1[k]; n2 = N2[k]
                v0 = V0[k]; v1 = V1[k]; v2 = V2[k]
                cos_l = n0 * lx + n1 * ly + n2 * lz
                w = W_V[k]
                lit = w > 0.0 and cos_l > 0.0
                e0 = e0 * w if lit else 0.0
                e1 = e1 * w if lit else 0.0
                e2 = e2 * w if lit else 0.0
                EC0[k] = e0 * cos_l
                EC1[k] = e1 * cos_l
                EC2[k] = e2 * cos_l
                ES0[k] = e0 * cos_l if normalized else e0
                ES1[k] = e1 * cos_l if normalized else e1
                ES2[k] = e2 * cos_l if normalized else e2
                bp = phong_base(n0, n1, n2, lx, ly, lz, v0, v1, v2)
                bb = blinn_phong_base(n0, n1, n2, lx, ly, lz, v0, v1, v2)
                model = MODEL[k]
                base = bp if model == MODEL_PHONG else (bb if model == MODEL_BLINN_PHONG else 0.0)
                BASE[k] = base if lit else 0.0
            # max(0, base)^p: whole exponents by squaring, bit by bit over all samples.
            for k in range(n):
                b = BASE[k]
                LOBE[k] = 1.0 if b > 0.0 else 0.0
                PB[k] = b
            for bit in range(p_bits):
                for k in range(n):
                    pw = PW[k]
                    take = pw >= 0 and ((pw >> bit) & 1) == 1
                    LOBE[k] = LOBE[k] * PB[k] if take else LOBE[k]
                    PB[k] = PB[k] * PB[k]
            for k in range(n):
                if PW[k] < 0 and BASE[k] > 0.0:
                    LOBE[k] = BASE[k] ** PE[k]
            for k in range(n):
                # classic: kd·E·cos/π + ks·E·lobe/π; normalized: (kd/π + ks·norm·lobe)·E·cos.
                sp = LOBE[k] * SF[k]
                T[3, k] += KD0[k] * EC0[k] * INV_PI
                T[4, k] += KD1[k] * EC1[k] * INV_PI
                T[5, k] += KD2[k] * EC2[k] * INV_PI
                T[6, k] += KS0[k] * ES0[k] * sp
                T[7, k] += KS1[k] * ES1[k] * sp
                T[8, k] += KS2[k] * ES2[k] * sp
                T[9, k] += EC0[k]
                T[10, k] += EC1[k]
                T[11, k] += EC2[k]
        # The box filter: the row's samples back to their pixels.
        if want_aovs:
            for k in range(n):
                i = pix[k] // S
                for c in range(12):
                    acc[i, c] += T[c, k]
            for i in range(W):
                miss = S - hits[i]
                for d in range(3):
                    rgb[j, i, d] = (acc[i, d] + acc[i, 3 + d] + acc[i, 6 + d] + miss * background[d]) * inv_s
                for c in range(7):
                    if want[c]:
                        o = chans[c]
                        for d in range(3):
                            o[j, i, d] = acc[i, 3 * c + d] * inv_s
                for c in range(21):
                    acc[i, c] = 0.0
        else:
            for i in range(W):
                miss = S - hits[i]
                for d in range(3):
                    rgb[j, i, d] = miss * background[d]
            if S == 1:
                for k in range(n):
                    i = pix[k]
                    rgb[j, i, 0] = T[0, k] + T[3, k] + T[6, k]
                    rgb[j, i, 1] = T[1, k] + T[4, k] + T[7, k]
                    rgb[j, i, 2] = T[2, k] + T[5, k] + T[8, k]
            else:
                for i in range(W):
                    acc[i, 0] = 0.0; acc[i, 1] = 0.0; acc[i, 2] = 0.0
                for k in range(n):
                    i = pix[k] // S
                    acc[i, 0] += T[0, k] + T[3, k] + T[6, k]
                    acc[i, 1] += T[1, k] + T[4, k] + T[7, k]
                    acc[i, 2] += T[2, k] + T[5, k] + T[8, k]
                for i in range(W):
                    miss = S - hits[i]
                    for d in range(3):
                        rgb[j, i, d] = (acc[i, d] + miss * background[d]) * inv_s
        if want_depth:
            for i in range(W):
                depth[j, i] = dsum[i] / hits[i] if hits[i] > 0 else np.inf
                dsum[i] = 0.0
