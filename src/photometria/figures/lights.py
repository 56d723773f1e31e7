"""The light types of the lecture on one floor, each with its illuminance at a metered point
(docs/lights/point.md, spot.md, directional.md, area.md)."""

from __future__ import annotations

import math

from .. import render
from ..scene import (AreaLight, Camera, DirectionalLight, Material, Object, PointLight, Scene,
                     SpotLight)
from ._base import FigureData, floor_illuminance, show

HEIGHT = 2.0                   # m above the metered point (the origin) for the local lights
LIGHTS = {
    "point": PointLight(position=(0.0, HEIGHT, 0.0), intensity=8.0),                      # cd
    "spot": SpotLight(position=(0.0, HEIGHT, 0.0), direction=(0.0, -1.0, 0.0), intensity=8.0,
                      outer_angle=30.0, inner_angle=20.0),
    "directional": DirectionalLight(direction=(1.0, -2.0, 0.5), intensity=2.0),            # lx
    "area": AreaLight(shape="disk", center=(0.0, HEIGHT, 0.0), normal=(0.0, -1.0, 0.0), radius=0.5,
                      intensity=8.0),                                                      # nits
}
# A sphere beside the metered point: it casts each light's shadow but hides none of them from it.
SPHERE = Object(shape="sphere", params={"radius": 0.5, "segments": 48}, translate=(1.0, 0.5, -0.6),
                material=Material(model="blinn-phong", kd=(0.2, 0.35, 0.7), ks=0.3, p=40))
CAMERA = Camera(position=(0.0, 3.0, 5.5), look_at=(0.2, 0.3, -0.3), fov=40.0)


def lights() -> FigureData:
    rows, images = [], {}
    for name, light in LIGHTS.items():
        e, _ = floor_illuminance([light], size=9, extent=4.0, floor_size=10.0, objects=[SPHERE])
        rows.append((name, e))
        floor = Object(shape="plane", params={"size": 10.0}, material=Material(kd=0.6))
        images[name] = render(Scene(camera=CAMERA, lights=[light], objects=[floor, SPHERE]),
                              width=200, height=150, aovs=[])
    return FigureData(
        "lights", CAPTIONS["lights"],
        ("light", "E_lx"), rows, images)


def closed_form(name: str) -> float:
    """E (lx) at the origin on the floor (normal +Y), for the checks and the plot."""
    light = LIGHTS[name]
    if name in ("point", "spot"):
        return light.intensity / HEIGHT ** 2     # straight below: n·l = 1, inside the spot's inner cone
    if name == "directional":
        d = light.direction
        return light.intensity * -d[1] / math.sqrt(sum(c * c for c in d))
    r = light.radius
    return math.pi * light.intensity * r * r / (r * r + HEIGHT ** 2)   # a disk on its axis: πL·sin²α


def plot_lights(data: FigureData, fig) -> None:
    gs = fig.add_gridspec(2, 4, height_ratios=(2, 1.3))
    for k, name in enumerate(LIGHTS):
        show(fig.add_subplot(gs[0, k]), data.images[name].rgb, name)
    ax = fig.add_subplot(gs[1, :])
    names = data.column("light")
    x = range(len(names))
    ax.bar([i - 0.2 for i in x], data.column("E_lx"), width=0.4, color="C0", label="measured (illuminance AOV)")
    ax.bar([i + 0.2 for i in x], [closed_form(n) for n in names], width=0.4, color="0.7", label="closed form")
    ax.set_xticks(list(x))
    ax.set_xticklabels(names)
    ax.set_ylabel("E at the metered point (lx)")
    ax.set_ylim(0.0, 1.35 * max(data.column("E_lx")))
    ax.legend(fontsize=8, ncol=2, loc="upper right")


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "lights": (
        "The light types, each alone over one floor with a sphere: a point light (8 cd, 2 m up: "
        "1/d² and hard shadows), a spot (the same, cut to a cone with a soft edge from 20° to 30°), a "
        "directional light (2 lx, no falloff, parallel shadows) and a disk area light (radius 0.5 m, "
        "8 nits: soft shadows). E_lx is the illuminance measured at the floor point below the lights."),
}
