"""The Scene: camera, lights, materials, objects and render settings, validated as a whole."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

from ..errors import PhotometriaError, did_you_mean
from .camera import Camera
from .lights import AmbientLight, AreaLight, DirectionalLight, PointLight, SpotLight
from .material import Material
from .objects import Object
from .settings import RenderSettings


@dataclass(frozen=True)
class Scene:
    """Everything a renderer needs. ``base_dir`` resolves relative mesh paths (the scene file's folder).

    ``ambient`` None means no ambient light (ca = 0). ``materials`` maps names to materials that
    objects may refer to by name.
    """

    camera: Camera = field(default_factory=Camera)
    lights: tuple = ()
    ambient: Optional[AmbientLight] = None
    materials: dict = field(default_factory=dict)
    objects: tuple = ()
    render: RenderSettings = field(default_factory=RenderSettings)
    base_dir: Optional[Path] = None
    source: Optional[str] = None  # the file it came from, for messages

    def __post_init__(self):
        s = object.__setattr__
        s(self, "lights", tuple(self.lights))
        s(self, "objects", tuple(self.objects))
        s(self, "materials", dict(self.materials))
        for i, light in enumerate(self.lights):
            if not isinstance(light, (PointLight, SpotLight, DirectionalLight, AreaLight)):
                raise PhotometriaError(f"lights[{i}] is a {type(light).__name__}, not a light", "PointLight, SpotLight, DirectionalLight or AreaLight")
        for name, m in self.materials.items():
            if not isinstance(m, Material):
                raise PhotometriaError(f"materials.{name} is not a Material", "Material(...)")
        for i, obj in enumerate(self.objects):
            if not isinstance(obj, Object):
                raise PhotometriaError(f"objects[{i}] is a {type(obj).__name__}, not an Object", "Object(...)")
            if isinstance(obj.material, str) and obj.material not in self.materials:
                hint = did_you_mean(obj.material, self.materials)
                raise PhotometriaError(f"unknown material {obj.material!r}" + (f", {hint}" if hint else ""),
                                       "a name defined under [materials]" if self.materials else "a [materials.NAME] table",
                                       key=f"objects[{i}].material")

    def material_of(self, obj: Object) -> Optional[Material]:
        """The material an object asked for (None: its mesh file's own, else the default)."""
        if isinstance(obj.material, str):
            return self.materials[obj.material]
        return obj.material

    def resolve(self, path) -> Path:
        p = Path(path)
        if not p.is_absolute() and self.base_dir is not None:
            p = Path(self.base_dir) / p
        return p

    def with_values(self, values: dict) -> "Scene":
        """A new, validated Scene with values set by dotted path (docs/parameters.md), e.g.
        ``scene.with_values({"materials.jade.p": 40, "lights.0.position": [1, 2, 3]})``."""
        from .paths import apply_values
        return apply_values(self, values)

    def with_render(self, **overrides) -> "Scene":
        return replace(self, render=self.render.with_overrides(**overrides))
