"""The compile step: a validated Scene becomes flat numpy arrays for the kernels.

Users see objects, kernels see arrays (ARCHITECTURE.md). Everything here runs once per render and
is vectorized; nothing per pixel or per triangle happens in Python.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import PhotometriaError
from .geometry.build import build_object
from .shading.lights import ambient as ambient_light
from .shading.lights import pack_lights
from .shading.lights.area import AreaLightBuilder, _AreaMesh
from .scene import AreaLight, Scene
from .scene.material import Material
from .shading import records as R
from .shading.texture import pack_textures


@dataclass
class PackedCamera:
    """Camera basis and projection as plain floats (docs/conventions.md)."""

    eye: np.ndarray
    forward: np.ndarray
    right: np.ndarray
    up: np.ndarray
    tan_half_fov: float
    orthographic: bool
    half_height: float  # orthographic: half the vertical extent (m)


@dataclass
class CompiledScene:
    """Packed geometry (world space), material and light records, camera and settings."""

    positions: np.ndarray      # (V, 3) float64, m
    normals: np.ndarray        # (V, 3) float64 unit shading normals
    faces: np.ndarray          # (M, 3) int32
    face_normals: np.ndarray   # (M, 3) float64 unit geometric normals (counter-clockwise)
    tri_material: np.ndarray   # (M,) int32 row of ``materials``
    tri_shading: np.ndarray    # (M,) int8 SHADING_* code
    materials: np.ndarray      # (K, MATERIAL_COLS)
    lights: np.ndarray         # (L, LIGHT_COLS)
    ambient: np.ndarray        # (3,) ambient radiance ca (nits)
    camera: PackedCamera
    settings: object           # RenderSettings
    material_list: list = field(default_factory=list)
    extent: float = 1.0        # size of the scene (m), sets ray offsets
    tri_light: np.ndarray = None     # (M,) int32 area light a triangle emits as, −1 for none
    area_lights: np.ndarray = None   # (A, AREA_COLS)
    area_vertices: np.ndarray = None  # (Nv, 3) polygon vertices, counter-clockwise about the normal
    area_tris: np.ndarray = None     # (T, 3, 3) triangles to sample points on polygons
    area_tri_cdf: np.ndarray = None  # (T,) cumulative area fraction within each light
    uvs: np.ndarray = None           # (V, 2) float64 texture coordinates (zeros where a mesh has none)
    textures: np.ndarray = None      # (N, 3) float32 linear texels of every texture (shading/texture.py)
    tex_info: np.ndarray = None      # (T, TEX_COLS) int64; materials[:, M_KD_TEXTURE] indexes it
    n_light_triangles: int = 0       # of n_triangles, those of [[lights]] area lights (not the objects')
    scene_materials: list = field(default_factory=list)  # material_list less the area lights' black surface

    @property
    def n_area_lights(self) -> int:
        return 0 if self.area_lights is None else int(self.area_lights.shape[0])

    @property
    def n_triangles(self) -> int:
        return int(self.faces.shape[0])


def pack_material(m: Material, model_override=None, kd_texture: int = -1) -> np.ndarray:
    """A material record; ``kd_texture`` is the row of ``tex_info`` of its texture (−1: none)."""
    row = np.zeros(R.MATERIAL_COLS)
    row[R.M_MODEL] = R.MODEL_CODES[model_override or m.model]
    row[R.M_KA:R.M_KA + 3] = m.ka
    row[R.M_KD:R.M_KD + 3] = m.kd
    row[R.M_KS:R.M_KS + 3] = m.ks
    row[R.M_P] = m.p
    if m.emission is not None:
        row[R.M_EMISSION:R.M_EMISSION + 3] = m.emission
    row[R.M_TWO_SIDED] = 1.0 if m.two_sided else 0.0
    row[R.M_KD_TEXTURE] = kd_texture
    row[R.M_KA_TEXTURED] = 1.0 if kd_texture >= 0 and tuple(m.ka) == tuple(m.kd) else 0.0
    return row




def pack_camera(scene: Scene) -> PackedCamera:
    cam = scene.camera
    f, r, u = (np.asarray(a, dtype=np.float64) for a in cam.basis())
    return PackedCamera(eye=np.asarray(cam.position, dtype=np.float64), forward=f, right=r, up=u,
                        tan_half_fov=math.tan(math.radians(cam.fov) / 2.0),
                        orthographic=cam.projection == "orthographic", half_height=cam.height / 2.0)


class BuildCache:
    """What compiling a scene again can reuse, owned by a render session (docs/sessions.md).

    Objects and Materials are immutable, so built triangles are kept by object identity (and the
    identity of the mesh file as read, which is read again where it changed on disk), and the joined geometry arrays by the identity of
    the parts they join. A change of material, light, ambient or camera therefore repacks a few
    small records and reuses every geometry array, as a GPU renderer keeps its vertex buffers.
    """

    def __init__(self):
        self.built: dict = {}      # object key -> (object, [TriangleMesh])
        self.joined = None         # (key, arrays) of the last joined geometry


def _built(obj, scene, normals_override, cache: BuildCache, store: bool = True):
    # The mesh file as the scene read it (read again only where it changed on disk since).
    mesh_file = scene.mesh_file(obj) if obj.mesh is not None else None
    chosen = scene.material_of(obj)
    # The material only decides whether texture coordinates are kept; it is attached afresh below.
    file_key = None if mesh_file is None else (str(mesh_file.path), mesh_file.stamp)
    key = (id(obj), normals_override, file_key, None if chosen is None else chosen.kd_texture is not None)
    hit = cache.built.get(key)
    if hit is not None and hit[0] is obj:
        meshes = hit[1]
    else:
        meshes = build_object(obj, scene, normals_override=normals_override)
        if store:
            cache.built[key] = (obj, meshes)
    if chosen is None:
        return meshes
    return [m if m.material is chosen else _with_material(m, chosen) for m in meshes]


def _with_material(mesh, material):
    """The same triangles with another material (a texture needs the mesh's uvs)."""
    from dataclasses import replace
    if material.kd_texture is not None and mesh.uvs is None:
        material = replace(material, kd_texture=None)
    out = replace(mesh, material=material)
    ng = getattr(mesh, "_face_normals", None)
    if ng is not None:
        out._face_normals = ng
    return out


def _material_slot(obj_index: int, obj, mesh):
    """Which material a part uses, by name rather than by value, so that a changed material value
    keeps the triangle → material numbering (and the joined arrays) as they are."""
    if isinstance(obj.material, str):
        return ("name", obj.material)
    if obj.material is not None:
        return ("inline", obj_index)
    return ("file", id(mesh.material))


def _join(parts, part_lights, slot_index, scene) -> dict:
    """The geometry arrays of CompiledScene: every part's triangles joined, in part order."""
    tri_material, tri_shading, tri_light = [], [], []
    positions, normals, faces, uvs, face_normals = [], [], [], [], []
    offset = 0
    for (mesh, shading, slot), light in zip(parts, part_lights):
        m = mesh.faces.shape[0]
        tri_light.append(np.full(m, light, dtype=np.int32))
        positions.append(mesh.positions)
        normals.append(mesh.normals)
        mesh_uvs = getattr(mesh, "uvs", None)
        uvs.append(np.zeros((mesh.positions.shape[0], 2)) if mesh_uvs is None else mesh_uvs)
        faces.append(mesh.faces if offset == 0 else mesh.faces + np.int32(offset))
        face_normals.append(_face_normals(mesh))
        tri_material.append(np.full(m, slot_index[slot], dtype=np.int32))
        tri_shading.append(np.full(m, R.SHADING_CODES[shading], dtype=np.int8))
        offset += mesh.positions.shape[0]
        if offset >= 2**31:
            raise PhotometriaError(f"the scene has {offset} vertices", "fewer than 2^31 vertices", file=scene.source)

    def joined(arrays, dtype, width):
        if not arrays:
            return np.zeros((0, width) if width else 0, dtype=dtype)
        # One part (the common case of one big mesh): its arrays as they are, no copy.
        out = arrays[0] if len(arrays) == 1 else np.concatenate(arrays)
        return np.ascontiguousarray(out, dtype=dtype)

    P = joined(positions, np.float64, 3)
    bounds = np.stack([P.min(axis=0), P.max(axis=0)]) if P.shape[0] else None
    return dict(positions=P, normals=joined(normals, np.float64, 3), uvs=joined(uvs, np.float64, 2),
                faces=joined(faces, np.int32, 3), face_normals=joined(face_normals, np.float64, 3),
                tri_material=joined(tri_material, np.int32, 0), tri_shading=joined(tri_shading, np.int8, 0),
                tri_light=joined(tri_light, np.int32, 0), bounds=bounds)


def _face_normals(mesh) -> np.ndarray:
    """Unit geometric normals (counter-clockwise) of a mesh's triangles, kept on the mesh."""
    ng = getattr(mesh, "_face_normals", None)
    if ng is None:
        P, F = mesh.positions, mesh.faces
        ng = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
        length = np.sqrt(np.einsum("ij,ij->i", ng, ng))[:, None]
        ng = np.ascontiguousarray(ng / np.where(length > 0, length, 1.0))
        mesh._face_normals = ng
    return ng


def compile_scene(scene: Scene, settings, cache: BuildCache | None = None, transient: bool = False) -> CompiledScene:
    """Build every object's triangles in world space and pack lights and materials.

    ``cache`` (a render session's :class:`BuildCache`) keeps built and joined geometry between
    compiles; without one everything is built afresh. ``transient``: use the cache but leave it
    as it is (no object evicted, the joined arrays kept), for a one-off frame of another scene.
    """
    cache = cache if cache is not None else BuildCache()
    shading_default = settings.shading
    parts = []  # (mesh, shading, material slot)
    live = set()
    for i, obj in enumerate(scene.objects):
        try:
            meshes = _built(obj, scene, settings.normals, cache, store=not transient)
        except PhotometriaError as e:
            raise e.located(file=scene.source, key_prefix=f"objects[{i + 1}]")
        live.add(id(obj))
        for mesh in meshes:
            parts.append((mesh, obj.shading or shading_default, _material_slot(i, obj, mesh)))
    # Objects no longer in the scene free their triangles.
    for key in [k for k, (o, _) in cache.built.items() if id(o) not in live and not transient]:
        del cache.built[key]
    area = AreaLightBuilder(warn_many=settings.renderer == "raster")
    for i, light in enumerate(scene.lights):
        if isinstance(light, AreaLight):  # checked and triangulated when it was made
            parts.append((area.add_light(light), shading_default, ("area", i)))

    materials, slot_index = [], {}
    for mesh, _, slot in parts:
        if slot not in slot_index:
            slot_index[slot] = len(materials)
            materials.append(mesh.material)
    # Area-light records are made afresh every time (their radiance may have changed); the big
    # joined arrays only when the parts, their shading, material slots or emitters changed.
    part_lights = [area.light_of(mesh) for mesh, _, _ in parts]
    key = tuple((tuple(mesh.positions.ravel()) if isinstance(mesh, _AreaMesh) else id(mesh.positions),
                 shading, slot_index[slot], k) for (mesh, shading, slot), k in zip(parts, part_lights))
    if cache.joined is not None and cache.joined[0] == key:
        geometry = cache.joined[1]
    else:
        geometry = _join(parts, part_lights, slot_index, scene)
        if not transient:
            cache.joined = (key, geometry)
    P = geometry["positions"]
    bounds = geometry["bounds"]
    geometry = {k: v for k, v in geometry.items() if k != "bounds"}

    texture_list, texture_index, mat_rows = [], {}, []
    for m in materials:
        k = -1
        if m.kd_texture is not None:
            k = texture_index.setdefault(id(m.kd_texture), len(texture_list))
            if k == len(texture_list):
                texture_list.append(m.kd_texture)
        mat_rows.append(pack_material(m, settings.model, k))
    mat_rows = np.array(mat_rows).reshape(-1, R.MATERIAL_COLS)
    textures, tex_info = pack_textures(texture_list)
    light_rows = pack_lights(scene.lights)
    ambient = ambient_light.pack(scene.ambient)

    camera = pack_camera(scene)
    pts = [camera.eye[None, :]]
    if bounds is not None:
        pts.append(bounds)
    for l in scene.lights:
        if hasattr(l, "position"):
            pts.append(np.asarray(l.position)[None, :])
    area_arrays = area.arrays()
    if area_arrays["area_vertices"].shape[0]:
        pts.append(area_arrays["area_vertices"])
    pts = np.concatenate(pts)
    extent = float(max(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)), 1e-6))

    n_light_triangles = sum(int(mesh.faces.shape[0]) for mesh, _, _ in parts if isinstance(mesh, _AreaMesh))
    light_slots = {slot_index[slot] for mesh, _, slot in parts if isinstance(mesh, _AreaMesh)}
    scene_materials = [m for k, m in enumerate(materials) if k not in light_slots]
    return CompiledScene(materials=np.ascontiguousarray(mat_rows), lights=np.ascontiguousarray(light_rows),
                         n_light_triangles=n_light_triangles, scene_materials=scene_materials,
                         ambient=ambient, camera=camera, settings=settings, material_list=materials,
                         extent=extent, textures=textures, tex_info=tex_info, **geometry, **area_arrays)
