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
        s(self, "lights", _sequence(self.lights, "lights", "lights", "lights=[PointLight(...), ...]"))
        s(self, "objects", _sequence(self.objects, "objects", "objects", "objects=[Object(...), ...]"))
        if not hasattr(self.materials, "items"):
            raise PhotometriaError(f"materials is {_a(self.materials)}, not a dict",
                                   'a dict of names to materials: materials={"jade": Material(...)}', key="materials")
        s(self, "materials", dict(self.materials))
        for key, value, kind in (("camera", self.camera, Camera), ("render", self.render, RenderSettings)):
            if not isinstance(value, kind):
                raise PhotometriaError(f"{key} is {_a(value)}, not a {kind.__name__}",
                                       f"{key}={kind.__name__}(...)", key=key)
        if self.ambient is not None and not isinstance(self.ambient, AmbientLight):
            raise PhotometriaError(f"ambient is {_a(self.ambient)}, not an AmbientLight",
                                   "ambient=AmbientLight(...) or None", key="ambient")
        for i, light in enumerate(self.lights):
            if not isinstance(light, (PointLight, SpotLight, DirectionalLight, AreaLight)):
                hint = "; an AmbientLight goes in ambient=" if isinstance(light, AmbientLight) else ""
                raise PhotometriaError(f"lights[{i}] is {_a(light)}, not a light" + hint,
                                       "PointLight, SpotLight, DirectionalLight or AreaLight")
        for name, m in self.materials.items():
            if not isinstance(m, Material):
                raise PhotometriaError(f"materials.{name} is not a Material", "Material(...)")
        for i, obj in enumerate(self.objects):
            if not isinstance(obj, Object):
                raise PhotometriaError(f"objects[{i}] is {_a(obj)}, not an Object", "Object(...)")
            if isinstance(obj.material, str) and obj.material not in self.materials:
                hint = did_you_mean(obj.material, self.materials)
                raise PhotometriaError(f"unknown material {obj.material!r}" + (f", {hint}" if hint else ""),
                                       "a name defined under [materials]" if self.materials else "a [materials.NAME] table",
                                       key=f"objects[{i}].material")
        # Meshes are read (files) and checked (files and in-code arrays) with the scene, not when
        # it is rendered: the compile step and the kernels see valid triangles only.
        for i, obj in enumerate(self.objects):
            try:
                if obj.mesh is not None:
                    obj.mesh_file(self.resolve(obj.mesh))
                elif obj.vertices is not None:
                    obj.checked_mesh()
            except PhotometriaError as e:
                raise e.located(file=self.source, key_prefix=f"objects[{i + 1}]")

    def material_of(self, obj: Object) -> Optional[Material]:
        """The material an object asked for (None: its mesh file's own, else the default)."""
        if isinstance(obj.material, str):
            return self.materials[obj.material]
        return obj.material

    def mesh_file(self, obj: Object):
        """The mesh file of ``obj`` (an object with ``mesh``) as read: its parts, checked."""
        return obj.mesh_file(self.resolve(obj.mesh))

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


def _sequence(value, key: str, what: str, example: str) -> tuple:
    """A list or tuple of scene parts as a tuple; one part or anything else is a clear error
    (``tuple(PointLight())`` would raise a bare TypeError)."""
    if isinstance(value, (list, tuple)):
        return tuple(value)
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise PhotometriaError(f"{key} is {_a(value)}, not a list of {what}", f"a list: {example}",
                               key=key)
    return tuple(value)


def _a(value) -> str:
    """'a PointLight', 'an int': the type of ``value`` with its article, for messages."""
    name = type(value).__name__
    return ("an " if name[:1].lower() in "aeiou" else "a ") + name
