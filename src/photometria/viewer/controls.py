"""The viewer's controls: one per parameter path of the scene (docs/parameters.md), with its kind
and slider range, for the page to draw.

The page gets a list of plain dicts (JSON): ``path``, ``group`` (``camera``, ``lights.0``, ...),
``key``, ``kind`` and ``value``, and per kind:

- ``"choice"``: ``choices`` (a ``null`` choice means "as the scene says", e.g. ``render.model``);
- ``"bool"``: a checkbox;
- ``"number"``: a slider from ``lo`` to ``hi`` with ``scale`` ``"linear"`` or ``"log"`` (a log
  slider whose left end is exactly 0), ``integer`` for whole numbers;
- ``"vector"``: three sliders (``lo``, ``hi``, ``scale`` as for a number); ``"color"`` is a vector
  of linear RGB whose sliders run from 0 to 1 (larger values can still be typed);
- ``"text"``: a value typed in TOML syntax (falloff ``[kc, kl, kq]``, polygon vertices, ...).

Every control also takes a typed value; either way the server validates it as a scene file's
value. Ranges are for the sliders only, never a limit on what may be typed. Paths that name files
(``objects.N.mesh``) get no control: the viewer reads no file the scene does not name.
"""

from __future__ import annotations

import math

from ..scene.lights import FALLOFFS
from ..scene.material import MODELS
from ..scene.objects import NORMALS, SHADINGS, SHAPES, WEIGHTINGS
from ..scene.settings import REFLECTIONS, RENDERERS, TONEMAPS

__all__ = ["describe", "settable", "HIDDEN_KEYS"]

# Keys the page may not set: a file name (reading it would read a file the scene does not name),
# names (they identify things; renaming breaks the paths), and the thread count (the viewer's own).
HIDDEN_KEYS = frozenset({"mesh", "name", "threads"})

CHOICES = {
    "model": MODELS,
    "shading": SHADINGS,
    "normals": NORMALS,
    "normal_weighting": WEIGHTINGS,
    "reflection": REFLECTIONS,
    "renderer": RENDERERS,
    "tonemap": TONEMAPS,
    "projection": ("perspective", "orthographic"),
    "shape": SHAPES,
}
LIGHT_TYPES = ("point", "spot", "directional")  # an area light cannot change type
AREA_SHAPES = ("rectangle", "disk", "polygon")
COLOR_KEYS = frozenset({"color", "kd", "ka", "ks", "emission", "background"})
UNIT_VECTOR_KEYS = frozenset({"direction", "up", "normal"})
POINT_KEYS = frozenset({"position", "look_at", "center", "translate", "u", "v"})

# key (or whole path) -> (lo, hi, scale, integer) of its slider.
NUMBERS = {
    "p": (0.0, 1000.0, "log", False),            # the Phong exponent: 1, 10, 100 equally spaced
    "fov": (1.0, 150.0, "linear", False),
    "inner_angle": (0.0, 90.0, "linear", False),
    "outer_angle": (0.0, 90.0, "linear", False),
    "exponent": (0.0, 128.0, "log", False),
    "crease_angle": (0.0, 180.0, "linear", False),
    "samples": (1, 16, "linear", True),
    "spp": (1, 4096, "log", True),
    "max_depth": (0, 16, "linear", True),
    "seed": (0, 1000, "linear", True),
    "exposure": (-8.0, 8.0, "linear", False),
    "area_samples": (1, 256, "log", True),
    "render.width": (16, 1920, "linear", True),
    "render.height": (16, 1080, "linear", True),
    "segments": (3, 256, "log", True),
    "roughness": (0.0, 90.0, "linear", False),
}


def settable(path: str) -> bool:
    """Whether the page may set ``path`` (no file names, names or thread counts)."""
    return path.rsplit(".", 1)[-1] not in HIDDEN_KEYS


def _group(path: str) -> str:
    parts = path.split(".")
    if parts[0] in ("lights", "materials", "objects") and len(parts) > 2:
        if parts[0] == "objects" and len(parts) > 3:  # objects.N.material.KEY: an inline material
            return ".".join(parts[:3])
        return ".".join(parts[:2])
    return parts[0]


def _magnitude(v) -> float:
    values = v if isinstance(v, (list, tuple)) else [v]
    return max([abs(float(x)) for x in values if isinstance(x, (int, float))] + [0.0])


def _nice_above(x: float) -> float:
    """The smallest 1, 2 or 5 × 10^k at or above x (a slider end a student can read)."""
    if x <= 0:
        return 1.0
    k = math.floor(math.log10(x))
    for m in (1, 2, 5, 10):
        if m * 10 ** k >= x * (1 - 1e-12):
            return float(m * 10 ** k)
    return float(10 ** (k + 1))


def _number(key: str, path: str, value) -> dict:
    if path in NUMBERS or key in NUMBERS:
        lo, hi, scale, integer = NUMBERS[path] if path in NUMBERS else NUMBERS[key]
        lo, hi = min(lo, value), max(hi, value)
    elif key == "intensity":
        # Candela, lux or nits: a scene's values span decades, so a log slider up to 10× today's.
        lo, hi, scale, integer = 0.0, _nice_above(10 * _magnitude(value) or 1.0), "log", False
    elif key in ("radius", "size", "major_radius", "minor_radius", "height", "range", "scale"):
        lo, hi, scale, integer = 0.0, _nice_above(4 * _magnitude(value) or 1.0), "linear", False
    else:
        lo, hi, scale, integer = 0.0, _nice_above(4 * _magnitude(value) or 1.0), "linear", isinstance(value, int)
    return {"kind": "number", "lo": lo, "hi": hi, "scale": scale, "integer": bool(integer)}


def _vector(key: str, value) -> dict:
    if key in COLOR_KEYS:
        return {"kind": "color", "lo": 0.0, "hi": max(1.0, _nice_above(_magnitude(value))), "scale": "linear"}
    if key in UNIT_VECTOR_KEYS:
        m = max(1.0, _magnitude(value))
        return {"kind": "vector", "lo": -_nice_above(m), "hi": _nice_above(m), "scale": "linear"}
    if key == "rotate":
        return {"kind": "vector", "lo": -180.0, "hi": 180.0, "scale": "linear"}
    if key == "scale":
        return {"kind": "vector", "lo": 0.0, "hi": _nice_above(4 * _magnitude(value) or 1.0), "scale": "linear"}
    m = _nice_above(max(2 * _magnitude(value), 2.0))
    return {"kind": "vector", "lo": -m, "hi": m, "scale": "linear"}


def describe(parameters: dict, materials=()) -> list:
    """Controls for ``parameters`` (``parameter_paths(scene)``: path → current value), in order.

    ``materials`` are the scene's material names, the choices of an object's ``material``.
    """
    out = []
    for path, value in parameters.items():
        if not settable(path):
            continue
        key = path.rsplit(".", 1)[-1]
        c = {"path": path, "group": _group(path), "key": key, "value": value}
        if key == "type" and path.startswith("lights."):
            c.update(kind="choice", choices=["area"] if value == "area" else list(LIGHT_TYPES))
        elif key == "shape" and path.startswith("lights."):
            c.update(kind="choice", choices=list(AREA_SHAPES))
        elif key == "material" and isinstance(value, str):
            c.update(kind="choice", choices=list(materials))
        elif key in CHOICES and (isinstance(value, str) or value is None):
            choices = list(CHOICES[key])
            if value is None or path in ("render.model", "render.normals"):
                choices = [None] + choices  # None: as each material / object says
            c.update(kind="choice", choices=choices)
        elif key == "falloff" and isinstance(value, str):
            c.update(kind="choice", choices=list(FALLOFFS), typed=True)
        elif isinstance(value, bool):
            c.update(kind="bool")
        elif isinstance(value, (int, float)):
            c.update(_number(key, path, value))
        elif isinstance(value, (list, tuple)) and len(value) == 3 and key != "falloff" \
                and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
            c.update(_vector(key, value))
        else:
            c.update(kind="text")
        out.append(c)
    return out
