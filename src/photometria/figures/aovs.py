"""The raster renderer's radiance AOVs and their sum (docs/aovs.md)."""

from __future__ import annotations

import numpy as np

from .. import render
from ..scene import AmbientLight, Camera, Material, Object, PointLight, Scene
from ._base import FigureData, show

TERMS = ("ambient", "diffuse", "specular")


def aov_scene() -> Scene:
    floor = Object(shape="plane", params={"size": 8.0}, material=Material(kd=0.6))
    sphere = Object(shape="sphere", params={"radius": 0.7, "segments": 64}, translate=(0.0, 0.7, 0.0),
                    material=Material(model="blinn-phong", kd=(0.7, 0.25, 0.2), ks=0.4, p=48))
    return Scene(camera=Camera(position=(0.0, 2.2, 4.5), look_at=(0.0, 0.5, 0.0), fov=40.0),
                 lights=[PointLight(position=(-2.0, 4.0, 3.0), intensity=30.0)],
                 ambient=AmbientLight(color=(0.6, 0.7, 1.0), intensity=0.12), objects=[floor, sphere])


def aovs() -> FigureData:
    image = render(aov_scene(), width=200, height=150, aovs=list(TERMS) + ["emission"])
    parts = {name: image.aovs[name].astype(np.float64) for name in TERMS}
    total = sum(parts.values())
    rows = [(name, float(parts[name].mean())) for name in TERMS]
    rows.append(("sum", float(total.mean())))
    rows.append(("image", float(image.rgb.astype(np.float64).mean())))
    return FigureData(
        "aovs", CAPTIONS["aovs"],
        ("aov", "mean_radiance"), rows, {"image": image}, extra={"sum": total})


def plot_aovs(data: FigureData, fig) -> None:
    image = data.images["image"]
    panels = [(name, image.aovs[name]) for name in TERMS] + [("sum", data.extra["sum"]), ("image", image.rgb)]
    for k, (name, rgb) in enumerate(panels):
        title = name if k == 0 else ("+ " + name if k < 3 else ("= sum" if name == "sum" else "the image"))
        show(fig.add_subplot(1, len(panels), k + 1), rgb, title)


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "aovs": (
        "The terms of the local model as AOVs: ambient ka·ca, diffuse Σ c_i·kd·max(0, n·l_i) and "
        "specular Σ c_i·ks·max(0, n·h_i)^p (Blinn-Phong); their sum is the image (over a black "
        "background and with no emitters). mean_radiance: the mean of each (nits)."),
}
