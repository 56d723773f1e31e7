"""Colour maths: the sRGB transfer function, tone maps, 8-bit encoding and luminance (docs/images.md).

A leaf module: it imports nothing of photometria but its errors, so that the scene model, the
texture reader and the image writer can all use it without import circles.
"""

from __future__ import annotations

import numpy as np

from .errors import one_of

__all__ = ["TONEMAPS", "as_floats", "srgb_encode", "srgb_decode", "tonemap", "to_srgb8", "quantize", "luminance"]

TONEMAPS = ("clamp", "reinhard", "aces")

# IEC 61966-2-1 constants: the linear segment ends at 0.0031308 linear = 0.04045 encoded.
_LIN_END = 0.0031308
_ENC_END = 0.04045


def as_floats(x) -> np.ndarray:
    """float32 arrays as they are, anything else as float64."""
    # float32 stays float32 (a 16384² image in float64 is 6 GiB); anything else computes in float64.
    a = np.asarray(x)
    return a if a.dtype == np.float32 else a.astype(np.float64)


def srgb_encode(linear):
    """sRGB transfer function (IEC 61966-2-1): linear value in [0, 1] → encoded value in [0, 1].

    ``12.92·x`` for x < 0.0031308, else ``1.055·x^(1/2.4) − 0.055``. Elementwise; values outside
    [0, 1] follow the same formulas (negatives on the linear segment).
    """
    x = as_floats(linear)
    # The power is taken of max(x, 0.0031308) so that np.where's unused branch never sees x < 0.
    curve = 1.055 * np.power(np.maximum(x, _LIN_END), 1.0 / 2.4) - 0.055
    return np.where(x < _LIN_END, 12.92 * x, curve).astype(x.dtype, copy=False)


def srgb_decode(encoded):
    """Inverse of :func:`srgb_encode`: ``x/12.92`` for x ≤ 0.04045, else ``((x+0.055)/1.055)^2.4``."""
    x = as_floats(encoded)
    curve = np.power((np.maximum(x, _ENC_END) + 0.055) / 1.055, 2.4)
    return np.where(x <= _ENC_END, x / 12.92, curve).astype(x.dtype, copy=False)


def tonemap(rgb, method: str = "clamp", exposure: float = 0.0):
    """Map radiance (nits) to display values in [0, 1], elementwise (per channel).

    The input is first multiplied by ``2**exposure`` (exposure in EV, so +1 doubles) and negatives
    are set to 0. Then:

    - ``"clamp"``: clip to [0, 1] (1 nit = display white).
    - ``"reinhard"``: ``x / (1 + x)`` (Reinhard et al. 2002, the simple global operator; +inf → 1).
    - ``"aces"``: Krzysztof Narkowicz's fit of the ACES RRT+ODT curve, "ACES Filmic Tone Mapping
      Curve" (blog post, 6 January 2016): ``x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14)`` clipped
      to [0, 1]. The fit is pre-exposed as published (1 maps to about 0.8); it is a luminance-only
      approximation applied per channel, so it over-saturates bright colours as the original does.
    """
    method = one_of(method, TONEMAPS, "tone map", key="tonemap")
    x = as_floats(rgb)
    x = np.maximum(x * (2.0 ** float(exposure)), 0.0)
    if method == "clamp":
        return np.clip(x, 0.0, 1.0)
    if method == "reinhard":
        with np.errstate(invalid="ignore"):  # inf/inf, replaced just below
            y = x / (1.0 + x)
        return np.where(np.isposinf(x), 1.0, y).astype(x.dtype, copy=False)
    # The ACES fit reaches 1 at x ≈ 7.24 and stays clipped above, so capping the input at 1e3
    # changes nothing but keeps x² from overflowing float32 (to inf/inf = NaN).
    x = np.minimum(x, 1e3)
    y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    return np.clip(y, 0.0, 1.0)


def quantize(v) -> np.ndarray:
    """Values in [0, 1] (clipped) → uint8, rounding half up."""
    # round half up: round(255·v) as the usual definition of 8-bit encoding reads
    return np.floor(np.clip(v, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def to_srgb8(rgb, method: str = "clamp", exposure: float = 0.0) -> np.ndarray:
    """Radiance → 8-bit sRGB: ``round(255 · srgb_encode(tonemap(rgb, method, exposure)))``, uint8."""
    return quantize(srgb_encode(tonemap(rgb, method, exposure)))


# Rec. 709 / sRGB luminance weights of linear RGB (ITU-R BT.709); the one place they are written
# (numba kernels read these module constants as compile-time numbers).
Y_R, Y_G, Y_B = 0.2126, 0.7152, 0.0722


def luminance(rgb) -> float:
    """Luminance Y of a linear RGB triple, with the Rec. 709 weights."""
    return float(Y_R * rgb[0] + Y_G * rgb[1] + Y_B * rgb[2])
