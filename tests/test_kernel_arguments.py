"""Kernels take a few bundles of arrays, not dozens of positional arrays (docs/architecture.md).

Scenes that exercise every raster path (Phong rows, Gouraud and flat shading points, shadows,
area lights with soft shadows, a kd texture) and the path tracer are rendered small; then every
numba kernel of the package that got compiled is read back from its signatures, counting the
arrays passed on their own (a named tuple of arrays counts as one argument, the bundle).
"""

import importlib
import pkgutil

import numpy as np
import pytest
from numba.core import types
from numba.core.registry import CPUDispatcher

import photometria as pm
from photometria.demo import demo_scene
from photometria.shading.texture import Texture

# The most arrays a kernel may take one by one; everything beyond goes in a bundle.
MAX_LOOSE_ARRAYS = 10

# Kernels these renders must compile (else the test would check nothing of them).
EXPECTED = {"shade_phong_rows", "shade_resolve", "trace_phong_shadows", "raster_bands", "fill_points",
            "mark_samples", "mark_corners", "point_textures", "resolve_point_rows", "shade_points_chunk", "unshadowed_area_terms", "area_shadow_rays",
            "add_area_terms", "trace_paths"}


def _exercise_every_kernel():
    demo = demo_scene().with_values({"render.width": 48, "render.height": 36})
    for shading in ("phong", "gouraud", "flat"):
        pm.render(demo.with_values({"render.shading": shading}))
    pm.render(demo.with_values({"render.renderer": "path", "render.spp": 2, "render.max_depth": 2}))
    checker = np.array([[[0.9, 0.1, 0.1], [0.1, 0.9, 0.1]], [[0.1, 0.1, 0.9], [0.9, 0.9, 0.1]]])
    quad = pm.Object(vertices=[(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1)], faces=[(0, 2, 1), (0, 3, 2)],
                     uvs=[(0, 0), (1, 0), (1, 1), (0, 1)],
                     material=pm.Material(kd=(1, 1, 1), kd_texture=Texture(checker)))
    ball = pm.Object(shape="sphere", params={"radius": 0.3}, translate=(0, 0.4, 0))
    scene = pm.Scene(camera=pm.Camera(position=(0, 2, 3), look_at=(0, 0, 0)),
                     lights=[pm.AreaLight(shape="rectangle", center=(0, 1.5, 0), u=(0.5, 0, 0), v=(0, 0, 0.5),
                                          intensity=5.0)],
                     objects=[quad, ball],
                     render=pm.RenderSettings(width=40, height=30, area_samples=4, shadows=True))
    pm.render(scene)


def _compiled_kernels():
    out = {}
    for info in pkgutil.walk_packages(pm.__path__, "photometria."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module.__name__:
                for sig in value.signatures:
                    loose = sum(isinstance(t, types.Array) for t in sig)
                    out[f"{info.name}.{name}"] = max(loose, out.get(f"{info.name}.{name}", 0))
    return out


@pytest.fixture(scope="module")
def kernels():
    _exercise_every_kernel()
    return _compiled_kernels()


def test_the_renders_compiled_every_kernel_that_is_checked(kernels):
    seen = {name.rsplit(".", 1)[-1] for name in kernels}
    assert EXPECTED <= seen, sorted(EXPECTED - seen)


def test_no_kernel_takes_dozens_of_loose_arrays(kernels):
    heavy = {name: n for name, n in kernels.items() if n > MAX_LOOSE_ARRAYS}
    assert not heavy, heavy
