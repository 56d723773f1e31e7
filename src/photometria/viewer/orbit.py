"""Moving the camera with the mouse, and drawing pick's vectors over the image (docs/viewer.md).

Orbit and zoom change only ``camera.position`` (and an orthographic camera's ``height``), as a
user could with the controls: the orbit turns the eye about ``look_at`` around the camera's
``up``, the wheel moves it along the line of sight. ``project`` is the camera of
docs/conventions.md run backwards: a world point to continuous pixel coordinates.
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry.transforms import unit

__all__ = ["orbit", "zoom", "project", "pick_overlay"]

RADIANS_PER_PIXEL = math.radians(0.4)
MAX_ELEVATION = math.radians(89.0)


def orbit(camera, dx: float, dy: float) -> list:
    """The new ``camera.position`` after dragging (dx, dy) pixels: right turns the scene to the
    right (the eye goes left), down tilts it toward the viewer (the eye rises), as in Blender's
    and three.js's orbit controls. The elevation stops 1° short of the poles."""
    target = np.asarray(camera.look_at, dtype=np.float64)
    offset = np.asarray(camera.position, dtype=np.float64) - target
    up = unit(camera.up)
    radius = float(np.linalg.norm(offset))
    along = float(offset @ up)
    flat = offset - along * up
    elevation = math.atan2(along, float(np.linalg.norm(flat)))
    # A reference frame in the plane perpendicular to up.
    e1 = unit(flat) if np.linalg.norm(flat) > 1e-12 * radius else unit(np.cross(up, [1.0, 0.0, 0.0]))
    if not np.linalg.norm(e1) > 0:
        e1 = unit(np.cross(up, [0.0, 0.0, 1.0]))
    e2 = np.cross(up, e1)
    azimuth = -dx * RADIANS_PER_PIXEL
    elevation = max(-MAX_ELEVATION, min(MAX_ELEVATION, elevation + dy * RADIANS_PER_PIXEL))
    direction = math.cos(elevation) * (math.cos(azimuth) * e1 + math.sin(azimuth) * e2) + math.sin(elevation) * up
    return [float(x) for x in target + radius * direction]


def zoom(camera, factor: float) -> dict:
    """Values for a wheel step: the eye's distance to ``look_at`` times ``factor`` (> 0); an
    orthographic camera scales its ``height`` instead. Returns ``{path: value}``."""
    factor = float(factor)
    if not (factor > 0 and math.isfinite(factor)):
        raise ValueError("zoom factor must be a positive number")
    if camera.projection == "orthographic":
        return {"camera.height": float(camera.height) * factor}
    target = np.asarray(camera.look_at, dtype=np.float64)
    offset = np.asarray(camera.position, dtype=np.float64) - target
    return {"camera.position": [float(x) for x in target + offset * factor]}


def project(camera, width: int, height: int, point):
    """World ``point`` → (x, y) in pixels from the image's top-left corner (pixel i spans
    [i, i+1)), or None behind the camera. Inverse of the pixel → image plane map of
    docs/conventions.md."""
    f, r, u = (np.asarray(a, dtype=np.float64) for a in camera.basis())
    d = np.asarray(point, dtype=np.float64) - np.asarray(camera.position, dtype=np.float64)
    aspect = width / height
    if camera.projection == "orthographic":
        half = camera.height / 2.0
        sx, sy = float(d @ r) / (half * aspect), float(d @ u) / half
    else:
        z = float(d @ f)
        if z <= 1e-9:
            return None
        t = math.tan(math.radians(camera.fov) / 2.0)
        sx, sy = float(d @ r) / (z * t * aspect), float(d @ u) / (z * t)
    return (sx + 1.0) / 2.0 * width, (1.0 - sy) / 2.0 * height


def pick_overlay(pick: dict, camera, width: int, height: int, length_px: float = 70.0) -> dict:
    """Screen-space arrows for pick's vectors at its surface point: ``{"origin": [x, y], "arrows":
    [{"name", "light", "to": [x, y]}, ...]}``, each unit vector drawn ``length_px`` long where it
    lies in the image plane and shorter as it turns toward or away from the eye (foreshortened as
    the camera sees it). Empty where the pick saw no surface."""
    if "position" not in pick:
        return {}
    p = np.asarray(pick["position"], dtype=np.float64)
    origin = project(camera, width, height, p)
    if origin is None:
        return {}
    f = np.asarray(camera.basis()[0], dtype=np.float64)
    if camera.projection == "orthographic":
        world_per_px = camera.height / height
    else:
        z = float((p - np.asarray(camera.position, dtype=np.float64)) @ f)
        world_per_px = 2.0 * z * math.tan(math.radians(camera.fov) / 2.0) / height
    eps = world_per_px  # one pixel's worth of world length: the projection is linear enough over it
    arrows = []

    def arrow(name, vec, light=None):
        if vec is None:
            return
        q = project(camera, width, height, p + eps * unit(vec))
        if q is None:
            return
        dx, dy = q[0] - origin[0], q[1] - origin[1]
        arrows.append({"name": name, "light": light,
                       "to": [origin[0] + dx * length_px, origin[1] + dy * length_px]})

    arrow("n", pick.get("n"))
    arrow("v", pick.get("v"))
    for i, light in enumerate(pick.get("lights", ())):
        for name in ("l", "r", "h"):
            if light.get(name) is not None:
                arrow(name, light[name], i)
    return {"origin": list(origin), "arrows": arrows}
