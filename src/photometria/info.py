"""``photometria info``: what a scene holds, with units, after full validation."""

from __future__ import annotations

import numpy as np

from .compile import compile_scene
from .shading.lights import describe
from .scene import Material


def _fmt(v) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def describe_light(light) -> str:
    """One line about a light with its units (each type's own ``describe``, photometria.shading.lights)."""
    return describe(light)


def _distinct_materials(materials) -> list:
    """The materials, equal ones (e.g. the default material of several objects) listed once."""
    out = []
    for m in materials:
        if m not in out:
            out.append(m)
    return out


def summarize(scene, name=None) -> str:
    """A few lines: size, triangles, lights with their units, materials and the bounds (m).

    ``name`` replaces the scene's source file in the first line (e.g. for the built-in demo).
    """
    st = scene.render
    lines = [f"scene: {name or scene.source or '(built in Python)'}",
             f"render: {st.width}×{st.height}, {st.renderer}, {st.shading} shading, {st.reflection} reflection"]
    cs = compile_scene(scene, st)
    # [[lights]] area lights' own triangles and black surface are not the objects' nor the user's.
    light_tris = cs.n_light_triangles
    extra = f" (+{light_tris} of area lights)" if light_tris else ""
    lines.append(f"objects: {len(scene.objects)}, triangles: {cs.n_triangles - light_tris}{extra}, "
                 f"vertices: {cs.positions.shape[0]}")
    if cs.positions.shape[0]:
        lo, hi = cs.positions.min(axis=0), cs.positions.max(axis=0)
        lines.append(f"bounds: {_fmt(np.round(lo, 6))} to {_fmt(np.round(hi, 6))} m")
    if scene.ambient:
        lines.append(f"ambient: {describe(scene.ambient)}")
    lines.append(f"lights: {len(scene.lights)}")
    for k, light in enumerate(scene.lights, 1):
        lines.append(f"  {k}. {describe_light(light)}")
    emitters = sum(1 for m in cs.scene_materials if m.is_emitter)
    if emitters:
        lines.append(f"emitting materials (area lights): {emitters}")
    materials = _distinct_materials(cs.scene_materials)
    lines.append(f"materials: {len(materials)}")
    for m in materials:
        spec = f", ks {_fmt(m.ks)}, p {m.p:g}" if m.model != "lambert" else ""
        if m.is_emitter:
            spec += f", emission {_fmt(m.emission)} nits" + (", two-sided" if m.two_sided else "")
        if m.kd_texture is not None:
            spec += f", kd texture {m.kd_texture.width}×{m.kd_texture.height}"
        label = m.name or ("(default)" if m == Material() else "(inline)")
        lines.append(f"  {label}: {m.model}, kd {_fmt(m.kd)}, ka {_fmt(m.ka)}{spec}")
    return "\n".join(lines)
