"""The AOVs ("arbitrary output variables"): one registry that the renderers, ``Image``, the command
line and its help read (docs/aovs.md).

An AOV costs time only when it is asked for: by name (``render(scene, aovs=["depth"])``,
``--aov depth``) or on first access of ``Image.aovs[NAME]``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import PhotometriaError, did_you_mean

__all__ = ["AOV", "AOVS", "AOV_NAMES", "aovs_of", "check_aovs"]


@dataclass(frozen=True)
class AOV:
    """One output variable: its ``name``, ``channels`` (3: RGB, 1: a scalar image), the
    ``renderers`` that make it, its ``unit`` and a one-line ``description``."""

    name: str
    channels: int
    renderers: tuple
    unit: str
    description: str


_ALL = (
    AOV("ambient", 3, ("raster",), "nits", "the ka·ca term; ambient + diffuse + specular + emission = the image"),
    AOV("diffuse", 3, ("raster",), "nits", "the diffuse terms of every light"),
    AOV("specular", 3, ("raster",), "nits", "the specular terms of every light"),
    AOV("emission", 3, ("raster",), "nits", "emitters' radiance seen directly"),
    AOV("normal", 3, ("raster", "path"), "unit vector", "world-space shading normal at the first hit"),
    AOV("depth", 1, ("raster", "path"), "m", "distance along the camera ray to the first hit; +inf where none"),
    AOV("albedo", 3, ("raster", "path"), "1", "kd at the first hit (texture included)"),
    AOV("illuminance", 3, ("raster",), "lx", "Σ E_i·max(0, n·l_i) per channel: what a light meter on the surface reads"),
    AOV("variance", 3, ("path",), "nits²", "variance of each pixel's mean: the Monte Carlo error squared"),
)

AOVS = {a.name: a for a in _ALL}
AOV_NAMES = tuple(AOVS)


def aovs_of(renderer: str) -> tuple:
    """The AOV names a renderer ("raster" | "path") makes, in registry order."""
    return tuple(a.name for a in _ALL if renderer in a.renderers)


def check_aovs(names, renderer: str | None = None, key: str = "aovs") -> tuple:
    """Validate a list of AOV names (a single string is one name) → a tuple without repeats.

    An unknown name, or one the given renderer does not make, is a :class:`PhotometriaError`.
    """
    if names is None:
        return ()
    if isinstance(names, str):
        names = (names,)
    try:
        names = tuple(dict.fromkeys(names))
    except TypeError:
        raise PhotometriaError(f"aovs = {names!r} is not a list of names", "e.g. aovs=[\"depth\", \"normal\"]",
                               key=key) from None
    for name in names:
        if not isinstance(name, str) or name not in AOVS:
            hint = did_you_mean(name, AOV_NAMES)
            raise PhotometriaError(f"unknown aov {name!r}" + (f", {hint}" if hint else ""),
                                   "one of " + ", ".join(AOV_NAMES), key=key)
        if renderer is not None and renderer not in AOVS[name].renderers:
            raise PhotometriaError(f"{name!r} is not produced by the {renderer} renderer",
                                   "one of " + ", ".join(aovs_of(renderer)), key=key)
    return names
