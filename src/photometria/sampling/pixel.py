"""Where inside a pixel the raster renderer samples (docs/renderers/raster.md).

One sample sits at the pixel centre. More samples form a deterministic, well-spread pattern over
the pixel square: a regular grid when the count is a square number, otherwise the Hammersley
point set (Hammersley 1960), so the same settings always give the same image.
"""

from __future__ import annotations

import math

import numpy as np


def radical_inverse_base2(i: int) -> float:
    x, f = 0.0, 0.5
    while i:
        if i & 1:
            x += f
        i >>= 1
        f *= 0.5
    return x


def pixel_sample_offsets(samples: int) -> np.ndarray:
    """(samples, 2) offsets in [0, 1)² from the pixel's top-left corner."""
    if samples == 1:
        return np.array([[0.5, 0.5]])
    k = int(round(math.sqrt(samples)))
    if k * k == samples:
        g = (np.arange(k) + 0.5) / k
        xs, ys = np.meshgrid(g, g)
        return np.stack([xs.ravel(), ys.ravel()], axis=1)
    return np.array([[(i + 0.5) / samples, radical_inverse_base2(i)] for i in range(samples)])
