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
        raise PhotometriaError(f"{key} = {value!r} is out of range", range_text(lo, hi, lo_open, hi_open, integer),
                               key=key)
    return int(v) if integer else v


def range_text(lo, hi, lo_open, hi_open, integer) -> str:
    """'an integer in 1..16384', 'a number in [0, 1]', 'a number > 0' (the expected part of a range error)."""
    if integer:
        # Integers are shown whole: "1..1048576", not "[1, 1.04858e+06]".
        lo_i = None if lo is None else int(lo) + (1 if lo_open else 0)
        hi_i = None if hi is None else int(hi) - (1 if hi_open else 0)
        if lo_i is not None and hi_i is not None:
            return f"an integer in {lo_i}..{hi_i}"
        return f"an integer >= {lo_i}" if lo_i is not None else f"an integer <= {hi_i}"
    if lo is not None and hi is not None:
        return f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f"a number {'>' if lo_open else '>='} {lo:g}"
    return f"a number {'<' if hi_open else '<='} {hi:g}"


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
