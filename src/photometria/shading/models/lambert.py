"""Lambert's law (Photometria, 1760; docs/models/lambert.md): the ideal diffuse reflector.

f = kd/π per steradian, classic and normalized alike (the 1/π of the classic form makes the two
identical). No specular lobe; importance sampling is the cosine-weighted hemisphere of the
shared diffuse lobe; an area light's integral is Lambert's polygon formula (exact).
"""

from __future__ import annotations

from ..records import MODEL_LAMBERT

NAME = "lambert"
CODE = MODEL_LAMBERT
PARAMS = ()                # Material keys it reads besides ka and kd
RASTER_ROWS = True         # raster/phong.py's fast per-pixel kernel writes its sums itself
SPECULAR = False           # whether ks and p apply
DOC = "docs/models/lambert.md"


def pack(material) -> tuple:
    """The model's two record constants (M_PARAM): none."""
    return 0.0, 0.0


def energy_sum(material) -> tuple:
    """What must stay ≤ 1 per channel for the normalized BRDF to conserve energy, and its name."""
    return "kd", tuple(material.kd)
