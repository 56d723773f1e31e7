"""A scene around a bare mesh file: an automatic camera and a key/fill/rim light rig (docs/cli.md).

The camera looks at the centre of the mesh's bounding sphere from the front, a little above and to
the right, at the distance where the sphere fills about 80% of the smaller image side. The rig is
three directional lights (so it does not depend on the mesh's size): a key light from the upper
left, a dimmer fill from the right and a rim light from behind, plus a little ambient light.
"""

from __future__ import annotations

import math

import numpy as np

from ..scene import AmbientLight, Camera, DirectionalLight, Material, Object, RenderSettings, Scene

FILL_FRACTION = 0.8
VIEW_DIRECTION = np.array([0.45, 0.35, 1.0])  # from the centre toward the camera


def bounding_sphere(parts):
    """Centre, radius, low and high corner of the vertices of mesh parts already loaded."""
    pts = np.concatenate([part.vertices for part in parts])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = 0.5 * (lo + hi)
    radius = float(np.linalg.norm(pts - center, axis=1).max())
    return center, max(radius, 1e-9), lo, hi


# Directional lights, so that the rig does not depend on the mesh's size.
RIG_LIGHTS = (
    DirectionalLight(direction=(0.6, -0.8, -0.5), intensity=2.2),   # key, upper left front
    DirectionalLight(direction=(-0.8, -0.3, -0.5), intensity=0.7),  # fill, right
    DirectionalLight(direction=(0.0, -0.5, 1.0), intensity=1.2),    # rim, from behind
)
RIG_AMBIENT = AmbientLight(intensity=0.05)


def ground_plane(center, radius, lo) -> Object:
    """A grey floor under the mesh (``--ground``), 12 bounding radii wide."""
    return Object(shape="plane", params={"size": 12.0 * radius},
                  translate=(float(center[0]), float(lo[1]), float(center[2])),
                  material=Material(kd=0.5, name="ground"))


def auto_camera(center, radius, width, height, fov=45.0) -> Camera:
    t = math.tan(math.radians(fov) / 2.0)
    t_small = t * min(1.0, width / height)  # tangent of the half-angle of the smaller image side
    alpha = math.atan(FILL_FRACTION * t_small)
    distance = radius / math.sin(alpha)
    d = VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)
    return Camera(position=tuple(center + distance * d), look_at=tuple(center), fov=fov)


def mesh_scene(path, ground=False, width=None, height=None) -> Scene:
    """A bare mesh file with the automatic camera and the rig; the file is read once, here (the
    Scene finds its Object's mesh loaded)."""
    settings = RenderSettings(**{k: v for k, v in (("width", width), ("height", height)) if v is not None})
    mesh = Object(mesh=str(path), normals="auto")
    center, radius, lo, hi = bounding_sphere(mesh.mesh_file(path).parts)
    objects = [mesh]
    if ground:
        objects.append(ground_plane(center, radius, lo))
    return Scene(camera=auto_camera(center, radius, settings.width, settings.height), lights=RIG_LIGHTS,
                 ambient=RIG_AMBIENT, objects=tuple(objects), render=settings, source=str(path))
