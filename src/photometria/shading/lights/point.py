"""The point light (docs/lights/point.md): isotropic, ``intensity`` in candela, E = I·att(d) toward it.

Everything the renderers know of the type: its record (:func:`pack`), its distance attenuation
att(d) (a numba function that :func:`photometria.shading.lights.dispatch.arrival` calls for point and spot
lights alike), and its one-line description (``photometria info``). The user-facing
:class:`~photometria.scene.PointLight` (validation, the TOML keys, which are its fields) is in
:mod:`photometria.scene.lights`, which imports no numba; the glTF ``KHR_lights_punctual`` mapping
is in :mod:`photometria.io.gltf_scene`. A path tracer samples it exactly: one shadow ray toward it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ...scene.lights import PointLight
from .. import records as R

CLASS = PointLight
CODE = R.LIGHT_POINT


def fmt(v) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def emitter_row(code: int, light) -> np.ndarray:
    """A punctual light's record with what every type has: its type code and colour × intensity."""
    row = np.zeros(R.LIGHT_COLS)
    row[R.L_TYPE] = code
    row[R.L_RGB:R.L_RGB + 3] = np.asarray(light.color) * light.intensity
    return row


def unit_direction(light) -> np.ndarray:
    """The light's ``direction`` made unit length (the scene file need not give it so)."""
    a = np.asarray(light.direction, dtype=np.float64)
    return a / np.linalg.norm(a)


def positioned_row(code: int, light) -> np.ndarray:
    """The record of a light at a position with a distance falloff (point and spot)."""
    row = emitter_row(code, light)
    row[R.L_POS:R.L_POS + 3] = light.position
    pack_falloff(light, row)
    return row


def pack_falloff(light, row: np.ndarray) -> None:
    """The falloff columns of a point or spot light's record: mode, OpenGL's kc, kl, kq, glTF's range."""
    if light.falloff == "inverse-square":
        row[R.L_FALLOFF] = R.FALLOFF_INVERSE_SQUARE
    elif light.falloff == "none":
        row[R.L_FALLOFF] = R.FALLOFF_NONE
    else:
        row[R.L_FALLOFF] = R.FALLOFF_POLYNOMIAL
        row[R.L_KC:R.L_KQ + 1] = light.falloff
    row[R.L_RANGE] = light.range or 0.0


def pack(light: PointLight) -> np.ndarray:
    """The light's record (LIGHT_COLS float64; records.py)."""
    return positioned_row(CODE, light)


def describe(light: PointLight) -> str:
    return f"point at {fmt(light.position)}, {light.intensity:g} cd × {fmt(light.color)}, falloff {light.falloff}"


@njit(cache=True, nogil=True, inline="always")
def distance_attenuation(mode, kc, kl, kq, rng, d):
    """att(d): 1/d² (Lambert's second law), 1, or OpenGL's 1/(kc + kl·d + kq·d²); times glTF's range window."""
    if mode == R.FALLOFF_INVERSE_SQUARE:
        # (1/d)·(1/d): the reciprocal ``arrival`` takes for l, so one division serves both.
        r = 1.0 / d if d > 0.0 else 0.0
        att = r * r
    elif mode == R.FALLOFF_NONE:
        att = 1.0
    else:
        den = kc + kl * d + kq * d * d
        att = 1.0 / den if den > 0.0 else 0.0
    if rng > 0.0:
        q = d / rng
        w = 1.0 - q * q * q * q
        att *= min(max(w, 0.0), 1.0)
    return att
