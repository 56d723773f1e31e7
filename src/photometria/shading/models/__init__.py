"""Reflection models (docs/models/*.md): one module each, one registry, one dispatch.

Each model is a module of this package holding everything about it: its name, record code and
parameters, its record constants (``pack``), what the loader's energy warning sums
(``energy_sum``), and its numba functions — the BRDF's pieces (classic and normalized), the
specular lobe's normalization, importance sampling and pdf, and how an area light's integral is
taken (exact where a closed form exists, else the shared quadrature of ``shading.area_exact``).

* ``lambert`` — Lambert 1760, f = kd/π;
* ``phong`` — Phong 1975, normalized as Lafortune & Willems 1994;
* ``blinn_phong`` — Blinn 1977, with its exact normalization;
* ``oren_nayar`` — Oren & Nayar 1994, rough diffuse.

``dispatch`` is the one place that branches on a model code; kernels call it. Adding a model is
one new module, its code in ``records``, its line in ``REGISTRY`` and its branches in ``dispatch``.
"""

from __future__ import annotations

from numba import njit

from ..records import M_KD, M_KS, M_MODEL, M_P, M_PARAM
from . import blinn_phong, lambert, oren_nayar, phong
from ._lobes import INV_PI, positive_power
from .blinn_phong import blinn_phong_base, blinn_phong_lobe
from .dispatch import (diffuse_factor, has_specular, lambertian, lobe_probability, mixture_pdf, reflection_weights,
                       sample_mixture, specular_lobe, specular_normalization)
from .phong import phong_base, phong_lobe

# name → module, in the order the docs list them.
REGISTRY = {m.NAME: m for m in (lambert, phong, blinn_phong, oren_nayar)}
MODEL_NAMES = tuple(REGISTRY)
SPECULAR_MODELS = tuple(name for name, m in REGISTRY.items() if m.SPECULAR)
RASTER_ROWS_CODES = tuple(m.CODE for m in REGISTRY.values() if m.RASTER_ROWS)


def model_module(name: str):
    """The module of the model called ``name``."""
    return REGISTRY[name]


def model_params(name: str) -> tuple:
    """The Material keys a model reads besides ka and kd (e.g. ("ks", "p"), ("roughness",))."""
    return REGISTRY[name].PARAMS


def all_params() -> tuple:
    """Every model-specific Material key, each once."""
    out = []
    for m in REGISTRY.values():
        out += [k for k in m.PARAMS if k not in out]
    return tuple(out)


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


__all__ = ["REGISTRY", "MODEL_NAMES", "SPECULAR_MODELS", "RASTER_ROWS_CODES", "model_module", "model_params", "all_params", "INV_PI",
           "positive_power", "phong_base", "phong_lobe", "blinn_phong_base", "blinn_phong_lobe", "specular_lobe",
           "specular_normalization", "diffuse_factor", "has_specular", "lambertian", "reflection_weights",
           "brdf_normalized_terms", "brdf_normalized", "specular_probability", "brdf_pdf", "sample_brdf"]
