"""What every figure shares: its measured data, small render helpers and the matplotlib import.

A figure is two steps. ``measure()`` renders with photometria and returns a :class:`FigureData`
(the CSV rows, the renders and anything else the plot draws); it needs no matplotlib, so the
tests can check every number. ``plot(data, fig)`` draws it on a ``matplotlib.figure.Figure``.
The reference for each figure is docs/figures.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import PhotometriaError

EXTRA_HINT = "pip install 'photometria[figures]'"


@dataclass
class FigureData:
    """The measurements of one figure: ``rows`` under ``columns`` go to NAME.csv; ``images`` are
    the renders shown (label → :class:`photometria.Image`); ``extra`` whatever else the plot uses."""

    name: str
    caption: str
    columns: tuple
    rows: list
    images: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    def column(self, name: str) -> list:
        k = self.columns.index(name)
        return [row[k] for row in self.rows]


def require_matplotlib():
    """matplotlib's ``Figure`` class, or a PhotometriaError naming the extra that installs it."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise PhotometriaError("the figures need matplotlib, which is not installed", EXTRA_HINT) from None
    return Figure


def grey(image_rgb) -> np.ndarray:
    """The mean over the three channels (a white light on a grey material makes them equal)."""
    return np.asarray(image_rgb, dtype=np.float64).mean(axis=-1)


def top_down_camera(extent: float) -> "object":
    """An orthographic camera 1 m above the origin looking straight down; ``extent`` m tall.

    It sits below every light of the figures: an area light is a surface the camera would see.

    With an odd image size the centre pixel's ray hits the floor exactly at the origin, so a light
    meter reading there is the centre pixel of the illuminance AOV.
    """
    from ..scene import Camera
    return Camera(position=(0.0, 1.0, 0.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                  projection="orthographic", height=extent)


def floor_illuminance(lights, size: int = 9, extent: float = 4.0, floor_size: float = 8.0, objects=()):
    """(E at the origin in lux, the render) for ``lights`` over a grey floor (normal +Y, y = 0)
    and any other ``objects`` (which must leave the origin's view of the lights free).

    E is the centre pixel of the ``illuminance`` AOV, ``Σ E_i·max(0, n·l_i)`` (mean of the three
    channels; white lights make them equal). ``size`` must be odd.
    """
    from .. import render
    from ..scene import Material, Object, Scene
    assert size % 2 == 1, "an odd size puts a pixel centre on the origin"
    floor = Object(shape="plane", params={"size": floor_size}, material=Material(kd=0.5))
    scene = Scene(camera=top_down_camera(extent), lights=list(lights), objects=[floor, *objects])
    # One thread: for images this small, waking a thread pool costs more than the work.
    image = render(scene, width=size, height=size, aovs=["illuminance"], threads=1)
    c = size // 2
    return float(grey(image.aovs["illuminance"][c, c])), image


def display(rgb, exposure: float = 0.0) -> np.ndarray:
    """Radiance → 8-bit sRGB for drawing (the PNG writer's own tone map, clamp)."""
    from ..image import to_srgb8
    return to_srgb8(np.asarray(rgb), "clamp", exposure)


def show(ax, rgb, title: str = "", exposure: float = 0.0) -> None:
    ax.imshow(display(rgb, exposure), interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=9)


def half_width(angles_deg, values) -> float:
    """The angle where ``values`` (a lobe sampled at increasing ``angles_deg``, peak first) first
    falls to half its peak, linearly interpolated between the two samples around it."""
    a = np.asarray(angles_deg, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    half = 0.5 * v.max()
    below = np.nonzero(v < half)[0]
    if below.size == 0 or below[0] == 0:
        raise ValueError("the lobe does not fall to half its peak inside the samples")
    k = below[0]
    t = (v[k - 1] - half) / (v[k - 1] - v[k])
    return float(a[k - 1] + t * (a[k] - a[k - 1]))


def deg(x) -> float:
    return math.degrees(x)
