"""Reflection models (docs/models/lambert.md, phong.md, blinn-phong.md, normalized.md), classic and normalized, one small function each.

The specular lobes are Phong's max(0, v·r)^p with r = 2(n·l)n − l (Phong 1975) and Blinn's
max(0, n·h)^p with h = (v + l)/|v + l| (Blinn 1977). The normalized forms divide by the lobes'
integrals so the BRDFs conserve energy and are reciprocal: Phong as Lafortune & Willems (1994),
(p+2)/(2π); Blinn-Phong with the exact factor (p+2)(p+4)/(8π(2^(−p/2)+p)).
"""

from __future__ import annotations

import math

from numba import njit

from .records import M_KD, M_KS, M_MODEL, M_P, MODEL_BLINN_PHONG, MODEL_PHONG

INV_PI = 1.0 / math.pi


@njit(cache=True, nogil=True, inline="always")
def positive_power(x, p):
    """max(0, x)^p, which is 0 wherever x ≤ 0 — p = 0 included (docs/models/lambert.md).

    A whole p up to 4096 is raised by repeated squaring (a few multiplications, within a few
    ulps of pow); any other p goes through pow.
    """
    if x <= 0.0:
        return 0.0
    if p >= 0.0 and p <= 4096.0:
        k = int(p)
        if k == p:
            r = 1.0
            b = x
            while k > 0:
                if k & 1:
                    r *= b
                b *= b
                k >>= 1
            return r
    return x ** p


@njit(cache=True, nogil=True, inline="always")
def phong_base(n0, n1, n2, l0, l1, l2, v0, v1, v2):
    """v·r with the reflection vector r = −l + 2(n·l)n."""
    ndl2 = 2.0 * (n0 * l0 + n1 * l1 + n2 * l2)
    r0 = ndl2 * n0 - l0
    r1 = ndl2 * n1 - l1
    r2 = ndl2 * n2 - l2
    return v0 * r0 + v1 * r1 + v2 * r2


@njit(cache=True, nogil=True, inline="always")
def phong_lobe(n0, n1, n2, l0, l1, l2, v0, v1, v2, p):
    """max(0, v·r)^p with the reflection vector r = −l + 2(n·l)n."""
    return positive_power(phong_base(n0, n1, n2, l0, l1, l2, v0, v1, v2), p)


@njit(cache=True, nogil=True, inline="always")
def blinn_phong_base(n0, n1, n2, l0, l1, l2, v0, v1, v2):
    """n·h with the halfway vector h = (v + l)/|v + l|; 0 where the sum vanishes (no specular)."""
    h0 = v0 + l0
    h1 = v1 + l1
    h2 = v2 + l2
    hl = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
    if hl < 1e-12:
        return 0.0
    return (n0 * h0 + n1 * h1 + n2 * h2) / hl


@njit(cache=True, nogil=True, inline="always")
def blinn_phong_lobe(n0, n1, n2, l0, l1, l2, v0, v1, v2, p):
    """max(0, n·h)^p with the halfway vector h = (v + l)/|v + l|; a zero sum gives no specular."""
    return positive_power(blinn_phong_base(n0, n1, n2, l0, l1, l2, v0, v1, v2), p)


@njit(cache=True, nogil=True, inline="always")
def specular_lobe(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p):
    if model == MODEL_PHONG:
        return phong_lobe(n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
    if model == MODEL_BLINN_PHONG:
        return blinn_phong_lobe(n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def specular_normalization(model, p):
    """The factor that makes ks·factor·lobe an energy-conserving BRDF (per steradian)."""
    if model == MODEL_PHONG:
        return (p + 2.0) / (2.0 * math.pi)
    if model == MODEL_BLINN_PHONG:
        return (p + 2.0) * (p + 4.0) / (8.0 * math.pi * (2.0 ** (-0.5 * p) + p))
    return 0.0


@njit(cache=True)
def brdf_normalized_terms(model, kd0, kd1, kd2, ks0, ks1, ks2, p, spec_norm, n0, n1, n2, l0, l1, l2, v0, v1, v2):
    """``brdf_normalized`` from the material's numbers (no record): f = kd/π + ks·spec_norm·lobe per sr.

    ``spec_norm`` is ``specular_normalization(model, p)``, computed once per shading point by
    the caller. Returns (f_r, f_g, f_b); 0 where n·l ≤ 0.
    """
    if n0 * l0 + n1 * l1 + n2 * l2 <= 0.0:
        return 0.0, 0.0, 0.0
    a, s = normalized_weights(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p, spec_norm)
    return kd0 * a + ks0 * s, kd1 * a + ks1 * s, kd2 * a + ks2 * s


@njit(cache=True, nogil=True, inline="always")
def normalized_weights(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p, spec_norm):
    """(a, b) with the normalized BRDF f = kd·a + ks·b per sr (docs/models/normalized.md): a = 1/π, b = spec_norm·lobe.

    The one place the normalized BRDF is written; the raster renderer's shade_point and the path
    tracer both use it. Assumes n·l > 0 (the callers check).
    """
    b = 0.0
    if model == MODEL_PHONG or model == MODEL_BLINN_PHONG:
        b = spec_norm * specular_lobe(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
    return INV_PI, b


@njit(cache=True)
def brdf_normalized(mat, n0, n1, n2, l0, l1, l2, v0, v1, v2):
    """The normalized BRDF f(l, v) of docs/models/normalized.md (per steradian) for a material record, as (f_r, f_g, f_b).

    f = kd/π + ks·specular_normalization·lobe, the lobe Phong's max(0, v·r)^p or Blinn's
    max(0, n·h)^p (none for Lambert). n, l, v are unit vectors; where n·l ≤ 0 the light
    contributes nothing and f is returned as 0 (specular included).
    """
    model = int(mat[M_MODEL])
    p = mat[M_P]
    return brdf_normalized_terms(model, mat[M_KD], mat[M_KD + 1], mat[M_KD + 2], mat[M_KS], mat[M_KS + 1],
                                 mat[M_KS + 2], p, specular_normalization(model, p), n0, n1, n2, l0, l1, l2,
                                 v0, v1, v2)
