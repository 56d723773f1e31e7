"""The figures in gallery order (``FIGURES``), each its name, measure, plot and caption (docs/figures.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import aovs, global_illumination, laws, lights, lobes, models, shading
from ._base import FigureData


@dataclass(frozen=True)
class FigureSpec:
    name: str
    measure: Callable[[], FigureData]
    plot: Callable
    caption: str
    size: tuple = (9.0, 4.2)   # inches, at 100 dpi


def _spec(module, name, measure, plot, size=(9.0, 4.2)):
    return FigureSpec(name, measure, plot, module.CAPTIONS[name], size)


FIGURES = {s.name: s for s in (
    _spec(laws, "lambert-sum", laws.lambert_sum, laws.plot_lambert_sum),
    _spec(laws, "inverse-square", laws.inverse_square, laws.plot_inverse_square),
    _spec(laws, "cosine-law", laws.cosine_law, laws.plot_cosine_law),
    _spec(models, "models", models.models, models.plot_models, (9.0, 3.9)),
    _spec(lobes, "phong-exponents", lobes.phong_exponents, lobes.plot_phong_exponents, (8.0, 5.2)),
    _spec(lobes, "phong-vs-blinn", lobes.phong_vs_blinn, lobes.plot_phong_vs_blinn, (8.0, 5.2)),
    _spec(shading, "shading-modes", shading.shading_modes, shading.plot_shading_modes, (7.5, 4.2)),
    _spec(shading, "normals", shading.normals, shading.plot_normals, (5.5, 5.6)),
    _spec(lights, "lights", lights.lights, lights.plot_lights, (9.0, 4.0)),
    _spec(aovs, "aovs", aovs.aovs, aovs.plot_aovs, (10.0, 2.2)),
    _spec(global_illumination, "local-vs-global", global_illumination.local_vs_global,
          global_illumination.plot_local_vs_global, (9.0, 2.6)),
)}


def measure(name: str) -> FigureData:
    """Render and measure one figure (a PhotometriaError for an unknown name)."""
    return FIGURES[check_names([name])[0]].measure()


def check_names(names) -> list:
    from ..errors import one_of
    return [one_of(n, tuple(FIGURES), "figure", key="--only") for n in names]
