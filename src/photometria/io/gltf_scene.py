"""A glTF 2.0 file as a whole scene: its geometry, first camera and punctual lights
(``photometria render scene.glb``; the mapping is in :mod:`photometria.io.gltf`'s docstring).

The file is read once (:func:`photometria.io.gltf.read_gltf`); its geometry comes from that same
document (:mod:`photometria.io.gltf_mesh`), and the bare-mesh rig's camera, lights and ground
(:mod:`photometria.io.bare_mesh`) are placed around the parts already loaded where the file has
none. The ``KHR_lights_punctual`` definitions and the cameras are read here.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import did_you_mean, warn
from ..scene import Camera, DirectionalLight, Object, PointLight, RenderSettings, Scene, SpotLight
from ..scene.settings import MAX_SIZE
from .bare_mesh import RIG_AMBIENT, RIG_LIGHTS, auto_camera, bounding_sphere, ground_plane
from .gltf import DEFAULT_WIDTH, LIGHTS_EXT, LIMIT, GltfDocument, read_gltf, scene_nodes, show
from .gltf_mesh import document_mesh_parts
from .meshes import checked_parts

__all__ = ["load_gltf_scene", "gltf_lights", "image_size"]


def load_gltf_scene(path, width=None, height=None, ground=False) -> Scene:
    """A glTF 2.0 file as a Scene: its geometry, first camera and punctual lights (the mapping is
    in the module docstring). ``width``/``height`` set the image size (docs/scene-format.md); ``ground`` adds
    the ground plane of a bare mesh. Raises PhotometriaError on bad input."""
    path = Path(path)
    d = read_gltf(path)
    nodes = d.array("nodes")
    order = scene_nodes(d)
    definitions = light_definitions(d)
    lights, used, camera_nodes, has_mesh = [], set(), [], False
    for ni, M in order:
        node = nodes[ni]
        ptr = f"/nodes/{ni}"
        if node.get("mesh") is not None:
            d.ref(node["mesh"], "meshes", f"{ptr}/mesh")
            has_mesh = True
        if node.get("camera") is not None:
            camera_nodes.append((ni, d.ref(node["camera"], "cameras", f"{ptr}/camera"), M))
        ext = d.extension(node, LIGHTS_EXT, ptr)
        if ext is not None:
            lptr = f"{ptr}/extensions/{LIGHTS_EXT}/light"
            if definitions is None:
                raise d.error(lptr, f"= {show(ext.get('light'))} refers to a light, but the file has no "
                              f"/extensions/{LIGHTS_EXT}/lights", f"a root /extensions/{LIGHTS_EXT}/lights array")
            li = ext.get("light")
            if isinstance(li, bool) or not isinstance(li, int) or not 0 <= li < len(definitions):
                raise d.error(lptr, f"= {show(li)} is not a light of the file ({len(definitions)} defined)",
                              f"an index 0..{len(definitions) - 1}" if definitions else "a defined light")
            placed = place_light(d, definitions[li], M, ptr)
            used.add(li)
            if placed is None:
                d.note(f"{ptr} has a zero scale; its light is skipped", scene=True)
            else:
                lights.append(placed)
    unused = [i for i in range(len(definitions or ())) if i not in used]
    if unused:
        d.note(f"light{'s' if len(unused) > 1 else ''} {', '.join(map(str, unused))} of {LIGHTS_EXT} "
               f"{'are' if len(unused) > 1 else 'is'} not placed by any node of the scene; ignored", scene=True)

    camera, aspect = None, None
    if camera_nodes:
        ni, ci, M = min(camera_nodes, key=lambda t: t[0])
        camera, aspect = camera_of(d, ci, M, f"/nodes/{ni}")
        if len(camera_nodes) > 1:
            d.note(f"{len(camera_nodes)} camera nodes; using the first, node {ni}", scene=True)
    w, h = image_size(width, height, aspect)
    settings = RenderSettings(width=w, height=h)

    # The file's notes about its lights and cameras first, then those about its geometry (and
    # the document as a whole), read from the same document.
    d.flush_notes(scene=True)
    parts = checked_parts(path, document_mesh_parts(d)) if has_mesh else []
    if not has_mesh:
        d.flush_notes()
    objects = [Object(vertices=p.vertices, faces=p.faces, vertex_normals=p.normals, material=p.material,
                      normals="auto" if p.normals is not None else "face", name=p.name, uvs=p.uvs) for p in parts]

    ambient = None
    if parts:
        center, radius, lo, _ = bounding_sphere(parts)
        if not lights:
            lights, ambient = list(RIG_LIGHTS), RIG_AMBIENT
        if ground:
            objects.append(ground_plane(center, radius, lo))
    elif ground:
        warn(f"{path}: --ground needs geometry; ignored")
    if camera is None:
        camera = auto_camera(center, radius, w, h) if parts else Camera()
    return Scene(camera=camera, lights=tuple(lights), ambient=ambient, objects=tuple(objects), render=settings,
                 base_dir=path.absolute().parent, source=str(path))


# ------------------------------------------------------------------------------- lights

def light_definitions(d: GltfDocument) -> Optional[list]:
    """The file's lights in their own frame (at the origin, pointing along −Z); None when the
    file has no root ``KHR_lights_punctual`` extension."""
    ext = d.extension(d.json, LIGHTS_EXT, "")
    if ext is None:
        return None
    base = f"/extensions/{LIGHTS_EXT}/lights"
    lights = ext.get("lights")
    if not isinstance(lights, list):
        raise d.error(base, "is missing or not an array", "an array of lights")
    out = []
    for i, L in enumerate(lights):
        ptr = f"{base}/{i}"
        L = d.obj(L, ptr)
        kind = L.get("type")
        types = ("directional", "point", "spot")
        if kind not in types:
            hint = did_you_mean(kind, types) if isinstance(kind, str) else ""
            raise d.error(f"{ptr}/type", ("is missing" if kind is None else f"= {show(kind)} is not a light type")
                          + (f", {hint}" if hint else ""), 'one of "directional", "point", "spot"')
        color = d.numbers(L.get("color", [1, 1, 1]), 3, f"{ptr}/color", lo=0)
        intensity = d.number(L.get("intensity", 1.0), f"{ptr}/intensity", lo=0)
        rng = None
        if "range" in L:
            if kind == "directional":
                d.note(f"{ptr}: a directional light has no range; range ignored", scene=True)
            else:
                rng = d.number(L["range"], f"{ptr}/range", lo=0, lo_open=True)
        if kind == "point":
            out.append(PointLight(position=(0, 0, 0), color=color, intensity=intensity, range=rng))
        elif kind == "directional":
            out.append(DirectionalLight(direction=(0, 0, -1), color=color, intensity=intensity))
        else:
            if "spot" not in L:
                raise d.error(ptr, 'is a spot light without a "spot" object',
                              '"spot": {"innerConeAngle": ..., "outerConeAngle": ...} (radians)')
            spot = d.obj(L["spot"], f"{ptr}/spot")
            inner = d.number(spot.get("innerConeAngle", 0.0), f"{ptr}/spot/innerConeAngle", lo=0, hi=math.pi / 2)
            outer = d.number(spot.get("outerConeAngle", math.pi / 4), f"{ptr}/spot/outerConeAngle",
                             lo=0, hi=math.pi / 2, lo_open=True)
            if inner > outer:
                raise d.error(f"{ptr}/spot", f"innerConeAngle {inner:g} exceeds outerConeAngle {outer:g}",
                              "innerConeAngle <= outerConeAngle, in radians")
            out.append(SpotLight(position=(0, 0, 0), direction=(0, 0, -1), color=color, intensity=intensity,
                                 range=rng, outer_angle=math.degrees(outer), inner_angle=math.degrees(inner)))
    return out


def gltf_lights(path) -> list:
    """The ``KHR_lights_punctual`` light definitions of a file, checked, as photometria lights in
    the light's own frame (at the origin, pointing along −Z); [] when it has none."""
    d = read_gltf(path)
    return light_definitions(d) or []


def place_light(d: GltfDocument, light, M: np.ndarray, ptr: str):
    """``light`` (own frame) as seen through node matrix M, or None for a zero-scale node."""
    pos = M[:3, 3]
    if not np.all(np.isfinite(pos)) or np.abs(pos).max() > LIMIT:
        raise d.error(ptr, f"places its light at {pos.tolist()}, not a finite point", f"coordinates within {LIMIT:g}")
    if isinstance(light, PointLight):
        return replace(light, position=tuple(pos))
    direction = M[:3, :3] @ np.array([0.0, 0.0, -1.0])
    length = float(np.linalg.norm(direction))
    if not math.isfinite(length) or length < 1e-12:
        return None
    direction = tuple(direction / length)
    if isinstance(light, DirectionalLight):
        return replace(light, direction=direction)
    return replace(light, position=tuple(pos), direction=direction)


# ------------------------------------------------------------------------------- cameras

def camera_of(d: GltfDocument, ci: int, M: np.ndarray, ptr: str):
    """(Camera, aspect ratio or None) of camera ``ci`` on a node with world matrix M."""
    cptr = f"/cameras/{ci}"
    c = d.item("cameras", ci)
    kind = c.get("type")
    if kind not in ("perspective", "orthographic"):
        raise d.error(f"{cptr}/type", f"= {show(kind)} is not a camera type", '"perspective" or "orthographic"')
    if kind not in c:
        raise d.error(cptr, f'is a {kind} camera without a "{kind}" object', f'"{kind}": {{...}}')
    p = d.obj(c[kind], f"{cptr}/{kind}")
    eye = M[:3, 3]
    if not np.all(np.isfinite(eye)) or np.abs(eye).max() > LIMIT:
        raise d.error(ptr, f"places its camera at {eye.tolist()}, not a finite point", f"coordinates within {LIMIT:g}")
    f = M[:3, :3] @ np.array([0.0, 0.0, -1.0])
    up = M[:3, :3] @ np.array([0.0, 1.0, 0.0])
    fl = float(np.linalg.norm(f))
    if not math.isfinite(fl) or fl < 1e-12:
        raise d.error(ptr, "has a zero scale, so its camera has no view direction", "a camera node with non-zero scale")
    f = f / fl
    up = up - np.dot(up, f) * f
    ul = float(np.linalg.norm(up))
    if not math.isfinite(ul) or ul < 1e-9:
        raise d.error(ptr, "gives its camera no up direction (its +Y collapses onto the view direction)",
                      "a camera node with a rotation and scale that keep +Y and −Z apart")
    up = up / ul
    reach = max(1.0, float(np.abs(eye).max()))
    common = dict(position=tuple(eye), look_at=tuple(eye + f * reach), up=tuple(up))
    if kind == "perspective":
        yfov = d.number(p.get("yfov"), f"{cptr}/perspective/yfov", lo=0, hi=math.pi, lo_open=True, hi_open=True)
        aspect = None
        if "aspectRatio" in p:
            aspect = d.number(p["aspectRatio"], f"{cptr}/perspective/aspectRatio", lo=0, lo_open=True)
        return Camera(fov=math.degrees(yfov), **common), aspect
    xmag = d.number(p.get("xmag"), f"{cptr}/orthographic/xmag", lo=0, lo_open=True)
    ymag = d.number(p.get("ymag"), f"{cptr}/orthographic/ymag", lo=0, lo_open=True)
    return Camera(projection="orthographic", height=2.0 * ymag, **common), xmag / ymag


def image_size(width, height, aspect):
    """(width, height): the ones given, a missing one from the camera's aspect ratio (width/height,
    from a width of 640 when neither is given), else RenderSettings' defaults."""
    if width is not None and height is not None:
        return width, height
    if aspect is None:
        base = RenderSettings()
        return (base.width if width is None else width), (base.height if height is None else height)
    clamp = lambda x: int(min(MAX_SIZE, max(1, round(x))))  # noqa: E731
    if width is None and height is None:
        width = DEFAULT_WIDTH
    if height is None:
        return width, clamp(width / aspect)
    return clamp(height * aspect), height
