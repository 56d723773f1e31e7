"""Noise-free integrals of an area light's radiance over the solid angle it subtends at x.

* Diffuse: the projected solid angle I₁ = ∫ max(0, n·u) dω, by Lambert's polygon formula
  (Photometria, 1760): I₁ = ½ Σ_i Θ_i (n·γ_i) over the polygon's edges, after clipping the polygon
  at the horizon plane of x. A disk uses the same formula in its continuous form, the contour
  integral ½∮ n·(r × dr)/|r|², evaluated by Gauss–Legendre quadrature on the arc above the horizon
  plus the exact term of the chord the horizon cuts.
* Phong (integer exponent): Arvo's irradiance-tensor moments (Arvo, SIGGRAPH 1995). Writing
  I_k(w) = ∫_A (w·u)^k dω and J_k(w, v) = ∫_A (w·u)^k (v·u) dω, the divergence theorem on the cone
  over A gives the recurrences
      I_{k+2} = [(k+1) I_k − Σ_i (w·γ_i) F_{k+1,i}] / (k+3),           I₀ = Ω, I₁ = −½ Σ_i (w·γ_i) Θ_i
      J_{k+2} = [(k+1) J_k + (w·v) I_{k+1} − Σ_i (w·γ_i) G_{k+1,i}] / (k+4)
  with γ_i the outward normal of the cone's side through edge i, and F, G closed-form integrals of
  powers of cosines along the edge's great-circle arc. Classic Phong needs I_p(r), normalized
  Phong J_p(r, n), both over the polygon clipped at the horizon and at the plane r·u = 0 (so that
  max(0, r·u)^p is what is integrated).
* Blinn-Phong, and Phong with a non-integer exponent: adaptive Gauss–Legendre quadrature over the
  clipped polygon in the light's plane; a triangle is split in four until Gauss–Legendre orders 2
  and 4 agree within its share of an error budget of ``QUAD_TOL`` (0.1%) of the integral
  (documented accuracy: within 1%; the tests measure it).
* Oren-Nayar: A·I₁ (exact) plus B times the same adaptive quadrature of the rest of its diffuse
  factor, max(0, cos(φ_v − φ_u))·sin α·tan β·(n·u) (docs/models/oren-nayar.md).
Which integral a model takes, and its integrand, come from ``models.dispatch`` (``area_*``).
A disk's specular and Oren-Nayar terms use a regular polygon of ``DISK_POLYGON`` (Phong) or
``DISK_POLYGON_QUAD`` sides with the disk's area.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .area import triangle_normal
from .models.dispatch import (AREA_EXACT, AREA_NONE, AREA_QUADRATURE, area_diffuse, area_diffuse_method,
                              area_feature_width, area_integrand, area_integrand_scale, area_lobe_about_mirror,
                              area_specular_method)
from .records import (A_CENTER, A_E1, A_E2, A_NORMAL, A_RADIUS, A_SHAPE, A_TWO_SIDED, A_VERT_COUNT,
                      A_TRI_COUNT, A_TRI_START, A_VERT_START, AREA_DISK, AREA_MESH)

DISK_POLYGON = 96      # sides of the polygon that stands in for a disk in Arvo's (Phong) specular term
DISK_POLYGON_QUAD = 32  # ... and in the quadrature (Blinn-Phong) one, where each side costs evaluations
QUAD_TOL = 1e-3        # error budget, relative to the integral, for the adaptive quadrature
QUAD_FLOOR = 1e-9      # ... but never below this fraction of a whole lobe's integral
QUAD_MAX_DEPTH = 12   # deep enough to resolve a highlight of p = 10⁵ (σ ≈ 0.003 rad) on a light spanning π

# Gauss–Legendre nodes and weights on [0, 1], orders 1, 2 and 4 (the adaptive ladder).
GL1_X = np.array([0.5])
GL1_W = np.array([1.0])
_x2, _w2 = np.polynomial.legendre.leggauss(2)
_x4, _w4 = np.polynomial.legendre.leggauss(4)
GL2_X = 0.5 * (_x2 + 1.0)
GL2_W = 0.5 * _w2
GL4_X = 0.5 * (_x4 + 1.0)
GL4_W = 0.5 * _w4
_x64, _w64 = np.polynomial.legendre.leggauss(64)
GL64_X = 0.5 * (_x64 + 1.0)
GL64_W = 0.5 * _w64


@njit(cache=True)
def clip_polygon(R, count, m0, m1, m2, out):
    """Sutherland–Hodgman: the part of polygon R[:count] (vectors from x) with m·r ≥ 0, into out."""
    k = 0
    for i in range(count):
        j = i + 1 if i + 1 < count else 0
        da = m0 * R[i, 0] + m1 * R[i, 1] + m2 * R[i, 2]
        db = m0 * R[j, 0] + m1 * R[j, 1] + m2 * R[j, 2]
        if da >= 0.0:
            out[k, 0] = R[i, 0]; out[k, 1] = R[i, 1]; out[k, 2] = R[i, 2]
            k += 1
        if (da >= 0.0) != (db >= 0.0):
            s = da / (da - db)
            for c in range(3):
                out[k, c] = R[i, c] + s * (R[j, c] - R[i, c])
            k += 1
    return k


@njit(cache=True, nogil=True, inline="always")
def _edge_frame(R, i, j):
    """Unit v_i, the unit s_i toward v_j in their plane, the angle Θ and the unit v_i × v_j."""
    la = math.sqrt(R[i, 0] ** 2 + R[i, 1] ** 2 + R[i, 2] ** 2)
    lb = math.sqrt(R[j, 0] ** 2 + R[j, 1] ** 2 + R[j, 2] ** 2)
    if la == 0.0 or lb == 0.0:
        # x on a vertex of the polygon: the edge subtends nothing there (sn = 0 skips it).
        return 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0
    a0 = R[i, 0] / la; a1 = R[i, 1] / la; a2 = R[i, 2] / la
    b0 = R[j, 0] / lb; b1 = R[j, 1] / lb; b2 = R[j, 2] / lb
    c0 = a1 * b2 - a2 * b1
    c1 = a2 * b0 - a0 * b2
    c2 = a0 * b1 - a1 * b0
    sn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    cs = a0 * b0 + a1 * b1 + a2 * b2
    theta = math.atan2(sn, cs)
    if sn > 0.0:
        c0 /= sn; c1 /= sn; c2 /= sn
    # s = γ' × v gives the in-plane direction perpendicular to v toward b.
    s0 = c1 * a2 - c2 * a1
    s1 = c2 * a0 - c0 * a2
    s2 = c0 * a1 - c1 * a0
    return a0, a1, a2, s0, s1, s2, theta, c0, c1, c2, sn


@njit(cache=True)
def _orientation(R, count):
    """σ such that the outward side normals are −σ·(v_i × v_j)/|…| (σ = sign(vector area · direction))."""
    S0 = 0.0; S1 = 0.0; S2 = 0.0
    d0 = 0.0; d1 = 0.0; d2 = 0.0
    for i in range(count):
        j = i + 1 if i + 1 < count else 0
        S0 += R[i, 1] * R[j, 2] - R[i, 2] * R[j, 1]
        S1 += R[i, 2] * R[j, 0] - R[i, 0] * R[j, 2]
        S2 += R[i, 0] * R[j, 1] - R[i, 1] * R[j, 0]
        d0 += R[i, 0]; d1 += R[i, 1]; d2 += R[i, 2]
    return 1.0 if S0 * d0 + S1 * d1 + S2 * d2 >= 0.0 else -1.0


@njit(cache=True)
def projected_solid_angle(R, count, n0, n1, n2):
    """I₁ = ∫ (n·u) dω over a polygon lying wholly in n·u ≥ 0 (Lambert's polygon formula)."""
    if count < 3:
        return 0.0
    total = 0.0
    for i in range(count):
        j = i + 1 if i + 1 < count else 0
        a0, a1, a2, s0, s1, s2, theta, c0, c1, c2, sn = _edge_frame(R, i, j)
        if sn > 0.0:
            total += theta * (n0 * c0 + n1 * c1 + n2 * c2)
    return 0.5 * abs(total)


@njit(cache=True)
def solid_angle(R, count):
    """Ω of a polygon (vectors from x): a fan of signed Van Oosterom–Strackee triangles."""
    total = 0.0
    l0 = math.sqrt(R[0, 0] ** 2 + R[0, 1] ** 2 + R[0, 2] ** 2)
    for k in range(1, count - 1):
        a = R[0]
        b = R[k]
        c = R[k + 1]
        lb = math.sqrt(b[0] ** 2 + b[1] ** 2 + b[2] ** 2)
        lc = math.sqrt(c[0] ** 2 + c[1] ** 2 + c[2] ** 2)
        triple = a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) + a[2] * (b[0] * c[1] - b[1] * c[0])
        den = (l0 * lb * lc + (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * lc
               + (a[0] * c[0] + a[1] * c[1] + a[2] * c[2]) * lb + (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) * l0)
        total += 2.0 * math.atan2(triple, den)
    return abs(total)


@njit(cache=True, nogil=True, inline="always")
def _cos_power_integrals(psi, m_max, K):
    """K[m] = ∫₀^ψ cos^m t dt for m = 0..m_max (the standard reduction formula)."""
    c = math.cos(psi)
    s = math.sin(psi)
    K[0] = psi
    if m_max >= 1:
        K[1] = s
    cp = 1.0  # cos^(m−1), updated by one multiplication per step
    for m in range(2, m_max + 1):
        cp *= c
        K[m] = (cp * s + (m - 1) * K[m - 2]) / m


@njit(cache=True)
def arvo_moments(R, count, w0, w1, w2, v0, v1, v2, p, want_double, scratch):
    """(I_p(w), J_p(w, v)) over the polygon R[:count] (Arvo 1995; see the module docstring).

    J is computed only when ``want_double``. The polygon must already lie where w·u ≥ 0 and
    v·u ≥ 0 for the results to be the clipped lobes' integrals. ``scratch`` is a (6, ≥ p + 3) array.
    """
    if count < 3:
        return 0.0, 0.0
    sigma = _orientation(R, count)
    m_max = p + 1
    I = scratch[0]
    J = scratch[1]
    Fsum = scratch[2]   # Σ_i (w·γ_i) F_{m,i}
    Gsum = scratch[3]   # Σ_i (w·γ_i) G_{m,i}
    Ka = scratch[4]
    Kb = scratch[5]
    for m in range(m_max + 1):
        Fsum[m] = 0.0
        Gsum[m] = 0.0
        I[m] = 0.0
        J[m] = 0.0
    lam_v = 0.0  # Σ_i (v·γ_i) Θ_i
    for i in range(count):
        j = i + 1 if i + 1 < count else 0
        a0, a1, a2, s0, s1, s2, theta, c0, c1, c2, sn = _edge_frame(R, i, j)
        if sn <= 0.0:
            continue
        g0 = -sigma * c0; g1 = -sigma * c1; g2 = -sigma * c2  # outward side normal
        wg = w0 * g0 + w1 * g1 + w2 * g2
        lam_v += (v0 * g0 + v1 * g1 + v2 * g2) * theta
        a = w0 * a0 + w1 * a1 + w2 * a2
        b = w0 * s0 + w1 * s1 + w2 * s2
        cw = math.sqrt(a * a + b * b)
        delta = math.atan2(b, a)
        _cos_power_integrals(theta - delta, m_max + 1, Kb)
        _cos_power_integrals(-delta, m_max + 1, Ka)
        cpow = 1.0
        for m in range(m_max + 1):
            Fsum[m] += wg * cpow * (Kb[m] - Ka[m])
            cpow *= cw
        if want_double:
            ap = v0 * a0 + v1 * a1 + v2 * a2
            bp = v0 * s0 + v1 * s1 + v2 * s2
            cv = math.sqrt(ap * ap + bp * bp)
            dd = delta - math.atan2(bp, ap)
            cdd = math.cos(dd)
            sdd = math.sin(dd)
            ca = math.cos(-delta)
            cb = math.cos(theta - delta)
            cpow = 1.0
            ca_m = ca
            cb_m = cb
            for m in range(m_max + 1):
                # ∫ cos^m ψ sin ψ dψ between the two ends: (cos^(m+1) a − cos^(m+1) b)/(m + 1)
                Lm = (ca_m - cb_m) / (m + 1)
                Gsum[m] += wg * cpow * cv * (cdd * (Kb[m + 1] - Ka[m + 1]) - sdd * Lm)
                cpow *= cw
                ca_m *= ca
                cb_m *= cb
    I[0] = solid_angle(R, count)
    I[1] = -0.5 * Fsum[0]
    for k in range(0, p):
        if k + 2 <= p + 1:
            I[k + 2] = ((k + 1) * I[k] - Fsum[k + 1]) / (k + 3)
    Jp = 0.0
    if want_double:
        wv = w0 * v0 + w1 * v1 + w2 * v2
        J[0] = -0.5 * lam_v
        if p >= 1:
            J[1] = (wv * I[0] - Gsum[0]) / 3.0
        for k in range(0, p - 1):
            J[k + 2] = ((k + 1) * J[k] + wv * I[k + 1] - Gsum[k + 1]) / (k + 4)
        Jp = J[p]
    return max(I[p], 0.0), max(Jp, 0.0)


@njit(cache=True, nogil=True, inline="always")
def _lobe_integrand(model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, weight_cos, u0, u1, u2):
    """The model's integrand at unit direction u (``dispatch.area_integrand``), times n·u when ``weight_cos``."""
    cos_n = n0 * u0 + n1 * u1 + n2 * u2
    if cos_n <= 0.0:
        return 0.0
    f = area_integrand(model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, u0, u1, u2)
    return f * cos_n if weight_cos else f


@njit(cache=True)
def _triangle_rule(A, B, C, order_x, order_w, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, wc):
    """Gauss–Legendre (collapsed square) on a planar triangle of vectors from x; the area-to-solid-angle
    Jacobian |N_l·u|/d² is included, N_l the light plane's unit normal."""
    e10 = B[0] - A[0]; e11 = B[1] - A[1]; e12 = B[2] - A[2]
    f0 = C[0] - B[0]; f1 = C[1] - B[1]; f2 = C[2] - B[2]
    cx = e11 * (C[2] - A[2]) - e12 * (C[1] - A[1])
    cy = e12 * (C[0] - A[0]) - e10 * (C[2] - A[2])
    cz = e10 * (C[1] - A[1]) - e11 * (C[0] - A[0])
    twice_area = math.sqrt(cx * cx + cy * cy + cz * cz)
    total = 0.0
    for a in range(order_x.shape[0]):
        s = order_x[a]
        for b in range(order_x.shape[0]):
            t = order_x[b]
            y0 = A[0] + s * (e10 + t * f0)
            y1 = A[1] + s * (e11 + t * f1)
            y2 = A[2] + s * (e12 + t * f2)
            d2 = y0 * y0 + y1 * y1 + y2 * y2
            if d2 == 0.0:
                continue  # a node on x itself: the integrand's weight there is zero measure
            d = math.sqrt(d2)
            u0 = y0 / d; u1 = y1 / d; u2 = y2 / d
            jac = abs(ln0 * u0 + ln1 * u1 + ln2 * u2) / d2
            total += order_w[a] * order_w[b] * s * jac * _lobe_integrand(
                model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, wc, u0, u1, u2)
    return total * twice_area


@njit(cache=True)
def _piece_cone(A, B, C, r0, r1, r2):
    """(angle from r to the piece's central direction, the piece's angular radius), radians: a
    bounding cone of the spherical triangle that the piece A, B, C (vectors from x) subtends."""
    la = math.sqrt(A[0] * A[0] + A[1] * A[1] + A[2] * A[2])
    lb = math.sqrt(B[0] * B[0] + B[1] * B[1] + B[2] * B[2])
    lc = math.sqrt(C[0] * C[0] + C[1] * C[1] + C[2] * C[2])
    if la == 0.0 or lb == 0.0 or lc == 0.0:
        return 0.0, math.pi
    m0 = A[0] / la + B[0] / lb + C[0] / lc
    m1 = A[1] / la + B[1] / lb + C[1] / lc
    m2 = A[2] / la + B[2] / lb + C[2] / lc
    lm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    if lm == 0.0:
        return 0.0, math.pi
    m0 /= lm; m1 /= lm; m2 /= lm
    radius = 0.0
    for k in range(3):
        if k == 0:
            c = (A[0] * m0 + A[1] * m1 + A[2] * m2) / la
        elif k == 1:
            c = (B[0] * m0 + B[1] * m1 + B[2] * m2) / lb
        else:
            c = (C[0] * m0 + C[1] * m1 + C[2] * m2) / lc
        radius = max(radius, math.acos(min(1.0, max(-1.0, c))))
    return math.acos(min(1.0, max(-1.0, r0 * m0 + r1 * m1 + r2 * m2))), radius


@njit(cache=True)
def quadrature_lobe(R, count, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, wc, stack, depth, tri):
    """∫ lobe(u) [· n·u] dω over polygon R[:count] by adaptive Gauss–Legendre on its fan triangles.

    Both lobes peak at u = r (the mirror of v) and fall off over an angle σ: max(0, r·u)^p ≈
    exp(−p θ²/2) gives σ = 1/√p for Phong, and h turning half as fast as u gives σ = 2/√p for
    Blinn-Phong. A piece within 3σ of the peak is split until it is no wider than σ/2 whatever
    its quadrature says — otherwise every node of a piece can miss a narrow highlight, agree with
    the others on nearly nothing, and the piece be accepted — and then needs orders 2 and 4 to
    agree — within the piece's share of the error budget, or within QUAD_TOL of its own value.
    Pieces away from the peak may stop at orders 1 and 2.

    ``stack`` (4·QUAD_MAX_DEPTH + 8, 3, 3), ``depth`` (same length, int) and ``tri`` (3, 3) are scratch.
    """
    A = tri[0]
    B = tri[1]
    C = tri[2]
    sigma = area_feature_width(model, p)
    # A first estimate of the whole integral sets an absolute error budget, shared out among the
    # pieces (a quarter per split), so that pieces which hardly contribute are not refined.
    estimate = 0.0
    for k in range(1, count - 1):
        for c in range(3):
            A[c] = R[0, c]
            B[c] = R[k, c]
            C[c] = R[k + 1, c]
        estimate += _triangle_rule(A, B, C, GL2_X, GL2_W, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                   r0, r1, r2, p, wc)
    # The whole lobe's integral, ∫ max(0, r·u)^p dω = 2π/(p+1) (four times that for Blinn-Phong,
    # whose lobe is twice as wide), floors the budget at 1e-9 of a full highlight's: a light that
    # catches only the far tail of a highlight is still integrated to 0.1% of its own value down to
    # there, but an exponentially small tail (1e-100) is not refined for nothing.
    lobe = area_integrand_scale(model, p)
    budget = QUAD_TOL * max(abs(estimate), QUAD_FLOOR * lobe)
    total = 0.0
    for k in range(1, count - 1):
        for c in range(3):
            stack[0, 0, c] = R[0, c]
            stack[0, 1, c] = R[k, c]
            stack[0, 2, c] = R[k + 1, c]
        depth[0] = 0
        top = 1
        while top > 0:
            top -= 1
            for c in range(3):
                A[c] = stack[top, 0, c]
                B[c] = stack[top, 1, c]
                C[c] = stack[top, 2, c]
            lev = depth[top]
            share = budget / ((count - 2) * 4.0 ** lev)
            off_peak, radius = _piece_cone(A, B, C, r0, r1, r2)
            near = off_peak - radius < 3.0 * sigma
            if near and radius > 0.5 * sigma and lev < QUAD_MAX_DEPTH:
                accept = False
                hi = 0.0
            else:
                if near:
                    lo = _triangle_rule(A, B, C, GL2_X, GL2_W, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                        r0, r1, r2, p, wc)
                    hi = _triangle_rule(A, B, C, GL4_X, GL4_W, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                        r0, r1, r2, p, wc)
                else:
                    # Orders 1, 2, then 4: small pieces (most of a finely tessellated light) stop early.
                    lo = _triangle_rule(A, B, C, GL1_X, GL1_W, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                        r0, r1, r2, p, wc)
                    hi = _triangle_rule(A, B, C, GL2_X, GL2_W, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                        r0, r1, r2, p, wc)
                    if abs(hi - lo) > share:
                        lo = hi
                        hi = _triangle_rule(A, B, C, GL4_X, GL4_W, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                            r0, r1, r2, p, wc)
                # The integrand is never negative, so pieces each within QUAD_TOL of their own value
                # add up to within QUAD_TOL of the whole: a piece may pass on either test.
                err = abs(hi - lo)
                accept = lev >= QUAD_MAX_DEPTH or err <= share or err <= QUAD_TOL * abs(hi)
            if accept:
                total += hi
                continue
            # Split at the edge midpoints into four.
            for q in range(4):
                for c in range(3):
                    ab = 0.5 * (A[c] + B[c]); bc = 0.5 * (B[c] + C[c]); ca = 0.5 * (C[c] + A[c])
                    if q == 0:
                        stack[top, 0, c] = A[c]; stack[top, 1, c] = ab; stack[top, 2, c] = ca
                    elif q == 1:
                        stack[top, 0, c] = ab; stack[top, 1, c] = B[c]; stack[top, 2, c] = bc
                    elif q == 2:
                        stack[top, 0, c] = ca; stack[top, 1, c] = bc; stack[top, 2, c] = C[c]
                    else:
                        stack[top, 0, c] = ab; stack[top, 1, c] = bc; stack[top, 2, c] = ca
                depth[top] = lev + 1
                top += 1
    return total


@njit(cache=True)
def light_polygon(rec, area_vertices, x0, x1, x2, out, sides):
    """The light's polygon as vectors from x into out; a disk becomes its equal-area regular polygon
    of ``sides`` sides."""
    if rec[A_SHAPE] == AREA_DISK:
        phi = 2.0 * math.pi / sides
        rr = rec[A_RADIUS] * math.sqrt(phi / math.sin(phi))
        for k in range(sides):
            ca = math.cos(k * phi)
            sa = math.sin(k * phi)
            for c in range(3):
                out[k, c] = rec[A_CENTER + c] + rr * (ca * rec[A_E1 + c] + sa * rec[A_E2 + c]) - (x0, x1, x2)[c]
        return sides
    start = int(rec[A_VERT_START])
    count = int(rec[A_VERT_COUNT])
    out[0, 0] = 0.0
    for k in range(count):
        out[k, 0] = area_vertices[start + k, 0] - x0
        out[k, 1] = area_vertices[start + k, 1] - x1
        out[k, 2] = area_vertices[start + k, 2] - x2
    return count


@njit(cache=True)
def disk_projected_solid_angle(rec, x0, x1, x2, n0, n1, n2):
    """I₁ for a disk: the contour form of Lambert's formula on the part above x's horizon."""
    r = rec[A_RADIUS]
    h = (rec[A_CENTER] - x0) * n0 + (rec[A_CENTER + 1] - x1) * n1 + (rec[A_CENTER + 2] - x2) * n2
    A = r * (rec[A_E1] * n0 + rec[A_E1 + 1] * n1 + rec[A_E1 + 2] * n2)
    B = r * (rec[A_E2] * n0 + rec[A_E2 + 1] * n1 + rec[A_E2 + 2] * n2)
    rho = math.sqrt(A * A + B * B)
    # Height above the horizon along the rim: h + ρ·cos(θ − φ0).
    if h <= -rho:
        return 0.0
    if h >= rho:
        lo = 0.0
        span = 2.0 * math.pi
        full = True
    else:
        phi0 = math.atan2(B, A)
        alpha = math.acos(-h / rho)
        lo = phi0 - alpha
        span = 2.0 * alpha
        full = False
    total = 0.0
    for k in range(GL64_X.shape[0]):
        th = lo + span * GL64_X[k]
        ct = math.cos(th)
        st = math.sin(th)
        p0 = rec[A_CENTER] + r * (ct * rec[A_E1] + st * rec[A_E2]) - x0
        p1 = rec[A_CENTER + 1] + r * (ct * rec[A_E1 + 1] + st * rec[A_E2 + 1]) - x1
        p2 = rec[A_CENTER + 2] + r * (ct * rec[A_E1 + 2] + st * rec[A_E2 + 2]) - x2
        t0 = r * (-st * rec[A_E1] + ct * rec[A_E2])
        t1 = r * (-st * rec[A_E1 + 1] + ct * rec[A_E2 + 1])
        t2 = r * (-st * rec[A_E1 + 2] + ct * rec[A_E2 + 2])
        cr0 = p1 * t2 - p2 * t1
        cr1 = p2 * t0 - p0 * t2
        cr2 = p0 * t1 - p1 * t0
        total += GL64_W[k] * span * (n0 * cr0 + n1 * cr1 + n2 * cr2) / (p0 * p0 + p1 * p1 + p2 * p2)
    if not full:
        # The chord in the horizon plane, from the arc's end back to its start.
        R = np.empty((2, 3))
        for e in range(2):
            th = lo + span if e == 0 else lo
            ct = math.cos(th)
            st = math.sin(th)
            for c in range(3):
                R[e, c] = rec[A_CENTER + c] + r * (ct * rec[A_E1 + c] + st * rec[A_E2 + c]) - (x0, x1, x2)[c]
        a0, a1, a2, s0, s1, s2, theta, c0, c1, c2, sn = _edge_frame(R, 0, 1)
        if sn > 0.0:
            total += theta * (n0 * c0 + n1 * c1 + n2 * c2)
    return 0.5 * abs(total)


@njit(cache=True)
def emits_toward(rec, x0, x1, x2):
    """True where x lies on a side of the light's plane that it emits toward (never in the plane:
    the light is edge-on there and sends nothing)."""
    side = ((x0 - rec[A_CENTER]) * rec[A_NORMAL] + (x1 - rec[A_CENTER + 1]) * rec[A_NORMAL + 1]
            + (x2 - rec[A_CENTER + 2]) * rec[A_NORMAL + 2])
    if rec[A_TWO_SIDED] != 0.0:
        return side != 0.0
    return side > 0.0


Scratch = namedtuple("Scratch", "buf buf2 buf3 moments stack depth tri")


@njit(cache=True)
def make_scratch(p_max, max_vertices):
    """Per-thread work arrays for area_light_integrals (p_max: the largest integer exponent;
    max_vertices: the most vertices of any polygon light). Each clip adds at most one vertex."""
    n = max(DISK_POLYGON, max_vertices) + 8
    return Scratch(np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((6, p_max + 4)),
                   np.empty((4 * QUAD_MAX_DEPTH + 8, 3, 3)), np.empty(4 * QUAD_MAX_DEPTH + 8, dtype=np.int64),
                   np.empty((3, 3)))


@njit(cache=True)
def polygon_parts(R, count, ln0, ln1, ln2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized, buf2, buf3, sc):
    """(I₁, X, S) of one planar emitting polygon R[:count] (vectors from x, light normal ln): I₁ and S
    as ``area_light_terms``, X the quadrature of the model's diffuse integrand beyond Lambert's
    (0 where ``dispatch.area_diffuse_method`` needs none)."""
    m = clip_polygon(R, count, n0, n1, n2, buf2)
    if m < 3:
        return 0.0, 0.0, 0.0
    projected = projected_solid_angle(buf2, m, n0, n1, n2)
    ndv = n0 * v0 + n1 * v1 + n2 * v2
    r0 = 2.0 * ndv * n0 - v0
    r1 = 2.0 * ndv * n1 - v1
    r2 = 2.0 * ndv * n2 - v2
    extra = 0.0
    if area_diffuse_method(model, c0, c1) == AREA_QUADRATURE:
        extra = quadrature_lobe(buf2, m, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, True,
                                sc.stack, sc.depth, sc.tri)
    method = area_specular_method(model, p)
    if method == AREA_NONE:
        return projected, extra, 0.0
    if area_lobe_about_mirror(model):
        # max(0, v·r_l)^p = max(0, r_v·u)^p with r_v the mirror of v: clip where r_v·u < 0.
        m2 = clip_polygon(buf2, m, r0, r1, r2, buf3)
        if m2 < 3:
            return projected, extra, 0.0
        if method == AREA_EXACT:
            I, J = arvo_moments(buf3, m2, r0, r1, r2, n0, n1, n2, int(p), normalized, sc.moments)
            return projected, extra, (J if normalized else I)
        return projected, extra, quadrature_lobe(buf3, m2, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2,
                                                   r0, r1, r2, p, normalized, sc.stack, sc.depth, sc.tri)
    return projected, extra, quadrature_lobe(buf2, m, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2, r0, r1, r2,
                                             p, normalized, sc.stack, sc.depth, sc.tri)


@njit(cache=True)
def polygon_terms(R, count, ln0, ln1, ln2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized, buf2, buf3, sc):
    """(I₁, D, S) of one planar emitting polygon: see ``area_light_terms``."""
    d, x, s = polygon_parts(R, count, ln0, ln1, ln2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized,
                            buf2, buf3, sc)
    return d, area_diffuse(model, d, x, c0, c1), s


@njit(cache=True)
def area_light_terms(rec, area_vertices, area_tris, x0, x1, x2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized,
                     sc):
    """(I₁, D, S) for one area light at x, unshadowed, in steradians: the projected solid angle above
    the horizon, the diffuse integral ∫ (diffuse factor)·max(0, n·u) dω (I₁ itself for Lambert's
    law; ``dispatch.area_diffuse``) and the specular integral (classic: ∫ lobe dω; normalized:
    ∫ lobe·(n·u) dω). ``c0, c1`` are the material record's model constants.

    ``sc`` is a :func:`make_scratch` tuple (one per thread). An emitting mesh sums its triangles,
    each one-sided by its own normal unless the light is two-sided. A disk's I₁ is exact; its other
    integrals are taken over its equal-area polygon.
    """
    buf = sc.buf
    buf2 = sc.buf2
    buf3 = sc.buf3
    if rec[A_SHAPE] == AREA_MESH:
        d_sum = 0.0
        f_sum = 0.0
        s_sum = 0.0
        start = int(rec[A_TRI_START])
        for t in range(start, start + int(rec[A_TRI_COUNT])):
            m0, m1, m2 = triangle_normal(area_tris, t)
            side = (x0 - area_tris[t, 0, 0]) * m0 + (x1 - area_tris[t, 0, 1]) * m1 + (x2 - area_tris[t, 0, 2]) * m2
            if side == 0.0 or (side < 0.0 and rec[A_TWO_SIDED] == 0.0):
                continue
            for k in range(3):
                buf[k, 0] = area_tris[t, k, 0] - x0
                buf[k, 1] = area_tris[t, k, 1] - x1
                buf[k, 2] = area_tris[t, k, 2] - x2
            d, f, s = polygon_terms(buf, 3, m0, m1, m2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized,
                                    buf2, buf3, sc)
            d_sum += d
            f_sum += f
            s_sum += s
        return d_sum, f_sum, s_sum
    if not emits_toward(rec, x0, x1, x2):
        return 0.0, 0.0, 0.0
    sides = DISK_POLYGON if area_lobe_about_mirror(model) else DISK_POLYGON_QUAD
    count = light_polygon(rec, area_vertices, x0, x1, x2, buf, sides)
    ln0 = rec[A_NORMAL]; ln1 = rec[A_NORMAL + 1]; ln2 = rec[A_NORMAL + 2]
    if rec[A_SHAPE] == AREA_DISK:
        m = clip_polygon(buf, count, n0, n1, n2, buf2)
        if m < 3:
            return 0.0, 0.0, 0.0
        exact = disk_projected_solid_angle(rec, x0, x1, x2, n0, n1, n2)
        d, x, s = polygon_parts(buf, count, ln0, ln1, ln2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized,
                                buf2, buf3, sc)
        return exact, area_diffuse(model, exact, x, c0, c1), s
    return polygon_terms(buf, count, ln0, ln1, ln2, n0, n1, n2, v0, v1, v2, model, p, c0, c1, normalized,
                         buf2, buf3, sc)


@njit(cache=True)
def area_light_integrals(rec, area_vertices, area_tris, x0, x1, x2, n0, n1, n2, v0, v1, v2, model, p, normalized,
                         sc):
    """(I₁, S) for one area light at x: the projected solid angle above the horizon and the specular
    integral (classic: ∫ lobe dω; normalized: ∫ lobe·(n·u) dω), both unshadowed, in steradians
    (``area_light_terms`` without the diffuse integral)."""
    d, f, s = area_light_terms(rec, area_vertices, area_tris, x0, x1, x2, n0, n1, n2, v0, v1, v2, model, p, 1.0, 0.0,
                               normalized, sc)
    return d, s
