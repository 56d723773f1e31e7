"""Counter-based random numbers for the path tracer.

Every random number is a pure function of (seed, pixel, sample, bounce, dimension): a 64-bit key
per path, hashed once more with the (bounce, dimension) counter. Nothing depends on which thread
draws it or in which order, so the same seed gives the same image at any thread count, and any
sample of any pixel can be recomputed on its own.

The mixing function is the 64-bit finalizer of SplitMix64 (Steele, Lea & Flood 2014, with
Stafford's "Mix13" constants), a bijection of the 64-bit integers with good avalanche.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)   # 2^64 / golden ratio, the SplitMix64 increment
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0     # 2^-53

# Dimensions per path vertex (bounce k ≥ 1; bounce 0 is the camera ray). A pair dimension gives
# two numbers (``uniform2``).
DIMS_PER_BOUNCE = 8
D_PIXEL = 0         # bounce 0: the position in the pixel (pair)
D_PICK_LOBE = 0     # which area light, which BRDF lobe (pair)
D_LIGHT = 1         # the point on the light (pair)
D_DIR = 2           # the BRDF-sampled direction (pair)
D_ROULETTE = 3      # Russian roulette
D_ENV = 4           # the direction toward the ambient environment (pair)

_M32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
_INV_2_32 = 1.0 / 4294967296.0


@njit(cache=True, inline="always")
def mix64(z):
    """SplitMix64's finalizer: a bijective 64-bit hash (uint64 → uint64)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def path_key(seed, pixel, sample):
    """The 64-bit key of one path: seed (uint64), pixel index and sample index (≥ 0 integers)."""
    k = mix64(seed + _GOLDEN)
    k = mix64(k ^ (np.uint64(pixel) * _GOLDEN))
    return mix64(k + np.uint64(sample) * _M1 + _GOLDEN)


@njit(cache=True, inline="always")
def hash_uniform(a, b, c):
    """A uniform number in [0, 1) from three non-negative integers (the raster renderer's
    soft-shadow patterns: shading point, light, sample dimension)."""
    k = mix64(np.uint64(a) * _GOLDEN + np.uint64(b) * _M1 + _GOLDEN)
    return float(mix64(k ^ (np.uint64(c) * _M2)) >> _S11) * _INV_2_53


@njit(cache=True, inline="always")
def uniform(key, bounce, dim):
    """A uniform number in [0, 1) for dimension ``dim`` of bounce ``bounce`` of the path ``key``."""
    c = np.uint64(bounce * DIMS_PER_BOUNCE + dim + 1)
    return float(mix64(key + c * _GOLDEN) >> _S11) * _INV_2_53


@njit(cache=True, inline="always")
def uniform2(key, bounce, dim):
    """Two uniform numbers in [0, 1) (32 bits each, from one hash) for pair dimension ``dim``."""
    c = np.uint64(bounce * DIMS_PER_BOUNCE + dim + 1)
    h = mix64(key + c * _GOLDEN)
    return float(h >> _S32) * _INV_2_32, float(h & _M32) * _INV_2_32
