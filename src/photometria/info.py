"""``photometria info``: what a scene holds, with units, after full validation."""

from __future__ import annotations

import numpy as np

from .compile import compile_scene
from .scene import AreaLight, DirectionalLight, PointLight, SpotLight


def _fmt(v) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def describe_light(light) -> str:
    c = _fmt(light.color)
    if isinstance(light, SpotLight):
        return (f"spot at {_fmt(light.position)} toward {_fmt(light.direction)}, {light.intensity:g} cd × {c}, "
                f"cone {light.inner_angle:g}°–{light.outer_angle:g}°, falloff {light.falloff}")
    if isinstance(light, PointLight):
        return f"point at {_fmt(light.position)}, {light.intensity:g} cd × {c}, falloff {light.falloff}"
    if isinstance(light, DirectionalLight):
        return f"directional along {_fmt(light.direction)}, {light.intensity:g} lx × {c}"
    if isinstance(light, AreaLight):
        return f"area {light.shape}, {light.intensity:g} nits × {c}" + (", two-sided" if light.two_sided else "")
    return repr(light)


def summarize(scene) -> str:
    """A few lines: size, triangles, lights with their units, materials and the bounds (m)."""
    st = scene.render
    lines = [f"scene: {scene.source or '(built in)'}",
             f"render: {st.width}×{st.height}, {st.renderer}, {st.shading} shading, {st.reflection} reflection"]
    cs = compile_scene(scene, st)
    lines.append(f"objects: {len(scene.objects)}, triangles: {cs.n_triangles}, vertices: {cs.positions.shape[0]}")
    if cs.positions.shape[0]:
        lo, hi = cs.positions.min(axis=0), cs.positions.max(axis=0)
        lines.append(f"bounds: {_fmt(np.round(lo, 6))} to {_fmt(np.round(hi, 6))} m")
    if scene.ambient:
        lines.append(f"ambient: {scene.ambient.intensity:g} nits × {_fmt(scene.ambient.color)}")
    lines.append(f"lights: {len(scene.lights)}")
    for k, light in enumerate(scene.lights, 1):
        lines.append(f"  {k}. {describe_light(light)}")
    lines.append(f"materials: {len(cs.material_list)}")
    for m in cs.material_list:
        spec = f", ks {_fmt(m.ks)}, p {m.p:g}" if m.model != "lambert" else ""
        lines.append(f"  {m.name or '(unnamed)'}: {m.model}, kd {_fmt(m.kd)}, ka {_fmt(m.ka)}{spec}")
    return "\n".join(lines)
