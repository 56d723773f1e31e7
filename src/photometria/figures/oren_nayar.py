"""Where Lambert's law fails: a rough sphere lit from the eye looks flat (Oren & Nayar 1994; docs/models/oren-nayar.md).

A sphere of kd = 1 is lit by a directional light travelling along the view direction (l = v, as
the full Moon is lit by the Sun behind the Earth) and seen by an orthographic camera. At a point
whose normal makes the angle θ with v, Lambert's radiance falls as cos θ toward the limb; an
Oren-Nayar surface of roughness σ gives E/π·(A cos θ + B sin²θ) (with l = v: cos(φ_v − φ_l) = 1 and
α = β = θ), so its limb stays bright. Measured on a one-pixel-high row through the sphere's centre,
from the ``diffuse`` and ``normal`` AOVs: ``limb_ratio`` is the radiance where θ = 60° over the
radiance at the centre, linearly interpolated between the two pixels around 60° (Lambert: 0.5).
"""

from __future__ import annotations

import math

import numpy as np

from .. import render
from ..scene import Camera, DirectionalLight, Material, Object, Scene
from ._base import FigureData, show

ROW = 801                       # pixels across the row (odd: the centre pixel looks at the sphere's centre)
EXTENT = 2.2                    # m across the row (the sphere's radius is 1 m)
SEGMENTS = 128
TILT = (7.3, 11.1, 0.0)         # keeps the row off the UV sphere's vertex rings and seams
ROUGHNESS = (0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0)   # σ, degrees
LIMB_DEG = 60.0
PICTURE = 161
PICTURE_ROUGHNESS = (0.0, 30.0, 90.0)
E = math.pi                     # lx: kd = 1 then gives L = cos θ·(A + B sin θ tan θ) nits
SPHERE = Object(shape="sphere", params={"radius": 1.0, "segments": SEGMENTS}, rotate=TILT, material="moon")


def moon_scene(roughness: float, row: bool = True) -> Scene:
    """The headlit sphere; ``row``: the camera of the one-pixel-high measuring row, else of a picture."""
    return Scene(lights=[DirectionalLight(direction=(0.0, 0.0, -1.0), intensity=E)], objects=[SPHERE],
                 materials={"moon": Material(model="oren-nayar", kd=1.0, roughness=roughness)},
                 camera=Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0),
                               projection="orthographic", height=EXTENT / ROW if row else EXTENT))


def profile(roughness: float):
    """(θ in degrees, radiance in nits) from the sphere's centre outward along the row."""
    image = render(moon_scene(roughness), width=ROW, height=1, shadows=False, aovs=["diffuse", "normal"],
                   threads=1)
    c = ROW // 2
    radiance = image.aovs["diffuse"][0, c:, :].astype(np.float64).mean(axis=1)
    nz = np.clip(image.aovs["normal"][0, c:, 2].astype(np.float64), -1.0, 1.0)
    hit = nz > 0.0
    return np.degrees(np.arccos(nz[hit])), radiance[hit]


def limb_ratio(theta_deg, radiance, at=LIMB_DEG) -> float:
    """The radiance at θ = ``at`` (linear between the two samples around it) over the centre's."""
    return float(np.interp(at, theta_deg, radiance) / radiance[0])


def oren_nayar_figure() -> FigureData:
    rows, profiles = [], {}
    for sigma in ROUGHNESS:
        theta, radiance = profile(sigma)
        profiles[sigma] = (theta, radiance)
        rows.append((sigma, limb_ratio(theta, radiance)))
    images = {f"σ = {s:g}°": render(moon_scene(s, row=False), width=PICTURE, height=PICTURE, shadows=False)
              for s in PICTURE_ROUGHNESS}
    return FigureData("oren-nayar", CAPTIONS["oren-nayar"], ("roughness_deg", "limb_ratio"), rows, images,
                      extra={"profiles": profiles})


def plot_oren_nayar(data: FigureData, fig) -> None:
    gs = fig.add_gridspec(1, len(PICTURE_ROUGHNESS) + 2)
    for k, (label, image) in enumerate(data.images.items()):
        show(fig.add_subplot(gs[0, k]), image.rgb, label)
    ax = fig.add_subplot(gs[0, len(PICTURE_ROUGHNESS):])
    for sigma, (theta, radiance) in data.extra["profiles"].items():
        ax.plot(theta, radiance / radiance[0], lw=1.2, label=f"σ = {sigma:g}°")
    t = np.linspace(0.0, 89.0, 200)
    ax.plot(t, np.cos(np.radians(t)), "k:", lw=1.0, label="cos θ (Lambert)")
    ax.set_xlabel("θ from the view direction (degrees)")
    ax.set_ylabel("radiance / radiance at the centre")
    ax.legend(fontsize=7)
    ax.tick_params(labelsize=8)


CAPTIONS = {
    "oren-nayar": (
        "A kd = 1 sphere lit from the eye (l = v, like the full Moon) with the Oren-Nayar model at "
        f"roughness σ = {', '.join(f'{s:g}' for s in ROUGHNESS)}°. Lambert's law (σ = 0) darkens it as cos θ "
        "toward the limb; rough surfaces scatter back toward the light and stay bright, E/π·(A cos θ + B sin²θ). "
        f"limb_ratio is the measured radiance at θ = {LIMB_DEG:g}° over the centre's (Lambert: 0.5)."),
}
