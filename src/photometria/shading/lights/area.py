"""The area light (docs/lights/area.md): a rectangle, disk or polygon of uniform radiance L_e (nits), or
an emitting mesh part (a material with ``emission``).

Its records (:class:`AreaLightBuilder`: one AREA_COLS row per light, polygon vertices, the
triangles it is sampled by, and the black surface it is drawn as, which blocks and reflects
nothing), its description, and its sampling for the path tracer (points uniform by area,
:func:`sample_area_light`; the radiance it emits toward a point, :func:`emitted_cosine_at`: numba,
kept in :mod:`photometria.shading.area` beside the exact integrals that share them).
:class:`~photometria.scene.AreaLight` (validated, its polygon checked and triangulated when it is
made) is in :mod:`photometria.scene.lights`.
"""

from __future__ import annotations

import math

import numpy as np

from ...color import luminance
from ...errors import warn
from ...geometry.polygon import newell_normal
from ...scene.lights import AreaLight
from ...scene.material import Material
from .. import records as R
from ..area import emitted_cosine_at, sample_area_light  # noqa: F401 (the type's sampling)
from .point import fmt

CLASS = AreaLight


def _unit(v) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    return a / np.linalg.norm(a)


def describe(light: AreaLight) -> str:
    if light.shape == "rectangle":
        u, v = np.asarray(light.u, dtype=float), np.asarray(light.v, dtype=float)
        where = (f" at {fmt(light.center)}, {np.linalg.norm(u):g} × {np.linalg.norm(v):g} m, "
                 f"facing {fmt(np.round(np.cross(u, v) / max(np.linalg.norm(np.cross(u, v)), 1e-300), 6))}")
    elif light.shape == "disk":
        where = f" at {fmt(light.center)}, radius {light.radius:g} m, facing {fmt(light.normal)}"
    else:
        where = f" with {len(light.vertices or ())} vertices"
    return (f"area {light.shape}{where}, {light.intensity:g} nits × {fmt(light.color)}"
            + (", two-sided" if light.two_sided else ""))


BLACK = Material(kd=0.0, ka=0.0, ks=0.0, name="(area light)")
DISK_SEGMENTS = 96
MANY_EMITTING_TRIANGLES = 256  # the disk's triangles for visibility: a 96-gon with the disk's area


class _AreaMesh:
    """A [[lights]] area light's triangles as a black surface (it emits and blocks, reflects nothing)."""

    def __init__(self, positions, faces, normal, light_index):
        self.positions = positions
        self.faces = faces.astype(np.int32)
        self.normals = np.tile(normal, (positions.shape[0], 1))
        self.material = BLACK
        self.shading = None
        self.light_index = light_index


class AreaLightBuilder:
    """Collects area-light records: [[lights]] area lights and emitting mesh triangles."""

    def __init__(self, warn_many=False):
        self.warn_many = warn_many
        self.records, self.vertices, self.tris, self.cdf = [], [], [], []
        self.n_vertices = 0
        self.n_tris = 0

    def _record(self, shape, radiance, two_sided, normal, center, area, polygon=None, tris=None,
                radius=0.0, e1=(0, 0, 0), e2=(0, 0, 0)) -> int:
        row = np.zeros(R.AREA_COLS)
        row[R.A_SHAPE] = shape
        row[R.A_RADIANCE:R.A_RADIANCE + 3] = radiance
        row[R.A_TWO_SIDED] = 1.0 if two_sided else 0.0
        row[R.A_NORMAL:R.A_NORMAL + 3] = normal
        row[R.A_CENTER:R.A_CENTER + 3] = center
        row[R.A_RADIUS] = radius
        row[R.A_E1:R.A_E1 + 3] = e1
        row[R.A_E2:R.A_E2 + 3] = e2
        row[R.A_AREA] = area
        row[R.A_POWER] = math.pi * area * luminance(radiance) * (2.0 if two_sided else 1.0)
        if polygon is not None:
            row[R.A_VERT_START] = self.n_vertices
            row[R.A_VERT_COUNT] = len(polygon)
            self.vertices.append(np.asarray(polygon, dtype=np.float64))
            self.n_vertices += len(polygon)
        if tris is not None:
            areas = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
            row[R.A_TRI_START] = self.n_tris
            row[R.A_TRI_COUNT] = len(tris)
            self.tris.append(tris)
            c = np.cumsum(areas) / areas.sum()
            c[-1] = 1.0
            self.cdf.append(c)
            self.n_tris += len(tris)
        self.records.append(row)
        return len(self.records) - 1

    def add_light(self, light: AreaLight) -> _AreaMesh:
        radiance = np.asarray(light.radiance)
        if light.shape == "disk":
            n = _unit(light.normal)
            helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
            e1 = _unit(np.cross(helper, n))
            e2 = np.cross(n, e1)
            c = np.asarray(light.center, dtype=np.float64)
            k = self._record(R.AREA_DISK, radiance, light.two_sided, n, c, math.pi * light.radius ** 2,
                             radius=light.radius, e1=e1, e2=e2)
            # Visibility geometry: a regular polygon with the disk's area, fanned from the centre.
            phi = 2.0 * math.pi / DISK_SEGMENTS
            rr = light.radius * math.sqrt(phi / math.sin(phi))
            ang = np.arange(DISK_SEGMENTS) * phi
            ring = c + rr * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
            pos = np.vstack([c[None, :], ring])
            faces = np.array([[0, 1 + j, 1 + (j + 1) % DISK_SEGMENTS] for j in range(DISK_SEGMENTS)])
            return _AreaMesh(pos, faces, n, k)
        P, n, faces = light.polygon()
        twice_area = float(np.linalg.norm(newell_normal(P)))
        c = P.mean(axis=0)
        tris = P[faces]
        k = self._record(R.AREA_POLYGON, radiance, light.two_sided, n, c, 0.5 * twice_area, polygon=P, tris=tris)
        return _AreaMesh(P, faces, n, k)

    def light_of(self, mesh) -> int:
        """The area light a part's triangles emit as (−1: none); records it the first time."""
        if isinstance(mesh, _AreaMesh):
            return mesh.light_index
        mat = mesh.material
        if not mat.is_emitter:
            return -1
        m = mesh.faces.shape[0]
        # One light for the whole part: its triangles are sampled by area, each emits along its
        # own geometric normal. The raster renderer's exact terms sum over every triangle.
        if m > MANY_EMITTING_TRIANGLES and self.warn_many:
            warn(f"an emitting mesh of {m} triangles: the raster renderer's exact area-light terms sum "
                 "over every one, which is slow (the path renderer is not; fewer segments help)")
        tris = mesh.positions[mesh.faces]
        vec = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        area = 0.5 * float(np.linalg.norm(vec, axis=1).sum())
        if not (area > 0.0 and math.isfinite(area)):
            return -1  # too small to have an area in floating point: emits nothing
        return self._record(R.AREA_MESH, np.asarray(mat.emission), mat.two_sided, np.zeros(3),
                            tris.reshape(-1, 3).mean(axis=0), area, tris=tris)

    def arrays(self) -> dict:
        return dict(
            area_lights=np.ascontiguousarray(np.array(self.records).reshape(-1, R.AREA_COLS)),
            area_vertices=np.ascontiguousarray(np.concatenate(self.vertices) if self.vertices else np.zeros((0, 3))),
            area_tris=np.ascontiguousarray(np.concatenate(self.tris) if self.tris else np.zeros((0, 3, 3))),
            area_tri_cdf=np.ascontiguousarray(np.concatenate(self.cdf) if self.cdf else np.zeros(0)),
        )
