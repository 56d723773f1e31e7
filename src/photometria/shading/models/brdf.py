"""The normalized BRDF and its importance sampling for a material record (docs/models/normalized.md),
through the one dispatch (``dispatch``): what the path tracer and the tests call with a record row."""

from __future__ import annotations

from numba import njit

from ..records import M_KD, M_KS, M_MODEL, M_P, M_PARAM
from ._lobes import INV_PI, positive_power  # noqa: F401  (re-exported)
from .blinn_phong import blinn_phong_base, blinn_phong_lobe  # noqa: F401
from .dispatch import (diffuse_factor, has_specular, lambertian, lobe_probability, mixture_pdf,  # noqa: F401
                       reflection_weights, sample_mixture, specular_lobe, specular_normalization)
from .phong import phong_base, phong_lobe  # noqa: F401


@njit(cache=True, nogil=True, inline="always")
def brdf_normalized_terms(model, kd0, kd1, kd2, ks0, ks1, ks2, p, spec_norm, c0, c1, n0, n1, n2, l0, l1, l2,
                          v0, v1, v2):
    """The normalized BRDF from the material's numbers (no record), (f_r, f_g, f_b) per sr; 0 where n·l ≤ 0.

    f = kd·(diffuse factor)/π + ks·spec_norm·lobe; ``spec_norm`` is ``specular_normalization(model,
    p)``, computed once per shading point by the caller, ``c0, c1`` the record's model constants.
    """
    cos_l = n0 * l0 + n1 * l1 + n2 * l2
    if cos_l <= 0.0:
        return 0.0, 0.0, 0.0
    a = INV_PI * diffuse_factor(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, c0, c1)
    s = 0.0
    if has_specular(model):
        s = spec_norm * specular_lobe(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
    return kd0 * a + ks0 * s, kd1 * a + ks1 * s, kd2 * a + ks2 * s


@njit(cache=True)
def brdf_normalized(mat, n0, n1, n2, l0, l1, l2, v0, v1, v2):
    """The normalized BRDF f(l, v) of docs/models/normalized.md (per steradian) for a material record, as (f_r, f_g, f_b).

    n, l, v are unit vectors; where n·l ≤ 0 the light contributes nothing and f is 0.
    """
    model = int(mat[M_MODEL])
    p = mat[M_P]
    return brdf_normalized_terms(model, mat[M_KD], mat[M_KD + 1], mat[M_KD + 2], mat[M_KS], mat[M_KS + 1],
                                 mat[M_KS + 2], p, specular_normalization(model, p), mat[M_PARAM],
                                 mat[M_PARAM + 1], n0, n1, n2, l0, l1, l2, v0, v1, v2)


@njit(cache=True, inline="always")
def specular_probability(mat):
    """``dispatch.lobe_probability`` of a material record."""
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
