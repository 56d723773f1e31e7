"""The user-facing scene model: frozen dataclasses that validate themselves (docs/conventions.md, docs/scene-format.md, docs/python-api.md)."""

from .camera import Camera
from .lights import AmbientLight, AreaLight, DirectionalLight, PointLight, SpotLight
from .material import Material
from .objects import Object
from .scene import Scene
from .settings import RenderSettings

__all__ = ["Camera", "AmbientLight", "AreaLight", "DirectionalLight", "PointLight", "SpotLight",
           "Material", "Object", "Scene", "RenderSettings"]
