"""The lecture's figures, regenerated from photometria's own renders (docs/figures.md).

``FIGURES`` names every figure in gallery order. ``measure(name)`` renders and returns its
:class:`FigureData` (the CSV rows and the images; no matplotlib needed); ``write_figures(folder,
names)`` also draws each as NAME.png, writes NAME.csv and the ``index.html`` gallery.
``photometria figures`` (``figures.command``) is a thin layer over ``write_figures``.
"""

from __future__ import annotations

from ._base import FigureData
from .registry import FIGURES, FigureSpec, check_names, measure


def write_figures(folder, names=None, progress=None) -> dict:
    """Write NAME.png and NAME.csv for each figure in ``names`` (None: all) and the gallery into
    ``folder`` (created if missing); returns {name: FigureData}. Every file is written whole or
    not at all."""
    from .write import write_all
    return write_all(folder, names, progress)


__all__ = ["FIGURES", "FigureData", "FigureSpec", "measure", "write_figures", "check_names"]
