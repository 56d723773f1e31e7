"""The local model against the rendering equation on one room (docs/renderers/raster.md,
docs/renderers/path.md)."""

from __future__ import annotations

import numpy as np

from .. import render
from ..scene import AreaLight, Camera, Material, Object, Scene
from ._base import FigureData, show

SPP = 64
WIDTH, HEIGHT = 160, 120


def room() -> Scene:
    """A 2.4 m room with a red and a green wall, two spheres and a ceiling panel light."""
    white = Material(kd=0.75)
    red = Material(kd=(0.7, 0.08, 0.06))
    green = Material(kd=(0.1, 0.6, 0.12))
    glossy = Material(model="blinn-phong", kd=(0.25, 0.35, 0.6), ks=0.3, p=60)
    wall = {"size": 2.4}
    objects = [
        Object(shape="plane", params=wall, material=white),                                            # floor
        Object(shape="plane", params=wall, rotate=(180, 0, 0), translate=(0, 2.4, 0), material=white),  # ceiling
        Object(shape="plane", params=wall, rotate=(90, 0, 0), translate=(0, 1.2, -1.2), material=white),
        Object(shape="plane", params=wall, rotate=(0, 0, -90), translate=(-1.2, 1.2, 0), material=red),
        Object(shape="plane", params=wall, rotate=(0, 0, 90), translate=(1.2, 1.2, 0), material=green),
        Object(shape="sphere", params={"radius": 0.4}, translate=(-0.45, 0.4, -0.2), material=white),
        Object(shape="sphere", params={"radius": 0.35}, translate=(0.5, 0.35, 0.3), material=glossy),
    ]
    panel = AreaLight(shape="rectangle", center=(0.0, 2.39, 0.0), u=(0.8, 0.0, 0.0), v=(0.0, 0.0, 0.8),
                      intensity=12.0)
    return Scene(camera=Camera(position=(0.0, 1.6, 4.2), look_at=(0.0, 0.8, 0.0), fov=45.0),
                 lights=[panel], objects=objects)


def local_vs_global() -> FigureData:
    scene = room()
    # Normalized reflection: the raster image is then exactly the path tracer's direct-light term.
    raster = render(scene, width=WIDTH, height=HEIGHT, reflection="normalized", aovs=[])
    path = render(scene, width=WIDTH, height=HEIGHT, renderer="path", spp=SPP, max_depth=8, aovs=["variance"])
    difference = path.rgb.astype(np.float64) - raster.rgb.astype(np.float64)
    rows = [("raster", float(raster.rgb.astype(np.float64).mean())),
            ("path", float(path.rgb.astype(np.float64).mean())),
            ("difference", float(difference.mean()))]
    return FigureData(
        "local-vs-global", CAPTIONS["local-vs-global"],
        ("image", "mean_radiance"), rows, {"raster": raster, "path": path}, extra={"difference": difference})


def plot_local_vs_global(data: FigureData, fig) -> None:
    show(fig.add_subplot(1, 3, 1), data.images["raster"].rgb, "raster: the local model")
    show(fig.add_subplot(1, 3, 2), data.images["path"].rgb, "path tracer: the rendering equation")
    # The difference is mostly small: shown 4× brighter, negative noise clipped to black.
    show(fig.add_subplot(1, 3, 3), np.clip(data.extra["difference"], 0.0, None), "difference (×4)", exposure=2.0)


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "local-vs-global": (
        "The local model against the rendering equation: one room rendered by the raster renderer "
        "(normalized reflection, direct light only) and by the path tracer (max_depth 8, "
        f"{SPP} samples per pixel), and their difference, the light that arrives after bouncing: colour "
        "bleeding from the red and green walls, a lit ceiling, filled shadows. mean_radiance: the "
        "mean of each image (nits)."),
}
