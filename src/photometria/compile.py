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
from .scene import AreaLight, DirectionalLight, PointLight, Scene, SpotLight
from .scene.material import Material
from .shading import records as R


@dataclass
class PackedCamera:
    """Camera basis and projection as plain floats (SPEC §5)."""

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

    @property
    def n_triangles(self) -> int:
        return int(self.faces.shape[0])


def pack_material(m: Material, model_override=None) -> np.ndarray:
    row = np.zeros(R.MATERIAL_COLS)
    row[R.M_MODEL] = R.MODEL_CODES[model_override or m.model]
    row[R.M_KA:R.M_KA + 3] = m.ka
    row[R.M_KD:R.M_KD + 3] = m.kd
    row[R.M_KS:R.M_KS + 3] = m.ks
    row[R.M_P] = m.p
    if m.emission is not None:
        row[R.M_EMISSION:R.M_EMISSION + 3] = m.emission
    row[R.M_TWO_SIDED] = 1.0 if m.two_sided else 0.0
    return row


def _unit(v) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    return a / np.linalg.norm(a)


def pack_light(light) -> np.ndarray:
    row = np.zeros(R.LIGHT_COLS)
    row[R.L_RGB:R.L_RGB + 3] = np.asarray(light.color) * light.intensity
    if isinstance(light, DirectionalLight):
        row[R.L_TYPE] = R.LIGHT_DIRECTIONAL
        row[R.L_DIR:R.L_DIR + 3] = _unit(light.direction)
        return row
    if isinstance(light, (PointLight, SpotLight)):
        row[R.L_TYPE] = R.LIGHT_SPOT if isinstance(light, SpotLight) else R.LIGHT_POINT
        row[R.L_POS:R.L_POS + 3] = light.position
        if light.falloff == "inverse-square":
            row[R.L_FALLOFF] = R.FALLOFF_INVERSE_SQUARE
        elif light.falloff == "none":
            row[R.L_FALLOFF] = R.FALLOFF_NONE
        else:
            row[R.L_FALLOFF] = R.FALLOFF_POLYNOMIAL
            row[R.L_KC:R.L_KQ + 1] = light.falloff
        row[R.L_RANGE] = light.range or 0.0
        if isinstance(light, SpotLight):
            row[R.L_DIR:R.L_DIR + 3] = _unit(light.direction)
            row[R.L_COS_OUTER] = math.cos(math.radians(light.outer_angle))
            row[R.L_COS_INNER] = math.cos(math.radians(light.inner_angle))
            # A hard edge also where the two cosines are too close to divide by their difference.
            hard = light.inner_angle == light.outer_angle or row[R.L_COS_INNER] - row[R.L_COS_OUTER] < 1e-12
            row[R.L_HARD_EDGE] = 1.0 if hard else 0.0
            row[R.L_EXPONENT] = light.exponent
        return row
    raise TypeError(f"not a punctual light: {light!r}")


def pack_camera(scene: Scene) -> PackedCamera:
    cam = scene.camera
    f, r, u = (np.asarray(a, dtype=np.float64) for a in cam.basis())
    return PackedCamera(eye=np.asarray(cam.position, dtype=np.float64), forward=f, right=r, up=u,
                        tan_half_fov=math.tan(math.radians(cam.fov) / 2.0),
                        orthographic=cam.projection == "orthographic", half_height=cam.height / 2.0)


def compile_scene(scene: Scene, settings) -> CompiledScene:
    """Build every object's triangles in world space and pack lights and materials."""
    area = [i for i, l in enumerate(scene.lights) if isinstance(l, AreaLight)]
    if area:
        raise PhotometriaError(f"lights[{area[0] + 1}] is an area light, which this version does not render yet",
                               "point, spot or directional lights", file=scene.source)
    shading_default = settings.shading
    parts = []
    for i, obj in enumerate(scene.objects):
        try:
            meshes = build_object(obj, scene, normals_override=settings.normals)
        except PhotometriaError as e:
            raise e.located(file=scene.source, key_prefix=f"objects[{i + 1}]")
        for mesh in meshes:
            if mesh.material.is_emitter:
                raise PhotometriaError(f"objects[{i + 1}] has an emitting material, which this version does not render yet",
                                       "a material without emission", file=scene.source)
            parts.append((mesh, obj.shading or shading_default))

    materials, material_index, tri_material, tri_shading = [], {}, [], []
    positions, normals, faces = [], [], []
    offset = 0
    for mesh, shading in parts:
        key = id(mesh.material)
        if key not in material_index:
            material_index[key] = len(materials)
            materials.append(mesh.material)
        m = mesh.faces.shape[0]
        positions.append(mesh.positions)
        normals.append(mesh.normals)
        faces.append(mesh.faces.astype(np.int64) + offset)
        tri_material.append(np.full(m, material_index[key], dtype=np.int32))
        tri_shading.append(np.full(m, R.SHADING_CODES[shading], dtype=np.int8))
        offset += mesh.positions.shape[0]

    if parts:
        P = np.ascontiguousarray(np.concatenate(positions), dtype=np.float64)
        N = np.ascontiguousarray(np.concatenate(normals), dtype=np.float64)
        F = np.ascontiguousarray(np.concatenate(faces), dtype=np.int32)
        tm = np.concatenate(tri_material)
        ts = np.concatenate(tri_shading)
    else:
        P = np.zeros((0, 3))
        N = np.zeros((0, 3))
        F = np.zeros((0, 3), dtype=np.int32)
        tm = np.zeros(0, dtype=np.int32)
        ts = np.zeros(0, dtype=np.int8)
    if F.shape[0]:
        e1 = P[F[:, 1]] - P[F[:, 0]]
        e2 = P[F[:, 2]] - P[F[:, 0]]
        ng = np.cross(e1, e2)
        length = np.linalg.norm(ng, axis=1, keepdims=True)
        ng = ng / np.where(length > 0, length, 1.0)
    else:
        ng = np.zeros((0, 3))

    mat_rows = np.array([pack_material(m, settings.model) for m in materials]).reshape(-1, R.MATERIAL_COLS)
    light_rows = np.array([pack_light(l) for l in scene.lights]).reshape(-1, R.LIGHT_COLS)
    ambient = np.asarray(scene.ambient.radiance if scene.ambient else (0.0, 0.0, 0.0), dtype=np.float64)

    camera = pack_camera(scene)
    pts = [camera.eye[None, :]]
    if P.shape[0]:
        pts += [P.min(axis=0)[None, :], P.max(axis=0)[None, :]]
    for l in scene.lights:
        if hasattr(l, "position"):
            pts.append(np.asarray(l.position)[None, :])
    pts = np.concatenate(pts)
    extent = float(max(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)), 1e-6))

    return CompiledScene(positions=P, normals=N, faces=F, face_normals=np.ascontiguousarray(ng), tri_material=tm,
                         tri_shading=ts, materials=np.ascontiguousarray(mat_rows),
                         lights=np.ascontiguousarray(light_rows), ambient=ambient, camera=camera,
                         settings=settings, material_list=materials, extent=extent)
