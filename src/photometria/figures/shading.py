"""Flat, Gouraud and Phong shading on a low-poly sphere, and face against vertex normals
(docs/shading.md)."""

from __future__ import annotations

import math

import numpy as np

from .. import render
from ..scene import AmbientLight, Camera, DirectionalLight, Material, Object, PointLight, Scene
from ._base import FigureData, grey, show

SEGMENTS = 12                  # 12 around, 6 bands: facets of 30°
# Rotated so that the view direction +Z meets the sphere in the middle of a quad, between vertices
# (longitude 0 is a vertex column on +Z, and the equator a vertex ring).
ROTATE = (15.0, 15.0, 0.0)
SIZE = 161
EXTENT = 2.4                   # m, the orthographic view's height
KD, KS, P = 0.5, 0.5, 32.0
E = 0.8 * math.pi              # lx: c = E/π = 0.8
MODES = ("flat", "gouraud", "phong")


def low_poly_scene(shading: str = "phong", normals: str = "auto", lights=None, ambient=None) -> Scene:
    """The low-poly sphere seen orthographically along −Z, lit along the view direction (l = v)."""
    sphere = Object(shape="sphere", params={"radius": 1.0, "segments": SEGMENTS}, rotate=ROTATE,
                    normals=normals, material=Material(model="phong", kd=KD, ks=KS, p=P))
    if lights is None:
        lights = [DirectionalLight(direction=(0.0, 0.0, -1.0), intensity=E)]
    return Scene(camera=Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0), projection="orthographic",
                               height=EXTENT),
                 lights=lights, ambient=ambient, objects=[sphere], render=_settings(shading))


def _settings(shading):
    from ..scene import RenderSettings
    return RenderSettings(width=SIZE, height=SIZE, shading=shading)


def shading_modes() -> FigureData:
    rows, images = [], {}
    for mode in MODES:
        image = render(low_poly_scene(mode), aovs=["normal", "specular"])
        rows.append((mode, float(grey(image.rgb).max())))
        images[mode] = image
    return FigureData(
        "shading-modes", CAPTIONS["shading-modes"],
        ("mode", "peak_radiance"), rows, images)


def plot_shading_modes(data: FigureData, fig) -> None:
    gs = fig.add_gridspec(2, 3, height_ratios=(3, 1.2))
    for k, mode in enumerate(MODES):
        show(fig.add_subplot(gs[0, k]), data.images[mode].rgb, mode)
    ax = fig.add_subplot(gs[1, :])
    ax.barh(list(MODES)[::-1], data.column("peak_radiance")[::-1], color="C0")
    ax.axvline(E / math.pi * (KD + KS), color="0.6", ls="--", label="c·(kd + ks): the exact peak")
    ax.set_xlabel("peak radiance (nits)")
    ax.legend(fontsize=8, loc="lower right")


NORMALS = ("face", "vertex")
NORMALS_LIGHT = PointLight(position=(-2.5, 2.5, 4.0), intensity=20.0)


def normals() -> FigureData:
    rows, images = [], {}
    for mode in NORMALS:
        image = render(low_poly_scene("phong", normals=mode, lights=[NORMALS_LIGHT], ambient=AmbientLight(intensity=0.15)), aovs=["normal", "depth"])
        hit = np.isfinite(image.aovs["depth"][..., 0] if image.aovs["depth"].ndim == 3 else image.aovs["depth"])
        n = np.round(image.aovs["normal"][hit].astype(np.float64), 5)
        rows.append((mode, int(np.unique(n, axis=0).shape[0]), float(image.rgb.astype(np.float64).mean())))
        images[mode] = image
    return FigureData(
        "normals", CAPTIONS["normals"],
        ("normals", "distinct_normals", "mean_radiance"), rows, images)


def plot_normals(data: FigureData, fig) -> None:
    from ..image import aov_to_uint8
    gs = fig.add_gridspec(2, 2)
    for k, mode in enumerate(NORMALS):
        show(fig.add_subplot(gs[0, k]), data.images[mode].rgb, f"{mode} normals")
        ax = fig.add_subplot(gs[1, k])
        ax.imshow(aov_to_uint8("normal", data.images[mode].aovs["normal"]), interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        count = data.rows[k][1]
        ax.set_title(f"normal AOV: {count} distinct normals", fontsize=9)


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "shading-modes": (
        f"Flat, Gouraud and Phong shading of one low-poly sphere ({SEGMENTS} segments, Phong model p = {P:g}, "
        "light and eye along the view direction, the highlight's centre between vertices). Flat lights "
        "each triangle once; Gouraud lights the vertices and interpolates their colours, so a highlight "
        "that falls between vertices is missed; Phong interpolates the normals and finds it. "
        "peak_radiance is each image's brightest pixel (nits)."),
    "normals": (
        "Face normals against vertex normals on the same low-poly sphere, Phong shading. With face "
        "normals every triangle has one normal and shows as a facet; with vertex normals (the "
        "sphere's own, interpolated across each triangle) the surface looks smooth, while its "
        "silhouette stays polygonal. distinct_normals counts the different normals in the normal AOV."),
}
