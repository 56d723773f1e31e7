"""A glTF 2.0 file as a whole scene: its geometry, first camera and punctual lights
(``photometria render scene.glb``; the mapping is in :mod:`photometria.io.gltf`'s docstring).

The document (JSON, buffers, nodes, materials, lights) is read by :mod:`photometria.io.gltf`; this
module only assembles a Scene from it, with the bare-mesh rig's camera and ground where the file
has none, so that the geometry readers never import the scene builder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import warn
from ..scene import Camera, Object, RenderSettings, Scene
from .bare_mesh import auto_camera, mesh_scene
from .gltf import LIGHTS_EXT, _camera, _light_definitions, _place_light, _show, image_size, read_gltf, scene_nodes
from .meshes import load_mesh

__all__ = ["load_gltf_scene"]


def load_gltf_scene(path, width=None, height=None, ground=False) -> Scene:
    """A glTF 2.0 file as a Scene: its geometry, first camera and punctual lights (the mapping is
    in the module docstring). ``width``/``height`` set the image size (docs/scene-format.md); ``ground`` adds
    the ground plane of a bare mesh. Raises PhotometriaError on bad input."""
    path = Path(path)
    d = read_gltf(path)
    nodes = d.array("nodes")
    order = scene_nodes(d)
    definitions = _light_definitions(d)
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
                raise d.error(lptr, f"= {_show(ext.get('light'))} refers to a light, but the file has no "
                              f"/extensions/{LIGHTS_EXT}/lights", f"a root /extensions/{LIGHTS_EXT}/lights array")
            li = ext.get("light")
            if isinstance(li, bool) or not isinstance(li, int) or not 0 <= li < len(definitions):
                raise d.error(lptr, f"= {_show(li)} is not a light of the file ({len(definitions)} defined)",
                              f"an index 0..{len(definitions) - 1}" if definitions else "a defined light")
            placed = _place_light(d, definitions[li], M, ptr)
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
        camera, aspect = _camera(d, ci, M, f"/nodes/{ni}")
        if len(camera_nodes) > 1:
            d.note(f"{len(camera_nodes)} camera nodes; using the first, node {ni}", scene=True)
    w, h = image_size(width, height, aspect)
    settings = RenderSettings(width=w, height=h)

    # The file's own notes (ignored extensions, matrix and TRS, ...) come once: from load_mesh,
    # which reads the file again for its geometry, or from here when it has none.
    d.flush_notes(scene=True)
    if has_mesh:
        d.notes = []
        parts = load_mesh(path)
    else:
        d.flush_notes()
        parts = []
    objects = [Object(vertices=p.vertices, faces=p.faces, vertex_normals=p.normals, material=p.material,
                      normals="auto" if p.normals is not None else "face", name=p.name, uvs=p.uvs) for p in parts]

    ambient = None
    if parts and (not lights or ground):
        rig = mesh_scene(path, ground=ground, width=w, height=h)
        if not lights:
            lights, ambient = list(rig.lights), rig.ambient
        objects += list(rig.objects[1:])  # the ground plane, if asked for
    elif ground:
        warn(f"{path}: --ground needs geometry; ignored")
    if camera is None:
        if parts:
            pts = np.concatenate([p.vertices for p in parts])
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            center = 0.5 * (lo + hi)
            radius = max(float(np.linalg.norm(pts - center, axis=1).max()), 1e-9)
            camera = auto_camera(center, radius, w, h)
        else:
            camera = Camera()
    return Scene(camera=camera, lights=tuple(lights), ambient=ambient, objects=tuple(objects), render=settings,
                 base_dir=path.absolute().parent, source=str(path))

