"""Any scene the command line or ``photometria.load_scene`` is given: a TOML scene, a glTF file
(its cameras and lights), a bare mesh (an automatic camera and light rig), or nothing (the demo)."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import PhotometriaError, warn

MESH_SUFFIXES = (".obj", ".ply", ".stl")
GLTF_SUFFIXES = (".gltf", ".glb")


def load_any(path, ground=False, width=None, height=None):
    """The scene ``path`` names: TOML, glTF, a bare mesh, or the demo when None (width and height
    shape an automatic or glTF camera's aspect ratio; ``ground`` adds a floor under a bare mesh)."""
    from ..demo import demo_scene
    if path is None:
        return demo_scene()
    if not isinstance(path, (str, os.PathLike)):
        raise PhotometriaError(f"a scene file name is needed, not {type(path).__name__}",
                               "a file name: a str or a pathlib.Path")
    p = Path(path)
    suffix = p.suffix.lower()
    if p.is_dir():
        raise PhotometriaError("is a folder, not a scene file",
                               "a .toml, .gltf, .glb, .obj, .ply or .stl file", file=p)
    if suffix == ".toml":
        from .scene_toml import load_scene
        if ground:
            warn("--ground applies to a bare mesh file only; ignored for a .toml scene")
        return load_scene(p)
    if suffix in GLTF_SUFFIXES or suffix in MESH_SUFFIXES:
        if not p.exists():
            raise PhotometriaError("no such file", "an existing scene or mesh file", file=p)
        if suffix in GLTF_SUFFIXES:  # its cameras and lights (io/gltf.py)
            from .gltf_scene import load_gltf_scene
            return load_gltf_scene(p, width=width, height=height, ground=ground)
        from .bare_mesh import mesh_scene
        return mesh_scene(p, ground=ground, width=width, height=height)
    if not p.exists():
        raise PhotometriaError("no such file", "an existing .toml, .gltf, .glb, .obj, .ply or .stl file", file=p)
    raise PhotometriaError(f"unknown scene format {p.suffix or '(no extension)'!r}",
                           ".toml, .gltf, .glb, .obj, .ply or .stl", file=p)
