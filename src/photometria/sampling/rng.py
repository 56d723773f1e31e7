"""Counter-based random numbers, shared by the path tracer and the raster renderer's area-light shadows.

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
    return sample_key(pixel_key(seed, pixel), sample)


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


# ----------------------------------------------------------------------------------------------
# Stratified pairs: Owen-scrambled Sobol points, shuffled per pixel (Burley 2020)
#
# The path tracer draws its 2D samples (the position in the pixel, the point on a light, the
# direction of the next ray, the environment direction) from the first two dimensions of the Sobol
# sequence, a (0, 2)-sequence: the first 2^m points of a pixel fall one in each cell of every
# 2^a × 2^b grid with a + b = m, so that direct light converges faster than with independent
# samples. Burley's "Practical hash-based Owen scrambling" (JCGT 9(4), 2020) makes each pair of
# each pixel its own randomization: the sample index is shuffled by a nested uniform
# (Owen) scramble, then each coordinate is Owen-scrambled; every point is uniform on [0, 1)²
# (the estimator stays unbiased), and sample j still depends only on (seed, pixel, j). A
# Laine–Karras style hash does the scrambling on bit-reversed integers (Laine & Karras 2011;
# Burley's constants).

_LK = (np.uint64(0x6C50B47C), np.uint64(0xB82F1E52), np.uint64(0xC7AFE638), np.uint64(0x8D22F6E6))
_B1 = np.uint64(0x55555555)
_B2 = np.uint64(0x33333333)
_B4 = np.uint64(0x0F0F0F0F)
_B8 = np.uint64(0x00FF00FF)
_S1 = np.uint64(1)
_S2 = np.uint64(2)
_S4 = np.uint64(4)
_S8 = np.uint64(8)
_S16 = np.uint64(16)
_TOP = np.uint64(1 << 31)
_ZERO = np.uint64(0)


@njit(cache=True, inline="always")
def reverse_bits32(x):
    """The 32 low bits of x (uint64) in reverse order."""
    x = ((x >> _S1) & _B1) | ((x & _B1) << _S1)
    x = ((x >> _S2) & _B2) | ((x & _B2) << _S2)
    x = ((x >> _S4) & _B4) | ((x & _B4) << _S4)
    x = ((x >> _S8) & _B8) | ((x & _B8) << _S8)
    return ((x >> _S16) | (x << _S16)) & _M32


@njit(cache=True, inline="always")
def _laine_karras(x, seed):
    """A permutation of 32-bit integers in which each bit changes with the lower bits only (so,
    on bit-reversed numbers, an Owen scramble)."""
    x = (x + seed) & _M32
    x ^= (x * _LK[0]) & _M32
    x ^= (x * _LK[1]) & _M32
    x ^= (x * _LK[2]) & _M32
    x ^= (x * _LK[3]) & _M32
    return x


@njit(cache=True, inline="always")
def owen_scramble(x, seed):
    """Nested uniform scramble of a 32-bit fixed-point number x ∈ [0, 2^32) (uint64)."""
    return reverse_bits32(_laine_karras(reverse_bits32(x), seed & _M32))


def _sobol_y_table():
    """Dimension 2 of Sobol (the Pascal matrix mod 2, bit-reversed: its column j is the bit-reversed
    direction number v_j) as four 256-entry tables of index bytes, so y = T[0][b0] ^ … ^ T[3][b3]."""
    v = [0] * 32
    v[0] = 1 << 31
    for j in range(1, 32):
        v[j] = v[j - 1] ^ (v[j - 1] >> 1)
    rev = [int(f"{x:032b}"[::-1], 2) for x in v]
    T = np.zeros((4, 256), dtype=np.uint64)
    for byte in range(4):
        for b in range(256):
            y = 0
            for k in range(8):
                if b >> k & 1:
                    y ^= rev[8 * byte + k]
            T[byte, b] = y
    return T


_SOBOL_Y = _sobol_y_table()
_BYTE = np.uint64(0xFF)
_S24 = np.uint64(24)


@njit(cache=True, inline="always")
def _sobol_y_reversed(i):
    """The bit-reversed dimension-2 Sobol point of index i (uint64 < 2^32)."""
    return (_SOBOL_Y[0, i & _BYTE] ^ _SOBOL_Y[1, (i >> _S8) & _BYTE] ^ _SOBOL_Y[2, (i >> _S16) & _BYTE]
            ^ _SOBOL_Y[3, i >> _S24])


@njit(cache=True, inline="always")
def sobol2(i):
    """The first two Sobol dimensions of index i as 32-bit fixed-point numbers: the van der Corput
    radical inverse and the second dimension (direction numbers v_k of the Pascal matrix mod 2)."""
    return reverse_bits32(i), reverse_bits32(_sobol_y_reversed(i))


@njit(cache=True, inline="always")
def pixel_key(seed, pixel):
    """The 64-bit key of one pixel of one seed (``path_key`` of its samples builds on it)."""
    k = mix64(seed + _GOLDEN)
    return mix64(k ^ (np.uint64(pixel) * _GOLDEN))


@njit(cache=True, inline="always")
def sample_key(pkey, sample):
    """``path_key`` from a ``pixel_key``: the key of one sample of that pixel."""
    return mix64(pkey + np.uint64(sample) * _M1 + _GOLDEN)


@njit(cache=True, inline="always")
def stratified2(pkey, sample, bounce, dim):
    """Two numbers in [0, 1) for pair dimension ``dim`` of bounce ``bounce``: point ``sample`` of
    this pixel's own shuffled, Owen-scrambled Sobol sequence (``pkey`` = ``pixel_key``)."""
    c = np.uint64(bounce * DIMS_PER_BOUNCE + dim + 1)
    s = np.uint64(sample)
    h = mix64(pkey ^ (c * _M2))
    hi = s >> _S32
    if hi != _ZERO:
        h = mix64(h + hi * _GOLDEN)     # beyond 2^32 samples: another sequence per 2^32
    # Owen scrambling is reverse(LK(reverse(·))); the reversals that cancel are left out:
    # xr = reverse(shuffled index) is the van der Corput point of that index, unscrambled.
    xr = _laine_karras(reverse_bits32(s & _M32), h & _M32)
    i = reverse_bits32(xr)
    h2 = mix64(h)
    x = reverse_bits32(_laine_karras(i, h2 & _M32))
    y = reverse_bits32(_laine_karras(_sobol_y_reversed(i), h2 >> _S32))
    return float(x) * _INV_2_32, float(y) * _INV_2_32
