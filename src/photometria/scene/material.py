"""Materials: the reflection models (docs/models/lambert.md, phong.md, blinn-phong.md, oren-nayar.md) and their coefficients."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from ..errors import PhotometriaError
from ..shading.models import MODEL_NAMES
from ._checks import boolean, choice, color, number

MODELS = MODEL_NAMES  # "lambert", "phong", "blinn-phong", "oren-nayar": the registry of shading.models


@dataclass(frozen=True)
class Material:
    """Reflection coefficients (dimensionless linear RGB) of one reflection model.

    ``model``: "lambert" | "phong" (Phong 1975) | "blinn-phong" (Blinn 1977) | "oren-nayar"
    (Oren & Nayar 1994). ``ka`` ambient (defaults to kd), ``kd`` diffuse, ``ks`` specular, ``p``
    the Phong exponent (≥ 0), ``roughness`` Oren-Nayar's facet slope deviation σ in degrees (0..90).
    ``emission`` (nits) makes the object an area light; ``two_sided`` emits from both faces.
    ``kd_texture`` (a :class:`photometria.shading.texture.Texture`, from a mesh file's
    ``map_Kd`` or ``baseColorTexture``) multiplies kd at each point by the texture colour at its
    texture coordinates; a ka equal to kd (its default) is multiplied by it too.
    """

    model: str = "lambert"
    kd: tuple = (0.8, 0.8, 0.8)
    ka: Optional[tuple] = None
    ks: tuple = (0.2, 0.2, 0.2)
    p: float = 32.0
    roughness: float = 20.0
    emission: Optional[tuple] = None
    two_sided: bool = False
    name: str = ""
    kd_texture: Any = None

    def __post_init__(self):
        s = object.__setattr__
        s(self, "model", choice(self.model, "model", MODELS))
        s(self, "kd", color(self.kd, "kd"))
        # Whether ka was left to default to kd: a kd set later by path (docs/parameters.md) moves it too.
        s(self, "_ka_follows_kd", self.ka is None)
        s(self, "ka", self.kd if self.ka is None else color(self.ka, "ka"))
        s(self, "ks", color(self.ks, "ks"))
        s(self, "p", number(self.p, "p", lo=0))
        s(self, "roughness", number(self.roughness, "roughness", lo=0, hi=90))  # degrees (docs/models/oren-nayar.md)
        s(self, "emission", None if self.emission is None else color(self.emission, "emission"))
        s(self, "two_sided", boolean(self.two_sided, "two_sided"))
        if self.kd_texture is not None:
            from ..shading.texture import Texture
            if not isinstance(self.kd_texture, Texture):
                raise PhotometriaError(f"kd_texture = {self.kd_texture!r} is not a Texture", "a Texture or None",
                                       key="kd_texture")

    @property
    def is_emitter(self) -> bool:
        return self.emission is not None and max(self.emission) > 0
