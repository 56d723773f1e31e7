"""Blinn's model (Blinn 1977; docs/models/blinn-phong.md, docs/models/normalized.md).

Specular lobe max(0, n·h)^p with the halfway vector h = (v + l)/|v + l| (a zero sum gives no
specular). Classic: ks·lobe/π per unit illuminance; normalized: ks·(p+2)(p+4)/(8π(2^(−p/2)+p))
·lobe per sr, the exact normalization. Importance sampling: h about n with pdf (p+1)/(2π)·cos^p θ_h,
reflected into l = 2(v·h)h − v with pdf_h/(4 v·h). An area light's specular integral goes through
the shared adaptive quadrature.
"""

from __future__ import annotations

import math

from numba import njit

from ...sampling.warps import cosine_power_dir, cosine_power_pdf, to_world
from ._lobes import positive_power


def pack(material) -> tuple:
    return 0.0, 0.0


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
def normalization(p):
    """(p+2)(p+4)/(8π(2^(−p/2)+p)): the exact factor that makes ks·factor·lobe conserve energy."""
    return (p + 2.0) * (p + 4.0) / (8.0 * math.pi * (2.0 ** (-0.5 * p) + p))


@njit(cache=True, nogil=True, inline="always")
def sample_lobe(n0, n1, n2, v0, v1, v2, p, u1, u2):
    """h about n with pdf_h (p+1)/(2π)·cos^p θ_h, reflected: l = 2(v·h)h − v; (l, ok), ok False
    where h faces away from v (v·h ≤ 0 reflects nothing)."""
    h0, h1, h2 = blinn_half_dir(n0, n1, n2, p, u1, u2)
    vh = v0 * h0 + v1 * h1 + v2 * h2
    if vh <= 0.0:
        return 0.0, 0.0, 1.0, False
    return 2.0 * vh * h0 - v0, 2.0 * vh * h1 - v1, 2.0 * vh * h2 - v2, True


@njit(cache=True, nogil=True, inline="always")
def blinn_half_dir(n0, n1, n2, p, u1, u2):
    """The halfway vector h about n with pdf_h (p+1)/(2π)·cos^p θ_h per sr."""
    x, y, z = cosine_power_dir(p, u1, u2)
    return to_world(n0, n1, n2, x, y, z)


@njit(cache=True, nogil=True, inline="always")
def lobe_pdf(n0, n1, n2, v0, v1, v2, l0, l1, l2, p):
    """The pdf (per sr) of ``sample_lobe`` at l: pdf_h/(4 v·h), h = (v + l)/|v + l|."""
    h0 = v0 + l0
    h1 = v1 + l1
    h2 = v2 + l2
    hl = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
    if hl <= 1e-12:
        return 0.0
    h0 /= hl
    h1 /= hl
    h2 /= hl
    vh = v0 * h0 + v1 * h1 + v2 * h2
    if vh <= 0.0:
        return 0.0
    return cosine_power_pdf(n0 * h0 + n1 * h1 + n2 * h2, p) / (4.0 * vh)


@njit(cache=True, nogil=True, inline="always")
def area_lobe(n0, n1, n2, v0, v1, v2, r0, r1, r2, p, u0, u1, u2):
    """The lobe toward the unit direction u of a light: the quadrature's integrand."""
    return blinn_phong_lobe(n0, n1, n2, u0, u1, u2, v0, v1, v2, p)


@njit(cache=True, nogil=True, inline="always")
def lobe_width(p):
    """The angle (rad) over which the lobe falls off about the mirror direction: h turns half as
    fast as l, so twice Phong's 1/√p."""
    return 2.0 / math.sqrt(max(p, 1.0))


@njit(cache=True, nogil=True, inline="always")
def lobe_integral(p):
    """A bound on ∫ lobe dω: four times Phong's 2π/(p+1) (the lobe is twice as wide)."""
    return 4.0 * 2.0 * math.pi / (p + 1.0)
