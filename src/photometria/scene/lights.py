"""Light sources of SPEC §2, in photometric units (as glTF KHR_lights_punctual).

Point and spot ``intensity`` is in candela (cd), directional in lux (lx), area and ambient radiance
in nits (cd/m²). ``color`` is a linear RGB factor multiplying the intensity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from ..errors import PhotometriaError
from ._checks import boolean, choice, color, cross, dot, number, vec3

FALLOFFS = ("inverse-square", "none")


def _falloff(value):
    """"inverse-square" | "none" | [kc, kl, kq] (OpenGL's 1/(kc + kl·d + kq·d²))."""
    if isinstance(value, str):
        return choice(value, "falloff", FALLOFFS)
    if isinstance(value, (list, tuple)) and len(value) == 3:
        k = tuple(number(x, "falloff", lo=0) for x in value)
        if sum(k) <= 0:
            raise PhotometriaError("falloff = [0, 0, 0] divides by zero", "[kc, kl, kq] not all zero", key="falloff")
        return k
    raise PhotometriaError(f"falloff = {value!r} is not a falloff",
                           '"inverse-square" | "none" | [kc, kl, kq]', key="falloff")


def _range(value):
    return None if value is None else number(value, "range", lo=0, lo_open=True)


@dataclass(frozen=True)
class AmbientLight:
    """Constant radiance ca = color·intensity (nits) from every direction (SPEC §2)."""

    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "color", color(self.color, "color"))
        object.__setattr__(self, "intensity", number(self.intensity, "intensity", lo=0))

    @property
    def radiance(self):
        return tuple(c * self.intensity for c in self.color)


@dataclass(frozen=True)
class PointLight:
    """Isotropic point light at ``position`` (m), ``intensity`` in candela.

    E = color·intensity·att(d): falloff "inverse-square" (1/d², Lambert's second law), "none", or
    [kc, kl, kq]; ``range`` (m) multiplies by clamp(1 − (d/range)⁴, 0, 1) as glTF does.
    """

    position: tuple = (0.0, 5.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    falloff: Union[str, tuple] = "inverse-square"
    range: Optional[float] = None

    def __post_init__(self):
        s = object.__setattr__
        s(self, "position", vec3(self.position, "position"))
        s(self, "color", color(self.color, "color"))
        s(self, "intensity", number(self.intensity, "intensity", lo=0))
        s(self, "falloff", _falloff(self.falloff))
        s(self, "range", _range(self.range))


@dataclass(frozen=True)
class SpotLight:
    """A point light restricted to a cone around ``direction`` (where it points).

    Angles in degrees, measured from the axis: full strength inside ``inner_angle``, nothing beyond
    ``outer_angle`` (default 45), s = t² between them (glTF); inner defaults to outer (a hard edge).
    ``exponent`` e multiplies by max(0, cos θ)^e (OpenGL's GL_SPOT_EXPONENT).
    """

    position: tuple = (0.0, 5.0, 0.0)
    direction: tuple = (0.0, -1.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    falloff: Union[str, tuple] = "inverse-square"
    range: Optional[float] = None
    outer_angle: float = 45.0
    inner_angle: Optional[float] = None
    exponent: float = 0.0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "position", vec3(self.position, "position"))
        s(self, "direction", vec3(self.direction, "direction", nonzero=True))
        s(self, "color", color(self.color, "color"))
        s(self, "intensity", number(self.intensity, "intensity", lo=0))
        s(self, "falloff", _falloff(self.falloff))
        s(self, "range", _range(self.range))
        s(self, "outer_angle", number(self.outer_angle, "outer_angle", lo=0, hi=180))
        inner = self.outer_angle if self.inner_angle is None else self.inner_angle
        s(self, "inner_angle", number(inner, "inner_angle", lo=0, hi=180))
        if self.inner_angle > self.outer_angle:
            raise PhotometriaError(f"inner_angle = {self.inner_angle:g} exceeds outer_angle = {self.outer_angle:g}",
                                   "inner_angle <= outer_angle", key="inner_angle")
        s(self, "exponent", number(self.exponent, "exponent", lo=0))


@dataclass(frozen=True)
class DirectionalLight:
    """A distant light travelling along ``direction``; ``intensity`` is illuminance in lux."""

    direction: tuple = (0.0, -1.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "direction", vec3(self.direction, "direction", nonzero=True))
        s(self, "color", color(self.color, "color"))
        s(self, "intensity", number(self.intensity, "intensity", lo=0))


@dataclass(frozen=True)
class AreaLight:
    """An emitting surface of radiance color·intensity (nits), one-sided toward its normal.

    ``shape`` "rectangle" (``center, u, v``: corners center ± u/2 ± v/2, normal u×v), "disk"
    (``center, normal, radius``) or "polygon" (``vertices``, planar, counter-clockwise seen from
    the lit side). ``two_sided`` emits from both faces. It reflects nothing (a black emitter).
    """

    shape: str = "rectangle"
    center: tuple = (0.0, 0.0, 0.0)
    u: tuple = (1.0, 0.0, 0.0)
    v: tuple = (0.0, 0.0, 1.0)
    normal: tuple = (0.0, -1.0, 0.0)
    radius: float = 0.5
    vertices: Optional[tuple] = None
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    two_sided: bool = False

    def __post_init__(self):
        s = object.__setattr__
        s(self, "shape", choice(self.shape, "shape", ("rectangle", "disk", "polygon")))
        s(self, "center", vec3(self.center, "center"))
        s(self, "u", vec3(self.u, "u", nonzero=True))
        s(self, "v", vec3(self.v, "v", nonzero=True))
        s(self, "normal", vec3(self.normal, "normal", nonzero=True))
        s(self, "radius", number(self.radius, "radius", lo=0, lo_open=True))
        s(self, "color", color(self.color, "color"))
        s(self, "intensity", number(self.intensity, "intensity", lo=0))
        s(self, "two_sided", boolean(self.two_sided, "two_sided"))
        if self.shape == "rectangle":
            n = cross(self.u, self.v)
            if dot(n, n) < 1e-24:
                raise PhotometriaError("u and v are parallel", "a rectangle of non-zero area", key="v")
        if self.shape == "polygon":
            if (self.vertices is None or isinstance(self.vertices, (str, bytes))
                    or not hasattr(self.vertices, "__len__") or len(self.vertices) < 3):
                raise PhotometriaError("a polygon needs at least 3 vertices", "vertices = [[x, y, z], ...]", key="vertices")
            s(self, "vertices", tuple(vec3(p, "vertices") for p in self.vertices))
        elif self.vertices is not None:
            raise PhotometriaError(f"vertices is only for shape = \"polygon\", not \"{self.shape}\"",
                                   "no vertices key", key="vertices")
        if self.shape == "disk":
            if not math.pi * self.radius ** 2 > 0.0:
                raise PhotometriaError(f"radius = {self.radius!r} is too small to have an area", "a radius > 1e-150",
                                       key="radius")
            s(self, "_polygon", None)
        else:
            # Checked (planar, simple, with an area) and triangulated once, when the light is made.
            from ..geometry.polygon import planar_polygon
            if self.shape == "rectangle":
                c, u, v = (np.asarray(a, dtype=np.float64) for a in (self.center, self.u, self.v))
                corners = np.array([c - u / 2 - v / 2, c + u / 2 - v / 2, c + u / 2 + v / 2, c - u / 2 + v / 2])
            else:
                corners = np.asarray(self.vertices, dtype=np.float64)
            s(self, "_polygon", planar_polygon(corners))

    def polygon(self):
        """A rectangle's or polygon's ``(vertices (k, 3), unit normal, triangles (k−2, 3))``."""
        return self._polygon

    @property
    def radiance(self):
        return tuple(c * self.intensity for c in self.color)


Light = Union[PointLight, SpotLight, DirectionalLight, AreaLight]
LIGHT_TYPES = {"point": PointLight, "spot": SpotLight, "directional": DirectionalLight, "area": AreaLight}
