"""The four reflection models of the lecture on one sphere, under one light (docs/models/*.md)."""

from __future__ import annotations

import numpy as np

from .. import render
from ..scene import AmbientLight, Camera, Material, Object, PointLight, Scene
from ._base import FigureData, show

KD = (0.8, 0.35, 0.2)
KS = 0.5
P = 32.0
AMBIENT = AmbientLight(intensity=0.1)                       # ca = 0.1 nits
LIGHT = PointLight(position=(-3.0, 3.0, 4.0), intensity=25.0)  # cd
CAMERA = Camera(position=(0.0, 0.0, 4.0), look_at=(0.0, 0.0, 0.0), fov=35.0)
SIZE = 160
# (row name, model, with the ambient light)
MODELS = (("lambert", "lambert", False), ("lambert-ambient", "lambert", True),
          ("phong", "phong", True), ("blinn-phong", "blinn-phong", True))


def model_scene(model: str, ambient: bool) -> Scene:
    sphere = Object(shape="sphere", params={"radius": 1.0, "segments": 64},
                    material=Material(model=model, kd=KD, ks=KS, p=P))
    return Scene(camera=CAMERA, lights=[LIGHT], ambient=AMBIENT if ambient else None, objects=[sphere])


def models() -> FigureData:
    rows, images = [], {}
    for name, model, ambient in MODELS:
        image = render(model_scene(model, ambient), width=SIZE, height=SIZE,
                       aovs=["ambient", "diffuse", "specular", "depth"])
        rows.append((name, float(image.rgb.astype(np.float64).mean())))
        images[name] = image
    return FigureData(
        "models", CAPTIONS["models"],
        ("model", "mean_radiance"), rows, images)


def plot_models(data: FigureData, fig) -> None:
    gs = fig.add_gridspec(2, 4, height_ratios=(3, 1.4))
    for k, (name, _, _) in enumerate(MODELS):
        show(fig.add_subplot(gs[0, k]), data.images[name].rgb, name)
    ax = fig.add_subplot(gs[1, :])
    names = data.column("model")
    ax.barh(names[::-1], data.column("mean_radiance")[::-1], color="C0")
    ax.set_xlabel("mean radiance of the image (nits)")
    ax.tick_params(labelsize=8)


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "models": (
        "The lecture's reflection models on one sphere under one point light (classic form, "
        f"kd = {list(KD)}, ks = {KS:g}, p = {P:g}, ca = {AMBIENT.intensity:g} nits): Lambert, Lambert + ambient "
        "(ka·ca lifts the unlit side), Phong (max(0, v·r)^p) and Blinn-Phong (max(0, n·h)^p, a "
        "broader highlight at the same p). mean_radiance is the mean of each image (nits)."),
}
