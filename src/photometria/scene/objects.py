"""Objects: a built-in shape or a mesh, with a material, a transform and a normals policy (docs/shading.md, docs/scene-format.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

from ..errors import PhotometriaError
from ._checks import choice, integer, number, vec3
from .material import Material

SHAPES = ("sphere", "cube", "plane", "cylinder", "torus")
# Each shape's size keys and defaults (docs/scene-format.md).
SHAPE_PARAMS = {
    "sphere": {"radius": 1.0, "segments": 64},
    "cube": {"size": 1.0},
    "plane": {"size": 10.0, "segments": 1},
    "cylinder": {"radius": 0.5, "height": 1.0, "segments": 64},
    "torus": {"major_radius": 1.0, "minor_radius": 0.25, "segments": 64},
}
MIN_SEGMENTS = {"sphere": 3, "plane": 1, "cylinder": 3, "torus": 3}
MAX_SEGMENTS = 8192
NORMALS = ("face", "vertex", "auto")
WEIGHTINGS = ("angle", "area", "uniform")
SHADINGS = ("flat", "gouraud", "phong")


def _frozen(a, dtype) -> np.ndarray:
    """A read-only copy: an Object is immutable, arrays included, so what it builds can be cached."""
    out = np.array(a, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class Object:
    """One thing in the scene: exactly one of ``shape``, ``mesh`` (a file) or ``vertices``+``faces``.

    ``shape`` takes its size keys in ``params`` (docs/scene-format.md, e.g. ``{"radius": 1}``; lengths in metres).
    ``mesh`` is a path (relative paths are resolved against the scene file's folder).
    ``vertices`` (N×3, m) and ``faces`` (M×3 indices) build a mesh in code; ``vertex_normals``
    (N×3) and ``uvs`` (N×2 texture coordinates, for a material with a ``kd_texture``; (0, 0) is
    the top-left of the image) are optional. ``material`` is a :class:`Material`, the name of a scene material, or
    None (the mesh file's own materials, else the default material). ``translate`` (m),
    ``rotate`` (degrees about X, then Y, then Z) and ``scale`` (a number or 3 factors) place it.
    ``normals`` "face" | "vertex" | "auto", ``crease_angle`` (degrees), ``normal_weighting``
    "angle" | "area" | "uniform"; ``shading`` overrides the render's shading for this object.
    """

    shape: Optional[str] = None
    params: dict = field(default_factory=dict)
    mesh: Optional[Union[str, Path]] = None
    vertices: Any = None
    faces: Any = None
    vertex_normals: Any = None
    uvs: Any = None
    material: Union[Material, str, None] = None
    translate: tuple = (0.0, 0.0, 0.0)
    rotate: tuple = (0.0, 0.0, 0.0)
    scale: Union[float, tuple] = (1.0, 1.0, 1.0)
    normals: str = "auto"
    crease_angle: float = 60.0
    normal_weighting: str = "angle"
    shading: Optional[str] = None
    name: str = ""

    def __post_init__(self):
        s = object.__setattr__
        given = [k for k in ("shape", "mesh", "vertices") if getattr(self, k) is not None]
        if len(given) != 1:
            raise PhotometriaError(
                "an object needs exactly one of shape, mesh or vertices" + (f" (it has {', '.join(given)})" if given else ""),
                'shape = "sphere" | ... or mesh = "file.obj"', key="shape" if not given else given[-1])
        if self.shape is not None:
            s(self, "shape", choice(self.shape, "shape", SHAPES))
            allowed = SHAPE_PARAMS[self.shape]
            params = dict(allowed)
            for k, v in dict(self.params).items():
                if k not in allowed:
                    from ..errors import did_you_mean
                    hint = did_you_mean(k, allowed)
                    raise PhotometriaError(f"unknown key {k!r} for shape \"{self.shape}\"" + (f", {hint}" if hint else ""),
                                           "one of " + ", ".join(allowed), key=k)
                if k == "segments":
                    params[k] = integer(v, k, lo=MIN_SEGMENTS[self.shape], hi=MAX_SEGMENTS)
                else:
                    params[k] = number(v, k, lo=0, lo_open=True)
            s(self, "params", params)
        elif self.params:
            raise PhotometriaError(f"size keys {sorted(self.params)} need a shape", "shape = ...", key=sorted(self.params)[0])
        if self.mesh is not None and not isinstance(self.mesh, (str, Path)):
            raise PhotometriaError(f"mesh = {self.mesh!r} is not a file name", '"file.obj"', key="mesh")
        if self.vertices is not None:
            v = _frozen(self.vertices, np.float64)
            f = _frozen(self.faces if self.faces is not None else [], np.int64)
            if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
                raise PhotometriaError("vertices must be N×3 and faces M×3", "arrays of shape (N, 3) and (M, 3)", key="vertices")
            s(self, "vertices", v)
            s(self, "faces", f)
            if self.vertex_normals is not None:
                vn = _frozen(self.vertex_normals, np.float64)
                if vn.shape != v.shape:
                    raise PhotometriaError("vertex_normals must match vertices", "an N×3 array", key="vertex_normals")
                s(self, "vertex_normals", vn)
            if self.uvs is not None:
                uv = _frozen(self.uvs, np.float64)
                if uv.shape != (v.shape[0], 2):
                    raise PhotometriaError("uvs must have one (u, v) per vertex", "an N×2 array", key="uvs")
                s(self, "uvs", uv)
        elif self.uvs is not None:
            raise PhotometriaError("uvs need vertices", "vertices = ..., faces = ..., uvs = ...", key="uvs")
        if isinstance(self.material, dict):
            s(self, "material", Material(**self.material))
        elif self.material is not None and not isinstance(self.material, (Material, str)):
            raise PhotometriaError(f"material = {self.material!r} is neither a name nor a table", "a material name or {kd = ...}", key="material")
        s(self, "translate", vec3(self.translate, "translate"))
        s(self, "rotate", vec3(self.rotate, "rotate"))
        sc = self.scale
        if isinstance(sc, (int, float)) and not isinstance(sc, bool):
            sc = (sc, sc, sc)
        sc = vec3(sc, "scale")
        if min(abs(c) for c in sc) < 1e-12:
            raise PhotometriaError(f"scale = {list(sc)} has a zero factor", "non-zero scale factors", key="scale")
        s(self, "scale", sc)
        s(self, "normals", choice(self.normals, "normals", NORMALS))
        s(self, "crease_angle", number(self.crease_angle, "crease_angle", lo=0, hi=180))
        s(self, "normal_weighting", choice(self.normal_weighting, "normal_weighting", WEIGHTINGS))
        if self.shading is not None:
            s(self, "shading", choice(self.shading, "shading", SHADINGS))

    def mesh_file(self, path):
        """The mesh file ``path`` (``mesh`` resolved by the scene) as read, read once per path: an
        Object is immutable, so what it loads is kept with it (and read again only where the file
        changed on disk). Raises PhotometriaError for a bad file (docs/errors.md)."""
        from ..io.meshes import MeshFile
        files = self.__dict__.setdefault("_mesh_files", {})
        key = str(path)
        loaded = files.get(key)
        loaded = MeshFile(path) if loaded is None else loaded.current()
        files[key] = loaded
        return loaded

    def checked_mesh(self):
        """An in-code mesh (``vertices`` + ``faces``) checked as a mesh file's are (docs/errors.md):
        ``(vertices, faces, normals or None, uvs or None)`` with degenerate triangles dropped (one
        warning, the first time). Checked once: the Scene does it when it is made."""
        checked = self.__dict__.get("_checked")
        if checked is None:
            from ..io.mesh_data import clean_mesh, warn_dropped
            if self.uvs is None:
                V, F, N, dropped = clean_mesh(self.vertices, self.faces, self.vertex_normals)
                UV = None
            else:
                V, F, N, dropped, UV = clean_mesh(self.vertices, self.faces, self.vertex_normals, uvs=self.uvs)
            warn_dropped(f"object {self.name!r}" if self.name else "object", dropped)
            checked = self.__dict__["_checked"] = (V, F, N, UV)
        return checked

    def __getstate__(self):
        # A pickled scene (a Dask task) carries the file name and the arrays as given; the worker
        # reads and checks them itself.
        return {k: v for k, v in self.__dict__.items() if k not in ("_mesh_files", "_checked")}

    def __setstate__(self, state):
        self.__dict__.update(state)
