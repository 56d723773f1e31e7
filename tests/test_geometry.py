"""Primitives, normals, transforms and build_object (docs/shading.md, docs/scene-format.md)."""

import math
import warnings

import numpy as np
import pytest

from photometria import Material, Object, PhotometriaError, PhotometriaWarning, Scene
from photometria.geometry import primitives
from photometria.geometry.build import TriangleMesh, build_object
from photometria.geometry.normals import (corner_angles, crease_split, face_normals, split_faces,
                                          vertex_normals)
from photometria.geometry.transforms import (flip_faces, flips_winding, object_matrix, transform_normals,
                                             transform_points)


def signed_volume(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def geometric_normals(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return np.cross(b - a, c - a)


def welded_cube():
    """The unit cube with 8 shared vertices and 12 triangles (as a file would store it)."""
    V, F, _ = primitives.cube(1.0)
    Vu, inv = np.unique(V, axis=0, return_inverse=True)
    return Vu, inv.reshape(-1)[F]


SHAPES = [
    ("sphere", dict(radius=1.5, segments=16)),
    ("sphere", dict(radius=1.0, segments=3)),
    ("cube", dict(size=2.0)),
    ("plane", dict(size=4.0, segments=3)),
    ("cylinder", dict(radius=0.5, height=2.0, segments=12)),
    ("torus", dict(major_radius=1.0, minor_radius=0.3, segments=12)),
]


# ----------------------------------------------------------------------------- primitives

@pytest.mark.parametrize("name,params", SHAPES)
def test_primitive_arrays_and_outward_winding(name, params):
    V, F, N = getattr(primitives, name)(**params)
    assert V.dtype == np.float64 and N.dtype == np.float64 and F.dtype == np.int64
    assert V.shape == N.shape and F.shape[1] == 3
    assert F.min() >= 0 and F.max() < len(V)
    assert len(np.unique(F)) == len(V)  # every vertex used
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0, atol=1e-12)
    g = geometric_normals(V, F)
    area = np.linalg.norm(g, axis=1)
    assert area.min() > 1e-6  # no degenerate triangles (the poles are fans)
    # Counter-clockwise from outside: each facet's normal agrees with its vertices' normals ...
    assert np.all(np.einsum("ij,ikj->ik", g, N[F]) > 0)
    if name == "plane":
        assert np.all(g[:, 1] > 0)
    else:
        # ... and points away from the centre.
        centroid = V[F].mean(axis=1)
        assert np.einsum("ij,ij->i", g, centroid).sum() > 0
        assert signed_volume(V, F) > 0


def test_sphere_counts_radius_normals_and_welded_seam():
    r, seg = 2.0, 64
    V, F, N = primitives.sphere(r, seg)
    rings = seg // 2 - 1
    assert V.shape == (rings * seg + 2, 3)
    assert F.shape == (2 * seg * rings, 3)
    np.testing.assert_allclose(np.linalg.norm(V, axis=1), r, rtol=1e-12)
    np.testing.assert_allclose(N, V / r, atol=1e-12)
    assert len(np.unique(np.round(V, 9), axis=0)) == len(V)  # no duplicated seam or pole vertices
    assert np.sum(np.isclose(V[:, 1], r)) == 1 and np.sum(np.isclose(V[:, 1], -r)) == 1
    # Closed and watertight: every edge is used twice, once in each direction.
    edges = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    fwd = {tuple(e) for e in edges}
    assert len(fwd) == len(edges) and all((b, a) in fwd for a, b in fwd)


def test_cube_24_vertices_12_triangles_face_normals():
    V, F, N = primitives.cube(2.0)
    assert V.shape == (24, 3) and F.shape == (12, 3)
    assert signed_volume(V, F) == pytest.approx(8.0)
    np.testing.assert_allclose(np.abs(V), 1.0)
    fn = face_normals(V, F)
    for k in range(3):  # the vertex normals are the face normals of their own face
        np.testing.assert_allclose(N[F[:, k]], fn, atol=1e-12)
    assert sorted(map(tuple, np.unique(N, axis=0).tolist())) == sorted(
        map(tuple, np.vstack([np.eye(3), -np.eye(3)]).tolist()))


def test_plane():
    V, F, N = primitives.plane(4.0, 3)
    assert V.shape == (16, 3) and F.shape == (18, 3)
    assert np.all(V[:, 1] == 0) and V[:, 0].min() == -2 and V[:, 2].max() == 2
    np.testing.assert_allclose(face_normals(V, F), np.tile([0, 1, 0], (18, 1)), atol=1e-12)
    np.testing.assert_allclose(N, np.tile([0, 1, 0], (16, 1)))
    a = np.linalg.norm(geometric_normals(V, F), axis=1).sum() / 2
    assert a == pytest.approx(16.0)


def test_cylinder_caps_and_side():
    r, h, seg = 0.5, 2.0, 12
    V, F, N = primitives.cylinder(r, h, seg)
    assert F.shape == (4 * seg, 3)
    side = np.isclose(N[:, 1], 0)
    np.testing.assert_allclose(np.hypot(V[side, 0], V[side, 2]), r)
    np.testing.assert_allclose(N[side] * r, V[side] * [1, 0, 1], atol=1e-12)
    caps = ~side
    np.testing.assert_allclose(np.abs(N[caps, 1]), 1)
    np.testing.assert_allclose(np.sign(N[caps, 1]) * h / 2, V[caps, 1])
    # Exact volume of the prism on a regular polygon.
    assert signed_volume(V, F) == pytest.approx(0.5 * seg * r * r * math.sin(2 * math.pi / seg) * h)


def test_torus_normals_point_from_tube_centre():
    R, r = 1.0, 0.3
    V, F, N = primitives.torus(R, r, 16)
    assert V.shape == (16 * 8, 3) and F.shape == (2 * 16 * 8, 3)
    radial = V * [1, 0, 1]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    np.testing.assert_allclose(N, (V - R * radial) / r, atol=1e-12)


# ----------------------------------------------------------------------------- normals

def test_face_normals_unit_and_degenerate_zero():
    V = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0], [4, 0, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 1, 3]])
    np.testing.assert_allclose(face_normals(V, F), [[0, 0, 1], [0, 0, 0]])


def fan():
    """Vertex 0 shared by a triangle in z = 0 (normal +Z, 90° at vertex 0, area 1/2) and one in
    x = 0 (normal +X, 45° at vertex 0, area 2)."""
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 2, 0], [0, 2, 2]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    return V, F


@pytest.mark.parametrize("weighting,expected", [
    ("angle", [math.pi / 4, 0, math.pi / 2]),
    ("area", [2.0, 0, 0.5]),
    ("uniform", [1, 0, 1]),
])
def test_vertex_normal_weightings_on_a_fan(weighting, expected):
    V, F = fan()
    n = vertex_normals(V, F, weighting)[0]
    e = np.array(expected) / np.linalg.norm(expected)
    np.testing.assert_allclose(n, e, atol=1e-12)


def test_corner_angles_sum_to_pi():
    V, F, _ = primitives.torus(1, 0.4, 9)
    ang = corner_angles(V, F)
    np.testing.assert_allclose(ang.sum(axis=1), math.pi, atol=1e-12)
    np.testing.assert_allclose(corner_angles(*fan())[:, 0], [math.pi / 2, math.pi / 4])


def test_vertex_normals_of_a_sphere_approach_the_analytic_ones():
    V, F, N = primitives.sphere(1.0, 64)
    # Angle weighting is least disturbed by the smaller triangles of the polar fans.
    for w, tol in (("angle", 2e-3), ("area", 2e-2), ("uniform", 2e-2)):
        assert np.abs(vertex_normals(V, F, w) - N).max() < tol


def test_vertex_normals_angle_weighting_is_independent_of_triangulation():
    Vc, Fc = welded_cube()
    n = vertex_normals(Vc, Fc, "angle")
    np.testing.assert_allclose(np.abs(n), 1 / math.sqrt(3), atol=1e-12)
    np.testing.assert_allclose(n, Vc / np.linalg.norm(Vc, axis=1, keepdims=True), atol=1e-12)


def test_vertex_normals_bad_weighting():
    with pytest.raises(ValueError):
        vertex_normals(*fan(), weighting="median")


def test_split_faces():
    V, F = welded_cube()
    V2, F2, N2 = split_faces(V, F)
    assert V2.shape == (36, 3) and N2.shape == (36, 3)
    np.testing.assert_array_equal(F2.ravel(), np.arange(36))
    np.testing.assert_allclose(V2[F2], V[F])
    np.testing.assert_allclose(N2[F2[:, 0]], face_normals(V, F))


@pytest.mark.parametrize("angle,n_vertices", [(60, 24), (89, 24), (100, 8), (180, 8)])
def test_crease_split_cube(angle, n_vertices):
    V, F = welded_cube()
    V2, F2, N2 = crease_split(V, F, angle)
    assert V2.shape == (n_vertices, 3) and N2.shape == (n_vertices, 3)
    np.testing.assert_allclose(V2[F2], V[F])  # same triangles
    if n_vertices == 24:
        fn = face_normals(V, F)
        for k in range(3):
            np.testing.assert_allclose(N2[F2[:, k]], fn, atol=1e-12)
    else:
        np.testing.assert_allclose(N2, V2 / np.linalg.norm(V2, axis=1, keepdims=True), atol=1e-12)


def test_crease_split_of_a_smooth_mesh_keeps_its_vertices():
    V, F, _ = primitives.sphere(1.0, 32)
    V2, F2, N2 = crease_split(V, F, 60)
    np.testing.assert_array_equal(V2, V)
    np.testing.assert_array_equal(F2, F)
    np.testing.assert_allclose(N2, vertex_normals(V, F), atol=1e-12)


def test_crease_split_averages_only_faces_within_the_angle():
    # A roof: two faces meet at 90° along the ridge, a third nearly coplanar with the first.
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 0.05]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 1], [0, 4, 1]])
    V2, F2, N2 = crease_split(V, F, 30, "uniform")
    fn = face_normals(V, F)
    n0 = N2[F2[0, 0]]  # vertex 0 in the first face: averages faces 0 and 2, not 1
    e = fn[0] + fn[2]
    np.testing.assert_allclose(n0, e / np.linalg.norm(e), atol=1e-12)
    np.testing.assert_allclose(N2[F2[1, 0]], fn[1], atol=1e-12)


# ----------------------------------------------------------------------------- transforms

def test_object_matrix_order_rotates_x_then_y_then_z():
    M = object_matrix((0, 0, 0), (90, 90, 0), 1)
    # Rx(90) takes +Y to +Z, then Ry(90) takes +Z to +X (Y first would leave +Y at +Z).
    np.testing.assert_allclose(transform_points(M, [[0, 1, 0]]), [[1, 0, 0]], atol=1e-12)
    M = object_matrix((0, 0, 0), (0, 90, 90), 1)
    # Ry(90): +X -> -Z; Rz(90) leaves -Z.   (Z first: +X -> +Y, then Y stays.)
    np.testing.assert_allclose(transform_points(M, [[1, 0, 0]]), [[0, 0, -1]], atol=1e-12)


def test_object_matrix_scale_then_rotate_then_translate():
    M = object_matrix((1, 2, 3), (0, 0, 90), (2, 1, 1))
    np.testing.assert_allclose(transform_points(M, [[1, 0, 0], [0, 1, 0]]), [[1, 4, 3], [0, 2, 3]], atol=1e-12)
    np.testing.assert_allclose(object_matrix(scale=3)[:3, :3], 3 * np.eye(3))


def test_normals_stay_perpendicular_under_non_uniform_scale():
    V, F, _ = primitives.sphere(1.0, 16)
    M = object_matrix((1, -2, 0.5), (30, -40, 75), (1, 4, 0.25))
    fn = face_normals(V, F)
    n = transform_normals(M, fn)
    P = transform_points(M, V)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1, atol=1e-12)
    for e in (P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]]):
        assert np.abs(np.einsum("ij,ij->i", n, e)).max() < 1e-12
    np.testing.assert_allclose(n, face_normals(P, F), atol=1e-10)


def test_mirror_flips_winding():
    M = object_matrix(scale=(-1, 1, 1))
    assert flips_winding(M) and not flips_winding(object_matrix(scale=(2, 3, 4)))
    V, F, _ = primitives.sphere(1.0, 8)
    P = transform_points(M, V)
    assert signed_volume(P, F) < 0 < signed_volume(P, flip_faces(F))


# ----------------------------------------------------------------------------- build_object

def test_build_sphere_auto_uses_analytic_normals_in_world_space():
    obj = Object(shape="sphere", params={"radius": 2.0, "segments": 16}, translate=(1, 2, 3))
    (m,) = build_object(obj, Scene(objects=[obj]))
    assert isinstance(m, TriangleMesh)
    assert m.faces.dtype == np.int32 and m.positions.dtype == np.float64
    assert m.normals_mode == "auto" and m.shading is None
    np.testing.assert_allclose(m.normals, (m.positions - [1, 2, 3]) / 2.0, atol=1e-12)
    assert m.material == Material()


def test_build_face_mode_and_override():
    obj = Object(shape="cube", normals="vertex", shading="flat")
    scene = Scene(objects=[obj])
    (m,) = build_object(obj, scene)
    assert m.positions.shape == (24, 3) and m.normals_mode == "vertex" and m.shading == "flat"
    (m,) = build_object(obj, scene, normals_override="face")
    assert m.positions.shape == (36, 3) and m.normals_mode == "face"
    np.testing.assert_allclose(m.normals[m.faces[:, 0]], face_normals(m.positions, m.faces), atol=1e-12)
    with pytest.raises(PhotometriaError):
        build_object(obj, scene, normals_override="smooth")


@pytest.mark.parametrize("mode,angle,n", [("auto", 60, 24), ("auto", 100, 8), ("vertex", 60, 8), ("face", 60, 36)])
def test_build_in_code_mesh_normals_policy(mode, angle, n):
    V, F = welded_cube()
    obj = Object(vertices=V, faces=F, normals=mode, crease_angle=angle)
    (m,) = build_object(obj, Scene(objects=[obj]))
    assert m.positions.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1, atol=1e-12)


def test_build_in_code_mesh_keeps_given_normals():
    V, F = welded_cube()
    given = np.tile([0.0, 0.0, 2.0], (8, 1))
    obj = Object(vertices=V, faces=F, vertex_normals=given, rotate=(90, 0, 0))
    (m,) = build_object(obj, Scene(objects=[obj]))
    np.testing.assert_allclose(m.normals, np.tile([0, -1, 0], (8, 1)), atol=1e-12)  # Rx(90): +Z -> -Y


def test_build_mirrored_object_keeps_outward_winding_and_normals():
    obj = Object(shape="sphere", params={"segments": 12}, scale=(-1, 2, 1))
    (m,) = build_object(obj, Scene(objects=[obj]))
    assert signed_volume(m.positions, m.faces) > 0
    g = geometric_normals(m.positions, m.faces)
    assert np.all(np.einsum("ij,ikj->ik", g, m.normals[m.faces]) > 0)


def test_build_computed_normals_follow_world_geometry():
    # Smooth normals computed after a non-uniform scale are those of the scaled mesh.
    V, F, _ = primitives.sphere(1.0, 16)
    obj = Object(vertices=V, faces=F, normals="vertex", scale=(1, 3, 1))
    (m,) = build_object(obj, Scene(objects=[obj]))
    np.testing.assert_allclose(m.normals, vertex_normals(m.positions, m.faces), atol=1e-12)


def test_build_material_resolution(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 1 0 0\nillum 1\n")
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n")
    own = Object(mesh="m.obj")
    named = Object(mesh="m.obj", material="blue")
    inline = Object(mesh="m.obj", material=Material(kd=0.5))
    blue = Material(kd=(0, 0, 1))
    scene = Scene(objects=[own, named, inline], materials={"blue": blue}, base_dir=tmp_path)
    assert build_object(own, scene)[0].material.kd == (1.0, 0.0, 0.0)
    assert build_object(named, scene)[0].material is blue
    assert build_object(inline, scene)[0].material.kd == (0.5, 0.5, 0.5)


def test_build_in_code_mesh_bad_input():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    good = Object(vertices=V, faces=[[0, 1, 2], [1, 3, 2], [0, 0, 1]])
    with pytest.warns(PhotometriaWarning, match="dropped 1 degenerate triangle"):
        (m,) = build_object(good, Scene(objects=[good]))
    assert m.faces.shape[0] == 2
    for faces, match in (([[0, 1, 4]], "out of range"), ([[0, 0, 1]], "no valid triangle")):
        obj = Object(vertices=V, faces=faces)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with pytest.raises(PhotometriaError, match=match):
                build_object(obj, Scene(objects=[obj]))
    Vn = V.copy()
    Vn[2, 1] = np.nan
    obj = Object(vertices=Vn, faces=[[0, 1, 2]])
    with pytest.raises(PhotometriaError, match="vertex 2 is NaN"):
        build_object(obj, Scene(objects=[obj]))
