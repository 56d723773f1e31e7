"""Reflection models (docs/models/*.md): one module each, one registry, one dispatch.

Each model is a module of this package holding its numba functions — the BRDF's pieces (classic
and normalized), the specular lobe's normalization, importance sampling and pdf, how an area
light's integral is taken (exact where a closed form exists, else the shared quadrature of
``shading.area_exact``) — and ``pack``, its two record constants:

* ``lambert`` — Lambert 1760, f = kd/π;
* ``phong`` — Phong 1975, normalized as Lafortune & Willems 1994;
* ``blinn_phong`` — Blinn 1977, with its exact normalization;
* ``oren_nayar`` — Oren & Nayar 1994, rough diffuse.

``REGISTRY`` (this module, no numba: the scene and its loader read it) names each model with its
record code, the Material keys it reads, whether it has a specular lobe and its docs page.
``dispatch`` is the one place that branches on a model code; kernels call it; ``brdf`` evaluates
and samples a material record. Adding a model is one new module, its code in ``records``, its
line in ``REGISTRY`` and its branches in ``dispatch``.
"""

from __future__ import annotations

import importlib
from collections import namedtuple

from ..records import MODEL_BLINN_PHONG, MODEL_LAMBERT, MODEL_OREN_NAYAR, MODEL_PHONG

ModelInfo = namedtuple("ModelInfo", "name code module params specular raster_rows doc")
ModelInfo.__doc__ = """One registered model: ``params`` the Material keys it reads besides ka and kd,
``specular`` whether it has a lobe (ks, p), ``raster_rows`` whether raster/phong.py's fast per-pixel
kernel writes its sums itself (else such scenes take the general shading-point path)."""

# name → model, in the order the docs list them.
REGISTRY = {m.name: m for m in (
    ModelInfo("lambert", MODEL_LAMBERT, "lambert", (), False, True, "docs/models/lambert.md"),
    ModelInfo("phong", MODEL_PHONG, "phong", ("ks", "p"), True, True, "docs/models/phong.md"),
    ModelInfo("blinn-phong", MODEL_BLINN_PHONG, "blinn_phong", ("ks", "p"), True, True, "docs/models/blinn-phong.md"),
    ModelInfo("oren-nayar", MODEL_OREN_NAYAR, "oren_nayar", ("roughness",), False, False,
              "docs/models/oren-nayar.md"),
)}
MODEL_NAMES = tuple(REGISTRY)
SPECULAR_MODELS = tuple(name for name, m in REGISTRY.items() if m.specular)
RASTER_ROWS_CODES = tuple(m.code for m in REGISTRY.values() if m.raster_rows)


def model_module(name: str):
    """The module (numba kernels and ``pack``) of the model called ``name``."""
    return importlib.import_module(f"{__name__}.{REGISTRY[name].module}")


def model_params(name: str) -> tuple:
    """The Material keys a model reads besides ka and kd (e.g. ("ks", "p"), ("roughness",))."""
    return REGISTRY[name].params


def all_params() -> tuple:
    """Every model-specific Material key, each once."""
    out = []
    for m in REGISTRY.values():
        out += [k for k in m.params if k not in out]
    return tuple(out)


def energy_sum(material) -> tuple:
    """(what, per-channel sum) that must stay ≤ 1 for the normalized BRDF to conserve energy:
    kd, or kd + ks for a model with a specular lobe."""
    if REGISTRY[material.model].specular:
        return "kd + ks", tuple(d + s for d, s in zip(material.kd, material.ks))
    return "kd", tuple(material.kd)


def __getattr__(name):
    # The numba side (brdf, the lobes, the dispatch) loads on first use: ``import photometria``
    # and the scene classes, which read REGISTRY, do not import numba.
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.brdf"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_LAZY = frozenset({"INV_PI", "positive_power", "phong_base", "phong_lobe", "blinn_phong_base", "blinn_phong_lobe",
                   "specular_lobe", "specular_normalization", "diffuse_factor", "has_specular", "lambertian",
                   "reflection_weights", "brdf_normalized_terms", "brdf_normalized", "specular_probability",
                   "brdf_pdf", "sample_brdf"})

__all__ = ["REGISTRY", "ModelInfo", "MODEL_NAMES", "SPECULAR_MODELS", "RASTER_ROWS_CODES", "model_module",
           "model_params", "all_params", "energy_sum"]
