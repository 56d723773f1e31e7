"""The Phong exponent: highlight width against p, and Phong against Blinn-Phong at matched highlights.

Measured on a one-pixel-high orthographic render through the centre of a sphere, lit by a
directional light travelling along the view direction (light and eye on the normal's side, l = v).
There the specular AOV is ks·E/π times the lobe; with ks = 1 and E = π lx it is the lobe itself:
Phong's max(0, v·r)^p = cos(2α)^p and Blinn's max(0, n·h)^p = cos(α)^p, α the angle of the
shading normal (the normal AOV) from v. Half-widths are where the lobe falls to half its peak,
linearly interpolated between the two pixels around it (docs/models/phong.md,
docs/models/blinn-phong.md).
"""

from __future__ import annotations

import math

import numpy as np

from .. import render
from ..scene import Camera, DirectionalLight, Material, Object, Scene
from ._base import FigureData, half_width, show

ROW = 801                      # pixels across the row (odd: the centre pixel looks at the sphere's centre)
EXTENT = 2.2                   # m across the row (the sphere's radius is 1 m)
SEGMENTS = 128
TILT = (7.3, 11.1, 0.0)        # keeps the row off the UV sphere's vertex rings and seams
PHONG_P = (1, 2, 4, 8, 16, 32, 64, 128, 256)
BLINN_P = tuple(2.0 ** (k / 4.0) for k in range(0, 4 * 11 + 1))   # 1 .. 2048, 4 per octave
PICTURE_P = (2, 8, 32, 128)
PICTURE = 161
# One object for every render (its material by name): the renderer keeps its built triangles.
SPHERE = Object(shape="sphere", params={"radius": 1.0, "segments": SEGMENTS}, rotate=TILT, material="lobe")


def headlight_scene(model: str, p: float, kd=0.0, ks=1.0, e=math.pi, row=True) -> Scene:
    """The sphere lit along the view; ``row``: the camera of the one-pixel-high measuring row,
    else of a square picture of the whole sphere."""
    return Scene(lights=[DirectionalLight(direction=(0.0, 0.0, -1.0), intensity=e)], objects=[SPHERE],
                 materials={"lobe": Material(model=model, kd=kd, ks=ks, p=p)},
                 camera=Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0),
                               projection="orthographic", height=EXTENT / ROW if row else EXTENT))


def lobe_row(model: str, p: float):
    """(α in degrees, lobe value) from the sphere's centre outward along the row."""
    # One thread: for an 801×1 image, waking a thread pool costs more than the work.
    image = render(headlight_scene(model, p), width=ROW, height=1, shadows=False, aovs=["specular", "normal"],
                   threads=1)
    c = ROW // 2
    spec = image.aovs["specular"][0, c:, :].astype(np.float64).mean(axis=1)
    nz = np.clip(image.aovs["normal"][0, c:, 2].astype(np.float64), -1.0, 1.0)
    return np.degrees(np.arccos(nz)), spec


def phong_exponents() -> FigureData:
    rows = []
    for p in PHONG_P:
        alpha, lobe = lobe_row("phong", p)
        rows.append((p, half_width(2.0 * alpha, lobe)))   # v·r = cos 2α when l = v
    return FigureData(
        "phong-exponents", CAPTIONS["phong-exponents"],
        ("p", "highlight_halfwidth_deg"), rows, _pictures("phong", PICTURE_P))


def phong_vs_blinn() -> FigureData:
    blinn_p = np.array(BLINN_P)
    blinn_w = np.array([half_width(*lobe_row("blinn-phong", p)) for p in BLINN_P])   # decreasing in p
    rows, phong_w = [], []
    for p in PHONG_P:
        w = half_width(*lobe_row("phong", p))
        phong_w.append(w)
        # The Blinn exponent of the same half-width, interpolated in log-log between the sweep's steps.
        k = int(np.nonzero(blinn_w <= w)[0][0])
        t = (math.log(blinn_w[k - 1]) - math.log(w)) / (math.log(blinn_w[k - 1]) - math.log(blinn_w[k]))
        rows.append((p, math.exp(math.log(blinn_p[k - 1]) + t * (math.log(blinn_p[k]) - math.log(blinn_p[k - 1])))))
    images = {}
    for p, matched in ((8, rows[PHONG_P.index(8)][1]), (64, rows[PHONG_P.index(64)][1])):
        images[f"Phong p = {p}"] = render(headlight_scene("phong", p, kd=(0.1, 0.2, 0.45), ks=0.7, e=0.8 * math.pi, row=False),
                                          width=PICTURE, height=PICTURE, aovs=[])
        images[f"Blinn-Phong p = {matched:.0f}"] = render(
            headlight_scene("blinn-phong", matched, kd=(0.1, 0.2, 0.45), ks=0.7, e=0.8 * math.pi, row=False),
            width=PICTURE, height=PICTURE, aovs=[])
    return FigureData(
        "phong-vs-blinn", CAPTIONS["phong-vs-blinn"],
        ("p_phong", "p_blinn_matched"), rows, images,
        extra={"blinn_p": blinn_p, "blinn_halfwidth_deg": blinn_w, "phong_halfwidth_deg": np.array(phong_w)})


def _pictures(model: str, exponents) -> dict:
    return {f"p = {p}": render(headlight_scene(model, p, kd=(0.1, 0.2, 0.45), ks=0.7, e=0.8 * math.pi, row=False),
                               width=PICTURE, height=PICTURE, aovs=[])
            for p in exponents}


def plot_phong_exponents(data: FigureData, fig) -> None:
    p = np.array(data.column("p"), dtype=float)
    w = np.array(data.column("highlight_halfwidth_deg"))
    gs = fig.add_gridspec(2, 4, height_ratios=(1.3, 1))
    ax = fig.add_subplot(gs[0, :])
    pp = np.geomspace(p.min(), p.max(), 200)
    ax.semilogx(pp, np.degrees(np.arccos(2.0 ** (-1.0 / pp))), "-", color="0.6", label="closed form arccos(2^(−1/p))")
    ax.semilogx(p, w, "o", color="C0", label="measured (specular AOV)")
    ax.set_xlabel("Phong exponent p")
    ax.set_ylabel("half-width at half peak (°)")
    ax.legend(fontsize=8)
    for k, label in enumerate(data.images):
        show(fig.add_subplot(gs[1, k]), data.images[label].rgb, label)


def plot_phong_vs_blinn(data: FigureData, fig) -> None:
    p = np.array(data.column("p_phong"), dtype=float)
    b = np.array(data.column("p_blinn_matched"))
    gs = fig.add_gridspec(2, 4, height_ratios=(1.3, 1))
    ax = fig.add_subplot(gs[0, :2])
    pp = np.geomspace(p.min(), p.max(), 200)
    exact = np.log(0.5) / np.log(np.cos(0.5 * np.arccos(2.0 ** (-1.0 / pp))))
    ax.loglog(pp, 4 * pp, "--", color="0.75", label="4·p (rule of thumb)")
    ax.loglog(pp, exact, "-", color="0.5", label="closed form")
    ax.loglog(p, b, "o", color="C0", label="measured match")
    ax.set_xlabel("Phong exponent")
    ax.set_ylabel("matched Blinn-Phong exponent")
    ax.legend(fontsize=8)
    ax2 = fig.add_subplot(gs[0, 2:])
    ax2.semilogx(p, b / p, "o-", color="C1")
    ax2.axhline(4.0, color="0.75", ls="--")
    ax2.set_xlabel("Phong exponent")
    ax2.set_ylabel("ratio p_blinn / p_phong")
    for k, label in enumerate(data.images):
        show(fig.add_subplot(gs[1, k]), data.images[label].rgb, label)


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "phong-exponents": (
        "The Phong exponent p sets the highlight's size: the angle between r and v at which the "
        "measured highlight (specular AOV, light and eye along the normal) falls to half its peak, "
        "beside the closed form arccos(2^(−1/p)). Higher p, a smaller, sharper highlight."),
    "phong-vs-blinn": (
        "Phong against Blinn-Phong at matched highlights: for each Phong exponent, the Blinn-Phong "
        "exponent whose measured highlight on the sphere has the same half-width (light and eye "
        "along the normal). The match is close to 4×, the rule of thumb (n·h is about cos(φ/2) where "
        "v·r = cos φ), tending to 4 as p grows."),
}
