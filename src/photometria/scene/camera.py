"""The pinhole (perspective) and orthographic camera of docs/conventions.md."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import PhotometriaError
from ._checks import choice, cross, dot, normalize, number, vec3


@dataclass(frozen=True)
class Camera:
    """A camera at ``position`` (m) looking at ``look_at`` (m).

    ``fov`` is the vertical field of view in degrees (perspective); ``height`` the vertical extent
    of the view in metres (orthographic). Basis (docs/conventions.md): forward f = normalize(look_at − position),
    right r = normalize(f × up), true up u = r × f.
    """

    position: tuple = (0.0, 1.0, 6.0)
    look_at: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    fov: float = 45.0
    projection: str = "perspective"
    height: float = 2.0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "position", vec3(self.position, "position"))
        s(self, "look_at", vec3(self.look_at, "look_at"))
        s(self, "up", vec3(self.up, "up", nonzero=True))
        s(self, "fov", number(self.fov, "fov", lo=0, hi=180, lo_open=True, hi_open=True))
        s(self, "projection", choice(self.projection, "projection", ("perspective", "orthographic")))
        s(self, "height", number(self.height, "height", lo=0, lo_open=True))
        f = tuple(a - b for a, b in zip(self.look_at, self.position))
        if math.sqrt(dot(f, f)) < 1e-12:
            raise PhotometriaError("look_at equals position", "a camera that looks somewhere", key="look_at")
        r = cross(normalize(f), normalize(self.up))
        if math.sqrt(dot(r, r)) < 1e-9:
            raise PhotometriaError("up is parallel to the view direction", "an up vector not along look_at − position", key="up")

    def basis(self):
        """(f, r, u): forward, right and true up unit vectors."""
        f = normalize(tuple(a - b for a, b in zip(self.look_at, self.position)))
        r = normalize(cross(f, normalize(self.up)))
        u = cross(r, f)
        return f, r, u
