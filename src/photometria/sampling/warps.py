"""Sampling warps: the unit square [0, 1)² onto the disk, the hemisphere and cosine-power lobes, each with its pdf.

All pdfs are per steradian (solid angle). Directions are unit 3-vectors passed as three floats
(numba kernels never build small arrays in the inner loop).

* ``concentric_disk``: area-preserving square → disk (Shirley & Chiu 1997).
* ``cosine_hemisphere``: pdf cos θ/π (Malley's method over the concentric disk).
* ``cosine_power_dir``: pdf (p+1)/(2π)·cos^p θ about +z.
* ``orthonormal_basis`` / ``to_world``: a local frame about a unit normal (Duff et al. 2017).
* ``power_heuristic``: Veach's (1995) weight for combining two strategies.
"""

from __future__ import annotations

import math

from numba import njit

INV_PI = 1.0 / math.pi
INV_2PI = 0.5 / math.pi


@njit(cache=True, nogil=True, inline="always")
def concentric_disk(u1, u2):
    """Shirley & Chiu (1997): the unit square onto the unit disk, preserving area and strata."""
    a = 2.0 * u1 - 1.0
    b = 2.0 * u2 - 1.0
    if a == 0.0 and b == 0.0:
        return 0.0, 0.0
    if abs(a) > abs(b):
        r = a
        phi = (math.pi / 4.0) * (b / a)
    else:
        r = b
        phi = math.pi / 2.0 - (math.pi / 4.0) * (a / b)
    return r * math.cos(phi), r * math.sin(phi)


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
def power_heuristic(pdf_a, pdf_b):
    """Veach's power heuristic (β = 2) weight of strategy a against b, one sample each."""
    a = pdf_a * pdf_a
    b = pdf_b * pdf_b
    if a + b <= 0.0:
        return 0.0
    return a / (a + b)
