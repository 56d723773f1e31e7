"""Phong's model (Phong 1975; docs/models/phong.md, docs/models/normalized.md).

Specular lobe max(0, v·r)^p with r = 2(n·l)n − l. Classic: ks·lobe/π per unit illuminance;
normalized: ks·(p+2)/(2π)·lobe per sr (Lafortune & Willems 1994), the lobe's normalization.
Importance sampling: l about the mirror direction of v with pdf (p+1)/(2π)·cos^p α. An area
light's specular integral is exact for a whole p (Arvo's irradiance tensors, in ``area_exact``);
any other p goes through the shared adaptive quadrature.
"""

from __future__ import annotations

import math

from numba import njit

from ...sampling.warps import cosine_power_dir, cosine_power_pdf, mirror, to_world
from ._lobes import positive_power


def pack(material) -> tuple:
    return 0.0, 0.0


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
def normalization(p):
    """(p+2)/(2π): ks times it times the lobe is an energy-conserving BRDF (per sr)."""
    return (p + 2.0) / (2.0 * math.pi)


@njit(cache=True, nogil=True, inline="always")
def sample_lobe(n0, n1, n2, v0, v1, v2, p, u1, u2):
    """l about the mirror direction r of v, pdf (p+1)/(2π)·cos^p α (α = angle(l, r)); (l, ok)."""
    r0, r1, r2 = mirror(n0, n1, n2, v0, v1, v2)
    l0, l1, l2 = phong_lobe_dir(r0, r1, r2, p, u1, u2)
    return l0, l1, l2, True


@njit(cache=True, nogil=True, inline="always")
def phong_lobe_dir(r0, r1, r2, p, u1, u2):
    """l about the unit mirror direction r with pdf (p+1)/(2π)·cos^p α (α = angle(l, r))."""
    x, y, z = cosine_power_dir(p, u1, u2)
    return to_world(r0, r1, r2, x, y, z)


@njit(cache=True, nogil=True, inline="always")
def lobe_pdf(n0, n1, n2, v0, v1, v2, l0, l1, l2, p):
    """The pdf (per sr) of ``sample_lobe`` at l."""
    r0, r1, r2 = mirror(n0, n1, n2, v0, v1, v2)
    return cosine_power_pdf(r0 * l0 + r1 * l1 + r2 * l2, p)


@njit(cache=True, nogil=True, inline="always")
def area_lobe(n0, n1, n2, v0, v1, v2, r0, r1, r2, p, u0, u1, u2):
    """The lobe toward the unit direction u of a light, written about the mirror r of v
    (max(0, v·r_u)^p = max(0, r·u)^p): the quadrature's integrand."""
    return positive_power(r0 * u0 + r1 * u1 + r2 * u2, p)


@njit(cache=True, nogil=True, inline="always")
def lobe_width(p):
    """The angle (rad) over which the lobe falls off: max(0, r·u)^p ≈ exp(−p θ²/2) gives 1/√p."""
    return 1.0 / math.sqrt(max(p, 1.0))


@njit(cache=True, nogil=True, inline="always")
def lobe_integral(p):
    """∫ max(0, r·u)^p dω over the sphere, 2π/(p+1)."""
    return 2.0 * math.pi / (p + 1.0)
