"""The path tracer's sampling, gathered from where each piece lives (one import for ``path``).

* warps and the power heuristic: ``photometria.sampling.warps``;
* each model's lobe sampling and pdf, and the one-sample mixture over a BRDF's lobes (Veach 1995):
  ``photometria.shading.models`` (``dispatch``; record-level ``sample_brdf``, ``brdf_pdf``).
"""

from __future__ import annotations

from ..sampling.warps import (INV_2PI, INV_PI, concentric_disk, cosine_hemisphere, cosine_power_dir,
                              cosine_power_pdf, mirror, orthonormal_basis, power_heuristic, to_world)
from ..shading.models import brdf_normalized, brdf_pdf, sample_brdf, specular_probability
from ..shading.models.blinn_phong import blinn_half_dir
from ..shading.models.dispatch import lobe_probability, luminance, mixture_pdf, sample_mixture
from ..shading.models.phong import phong_lobe_dir

__all__ = ["INV_PI", "INV_2PI", "luminance", "orthonormal_basis", "to_world", "concentric_disk", "cosine_hemisphere",
           "cosine_power_dir", "cosine_power_pdf", "mirror", "phong_lobe_dir", "blinn_half_dir", "lobe_probability",
           "mixture_pdf", "sample_mixture", "specular_probability", "brdf_pdf", "sample_brdf", "power_heuristic",
           "brdf_normalized"]
