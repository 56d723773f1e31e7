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
                               L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, M_KA,
                               M_KD, M_KS, M_MODEL, M_P, MODEL_BLINN_PHONG, MODEL_LAMBERT, MODEL_PHONG,
                               REFLECTION_CLASSIC)
from .shade import phong_interpolate, phong_orient

MAX_WHOLE_EXPONENT = 4096.0  # as models.positive_power


@njit(cache=True, nogil=True, inline="always")
def _arrivals(kind, rec, ex, n, X0, X1, X2, L0, L1, L2, E0, E1, E2):
    """``arrival`` of one light (its record's fields ``rec``, a spot's exponent ``ex``) at samples
    0 … n−1, into l = (L0, L1, L2) and E = (E0, E1, E2)."""
    q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl, kq, rng, cos_outer, cos_inner, hard = rec
    for k in range(n):
        lx, ly, lz, dist, e0, e1, e2 = arrival(kind, q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl, kq, rng,
                                               cos_outer, cos_inner, hard, ex, X0[k], X1[k], X2[k])
        L0[k] = lx; L1[k] = ly; L2[k] = lz
        E0[k] = e0; E1[k] = e1; E2[k] = e2


# The numpy error model: a division by zero gives inf or nan (as IEEE arithmetic does) instead of
# a check and a raise at every division, which would keep the loops off SIMD lanes; the
# formulas guard their divisions themselves.
@njit(cache=True, nogil=True, error_model="numpy")
def shade_phong_rows(j0, j1, gb, mesh, lit, shadow, view, out):
    """Rows j0 … j1−1 of the frame buffers ``out`` as ``resolve.shade_resolve`` computes them
    for a scene whose triangles are all Phong-shaded, without area lights or textures (same
    bundles, less the shading points; ``shadow.vis`` (L, H, W·S) is the shadow rays' answer,
    ``shadows.trace_phong_shadows``)."""
    # The bundles' fields as locals, so the loops below index plain arrays.
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2
    F, P, N, NG, tri_material = mesh.faces, mesh.positions, mesh.normals, mesh.face_normals, mesh.tri_material
    materials, lights, reflection, ca = lit.materials, lit.punctual, lit.reflection, lit.ambient
    vis, has_vis = shadow.vis, shadow.known
    eye, fwd, ortho, background = view.eye, view.forward, view.orthographic, view.background
    rgb, chans, depth, want = out.rgb, out.chans, out.depth, out.want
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
    AL0 = np.empty(n_max); AL1 = np.empty(n_max); AL2 = np.empty(n_max)   # l
    AE0 = np.empty(n_max); AE1 = np.empty(n_max); AE2 = np.empty(n_max)   # E
    EC0 = np.empty(n_max); EC1 = np.empty(n_max); EC2 = np.empty(n_max)   # E·w·cos
    ES0 = np.empty(n_max); ES1 = np.empty(n_max); ES2 = np.empty(n_max)   # E·w (·cos if normalized)
    # Per-sample sums: ambient, diffuse, specular, illuminance (×3).
    T = np.zeros((12, n_max))
    acc = np.zeros((W, 21))
    hits = np.zeros(W, dtype=np.int64)
    dsum = np.zeros(W)
    # Each material's numbers, once (the same products as per sample).
    K = materials.shape[0]
    m_model = np.empty(K, dtype=np.int64)
    m_whole = np.empty(K, dtype=np.int64)
    m_bits = np.zeros(K, dtype=np.int64)
    m_num = np.empty((K, 11))  # p, specular factor, ka·ca ×3, kd ×3, ks ×3
    for m in range(K):
        model = int(materials[m, M_MODEL])
        p = materials[m, M_P]
        m_model[m] = model
        whole = -1
        if p >= 0.0 and p <= MAX_WHOLE_EXPONENT and int(p) == p:
            whole = int(p)
            while (whole >> m_bits[m]) > 0:
                m_bits[m] += 1
        m_whole[m] = whole
        m_num[m, 0] = p
        m_num[m, 1] = specular_normalization(model, p) if normalized else INV_PI
        has_spec = model != MODEL_LAMBERT
        for d in range(3):
            m_num[m, 2 + d] = materials[m, M_KA + d] * ca[d]  # no textures here
            m_num[m, 5 + d] = materials[m, M_KD + d] * 1.0
            m_num[m, 8 + d] = materials[m, M_KS + d] if has_spec else 0.0
    TRI = np.empty(n_max, dtype=np.int64)
    PI = np.empty(n_max, dtype=np.int64)    # the sample's pixel column
    B1 = np.empty(n_max); B2 = np.empty(n_max)
    for j in range(j0, j1):
        n = 0
        for i in range(W):
            hits[i] = 0
            for s in range(S):
                t = g_tri[j, i, s]
                if t >= 0:
                    pix[n] = i * S + s
                    PI[n] = i
                    TRI[n] = t
                    B1[n] = g_b1[j, i, s]
                    B2[n] = g_b2[j, i, s]
                    hits[i] += 1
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
        # Shading points, then materials, each in a loop of its own (branch-free: SIMD lanes).
        # (phong_point in two loops: the gathers, then the arithmetic over arrays.)
        for k in range(n):
            t = TRI[k]
            x0, x1, x2, n0, n1, n2 = phong_interpolate(t, B1[k], B2[k], F, P, N)
            X0[k] = x0; X1[k] = x1; X2[k] = x2
            N0[k] = n0; N1[k] = n1; N2[k] = n2
            V0[k] = NG[t, 0]; V1[k] = NG[t, 1]; V2[k] = NG[t, 2]
        for k in range(n):
            n0, n1, n2, v0, v1, v2, sgn = phong_orient(X0[k], X1[k], X2[k], N0[k], N1[k], N2[k], V0[k], V1[k], V2[k],
                                                       eye, fwd, ortho)
            N0[k] = n0; N1[k] = n1; N2[k] = n2
            V0[k] = v0; V1[k] = v1; V2[k] = v2
        p_bits = 0
        for k in range(n):
            m = tri_material[TRI[k]]
            MODEL[k] = m_model[m]
            PW[k] = m_whole[m]
            p_bits = max(p_bits, m_bits[m])
            PE[k] = m_num[m, 0]
            SF[k] = m_num[m, 1]
            T[0, k] = m_num[m, 2]
            T[1, k] = m_num[m, 3]
            T[2, k] = m_num[m, 4]
            KD0[k] = m_num[m, 5]; KD1[k] = m_num[m, 6]; KD2[k] = m_num[m, 7]
            KS0[k] = m_num[m, 8]; KS1[k] = m_num[m, 9]; KS2[k] = m_num[m, 10]
        for c in range(3, 12):
            for k in range(n):
                T[c, k] = 0.0
        if want_aovs or want_depth:
            for k in range(n):
                i = PI[k]
                if want_aovs:
                    acc[i, 12] += N0[k]
                    acc[i, 13] += N1[k]
                    acc[i, 14] += N2[k]
                    m = tri_material[TRI[k]]
                    for d in range(3):
                        acc[i, 15 + d] += materials[m, M_KD + d]
                if want_depth:
                    e0 = X0[k] - eye[0]
                    e1 = X1[k] - eye[1]
                    e2 = X2[k] - eye[2]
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
            # The light's arrival at every sample, in a loop of its own for each kind of light:
            # the kind (and a spot's exponent 0) known to the compiler leave no branch or pow
            # in the loop, which then runs on SIMD lanes.
            rec = (q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl, kq, rng, cos_outer, cos_inner, hard)
            if kind == LIGHT_DIRECTIONAL:
                _arrivals(LIGHT_DIRECTIONAL, rec, ex, n, X0, X1, X2, AL0, AL1, AL2, AE0, AE1, AE2)
            elif kind == LIGHT_SPOT and ex == 0.0:
                _arrivals(LIGHT_SPOT, rec, 0.0, n, X0, X1, X2, AL0, AL1, AL2, AE0, AE1, AE2)
            elif kind == LIGHT_SPOT:
                _arrivals(LIGHT_SPOT, rec, ex, n, X0, X1, X2, AL0, AL1, AL2, AE0, AE1, AE2)
            else:
                _arrivals(LIGHT_POINT, rec, ex, n, X0, X1, X2, AL0, AL1, AL2, AE0, AE1, AE2)
            # n·l and the lobe's base at every sample: no calls, no branches the compiler cannot
            # turn into selects.
            for k in range(n):
                lx = AL0[k]; ly = AL1[k]; lz = AL2[k]
                e0 = AE0[k]; e1 = AE1[k]; e2 = AE2[k]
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
                i = PI[k]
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
                    i = PI[k]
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
