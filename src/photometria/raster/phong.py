"""The common frame, fast: every surface Phong-shaded (per pixel), point, spot and directional lights.

``shade_phong_rows`` does what ``resolve.shade_resolve`` does for such a scene, row by row,
block by block of a row's samples and light by light, so that the compiler turns each pass over
a block into SIMD code: the light's record is read into scalars before the loop, branches become
selects, and the specular power of a whole exponent is raised by squaring over a fixed number of
bits (the same multiplications, in the same order, as ``models.positive_power``; any other
exponent goes through pow, sample by sample). The formulas are those of ``shading/``
(``arrival``, the lobes' bases, the classic and normalized sums of ``shade_sample``), called
with scalars.

A block's numbers all live in one scratch array ``R`` (ROWS × BLOCK, BLOCK a constant): every
access of a pass is then at a constant distance from every other, which the compiler proves
free of overlap by itself. Separate arrays would need a run-time overlap check for each pair,
and with twenty of them it gives up and leaves the loop scalar.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..shading.lights import arrival
from ..shading.models import INV_PI, blinn_phong_base, phong_base, specular_normalization
from ..shading.records import (FALLOFF_INVERSE_SQUARE, FALLOFF_NONE, L_COS_INNER, L_COS_OUTER, L_DIR, L_EXPONENT,
                               L_FALLOFF, L_HARD_EDGE, L_KC, L_KL, L_KQ, L_POS, L_RANGE, L_RGB, L_TYPE, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, M_KA,
                               M_KD, M_KS, M_MODEL, M_P, MODEL_BLINN_PHONG, MODEL_LAMBERT, MODEL_PHONG,
                               REFLECTION_CLASSIC)
from .barycentrics import (barycentrics_at, row_coefficients, store_row_coefficients, stored_barycentrics_at,
                           triangle_corners)
from .outputs import fill_background, saturate
from .shade import phong_orient_ray

MAX_WHOLE_EXPONENT = 4096.0  # as models.positive_power
MODEL_ANY = -1               # a block whose samples' models differ
WHOLE_BITS = 13              # the bits of a whole exponent up to MAX_WHOLE_EXPONENT = 2^12
SHORT_BITS = 6               # those of the exponents below 64

BLOCK = 128  # samples per block
# The rows of the scratch array R: position, normal, view vector (the face normal until the
# normal is oriented), kd, ks, the specular factor (1/π classic, else the normalization), the
# exponent p, p as a whole number (−1 where it is not one), the model code, the light's
# visibility, l, E, the depth, then the 12 sums: ambient, diffuse, specular, illuminance (×3).
R_X, R_N, R_V, R_KD, R_KS = 0, 3, 6, 9, 12
R_SF, R_PE, R_PW, R_MODEL, R_W = 15, 16, 17, 18, 19
R_L, R_E, R_D, R_T = 20, 23, 26, 27   # R_D: the distance along the camera ray
ROWS = R_T + 12


@njit(cache=True, nogil=True, inline="always")
def _square(lobe, pb, pw, bit):
    """One step of raising to a whole power pw by squaring (``models.positive_power``)."""
    take = pw >= 0 and ((pw >> bit) & 1) == 1
    return (lobe * pb if take else lobe), pb * pb


@njit(cache=True, nogil=True, inline="always")
def _arrivals(kind, falloff, ranged, rec, ex, n, R):
    """``arrival`` of one light (its record's fields ``rec``, a spot's exponent ``ex``) at the
    block's samples 0 … n−1, into its rows l and E. ``falloff`` (the light's mode) and ``ranged``
    (whether it may have a range) stand for the record's fields: constants where this is inlined,
    so that the loop computes its own falloff only (a select would compute every mode's)."""
    q0, q1, q2, a0, a1, a2, c0, c1, c2, _, kc, kl, kq, rng, cos_outer, cos_inner, hard = rec
    if not ranged:
        rng = 0.0
    for k in range(n):
        lx, ly, lz, dist, e0, e1, e2 = arrival(kind, q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl, kq, rng,
                                               cos_outer, cos_inner, hard, ex, R[R_X, k], R[R_X + 1, k],
                                               R[R_X + 2, k])
        R[R_L, k] = lx; R[R_L + 1, k] = ly; R[R_L + 2, k] = lz
        R[R_E, k] = e0; R[R_E + 1, k] = e1; R[R_E + 2, k] = e2


@njit(cache=True, nogil=True, inline="always")
def _add_light(model, fractional, bits, illuminance, pw_block, n, normalized, R):
    """One light's terms at the block's samples 0 … n−1 added to its sums, its l and E given.

    ``model``: the samples' one model code, or MODEL_ANY (each sample's own); ``fractional``:
    some exponent is not whole (raised by pow); ``bits``: how many bits a whole exponent may
    have (SHORT_BITS or WHOLE_BITS); ``illuminance``: add to the illuminance sums (an AOV) too.
    All four are constants where this is inlined, so the loop has no branch the compiler cannot
    turn into a select. ``pw_block``: the block's one whole exponent, or −1 to read each
    sample's. The arithmetic is ``shade_sample``'s, in its order: max(0, base)^p by the
    multiplications of ``models.positive_power`` (the bits above p's highest multiply nothing in).
    """
    for k in range(n):
        lx = R[R_L, k]; ly = R[R_L + 1, k]; lz = R[R_L + 2, k]
        n0 = R[R_N, k]; n1 = R[R_N + 1, k]; n2 = R[R_N + 2, k]
        v0 = R[R_V, k]; v1 = R[R_V + 1, k]; v2 = R[R_V + 2, k]
        cos_l = n0 * lx + n1 * ly + n2 * lz
        w = R[R_W, k]
        lit = (w > 0.0) & (cos_l > 0.0)
        e0 = R[R_E, k] * w if lit else 0.0
        e1 = R[R_E + 1, k] * w if lit else 0.0
        e2 = R[R_E + 2, k] * w if lit else 0.0
        ec0 = e0 * cos_l
        ec1 = e1 * cos_l
        ec2 = e2 * cos_l
        es0 = ec0 if normalized else e0
        es1 = ec1 if normalized else e1
        es2 = ec2 if normalized else e2
        if model == MODEL_BLINN_PHONG:
            base = blinn_phong_base(n0, n1, n2, lx, ly, lz, v0, v1, v2)
        elif model == MODEL_PHONG:
            base = phong_base(n0, n1, n2, lx, ly, lz, v0, v1, v2)
        else:
            bp = phong_base(n0, n1, n2, lx, ly, lz, v0, v1, v2)
            bb = blinn_phong_base(n0, n1, n2, lx, ly, lz, v0, v1, v2)
            mk = R[R_MODEL, k]
            base = bp if mk == MODEL_PHONG else (bb if mk == MODEL_BLINN_PHONG else 0.0)
        base = base if lit else 0.0
        lobe = 1.0 if base > 0.0 else 0.0
        pb = base
        pw = pw_block if pw_block >= 0 else int(R[R_PW, k])
        lobe, pb = _square(lobe, pb, pw, 0)
        lobe, pb = _square(lobe, pb, pw, 1)
        lobe, pb = _square(lobe, pb, pw, 2)
        lobe, pb = _square(lobe, pb, pw, 3)
        lobe, pb = _square(lobe, pb, pw, 4)
        lobe, pb = _square(lobe, pb, pw, 5)
        if bits > SHORT_BITS:
            lobe, pb = _square(lobe, pb, pw, 6)
            lobe, pb = _square(lobe, pb, pw, 7)
            lobe, pb = _square(lobe, pb, pw, 8)
            lobe, pb = _square(lobe, pb, pw, 9)
            lobe, pb = _square(lobe, pb, pw, 10)
            lobe, pb = _square(lobe, pb, pw, 11)
            lobe, pb = _square(lobe, pb, pw, 12)
        if fractional:
            if pw < 0 and base > 0.0:
                lobe = base ** R[R_PE, k]
        # classic: kd·E·cos/π + ks·E·lobe/π; normalized: (kd/π + ks·norm·lobe)·E·cos.
        sp = lobe * R[R_SF, k]
        R[R_T + 3, k] += R[R_KD, k] * ec0 * INV_PI
        R[R_T + 4, k] += R[R_KD + 1, k] * ec1 * INV_PI
        R[R_T + 5, k] += R[R_KD + 2, k] * ec2 * INV_PI
        R[R_T + 6, k] += R[R_KS, k] * es0 * sp
        R[R_T + 7, k] += R[R_KS + 1, k] * es1 * sp
        R[R_T + 8, k] += R[R_KS + 2, k] * es2 * sp
        if illuminance:
            R[R_T + 9, k] += ec0
            R[R_T + 10, k] += ec1
            R[R_T + 11, k] += ec2


@njit(cache=True, nogil=True)
def material_table(materials, ca, normalized):
    """Each material's numbers, once (the same products as per sample): its model code, its
    exponent as a whole number (−1 where it is not one) and (K, 11) p, the specular factor
    (1/π classic, else the normalization), ka·ca ×3, kd ×3, ks ×3 (0 for a model without a lobe)."""
    K = materials.shape[0]
    m_model = np.empty(K, dtype=np.int64)
    m_whole = np.empty(K, dtype=np.int64)
    m_num = np.empty((K, 11))
    for m in range(K):
        model = int(materials[m, M_MODEL])
        p = materials[m, M_P]
        m_model[m] = model
        whole = -1
        if p >= 0.0 and p <= MAX_WHOLE_EXPONENT and int(p) == p:
            whole = int(p)
        m_whole[m] = whole
        m_num[m, 0] = p
        m_num[m, 1] = specular_normalization(model, p) if normalized else INV_PI
        has_spec = model != MODEL_LAMBERT
        for d in range(3):
            m_num[m, 2 + d] = materials[m, M_KA + d] * ca[d]  # no textures here
            m_num[m, 5 + d] = materials[m, M_KD + d] * 1.0
            m_num[m, 8 + d] = materials[m, M_KS + d] if has_spec else 0.0
    return m_model, m_whole, m_num


@njit(cache=True, nogil=True, inline="always")
def _material_column(R, k, m, m_model, m_whole, m_num):
    """Material m's numbers into column k of R's material rows (and the ambient sum)."""
    R[R_MODEL, k] = m_model[m]
    R[R_PW, k] = m_whole[m]
    R[R_PE, k] = m_num[m, 0]
    R[R_SF, k] = m_num[m, 1]
    R[R_T, k] = m_num[m, 2]
    R[R_T + 1, k] = m_num[m, 3]
    R[R_T + 2, k] = m_num[m, 4]
    R[R_KD, k] = m_num[m, 5]; R[R_KD + 1, k] = m_num[m, 6]; R[R_KD + 2, k] = m_num[m, 7]
    R[R_KS, k] = m_num[m, 8]; R[R_KS + 1, k] = m_num[m, 9]; R[R_KS + 2, k] = m_num[m, 10]


@njit(cache=True, nogil=True, inline="always")
def block_materials(MB, nb, m_model, m_whole, m_num, filled, R):
    """The block's material rows from its samples' materials MB[0 … nb−1] (``material_table``),
    its sums zeroed but the ambient's. ``filled``: the material whose numbers fill the rows in
    every column of R (−1: none), as the last call left them: a block of that one material
    writes nothing, a block of another one material fills every column once. Returns the
    block's one model (MODEL_ANY where they differ), its one exponent (−1 where they differ),
    whether every exponent is whole, and ``filled`` for the next call."""
    m = MB[0]
    one = True
    for k in range(nb):
        if MB[k] != m:
            one = False
    if one:
        block_model = m_model[m]
        block_pw = m_whole[m]
        block_whole = m_whole[m] >= 0
        if filled != m:
            for k in range(BLOCK):
                _material_column(R, k, m, m_model, m_whole, m_num)
            filled = m
    else:
        block_model = m_model[m]
        block_pw = -1
        block_whole = True
        for k in range(nb):
            mk = MB[k]
            _material_column(R, k, mk, m_model, m_whole, m_num)
            if m_model[mk] != block_model:
                block_model = MODEL_ANY
            if m_whole[mk] < 0:
                block_whole = False
        filled = -1
    for c in range(R_T + 3, R_T + 12):
        for k in range(nb):
            R[c, k] = 0.0
    return block_model, block_pw, block_whole, filled


@njit(cache=True, nogil=True, inline="always")
def light_block(lights, li, nb, normalized, block_model, block_pw, block_whole, illuminance, R):
    """Light li's terms added to the block's sums (its visibility row R_W given);
    ``illuminance``: the illuminance sums are wanted too (an AOV)."""
    kind = lights[li, L_TYPE]
    q0 = lights[li, L_POS]; q1 = lights[li, L_POS + 1]; q2 = lights[li, L_POS + 2]
    a0 = lights[li, L_DIR]; a1 = lights[li, L_DIR + 1]; a2 = lights[li, L_DIR + 2]
    c0 = lights[li, L_RGB]; c1 = lights[li, L_RGB + 1]; c2 = lights[li, L_RGB + 2]
    falloff = lights[li, L_FALLOFF]
    kc = lights[li, L_KC]; kl = lights[li, L_KL]; kq = lights[li, L_KQ]
    rng = lights[li, L_RANGE]
    cos_outer = lights[li, L_COS_OUTER]; cos_inner = lights[li, L_COS_INNER]
    hard = lights[li, L_HARD_EDGE]; ex = lights[li, L_EXPONENT]
    # The light's arrival at every sample, in a loop of its own for each kind of light: the kind
    # (and a spot's exponent 0) known to the compiler leave no branch or pow in the loop.
    rec = (q0, q1, q2, a0, a1, a2, c0, c1, c2, falloff, kc, kl, kq, rng, cos_outer, cos_inner, hard)
    # The commonest point light, inverse-square without a range, has a loop of its own too.
    if kind == LIGHT_DIRECTIONAL:
        _arrivals(LIGHT_DIRECTIONAL, FALLOFF_NONE, False, rec, ex, nb, R)
    elif kind == LIGHT_POINT and falloff == FALLOFF_INVERSE_SQUARE and not rng > 0.0:
        _arrivals(LIGHT_POINT, FALLOFF_INVERSE_SQUARE, False, rec, ex, nb, R)
    elif kind == LIGHT_SPOT and ex == 0.0:
        _arrivals(LIGHT_SPOT, falloff, True, rec, 0.0, nb, R)
    elif kind == LIGHT_SPOT:
        _arrivals(LIGHT_SPOT, falloff, True, rec, ex, nb, R)
    else:
        _arrivals(LIGHT_POINT, falloff, True, rec, ex, nb, R)
    # n·l, the lobe and the sums, in one loop, the block's model known to the compiler where it
    # has one (one base computed, not both); pow only in blocks with an exponent that is not
    # whole. The common block, one exponent below 2^SHORT_BITS and no illuminance, has a loop of
    # its own that skips the squarings no such exponent needs.
    short = block_pw >= 0 and block_pw < (1 << SHORT_BITS) and not illuminance
    if not block_whole:
        _add_light(MODEL_ANY, True, WHOLE_BITS, True, -1, nb, normalized, R)
    elif block_model == MODEL_BLINN_PHONG and short:
        _add_light(MODEL_BLINN_PHONG, False, SHORT_BITS, False, block_pw, nb, normalized, R)
    elif block_model == MODEL_PHONG and short:
        _add_light(MODEL_PHONG, False, SHORT_BITS, False, block_pw, nb, normalized, R)
    elif block_model == MODEL_BLINN_PHONG:
        _add_light(MODEL_BLINN_PHONG, False, WHOLE_BITS, True, block_pw, nb, normalized, R)
    elif block_model == MODEL_PHONG:
        _add_light(MODEL_PHONG, False, WHOLE_BITS, True, block_pw, nb, normalized, R)
    else:
        _add_light(MODEL_ANY, False, WHOLE_BITS, True, block_pw, nb, normalized, R)


@njit(cache=True, nogil=True)
def _gather_direct(g_tri, j, lo, hi, pix, PI, TRI, rgb, depth, bg0, bg1, bg2, want_depth):
    """One sample a pixel: row j's pixels lo … hi that hit into pix, PI, TRI (returns how many);
    those that miss get the background (and depth +inf where wanted). A function of its own, not
    inlined: inside the shading kernel its loop had to reload its arrays' addresses from the
    stack at every pixel (so has ``outputs.fill_background``)."""
    n = np.uint64(0)
    row = g_tri[j]
    out = rgb[j]
    drow = depth[j]
    for i in range(np.uint64(lo), np.uint64(hi + 1)):
        t = row[i, 0]
        if t >= 0:
            pix[n] = i
            PI[n] = i
            TRI[n] = t
            n += np.uint64(1)
        else:
            out[i, 0] = bg0; out[i, 1] = bg1; out[i, 2] = bg2
            if want_depth:
                drow[i] = np.inf
    return np.int64(n)


# The numpy error model: a division by zero gives inf or nan (as IEEE arithmetic does) instead of
# a check and a raise at every division, which would keep the loops off SIMD lanes; the
# formulas guard their divisions themselves.
@njit(cache=True, nogil=True, error_model="numpy")
def shade_phong_rows(j0, j1, gb, span, screen, mesh, lit, shadow, view, out):
    """Rows j0 … j1−1 of the frame buffers ``out`` as ``resolve.shade_resolve`` computes them
    for a scene whose triangles are all Phong-shaded, without area lights or textures (same
    bundles, less the shading points; ``shadow.vis`` (L, H, W·S) is the shadow rays' answer,
    ``shadows.trace_phong_shadows``). ``span`` (H, 2): no sample of row j outside pixels
    span[j, 0] … span[j, 1] is hit (``rasterize.GBuffer``). ``screen`` (a ScreenSamples): the
    samples' barycentrics are worked out here from their triangles' screen corners
    (``barycentrics.py``), but where the G-buffer holds them (``screen.known``, or a clipped
    triangle's)."""
    # The bundles' fields as locals, so the loops below index plain arrays.
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2
    F, P, N, NG, tri_material = mesh.faces, mesh.positions, mesh.normals, mesh.face_normals, mesh.tri_material
    materials, lights, reflection, ca = lit.materials, lit.punctual, lit.reflection, lit.ambient
    vis, has_vis = shadow.vis, shadow.known
    eye, fwd, ortho, background = view.eye, view.forward, view.orthographic, view.background
    rgb, chans, depth, want = out.rgb, out.chans, out.depth, out.want
    tris, clipped, sample_off, known = screen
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
    # The row's samples that hit: where they are (i·S + s), their pixel and triangle.
    # Unsigned, as are the loop indices of a run (ku, eu): numba wraps a negative signed index
    # around, and that select at every access kept the run loops off SIMD lanes
    # (docs/renderers/raster.md, "Speed").
    pix = np.empty(n_max, dtype=np.uint64)
    PI = np.empty(n_max, dtype=np.uint64)
    TRI = np.empty(n_max, dtype=np.uint64)
    R = np.empty((ROWS, BLOCK))   # a block of them, structure of arrays
    # One sample a pixel and no AOVs: each pixel is written once, where its sample is known to
    # hit or miss, without the per-pixel sums (``direct``; their arrays are then placeholders).
    direct = S == 1 and not want_aovs
    sums = 1 if direct else W
    acc = np.zeros((sums, 21))
    hits = np.zeros(sums, dtype=np.int64)
    dsum = np.zeros(sums)
    m_model, m_whole, m_num = material_table(materials, ca, normalized)
    MB = np.empty(BLOCK, dtype=np.int64)  # the block's materials
    # The background as one sample that misses makes it (S == 1: miss · background, miss = 1).
    bg0 = np.float32(background[0]); bg1 = np.float32(background[1]); bg2 = np.float32(background[2])
    # A row that no sample hits: S misses' background, averaged.
    bgs0 = np.float32((S * background[0]) * inv_s)
    bgs1 = np.float32((S * background[1]) * inv_s)
    bgs2 = np.float32((S * background[2]) * inv_s)
    filled = -1  # the material whose numbers fill R's material rows in every column (−1: none)
    coef = np.zeros((S, 6))  # a run's triangle's ``row_coefficients`` at each sample height
    ox0 = sample_off[0, 0]; oy0 = sample_off[0, 1]
    # The camera as tuples: in the loops their components are values, not loads (a load under a
    # branch the compiler turns into a select becomes a masked gather on SIMD lanes).
    eye_t = (eye[0], eye[1], eye[2])
    fwd_t = (fwd[0], fwd[1], fwd[2])
    for j in range(j0, j1):
        n = 0
        lo = max(span[j, 0], 0)
        hi = min(span[j, 1], W - 1)
        if direct:
            n = _gather_direct(g_tri, j, lo, hi, pix, PI, TRI, rgb, depth, bg0, bg1, bg2, want_depth)
        else:
            for i in range(W):
                hits[i] = 0
            for i in range(lo, hi + 1):
                for s in range(S):
                    t = g_tri[j, i, s]
                    if t >= 0:
                        pix[n] = i * S + s
                        PI[n] = i
                        TRI[n] = t
                        hits[i] += 1
                        n += 1
        if n == 0:
            fill_background(rgb, depth, j, 0, W, bgs0, bgs1, bgs2, want_depth)
            if want_aovs:
                for c in range(7):
                    if want[c]:
                        o = chans[c]
                        for i in range(W):
                            for d in range(3):
                                o[j, i, d] = 0.0
            continue
        if not want_aovs:
            if direct:
                # The background outside the span (inside it, the misses have it already).
                fill_background(rgb, depth, j, 0, lo, bg0, bg1, bg2, want_depth)
                fill_background(rgb, depth, j, hi + 1, W, bg0, bg1, bg2, want_depth)
            else:
                for i in range(W):
                    acc[i, 0] = 0.0; acc[i, 1] = 0.0; acc[i, 2] = 0.0
        for k0 in range(0, n, BLOCK):
            nb = min(BLOCK, n - k0)
            # Shading points, then materials, each in a loop of its own (branch-free: SIMD lanes).
            # A run of samples of one triangle (k … e−1) reads its corners and screen corners
            # once; its barycentrics (into rows R_L, R_L + 1, free until the lights), then its
            # positions and normals (the products of ``shade.interpolate_corners``, in its order)
            # are loops of their own over the run. (One loop for both measured 3% slower.)
            k = 0
            while k < nb:
                t = TRI[k0 + k]
                e = k + 1
                while e < nb and TRI[k0 + e] == t:
                    e += 1
                ku = np.uint64(k); eu = np.uint64(e); k0u = np.uint64(k0)
                if known or clipped[t] != 0:
                    for q in range(ku, eu):
                        i = PI[k0u + q]
                        s = pix[k0u + q] - i * S
                        R[R_L, q] = g_b1[j, i, s]
                        R[R_L + 1, q] = g_b2[j, i, s]
                else:
                    qx0, qy0, qx1, qy1, qx2, qy2, w0, w1, w2, inv_area = triangle_corners(t, tris)
                    if S == 1:
                        u1, du1, u2, du2, kk, dk = row_coefficients(qx0, qy0, qx1, qy1, qx2, qy2, w0, w1, w2,
                                                                    inv_area, j + oy0, ortho)
                        for q in range(ku, eu):
                            b1, b2 = barycentrics_at(PI[k0u + q] + ox0, u1, du1, u2, du2, kk, dk)
                            R[R_L, q] = b1
                            R[R_L + 1, q] = b2
                    else:
                        for s in range(S):
                            store_row_coefficients(coef, s, qx0, qy0, qx1, qy1, qx2, qy2, w0, w1, w2, inv_area,
                                                   j + sample_off[s, 1], ortho)
                        for q in range(ku, eu):
                            i = PI[k0u + q]
                            s = pix[k0u + q] - i * S
                            b1, b2 = stored_barycentrics_at(i + sample_off[s, 0], coef, s)
                            R[R_L, q] = b1
                            R[R_L + 1, q] = b2
                a = F[t, 0]; b = F[t, 1]; c = F[t, 2]
                pa0 = P[a, 0]; pa1 = P[a, 1]; pa2 = P[a, 2]
                pb0 = P[b, 0]; pb1 = P[b, 1]; pb2 = P[b, 2]
                pc0 = P[c, 0]; pc1 = P[c, 1]; pc2 = P[c, 2]
                na0 = N[a, 0]; na1 = N[a, 1]; na2 = N[a, 2]
                nb0 = N[b, 0]; nb1 = N[b, 1]; nb2 = N[b, 2]
                nc0 = N[c, 0]; nc1 = N[c, 1]; nc2 = N[c, 2]
                g0 = NG[t, 0]; g1 = NG[t, 1]; g2 = NG[t, 2]
                for q in range(ku, eu):
                    b1 = R[R_L, q]
                    b2 = R[R_L + 1, q]
                    b0 = 1.0 - b1 - b2
                    R[R_X, q] = b0 * pa0 + b1 * pb0 + b2 * pc0
                    R[R_X + 1, q] = b0 * pa1 + b1 * pb1 + b2 * pc1
                    R[R_X + 2, q] = b0 * pa2 + b1 * pb2 + b2 * pc2
                    R[R_N, q] = b0 * na0 + b1 * nb0 + b2 * nc0
                    R[R_N + 1, q] = b0 * na1 + b1 * nb1 + b2 * nc1
                    R[R_N + 2, q] = b0 * na2 + b1 * nb2 + b2 * nc2
                    R[R_V, q] = g0; R[R_V + 1, q] = g1; R[R_V + 2, q] = g2
                k = e
            for k in range(nb):
                n0, n1, n2, v0, v1, v2, sgn, dist = phong_orient_ray(R[R_X, k], R[R_X + 1, k], R[R_X + 2, k],
                                                                     R[R_N, k], R[R_N + 1, k], R[R_N + 2, k],
                                                                     R[R_V, k], R[R_V + 1, k], R[R_V + 2, k],
                                                                     eye_t, fwd_t, ortho)
                R[R_N, k] = n0; R[R_N + 1, k] = n1; R[R_N + 2, k] = n2
                R[R_V, k] = v0; R[R_V + 1, k] = v1; R[R_V + 2, k] = v2
                R[R_D, k] = dist
            for k in range(nb):
                MB[k] = tri_material[TRI[k0 + k]]
            block_model, block_pw, block_whole, filled = block_materials(MB, nb, m_model, m_whole, m_num, filled, R)
            # The block's pixels side by side (the common case): stores on SIMD lanes.
            side_by_side = PI[k0 + nb - 1] - PI[k0] == nb - 1
            if want_depth:
                if direct and side_by_side:
                    run_depth = depth[j, PI[k0]:]
                    for k in range(np.uint64(nb)):
                        run_depth[k] = R[R_D, k]
                elif direct:
                    for k in range(nb):
                        depth[j, PI[k0 + k]] = R[R_D, k]
                else:
                    for k in range(nb):
                        dsum[PI[k0 + k]] += R[R_D, k]
            if want_aovs:
                for k in range(nb):
                    i = PI[k0 + k]
                    acc[i, 12] += R[R_N, k]
                    acc[i, 13] += R[R_N + 1, k]
                    acc[i, 14] += R[R_N + 2, k]
                    m = tri_material[TRI[k0 + k]]
                    for d in range(3):
                        acc[i, 15 + d] += materials[m, M_KD + d]
            for li in range(L):
                if has_vis:
                    for k in range(nb):
                        R[R_W, k] = vis[li, j, pix[k0 + k]]
                else:
                    for k in range(nb):
                        R[R_W, k] = 1.0
                light_block(lights, li, nb, normalized, block_model, block_pw, block_whole, want_aovs, R)
            # The box filter: the block's samples back to their pixels.
            if want_aovs:
                for k in range(nb):
                    i = PI[k0 + k]
                    for c in range(12):
                        acc[i, c] += R[R_T + c, k]
            elif S == 1 and side_by_side:
                run_rgb = rgb[j, pix[k0]:]
                for k in range(np.uint64(nb)):
                    run_rgb[k, 0] = saturate(R[R_T, k] + R[R_T + 3, k] + R[R_T + 6, k])
                    run_rgb[k, 1] = saturate(R[R_T + 1, k] + R[R_T + 4, k] + R[R_T + 7, k])
                    run_rgb[k, 2] = saturate(R[R_T + 2, k] + R[R_T + 5, k] + R[R_T + 8, k])
            elif S == 1:
                for k in range(nb):
                    i = pix[k0 + k]
                    rgb[j, i, 0] = saturate(R[R_T, k] + R[R_T + 3, k] + R[R_T + 6, k])
                    rgb[j, i, 1] = saturate(R[R_T + 1, k] + R[R_T + 4, k] + R[R_T + 7, k])
                    rgb[j, i, 2] = saturate(R[R_T + 2, k] + R[R_T + 5, k] + R[R_T + 8, k])
            else:
                for k in range(nb):
                    i = PI[k0 + k]
                    acc[i, 0] += R[R_T, k] + R[R_T + 3, k] + R[R_T + 6, k]
                    acc[i, 1] += R[R_T + 1, k] + R[R_T + 4, k] + R[R_T + 7, k]
                    acc[i, 2] += R[R_T + 2, k] + R[R_T + 5, k] + R[R_T + 8, k]
        if want_aovs:
            for i in range(W):
                miss = S - hits[i]
                for d in range(3):
                    rgb[j, i, d] = saturate((acc[i, d] + acc[i, 3 + d] + acc[i, 6 + d] + miss * background[d]) * inv_s)
                for c in range(7):
                    if want[c]:
                        o = chans[c]
                        for d in range(3):
                            o[j, i, d] = acc[i, 3 * c + d] * inv_s
                for c in range(21):
                    acc[i, c] = 0.0
        elif S > 1:
            for i in range(W):
                miss = S - hits[i]
                for d in range(3):
                    rgb[j, i, d] = saturate((acc[i, d] + miss * background[d]) * inv_s)
        if want_depth and not direct:
            for i in range(W):
                depth[j, i] = np.inf
            for i in range(lo, hi + 1):
                if hits[i] > 0:
                    depth[j, i] = dsum[i] / hits[i]
                dsum[i] = 0.0

