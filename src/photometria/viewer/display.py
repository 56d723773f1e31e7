"""The viewer's 8-bit encoding of a frame: exactly ``Image.to_uint8``, faster (docs/viewer.md).

``to_srgb8`` (docs/images.md) maps each channel's radiance through the exposure, the tone map,
the sRGB curve and rounding to 8 bits. After the exposure factor, that chain is a non-decreasing
function f of one float32 value y, so the 8-bit value is the number of thresholds t_k ≤ y, where
t_k is the smallest float32 with f(t_k) ≥ k (k = 1..255). The thresholds are found once per tone
map by bisection over float32 bit patterns, evaluating ``to_srgb8`` itself, and laid out as a
table over the high bits of y: a frame then costs a multiply and two table reads per channel in
a serial nogil numba kernel, run on row chunks by the render's own thread pool, writing the RGBA
rows the page draws. The result is the same bytes as
``to_srgb8``, not an approximation of them: the tests compare both on every threshold and a band
of neighbours around it. Only ``clamp`` (the default) takes this path; see ``EXACT``.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from ..color import TONEMAPS, to_srgb8

__all__ = ["thresholds", "encode_rgba", "encode_rgb"]

_INF_BITS = np.int64(0x7F800000)  # +inf as float32 bits; non-negative floats sort as their bits
# The tone maps whose chain to 8 bits is non-decreasing in float32 (checked by the tests); the
# others fall back to to_srgb8 itself.
EXACT = ("clamp",)


@functools.lru_cache(maxsize=None)
def thresholds(method: str) -> np.ndarray:
    """The 255 float32 thresholds of ``to_srgb8(·, method, 0)``: t[k−1] = min{y : f(y) ≥ k}."""
    if method not in TONEMAPS:
        raise ValueError(f"unknown tone map {method!r}")
    k = np.arange(1, 256, dtype=np.int64)
    lo = np.zeros(255, dtype=np.int64)
    hi = np.full(255, _INF_BITS, dtype=np.int64)
    while np.any(lo < hi):
        mid = (lo + hi) // 2
        values = mid.astype(np.int32).view(np.float32)
        f = to_srgb8(values, method, 0.0).astype(np.int64)
        reached = f >= k
        hi = np.where(reached, mid, hi)
        lo = np.where(reached, lo, mid + 1)
    return lo.astype(np.int32).view(np.float32).copy()


SHIFT = 14  # float32 bit patterns per bucket: 2^14


@functools.lru_cache(maxsize=None)
def bucket_table(method: str):
    """(base, next) per bucket of 2^SHIFT consecutive non-negative float32 bit patterns: ``base``
    the 8-bit value at the bucket's first float, ``next`` the threshold inside the bucket (NaN if
    none), so that the value of any y in it is ``base + (y >= next)``. The thresholds are far
    enough apart that a bucket never holds two (checked here)."""
    t = thresholds(method)
    n = int(_INF_BITS >> SHIFT) + 1
    starts = (np.arange(n, dtype=np.int64) << SHIFT).astype(np.int32).view(np.float32)
    base = np.searchsorted(t, starts, side="right").astype(np.int64)
    nxt = np.full(n, np.nan, dtype=np.float32)  # no threshold here: y >= NaN is never true (not even for +inf)
    tb = t.view(np.int32).astype(np.int64) >> SHIFT
    has = base < 255
    k = np.minimum(base, 254)
    inside = has & (tb[k] == np.arange(n))
    nxt[inside] = t[k[inside]]
    k2 = np.minimum(base + 1, 254)
    if np.any(inside & (base + 1 < 255) & (tb[k2] == np.arange(n))):
        raise AssertionError("two thresholds in one bucket: lower SHIFT")
    return base.astype(np.uint8), nxt


@numba.njit(cache=True, nogil=True)
def _encode_rows(chunk, n_chunks, rgb, scale, base, nxt, out):
    # Rows [j0, j1) of the frame: a serial nogil kernel, run on the render's thread pool (the
    # pool is idle between frames), so no second set of threads competes with it for the cores.
    h, w = rgb.shape[0], rgb.shape[1]
    j0, j1 = chunk * h // n_chunks, (chunk + 1) * h // n_chunks
    channels = out.shape[2]
    last = base.shape[0] - 1
    y = np.empty(3 * w, dtype=np.float32)
    bits = y.view(np.int32)  # the same memory: a float32's bits
    zero = np.float32(0.0)
    for j in range(j0, j1):
        for i in range(w):
            for c in range(3):
                # float32 times float32, as numpy computes a float32 array times a Python float;
                # "not > 0" also sends NaN and -0.0 (sign bit set) to +0.0, as to_srgb8 does.
                v = rgb[j, i, c] * scale
                y[3 * i + c] = v if v > zero else zero
        for i in range(w):
            for c in range(3):
                k = 3 * i + c
                b = min(np.int64(bits[k]) >> SHIFT, last)
                out[j, i, c] = base[b] + (1 if y[k] >= nxt[b] else 0)
            if channels == 4:
                out[j, i, 3] = 255


def _scale(exposure: float) -> np.float32:
    return np.float32(2.0 ** float(exposure))


def encode_rgba(rgb: np.ndarray, method: str = "clamp", exposure: float = 0.0) -> np.ndarray:
    """float32 H×W×3 radiance → H×W×4 uint8 RGBA (alpha 255), RGB equal to ``to_srgb8``."""
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    out = np.empty(rgb.shape[:2] + (4,), dtype=np.uint8)
    _run(rgb, method, exposure, out)
    return out


def encode_rgb(rgb: np.ndarray, method: str = "clamp", exposure: float = 0.0) -> np.ndarray:
    """float32 H×W×3 radiance → H×W×3 uint8, equal to ``to_srgb8``."""
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    out = np.empty(rgb.shape, dtype=np.uint8)
    _run(rgb, method, exposure, out)
    return out


def _run(rgb, method, exposure, out):
    if method not in EXACT:
        # Reinhard's and the ACES fit's float32 arithmetic is not monotonic to the last bit, so
        # thresholds cannot reproduce it exactly: those take the reference path.
        out[..., :3] = to_srgb8(rgb, method, exposure)
        if out.shape[2] == 4:
            out[..., 3] = 255
        return
    from ..raster.parallel import run_chunks
    from ..session import thread_count
    base, nxt = bucket_table(method)
    # Small frames (tests, thumbnails) are not worth a hand-off to the pool.
    threads = thread_count(None) if rgb.shape[0] >= 64 else 1
    run_chunks(_encode_rows, threads, threads, rgb, _scale(exposure), base, nxt, out)
