"""The viewer's presets: one small scene per concept of the illumination lecture, each with the
view that shows it (a compare split, the false-colour illuminance, ...). The scenes are TOML files
inside the package (``viewer/presets/NAME.toml``), in the scene format of docs/scene-format.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from typing import Optional

from ..errors import PhotometriaError, did_you_mean

__all__ = ["Preset", "PRESETS", "preset_scene", "preset_list"]


@dataclass(frozen=True)
class Preset:
    """A lecture concept: its ``title``, a sentence of ``text`` for the page, the scene file, and
    how to look at it: ``compare`` = (path, left value, right value) or None, ``view`` "image" |
    "falsecolor" | "difference", ``falsecolor_scale`` "linear" | "log"."""

    name: str
    title: str
    text: str
    group: str
    compare: Optional[tuple] = None
    view: str = "image"
    falsecolor_scale: str = "linear"
    extra: dict = field(default_factory=dict)


PRESETS = {p.name: p for p in (
    Preset("demo", "The demo scene", "Lambert, Phong and Blinn-Phong spheres under a point, a spot and a "
           "directional light.", "scene"),
    Preset("law-addition", "First law: lights add",
           "One point light (left) against two identical ones (right): the false colours show twice the lux.",
           "Lambert's laws", compare=("lights.1.intensity", 0.0, 20.0), view="falsecolor"),
    Preset("law-inverse-square", "Second law: E = I/d²",
           "The same light 1 m (left) and 2 m (right) above the floor: a quarter of the lux below it.",
           "Lambert's laws", compare=("lights.0.position", [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]),
           view="falsecolor", falsecolor_scale="log"),
    Preset("law-cosine", "Third law: E = E⊥·cos θ",
           "Light straight down (left) against 60° from the normal (right): the floor gets half.",
           "Lambert's laws", compare=("lights.0.direction", [0.0, -1.0, 0.0], [0.8660254, -0.5, 0.0]),
           view="falsecolor"),
    Preset("models", "The four models",
           "Left to right: Lambert, Lambert + ambient (ka·ca), Phong (v·r)^p, Blinn-Phong (n·h)^p.",
           "reflection models"),
    Preset("phong-vs-blinn", "Phong | Blinn-Phong",
           "The same exponent p = 32: Blinn-Phong's highlight (right) is wider; p ≈ 4× matches Phong.",
           "reflection models", compare=("render.model", "phong", "blinn-phong")),
    Preset("classic-vs-normalized", "Classic | normalized",
           "The lecture's formulas (left) against energy-conserving BRDFs (right): Lambert is identical, "
           "the highlights are not.", "reflection models",
           compare=("render.reflection", "classic", "normalized"), view="difference"),
    Preset("shading-modes", "Flat, Gouraud, Phong shading",
           "Low-poly spheres, left to right: flat, Gouraud (the highlight smears), Phong.", "shading"),
    Preset("gouraud-vs-phong", "Gouraud | Phong",
           "The same low-poly spheres shaded Gouraud (left) and Phong (right).", "shading",
           compare=("render.shading", "gouraud", "phong")),
    Preset("normals", "Face | vertex normals",
           "Face normals (left) show every facet; vertex normals (right) make the same mesh look round.",
           "shading", compare=("render.normals", "face", "vertex")),
    Preset("light-point", "Point light", "Candela, inverse-square falloff, a hard shadow.", "lights"),
    Preset("light-spot", "Spot light", "A cone: full inside inner_angle, nothing beyond outer_angle.", "lights"),
    Preset("light-directional", "Directional light", "Lux, no falloff, parallel shadows: the sun.", "lights"),
    Preset("light-area", "Area light", "A glowing rectangle (nits): soft shadows, umbra and penumbra.", "lights"),
    Preset("light-ambient", "Ambient light", "The same radiance from everywhere: ka·ca, flat, no shadow.",
           "lights"),
    Preset("local-vs-global", "Local model | rendering equation",
           "Raster (left, direct light only) against the path tracer (right, every bounce).",
           "the rendering equation", compare=("render.renderer", "raster", "path")),
)}

# Presets that reuse another preset's scene.
_SCENE_OF = {"classic-vs-normalized": "models", "gouraud-vs-phong": "shading-modes"}


def preset_scene(name: str):
    """The Scene of preset ``name`` (the demo for "demo")."""
    if name not in PRESETS:
        hint = did_you_mean(name, PRESETS)
        raise PhotometriaError(f"unknown preset {name!r}" + (f", {hint}" if hint else ""),
                               "one of " + ", ".join(PRESETS))
    if name == "demo":
        from ..demo import demo_scene
        return demo_scene()
    from ..io.scene_toml import parse_scene
    file = _SCENE_OF.get(name, name) + ".toml"
    text = resources.files("photometria.viewer").joinpath("presets", file).read_text(encoding="utf-8")
    return parse_scene(text, file)


def preset_list() -> list:
    """The presets as plain dicts, for the page's menu."""
    return [{"name": p.name, "title": p.title, "text": p.text, "group": p.group} for p in PRESETS.values()]
