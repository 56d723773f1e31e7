"""What a render session's next raster frame may reuse, and for how long (docs/sessions.md).

A frame's work comes in three layers, each kept in the session's ``state`` with the key of what
it depends on, and redone only when that key changes:

* the z-buffer (G-buffer): the triangles (the very joined arrays: a session's build cache hands
  back the same objects while no object changes), the camera, the image size and the samples;
* the shading points of flat, Gouraud and batched Phong samples: the G-buffer's key, the normals,
  the triangles' shading modes and materials;
* the shadow rays' answers, light by light: the G-buffer's key, the normals, the shading modes,
  the Embree scene and that light's record less its colour·intensity (``shadows.visibility_lights``).

So a change of a material's values, of the ambient light or of a light's colour or intensity
re-shades from kept buffers; moving one light traces that light's shadow rays alone; moving the
camera draws everything again. Arrays are compared by identity (the cache holds them, so an
identity cannot be reused by another array), everything else by value: a reused layer is the
one a fresh render computes, bit for bit.
"""

from __future__ import annotations

import types

import numpy as np


class Key:
    """What a kept layer depends on: ``arrays`` compared by identity, ``values`` by equality."""

    __slots__ = ("arrays", "values")

    def __init__(self, arrays, values):
        self.arrays = tuple(arrays)
        self.values = tuple(values)

    def __eq__(self, other):
        return (isinstance(other, Key) and len(self.arrays) == len(other.arrays)
                and all(a is b for a, b in zip(self.arrays, other.arrays)) and self.values == other.values)

    def extend(self, arrays=(), values=()):
        return Key(self.arrays + tuple(arrays), self.values + tuple(values))


def view_key(cs, width, height, sample_off) -> Key:
    """The G-buffer's key: triangles, camera, size, samples (and the scene's extent: the near plane)."""
    cam = cs.camera
    return Key((cs.positions, cs.faces),
               (int(width), int(height), np.ascontiguousarray(sample_off, dtype=np.float64).tobytes(),
                np.asarray(cam.eye, dtype=np.float64).tobytes(), np.asarray(cam.forward, dtype=np.float64).tobytes(),
                np.asarray(cam.right, dtype=np.float64).tobytes(), np.asarray(cam.up, dtype=np.float64).tobytes(),
                float(cam.tan_half_fov), bool(cam.orthographic), float(cam.half_height), float(cs.extent)))


def reused_gbuffer(state, view: Key):
    """The G-buffer the last frame drew, if its key is ``view``; else None."""
    held = getattr(state, "gbuffer", None) if state is not None else None
    if held is not None and held[0] == view:
        return held[1]
    return None


def keep_gbuffer(state, view: Key, g):
    """Remember the G-buffer just drawn (its arrays are the state's own z-buffer, redrawn in place
    by the next ``rasterize``, which always calls this again)."""
    if state is not None:
        state.gbuffer = (view, g)


def forget(state):
    """Drop every kept layer: the next frame draws, places and traces everything again (what a
    benchmark does to time a whole frame)."""
    if state is not None:
        for name in ("gbuffer", "shadow_vis", "points"):
            if hasattr(state, name):
                delattr(state, name)


def _lighting_key(cs, view: Key, phong_points: bool, extra_arrays=()) -> Key:
    return view.extend((cs.normals, cs.face_normals, cs.tri_shading) + tuple(extra_arrays), (bool(phong_points),))


def phong_visibility(state, cs, view: Key, phong_points: bool, ray_scene, ray_lights, shape):
    """(vis, trace, commit) for the shadow rays of the Phong samples lit in resolve: ``vis``
    (L, H, W·S) uint8, kept in ``state``; ``trace`` (L,) bool, the lights whose answers must be
    traced again into ``vis``; ``commit()``, to call once they are, records them as kept."""
    L = shape[0]
    common = _lighting_key(cs, view, phong_points, (ray_scene,))
    keys = [ray_lights[i].tobytes() for i in range(L)]
    held = getattr(state, "shadow_vis", None) if state is not None else None
    if held is None or held.vis.shape != shape or held.common != common:
        vis = held.vis if held is not None and held.vis.shape == shape else np.empty(shape, dtype=np.uint8)
        held = types.SimpleNamespace(vis=vis, common=common, keys=[None] * L)
    trace = np.array([held.keys[i] != keys[i] for i in range(L)], dtype=np.bool_)
    # Until the rays are traced, the lights being traced are kept as nothing.
    for i in range(L):
        if trace[i]:
            held.keys[i] = None
    if state is not None:
        state.shadow_vis = held

    def commit():
        held.keys = keys

    return held.vis, trace, commit


def points_cache(state, cs, view: Key, phong_points: bool):
    """The namespace where ``points.shading_points`` keeps this G-buffer's shading points
    (``placed``) and their shadow answers (``vis`` for the light records ``vis_key``), emptied
    when its key changes; None without a state."""
    if state is None:
        return None
    key = _lighting_key(cs, view, phong_points, (cs.tri_material,))
    held = getattr(state, "points", None)
    if held is None or held.key != key:
        held = state.points = types.SimpleNamespace(key=key, placed=None, vis=None, vis_key=None)
    return held
