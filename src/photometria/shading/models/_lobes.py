"""What the reflection models share: 1/π and max(0, x)^p (docs/models/lambert.md)."""

from __future__ import annotations

import math

from numba import njit

INV_PI = 1.0 / math.pi


@njit(cache=True, nogil=True, inline="always")
def positive_power(x, p):
    """max(0, x)^p, which is 0 wherever x ≤ 0 — p = 0 included (docs/models/lambert.md).

    A whole p up to 4096 is raised by repeated squaring (a few multiplications, within a few
    ulps of pow); any other p goes through pow.
    """
    if x <= 0.0:
        return 0.0
    if p >= 0.0 and p <= 4096.0:
        k = int(p)
        if k == p:
            r = 1.0
            b = x
            while k > 0:
                if k & 1:
                    r *= b
                b *= b
                k >>= 1
            return r
    return x ** p
