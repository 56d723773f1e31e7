"""Oren & Nayar's rough diffuse reflector (Oren & Nayar 1994, the qualitative model; docs/models/oren-nayar.md).

A surface of V-shaped facets whose slopes have the standard deviation σ (``roughness``, degrees)
scatters back toward the light more than Lambert's law allows, which is why the full Moon looks
flat rather than shaded like a ball. Per steradian

    f(l, v) = kd/π · (A + B·max(0, cos(φ_v − φ_l))·sin α·tan β),
    A = 1 − 0.5σ²/(σ² + 0.33),  B = 0.45σ²/(σ² + 0.09)   (σ in radians),

α = max(θ_l, θ_v), β = min(θ_l, θ_v), θ the angles from n, and cos(φ_v − φ_l) the cosine between l
and v projected onto the tangent plane (0 where either is along n). σ = 0 gives A = 1, B = 0:
Lambert exactly. There is no specular term, and classic and normalized reflection are the same
BRDF. Importance sampling is the cosine-weighted hemisphere (the shared diffuse lobe); an area
light's integral is A times Lambert's polygon formula (exact) plus B times the shared adaptive
quadrature of the rest.
"""

from __future__ import annotations

import math

from numba import njit


def coefficients(roughness_deg: float) -> tuple:
    """(A, B) of the model for the slope deviation σ in degrees."""
    s2 = math.radians(roughness_deg) ** 2
    return 1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09)


def pack(material) -> tuple:
    """The record constants (M_PARAM): A and B, computed once per material."""
    return coefficients(material.roughness)


@njit(cache=True, nogil=True, inline="always")
def diffuse_factor(n0, n1, n2, l0, l1, l2, v0, v1, v2, a, b):
    """A + B·max(0, cos(φ_v − φ_l))·sin α·tan β: f divided by kd/π. Assumes n·l > 0; a v below
    the tangent plane (a shading normal's artefact) counts as grazing (θ_v = 90°)."""
    if b == 0.0:
        return a
    return a + b * extra_factor(n0, n1, n2, l0, l1, l2, v0, v1, v2)


@njit(cache=True, nogil=True, inline="always")
def extra_factor(n0, n1, n2, l0, l1, l2, v0, v1, v2):
    """max(0, cos(φ_v − φ_l))·sin α·tan β, the factor B multiplies (0 where n·l ≤ 0)."""
    cl = n0 * l0 + n1 * l1 + n2 * l2
    if cl <= 0.0:
        return 0.0
    cl = min(cl, 1.0)
    cn = min(max(n0 * v0 + n1 * v1 + n2 * v2, -1.0), 1.0)
    sl = math.sqrt(1.0 - cl * cl)
    sv = math.sqrt(1.0 - cn * cn)
    if sl < 1e-12 or sv < 1e-12:
        return 0.0  # l or v along n: no azimuth, no term
    # The cosine between the tangent-plane projections l − (n·l)n and v − (n·v)n.
    cos_phi = (l0 * v0 + l1 * v1 + l2 * v2 - cl * cn) / (sl * sv)
    if cos_phi <= 0.0:
        return 0.0
    cv = max(cn, 0.0)  # θ_v at most 90°
    if cn < 0.0:
        sv = 1.0
    # α is the larger angle (the smaller cosine), β the smaller; cos β ≥ n·l > 0.
    if cl < cv:
        return min(cos_phi, 1.0) * sl * (sv / cv)
    return min(cos_phi, 1.0) * sv * (sl / cl)
