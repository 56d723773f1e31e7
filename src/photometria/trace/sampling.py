"""Sampling warps and BRDF importance sampling for the path tracer, each with its pdf.

All pdfs are per steradian (solid angle) unless they say per m². Directions are unit 3-vectors
passed as three floats (numba kernels never build small arrays in the inner loop).

* ``cosine_hemisphere``: pdf cos θ/π (Malley's method over Shirley & Chiu's concentric disk).
* ``phong_lobe_dir``: l about the mirror direction r with pdf (p+1)/(2π)·cos^p α (Lafortune &
  Willems 1994), α the angle between l and r.
* ``blinn_half_dir``: the halfway vector h about n with pdf_h (p+1)/(2π)·cos^p θ_h; the reflected
  l = 2(v·h)h − v then has pdf_l = pdf_h/(4 v·h) (the Jacobian of the reflection).
* ``sample_brdf`` / ``brdf_pdf``: the normalized BRDFs (docs/models/normalized.md) as a one-sample mixture: the
  diffuse lobe with probability ∝ luminance(kd), the specular lobe ∝ luminance(ks); the pdf of a
  direction is the mixture's (both lobes' pdfs weighted), which is what the estimator and the MIS
  weights use (Veach 1995, the one-sample model).
"""

from __future__ import annotations

import math

from numba import njit

from ..shading.area import concentric_disk
from ..shading.models import brdf_normalized
from ..shading.records import M_KD, M_KS, M_MODEL, M_P, MODEL_BLINN_PHONG, MODEL_LAMBERT, MODEL_PHONG

INV_PI = 1.0 / math.pi
INV_2PI = 0.5 / math.pi


@njit(cache=True, inline="always")
def luminance(r, g, b):
    """Rec. 709 luminance weights of a linear RGB triple."""
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


@njit(cache=True, inline="always")
def orthonormal_basis(n0, n1, n2):
    """Two unit tangents (t, b) with t × b = n for a unit n (Duff et al. 2017, branch on the sign of n_z)."""
    sign = 1.0 if n2 >= 0.0 else -1.0
    a = -1.0 / (sign + n2)
    b = n0 * n1 * a
    return (1.0 + sign * n0 * n0 * a, sign * b, -sign * n0,
            b, sign + n1 * n1 * a, -n1)


@njit(cache=True, inline="always")
def to_world(n0, n1, n2, x, y, z):
    """The local direction (x, y, z) with z along n, in world coordinates."""
    t0, t1, t2, b0, b1, b2 = orthonormal_basis(n0, n1, n2)
    return (x * t0 + y * b0 + z * n0, x * t1 + y * b1 + z * n1, x * t2 + y * b2 + z * n2)


@njit(cache=True, inline="always")
def cosine_hemisphere(u1, u2):
    """A local direction (x, y, z), z ≥ 0, with pdf z/π per sr: a uniform disk point lifted to the hemisphere."""
    x, y = concentric_disk(u1, u2)
    z = math.sqrt(max(0.0, 1.0 - x * x - y * y))
    return x, y, z


@njit(cache=True, inline="always")
def cosine_power_dir(p, u1, u2):
    """A local direction with pdf (p+1)/(2π)·cos^p θ per sr about +z: cos θ = u1^(1/(p+1)), φ = 2π·u2."""
    c = u1 ** (1.0 / (p + 1.0))
    s = math.sqrt(max(0.0, 1.0 - c * c))
    phi = 2.0 * math.pi * u2
    return s * math.cos(phi), s * math.sin(phi), c


@njit(cache=True, inline="always")
def cosine_power_pdf(c, p):
    """(p+1)/(2π)·max(0, c)^p: the pdf of ``cosine_power_dir`` at cos θ = c, per sr."""
    if c <= 0.0:
        return 0.0
    return (p + 1.0) * INV_2PI * c ** p


@njit(cache=True, inline="always")
def mirror(n0, n1, n2, v0, v1, v2):
    """r = 2(n·v)n − v, the mirror direction of v about n."""
    d2 = 2.0 * (n0 * v0 + n1 * v1 + n2 * v2)
    return d2 * n0 - v0, d2 * n1 - v1, d2 * n2 - v2


@njit(cache=True, inline="always")
def phong_lobe_dir(r0, r1, r2, p, u1, u2):
    """l about the unit mirror direction r with pdf (p+1)/(2π)·cos^p α (α = angle(l, r))."""
    x, y, z = cosine_power_dir(p, u1, u2)
    return to_world(r0, r1, r2, x, y, z)


@njit(cache=True, inline="always")
def blinn_half_dir(n0, n1, n2, p, u1, u2):
    """The halfway vector h about n with pdf_h (p+1)/(2π)·cos^p θ_h per sr."""
    x, y, z = cosine_power_dir(p, u1, u2)
    return to_world(n0, n1, n2, x, y, z)


@njit(cache=True, inline="always")
def lobe_probability(model, kd0, kd1, kd2, ks0, ks1, ks2):
    """The probability ps of sampling the specular lobe: luminance(ks)/(luminance(kd) + luminance(ks)).

    0 for Lambert; −1 for a black material (nothing to sample).
    """
    wd = luminance(kd0, kd1, kd2)
    if model == MODEL_LAMBERT:
        return 0.0 if wd > 0.0 else -1.0
    ws = luminance(ks0, ks1, ks2)
    if wd + ws <= 0.0:
        return -1.0
    return ws / (wd + ws)


@njit(cache=True)
def mixture_pdf(model, ps, p, n0, n1, n2, v0, v1, v2, l0, l1, l2):
    """The pdf (per sr) of direction l under the lobe mixture: (1 − ps)·cos θ/π + ps·specular pdf.

    Phong: (p+1)/(2π)·max(0, l·r)^p with r the mirror direction of v; Blinn-Phong:
    (p+1)/(2π)·max(0, n·h)^p/(4 v·h) with h = (v + l)/|v + l|.
    """
    if ps < 0.0:
        return 0.0
    cos_l = n0 * l0 + n1 * l1 + n2 * l2
    pdf = 0.0
    if ps < 1.0 and cos_l > 0.0:
        pdf = (1.0 - ps) * cos_l * INV_PI
    if ps > 0.0:
        if model == MODEL_PHONG:
            r0, r1, r2 = mirror(n0, n1, n2, v0, v1, v2)
            pdf += ps * cosine_power_pdf(r0 * l0 + r1 * l1 + r2 * l2, p)
        elif model == MODEL_BLINN_PHONG:
            h0 = v0 + l0
            h1 = v1 + l1
            h2 = v2 + l2
            hl = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
            if hl > 1e-12:
                h0 /= hl
                h1 /= hl
                h2 /= hl
                vh = v0 * h0 + v1 * h1 + v2 * h2
                if vh > 0.0:
                    pdf += ps * cosine_power_pdf(n0 * h0 + n1 * h1 + n2 * h2, p) / (4.0 * vh)
    return pdf


@njit(cache=True)
def sample_mixture(model, ps, p, n0, n1, n2, v0, v1, v2, u_lobe, u1, u2):
    """Sample l from the lobe mixture: returns (l0, l1, l2, pdf, ok) with pdf = ``mixture_pdf``.

    u_lobe < ps picks the specular lobe. ok is False where the sample fails: a Blinn-Phong half
    vector facing away from v (v·h ≤ 0, which reflects nothing), or a black material.
    Directions below the shading horizon are returned; the caller's max(0, n·l) zeroes them.
    """
    if ps < 0.0:
        return 0.0, 0.0, 1.0, 0.0, False
    if u_lobe >= ps:
        x, y, z = cosine_hemisphere(u1, u2)
        l0, l1, l2 = to_world(n0, n1, n2, x, y, z)
    elif model == MODEL_PHONG:
        r0, r1, r2 = mirror(n0, n1, n2, v0, v1, v2)
        l0, l1, l2 = phong_lobe_dir(r0, r1, r2, p, u1, u2)
    else:
        h0, h1, h2 = blinn_half_dir(n0, n1, n2, p, u1, u2)
        vh = v0 * h0 + v1 * h1 + v2 * h2
        if vh <= 0.0:
            return 0.0, 0.0, 1.0, 0.0, False
        l0 = 2.0 * vh * h0 - v0
        l1 = 2.0 * vh * h1 - v1
        l2 = 2.0 * vh * h2 - v2
    ln = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
    l0 /= ln
    l1 /= ln
    l2 /= ln
    pdf = mixture_pdf(model, ps, p, n0, n1, n2, v0, v1, v2, l0, l1, l2)
    return l0, l1, l2, pdf, pdf > 0.0


@njit(cache=True, inline="always")
def specular_probability(mat):
    """``lobe_probability`` of a material record."""
    return lobe_probability(int(mat[M_MODEL]), mat[M_KD], mat[M_KD + 1], mat[M_KD + 2],
                            mat[M_KS], mat[M_KS + 1], mat[M_KS + 2])


@njit(cache=True)
def brdf_pdf(mat, n0, n1, n2, v0, v1, v2, l0, l1, l2):
    """The pdf (per sr) with which ``sample_brdf`` returns the unit direction l at a point of shading normal n, view v."""
    return mixture_pdf(int(mat[M_MODEL]), specular_probability(mat), mat[M_P], n0, n1, n2, v0, v1, v2, l0, l1, l2)


@njit(cache=True)
def sample_brdf(mat, n0, n1, n2, v0, v1, v2, u_lobe, u1, u2):
    """Sample a direction l for the normalized BRDF of ``mat`` (docs/models/normalized.md) at shading normal n, view v.

    Returns (l0, l1, l2, pdf, ok): the diffuse lobe with probability ∝ luminance(kd), the
    specular lobe ∝ luminance(ks); pdf is the mixture's (``brdf_pdf``), as the one-sample MIS
    model needs. ok is False where the sample fails.
    """
    return sample_mixture(int(mat[M_MODEL]), specular_probability(mat), mat[M_P], n0, n1, n2, v0, v1, v2,
                          u_lobe, u1, u2)


@njit(cache=True, inline="always")
def power_heuristic(pdf_a, pdf_b):
    """Veach's power heuristic (β = 2) weight of strategy a against b, one sample each."""
    a = pdf_a * pdf_a
    b = pdf_b * pdf_b
    if a + b <= 0.0:
        return 0.0
    return a / (a + b)


__all__ = ["luminance", "orthonormal_basis", "to_world", "cosine_hemisphere", "cosine_power_dir",
           "cosine_power_pdf", "mirror", "phong_lobe_dir", "blinn_half_dir", "lobe_probability", "mixture_pdf", "sample_mixture",
           "specular_probability",
           "brdf_pdf", "sample_brdf", "power_heuristic", "brdf_normalized"]
