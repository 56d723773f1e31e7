"""Lambert's three laws (Photometria, 1760, §21), measured on the ``illuminance`` AOV.

Each figure is a light meter on a grey floor: the centre pixel of the illuminance AOV of an
orthographic top-down render (docs/figures.md), plotted beside the closed form. The formulas are
on docs/lights/point.md.
"""

from __future__ import annotations

import math

import numpy as np

from ..scene import PointLight
from ._base import FigureData, floor_illuminance, show

# lambert-sum: equal candles on a circle around the metered point, so each delivers the same E.
SUM_INTENSITY = 4.0        # cd
SUM_HEIGHT = 2.0           # m
SUM_RADIUS = 1.0           # m
SUM_COUNT = 6
SIZE = 121                 # pixels (odd: a pixel centre on the origin)


def sum_light(k: int) -> PointLight:
    a = 2.0 * math.pi * k / SUM_COUNT
    return PointLight(position=(SUM_RADIUS * math.cos(a), SUM_HEIGHT, SUM_RADIUS * math.sin(a)),
                      intensity=SUM_INTENSITY)


def lambert_sum() -> FigureData:
    rows, images = [], {}
    for n in range(1, SUM_COUNT + 1):
        e, image = floor_illuminance([sum_light(k) for k in range(n)], size=SIZE, extent=6.0, floor_size=8.0)
        rows.append((n, e))
        images[f"{n} light" + ("s" if n > 1 else "")] = image
    return FigureData(
        "lambert-sum", CAPTIONS["lambert-sum"],
        ("lights", "E_lx"), rows, images)


def plot_lambert_sum(data: FigureData, fig) -> None:
    n = np.array(data.column("lights"))
    e = np.array(data.column("E_lx"))
    one = SUM_INTENSITY * SUM_HEIGHT / (SUM_RADIUS ** 2 + SUM_HEIGHT ** 2) ** 1.5
    gs = fig.add_gridspec(2, 4)
    ax = fig.add_subplot(gs[:, :2])
    ax.plot(n, n * one, "-", color="0.6", label="closed form n·E₁")
    ax.plot(n, e, "o", color="C0", label="measured (illuminance AOV)")
    ax.set_xlabel("number of equal point lights")
    ax.set_ylabel("illuminance E at the centre (lx)")
    ax.legend(fontsize=8)
    for k, label in enumerate([f"{m} light" + ("s" if m > 1 else "") for m in (1, 2, 3, 6)]):
        show(fig.add_subplot(gs[k // 2, 2 + k % 2]), data.images[label].rgb, label)


SQUARE_INTENSITY = 1.0     # cd
SQUARE_DISTANCES = (0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0)   # m


def inverse_square() -> FigureData:
    rows, images = [], {}
    for d in SQUARE_DISTANCES:
        e, image = floor_illuminance([PointLight(position=(0.0, d, 0.0), intensity=SQUARE_INTENSITY)],
                                     size=SIZE, extent=4.0, floor_size=12.0)
        rows.append((d, e))
        images[f"d = {d:g} m"] = image
    return FigureData(
        "inverse-square", CAPTIONS["inverse-square"],
        ("d_m", "E_lx"), rows, images)


def plot_inverse_square(data: FigureData, fig) -> None:
    d = np.array(data.column("d_m"))
    e = np.array(data.column("E_lx"))
    gs = fig.add_gridspec(2, 3)
    ax = fig.add_subplot(gs[:, :2])
    dd = np.geomspace(d.min(), d.max(), 100)
    ax.loglog(dd, SQUARE_INTENSITY / dd ** 2, "-", color="0.6", label="closed form I/d²")
    ax.loglog(d, e, "o", color="C0", label="measured (illuminance AOV)")
    ax.set_xlabel("distance d (m)")
    ax.set_ylabel("illuminance E (lx)")
    ax.legend(fontsize=8)
    show(fig.add_subplot(gs[0, 2]), data.images["d = 1 m"].rgb, "d = 1 m", exposure=2.0)
    show(fig.add_subplot(gs[1, 2]), data.images["d = 2 m"].rgb, "d = 2 m: a quarter", exposure=2.0)


COSINE_INTENSITY = 4.0     # cd
COSINE_DISTANCE = 2.0      # m: E = I/d² = 1 lx at normal incidence
COSINE_ANGLES = (0, 10, 20, 30, 40, 50, 60, 70, 80, 85)  # degrees from the floor's normal


def cosine_light(theta_deg: float) -> PointLight:
    t = math.radians(theta_deg)
    return PointLight(position=(COSINE_DISTANCE * math.sin(t), COSINE_DISTANCE * math.cos(t), 0.0),
                      intensity=COSINE_INTENSITY)


def cosine_law() -> FigureData:
    rows, images = [], {}
    for theta in COSINE_ANGLES:
        e, image = floor_illuminance([cosine_light(theta)], size=SIZE, extent=4.0, floor_size=12.0)
        rows.append((theta, e))
        images[f"θ = {theta}°"] = image
    return FigureData(
        "cosine-law", CAPTIONS["cosine-law"],
        ("theta_deg", "E_lx"), rows, images)


def plot_cosine_law(data: FigureData, fig) -> None:
    t = np.array(data.column("theta_deg"), dtype=float)
    e = np.array(data.column("E_lx"))
    gs = fig.add_gridspec(2, 3)
    ax = fig.add_subplot(gs[:, :2])
    tt = np.linspace(0.0, 90.0, 181)
    ax.plot(tt, COSINE_INTENSITY / COSINE_DISTANCE ** 2 * np.cos(np.radians(tt)), "-", color="0.6",
            label="closed form I·cos θ/d²")
    ax.plot(t, e, "o", color="C0", label="measured (illuminance AOV)")
    ax.set_xlabel("angle θ between the light and the normal (°)")
    ax.set_ylabel("illuminance E (lx)")
    ax.set_xticks(range(0, 91, 15))
    ax.legend(fontsize=8)
    show(fig.add_subplot(gs[0, 2]), data.images["θ = 0°"].rgb, "θ = 0°", exposure=1.0)
    show(fig.add_subplot(gs[1, 2]), data.images["θ = 60°"].rgb, "θ = 60°: half", exposure=1.0)


# Shown under each figure in the gallery (also for figures written by an earlier run).
CAPTIONS = {
    "lambert-sum": (
        "Lambert's first law: two or more candles illuminate more than a single one. Equal point "
        f"lights ({SUM_INTENSITY:g} cd, {SUM_HEIGHT:g} m up, on a circle of {SUM_RADIUS:g} m) are added one by "
        "one; the illuminance at the floor's centre, read from the illuminance AOV, grows by the "
        "same step each time (the line: n·I·h/(r²+h²)^(3/2))."),
    "inverse-square": (
        "Lambert's second law: an object brought closer to a light becomes brighter, as 1/d². A "
        f"floor faces a point light of {SQUARE_INTENSITY:g} cd straight above it at distance d; the "
        "illuminance measured at the point below the light follows E = I/d² (the line)."),
    "cosine-law": (
        "Lambert's third law: light striking a surface obliquely illuminates it less. A point light "
        f"of {COSINE_INTENSITY:g} cd at {COSINE_DISTANCE:g} m is moved on a circle around the metered point, "
        "θ from the floor's normal; the measured illuminance is E = I·cos θ/d² (the line): half at 60°."),
}
