"""Lambert's law (Photometria, 1760; docs/models/lambert.md): the ideal diffuse reflector.

f = kd/π per steradian, classic and normalized alike (the 1/π of the classic form makes the two
identical). No specular lobe; importance sampling is the cosine-weighted hemisphere of the
shared diffuse lobe; an area light's integral is Lambert's polygon formula (exact).
"""

from __future__ import annotations


def pack(material) -> tuple:
    """The model's two record constants (M_PARAM): none."""
    return 0.0, 0.0

