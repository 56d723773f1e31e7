"""The raster benchmark scene, as plain data, shared by the peer (bench/peer_llvmpipe.py) and photometria.

Everything here is in photometria's units and conventions (docs/conventions.md, docs/lights/point.md, docs/models/blinn-phong.md): world right-handed
and Y up, fov the vertical field of view in degrees, directional intensity in lux, point
intensity in candela, ambient radiance in nits, colours linear RGB. The keys are those of a
scene file's tables (docs/scene-format.md) so the same dicts can be written to TOML or handed to
photometria's ``Camera``/``DirectionalLight``/``PointLight``/``AmbientLight``/``Material``.

The mesh is not stored: ``build_mesh(name)`` makes it with trimesh's UV sphere, so both sides
draw the very same triangles (photometria's own ``shape = "sphere"`` tessellates differently).
"""

from __future__ import annotations

CAMERA = {
    "position": (0.0, 0.0, 3.2),
    "look_at": (0.0, 0.0, 0.0),
    "up": (0.0, 1.0, 0.0),
    "fov": 45.0,
    # Clip planes for the OpenGL peer only (photometria's raster has none); the sphere lies at
    # distances 2.2..4.2 from the eye, well inside them.
    "near": 0.1,
    "far": 100.0,
}

LIGHTS = [
    {"type": "directional", "direction": (-1.0, -1.0, -1.0), "color": (1.0, 1.0, 1.0), "intensity": 2.0},
    {"type": "point", "position": (2.0, 2.0, 2.0), "color": (1.0, 1.0, 1.0), "intensity": 8.0,
     "falloff": "inverse-square"},
    {"type": "point", "position": (-2.0, 1.0, 2.0), "color": (1.0, 1.0, 1.0), "intensity": 8.0,
     "falloff": "inverse-square"},
]

# [ambient]: a constant radiance ca = color·intensity (nits).
AMBIENT = {"color": (1.0, 1.0, 1.0), "intensity": 0.05}

# ka = kd, as photometria defaults it; ks a grey.
MATERIAL = {
    "model": "blinn-phong",
    "kd": (0.7, 0.3, 0.2),
    "ka": (0.7, 0.3, 0.2),
    "ks": (0.3, 0.3, 0.3),
    "p": 32.0,
}

# Render settings photometria must use to draw what the peer draws: classic formulas, one
# sample per pixel at its centre, no shadows (OpenGL has none; on a convex sphere they would
# change nothing but cost time), black background.
RENDER = {
    "renderer": "raster",
    "reflection": "classic",
    "shading": "phong",
    "samples": 1,
    "shadows": False,
    "background": (0.0, 0.0, 0.0),
}

# The meshes: trimesh.creation.uv_sphere(radius, count) -> faces; all watertight, no
# degenerate triangle, counter-clockwise seen from outside. Vertex normals are the exact
# sphere normals (vertex / radius).
MESHES = {
    "sphere_1m": {"radius": 1.0, "count": (500, 500)},   # 996,000 triangles, 498,002 vertices
    "sphere_10k": {"radius": 1.0, "count": (50, 50)},    # 9,600 triangles, 4,802 vertices
    "sphere_100k": {"radius": 1.0, "count": (158, 158)},  # 98,592 triangles (the viewer's case)
}

# The benchmark cases: (mesh, width, height, shading); PEERS.md gives llvmpipe's figures for them.
CASES = [
    ("sphere_1m", 1920, 1080, "phong"),
    ("sphere_1m", 1920, 1080, "gouraud"),
    ("sphere_1m", 1920, 1080, "flat"),
    ("sphere_10k", 1920, 1080, "phong"),
    ("sphere_1m", 512, 512, "phong"),
    ("sphere_100k", 640, 480, "phong"),
]

SCENE = {
    "camera": CAMERA,
    "lights": LIGHTS,
    "ambient": AMBIENT,
    "material": MATERIAL,
    "render": RENDER,
    "meshes": MESHES,
    "cases": CASES,
}


def build_mesh(name: str):
    """(vertices float64 N×3, faces int64 M×3, vertex normals float64 N×3) of ``MESHES[name]``."""
    import numpy as np
    import trimesh

    spec = MESHES[name]
    mesh = trimesh.creation.uv_sphere(radius=spec["radius"], count=list(spec["count"]))
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    normals = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    return vertices, faces, normals
