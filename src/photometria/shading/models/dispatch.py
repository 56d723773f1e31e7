"""The one place that branches on a material's model code (numba kernels need static dispatch).

Every function here takes the record's model code and calls the module of that model
(``lambert``, ``phong``, ``blinn_phong``, ``oren_nayar``); kernels call these and never compare
codes themselves. A new model adds its branch to each function below (``tests/test_models.py``
checks that every registered model is dispatched). ``p`` is the record's exponent, ``c0, c1`` its
two model constants (M_PARAM: Oren-Nayar's A and B).

The BRDF is written as f = kd·(diffuse_factor/π) + ks·(normalization·lobe) per sr (normalized), and
the classic form of the lecture as kd·max(0, n·l)/π + ks·lobe/π per unit illuminance; both sums are
``reflection_weights``. Importance sampling is a one-sample mixture (Veach 1995): the diffuse lobe
(cosine-weighted, every model's) with probability ∝ luminance(kd), the model's specular lobe ∝
luminance(ks); the pdf of a direction is the mixture's.
"""

from __future__ import annotations

import math

from numba import njit

from ...color import Y_B, Y_G, Y_R
from ...sampling.warps import cosine_hemisphere, to_world
from ..records import MODEL_BLINN_PHONG, MODEL_LAMBERT, MODEL_OREN_NAYAR, MODEL_PHONG
from . import blinn_phong, oren_nayar, phong
from ._lobes import INV_PI

# How an area light's terms are integrated (``area_exact``): the model's answer to each.
AREA_NONE = 0          # no such term
AREA_EXACT = 1         # in closed form (Lambert's polygon formula; Arvo's moments for Phong)
AREA_QUADRATURE = 2    # the shared adaptive quadrature of the model's integrand

DISPATCHED = (MODEL_LAMBERT, MODEL_PHONG, MODEL_BLINN_PHONG, MODEL_OREN_NAYAR)


@njit(cache=True, nogil=True, inline="always")
def has_specular(model):
    """Whether the model has a specular lobe (ks and p apply)."""
    return model == MODEL_PHONG or model == MODEL_BLINN_PHONG


@njit(cache=True, nogil=True, inline="always")
def lambertian(model, c0, c1):
    """Whether the model's diffuse part is exactly kd/π (Oren-Nayar only at σ = 0)."""
    if model == MODEL_OREN_NAYAR:
        return c0 == 1.0 and c1 == 0.0
    return True


@njit(cache=True, nogil=True, inline="always")
def specular_lobe(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p):
    """The model's specular lobe toward v for light from l (0 for a model without one)."""
    if model == MODEL_PHONG:
        return phong.phong_lobe(n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.blinn_phong_lobe(n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def specular_normalization(model, p):
    """The factor that makes ks·factor·lobe an energy-conserving BRDF (per steradian)."""
    if model == MODEL_PHONG:
        return phong.normalization(p)
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.normalization(p)
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def diffuse_factor(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, c0, c1):
    """The diffuse BRDF divided by kd/π: 1 for Lambert's law, Oren-Nayar's A + B·(...)."""
    if model == MODEL_OREN_NAYAR:
        return oren_nayar.diffuse_factor(n0, n1, n2, l0, l1, l2, v0, v1, v2, c0, c1)
    return 1.0


@njit(cache=True, nogil=True, inline="always")
def reflection_weights(model, classic, cos_l, n0, n1, n2, l0, l1, l2, v0, v1, v2, p, spec_norm, c0, c1):
    """(a, b) such that a light of illuminance E from l adds E·(kd·a + ks·b) nits toward v.

    Classic (the lecture's): a = max(0, n·l)/π·(diffuse factor), b = lobe/π. Normalized:
    a the same, b = spec_norm·lobe·max(0, n·l) (``spec_norm`` is ``specular_normalization``,
    computed once per shading point). Assumes cos_l = n·l > 0 (the callers check).
    """
    a = cos_l * INV_PI * diffuse_factor(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, c0, c1)
    b = 0.0
    if has_specular(model):
        lobe = specular_lobe(model, n0, n1, n2, l0, l1, l2, v0, v1, v2, p)
        b = lobe * INV_PI if classic else spec_norm * lobe * cos_l
    return a, b


@njit(cache=True, nogil=True, inline="always")
def specular_factor(model, classic, p):
    """What multiplies ks·L·S for an area light's specular integral S: 1/π (classic) or the normalization."""
    return INV_PI if classic else specular_normalization(model, p)


@njit(cache=True, nogil=True, inline="always")
def sample_specular(model, n0, n1, n2, v0, v1, v2, p, u1, u2):
    """A direction from the model's specular lobe: (l0, l1, l2, ok)."""
    if model == MODEL_PHONG:
        return phong.sample_lobe(n0, n1, n2, v0, v1, v2, p, u1, u2)
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.sample_lobe(n0, n1, n2, v0, v1, v2, p, u1, u2)
    return 0.0, 0.0, 1.0, False


@njit(cache=True, nogil=True, inline="always")
def specular_pdf(model, n0, n1, n2, v0, v1, v2, l0, l1, l2, p):
    """The pdf (per sr) of ``sample_specular`` at l."""
    if model == MODEL_PHONG:
        return phong.lobe_pdf(n0, n1, n2, v0, v1, v2, l0, l1, l2, p)
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.lobe_pdf(n0, n1, n2, v0, v1, v2, l0, l1, l2, p)
    return 0.0


@njit(cache=True, inline="always")
def luminance(r, g, b):
    """Rec. 709 luminance weights of a linear RGB triple."""
    return Y_R * r + Y_G * g + Y_B * b


@njit(cache=True, inline="always")
def lobe_probability(model, kd0, kd1, kd2, ks0, ks1, ks2):
    """The probability ps of sampling the specular lobe: luminance(ks)/(luminance(kd) + luminance(ks)).

    0 for a model without a specular lobe; −1 for a black material (nothing to sample).
    """
    wd = luminance(kd0, kd1, kd2)
    if not has_specular(model):
        return 0.0 if wd > 0.0 else -1.0
    ws = luminance(ks0, ks1, ks2)
    if wd + ws <= 0.0:
        return -1.0
    return ws / (wd + ws)


@njit(cache=True)
def mixture_pdf(model, ps, p, n0, n1, n2, v0, v1, v2, l0, l1, l2):
    """The pdf (per sr) of direction l under the lobe mixture: (1 − ps)·cos θ/π + ps·specular pdf."""
    if ps < 0.0:
        return 0.0
    cos_l = n0 * l0 + n1 * l1 + n2 * l2
    pdf = 0.0
    if ps < 1.0 and cos_l > 0.0:
        pdf = (1.0 - ps) * cos_l * INV_PI
    if ps > 0.0:
        pdf += ps * specular_pdf(model, n0, n1, n2, v0, v1, v2, l0, l1, l2, p)
    return pdf


@njit(cache=True)
def sample_mixture(model, ps, p, n0, n1, n2, v0, v1, v2, u_lobe, u1, u2):
    """Sample l from the lobe mixture: returns (l0, l1, l2, pdf, ok) with pdf = ``mixture_pdf``.

    u_lobe < ps picks the specular lobe. ok is False where the sample fails (a lobe that
    reflects nothing there, or a black material). Directions below the shading horizon are
    returned; the caller's max(0, n·l) zeroes them.
    """
    if ps < 0.0:
        return 0.0, 0.0, 1.0, 0.0, False
    if u_lobe >= ps:
        x, y, z = cosine_hemisphere(u1, u2)
        l0, l1, l2 = to_world(n0, n1, n2, x, y, z)
    else:
        l0, l1, l2, ok = sample_specular(model, n0, n1, n2, v0, v1, v2, p, u1, u2)
        if not ok:
            return 0.0, 0.0, 1.0, 0.0, False
    ln = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
    l0 /= ln
    l1 /= ln
    l2 /= ln
    pdf = mixture_pdf(model, ps, p, n0, n1, n2, v0, v1, v2, l0, l1, l2)
    return l0, l1, l2, pdf, pdf > 0.0


# ---- area lights (``area_exact``)

@njit(cache=True, nogil=True, inline="always")
def area_specular_method(model, p):
    """How an area light's specular term is integrated for this model and exponent."""
    if model == MODEL_PHONG:
        return AREA_EXACT if p == math.floor(p) and p <= 4096 else AREA_QUADRATURE
    if model == MODEL_BLINN_PHONG:
        return AREA_QUADRATURE
    return AREA_NONE


@njit(cache=True, nogil=True, inline="always")
def area_diffuse_method(model, c0, c1):
    """How the diffuse term beyond Lambert's (exact) one is integrated: Oren-Nayar's B part by quadrature."""
    if model == MODEL_OREN_NAYAR and c1 != 0.0:
        return AREA_QUADRATURE
    return AREA_NONE


@njit(cache=True, nogil=True, inline="always")
def area_diffuse(model, projected, extra, c0, c1):
    """The diffuse integral ∫ (diffuse factor)·max(0, n·u) dω from Lambert's I₁ (``projected``) and
    the quadrature of the rest (``extra``, where ``area_diffuse_method`` asked for it)."""
    if model == MODEL_OREN_NAYAR:
        return c0 * projected + c1 * extra
    return projected


@njit(cache=True, nogil=True, inline="always")
def area_lobe_about_mirror(model):
    """Whether the model's lobe depends on u only through r·u (r the mirror of v): Phong's. Its
    integral is clipped at r·u ≥ 0, and a disk becomes a polygon of many sides (Arvo's moments
    cost per edge, not per node)."""
    return model == MODEL_PHONG


@njit(cache=True, nogil=True, inline="always")
def area_integrand(model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, u0, u1, u2):
    """The quadrature's integrand toward unit u (before any n·u weight), r the mirror of v about n:
    the specular lobe of Phong and Blinn-Phong, Oren-Nayar's B factor (its only term without a
    closed form). A model that needed both would pass which one."""
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.area_lobe(n0, n1, n2, v0, v1, v2, r0, r1, r2, p, u0, u1, u2)
    if model == MODEL_PHONG:
        return phong.area_lobe(n0, n1, n2, v0, v1, v2, r0, r1, r2, p, u0, u1, u2)
    if model == MODEL_OREN_NAYAR:
        return oren_nayar.extra_factor(n0, n1, n2, u0, u1, u2, v0, v1, v2)
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def area_feature_width(model, p):
    """The angle (rad) over which the integrand changes about the mirror direction: the
    quadrature splits pieces near the peak down to half of it. A diffuse integrand is smooth
    on the scale of the hemisphere (π)."""
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.lobe_width(p)
    if model == MODEL_PHONG:
        return phong.lobe_width(p)
    return math.pi


@njit(cache=True, nogil=True, inline="always")
def area_integrand_scale(model, p):
    """A bound on the integrand's whole integral (sr): it floors the quadrature's error budget."""
    if model == MODEL_BLINN_PHONG:
        return blinn_phong.lobe_integral(p)
    if model == MODEL_PHONG:
        return phong.lobe_integral(p)
    return math.pi
