"""Checks shared by the scene classes: numbers, vectors, colours (SPEC §9).

Each raises :class:`PhotometriaError` naming the key; the TOML loader adds the file and line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from numbers import Real

from ..errors import PhotometriaError, one_of

LIMIT = 1e15  # SPEC §9: a number beyond this magnitude is rejected


def number(value, key: str, *, lo=None, hi=None, lo_open=False, hi_open=False, integer=False) -> float:
    """A finite real number within [lo, hi] (open ends where asked)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        kind = "an integer" if integer else "a number"
        raise PhotometriaError(f"{key} = {value!r} is not {kind}", kind, key=key)
    try:
        v = float(value)
    except OverflowError:  # an integer literal with hundreds of digits
        raise PhotometriaError(f"{key} = {value!r} is too large", f"a magnitude <= {LIMIT:g}", key=key) from None
    # Finiteness first: int(nan) and int(inf) would raise before the integer check could.
    if not math.isfinite(v):
        raise PhotometriaError(f"{key} = {value!r} is not a finite number",
                               f"a finite number of magnitude <= {LIMIT:g}", key=key)
    if abs(v) > LIMIT:
        raise PhotometriaError(f"{key} = {value!r} is too large", f"a magnitude <= {LIMIT:g}", key=key)
    if integer and int(value) != value:
        raise PhotometriaError(f"{key} = {value!r} is not an integer", "an integer", key=key)
    bad = (lo is not None and (v < lo or (lo_open and v == lo))) or (
        hi is not None and (v > hi or (hi_open and v == hi))
    )
    if bad:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        rng = f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"
        raise PhotometriaError(f"{key} = {value!r} is out of range", f"a number in {rng}", key=key)
    return int(v) if integer else v


def integer(value, key: str, *, lo=None, hi=None) -> int:
    return number(value, key, lo=lo, hi=hi, integer=True)


def boolean(value, key: str) -> bool:
    if not isinstance(value, bool):
        raise PhotometriaError(f"{key} = {value!r} is not a boolean", "true or false", key=key)
    return value


def vec3(value, key: str, *, nonzero=False) -> tuple[float, float, float]:
    """Three finite numbers; with nonzero, a vector of non-zero length (a direction)."""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") or len(value) != 3:
        raise PhotometriaError(f"{key} = {value!r} is not a 3-vector", "[x, y, z]", key=key)
    v = tuple(number(c, key) for c in value)
    if nonzero and math.sqrt(sum(c * c for c in v)) < 1e-12:
        raise PhotometriaError(f"{key} = {value!r} has zero length", "a direction of non-zero length", key=key)
    return v


def color(value, key: str, *, nonnegative=True) -> tuple[float, float, float]:
    """A linear RGB triple; a scalar means grey."""
    if isinstance(value, Real) and not isinstance(value, bool):
        value = (value, value, value)
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") or len(value) != 3:
        raise PhotometriaError(f"{key} = {value!r} is not a colour", "[r, g, b] or a number", key=key)
    c = tuple(number(x, key) for x in value)
    if nonnegative and min(c) < 0:
        raise PhotometriaError(f"{key} = {value!r} has a negative component", "components >= 0", key=key)
    return c


def choice(value, key: str, choices) -> str:
    if not isinstance(value, str):
        raise PhotometriaError(f"{key} = {value!r} is not a string", " | ".join(f'"{c}"' for c in choices), key=key)
    return one_of(value, tuple(choices), key, key=key)


def normalize(v) -> tuple[float, float, float]:
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b) -> float:
    return sum(x * y for x, y in zip(a, b))
