"""Flat, Gouraud and Phong shading, face and vertex normals, two-sided shading and pixel samples
(docs/conventions.md, docs/shading.md, docs/renderers/raster.md) against the independent reference in ``reference.py``.

Tolerances: ``reference.RTOL`` / ``reference.FLOOR`` (1e-4 relative, a floor of 1e-6 of the
output's maximum for values ~0) unless a test says otherwise. Pixels whose centre ray passes
within ``reference.EDGE_EPS`` (barycentric) of a triangle edge are skipped where the answer
depends on which triangle wins (flat shading, per-triangle normals): the rasterizer's edge
functions and the reference's ray test may round that choice differently.
"""

import numpy as np
import pytest

import photometria as pm
from photometria import render

import reference as R

AMBIENT = pm.AmbientLight(color=(0.1, 0.2, 0.15), intensity=0.5)


def material(model, p=8.0):
    return pm.Material(model=model, kd=(0.6, 0.5, 0.3), ka=(0.2, 0.3, 0.4), ks=(0.4, 0.35, 0.3), p=p)


# ----------------------------------------------------------------------------------------------
# Gouraud: one big tilted triangle with three distinct vertex normals

TRI_P = np.array([[-3.0, 0.2, -5.0], [-0.8, 0.3, 2.5], [3.5, -0.1, -1.5]])   # counter-clockwise from +Y
TRI_N = R.unit(np.array([[-0.5, 1.0, 0.2], [0.1, 1.0, 0.7], [0.6, 1.0, -0.3]]))
# Vertex depths 2.0, 5.6 and 8.0 m: strong perspective, so affine interpolation would be wrong.
TRI_CAMERA = pm.Camera(position=(0.0, 3.0, 3.0), look_at=(0.2, 0.0, -1.0), fov=70.0)
TRI_LIGHTS = {
    "directional": pm.DirectionalLight(direction=(0.3, -1.0, -0.4), color=(1.0, 0.8, 0.6), intensity=2.0),
    "point": pm.PointLight(position=(0.5, 3.0, 1.0), color=(1.0, 0.8, 0.6), intensity=30.0),
}


# A camera above the triangle with its near vertex behind it: the rasterizer clips the triangle at
# the near plane, and Gouraud must still interpolate the three original vertex colours.
TRI_CAMERA_CLIPPING = pm.Camera(position=(-0.5, 1.6, 1.5), look_at=(0.0, 0.0, -2.0), fov=80.0)


def triangle_scene(model, light, shading, reflection="classic", W=64, H=48, camera=TRI_CAMERA):
    obj = pm.Object(vertices=TRI_P, faces=[[0, 1, 2]], vertex_normals=TRI_N, material=material(model))
    scene = pm.Scene(camera=camera, lights=[light], ambient=AMBIENT, objects=[obj],
                     render=pm.RenderSettings(width=W, height=H, shading=shading, reflection=reflection))
    return scene, obj


@pytest.mark.parametrize("reflection", ["classic", "normalized"])
@pytest.mark.parametrize("light_name", list(TRI_LIGHTS))
@pytest.mark.parametrize("model", ["lambert", "phong", "blinn-phong"])
def test_gouraud_is_perspective_correct_interpolation_of_vertex_colours(model, light_name, reflection):
    light = TRI_LIGHTS[light_name]
    scene, obj = triangle_scene(model, light, "gouraud", reflection)
    image = render(scene)
    mesh = R.object_mesh(obj, scene)
    ref = R.centre(R.render_reference(scene, [mesh], shading="gouraud", reflection=reflection))
    mask = R.assert_matches(image, ref)
    assert mask.sum() > 500

    # Not vacuous: the three vertex colours differ, ...
    v = R.view_vectors(TRI_CAMERA, TRI_P)
    corners = R.shade(TRI_P, TRI_N, v, obj.material, [light], AMBIENT.radiance, reflection)["rgb"]
    assert np.ptp(corners[:, 0]) > 0.1 * corners[:, 0].max()
    # ... screen-space (affine) interpolation would be visibly wrong: λ_k ∝ b_k·z_k ...
    b = ref["bary"][mask]
    f, _, _ = R.camera_basis(TRI_CAMERA)
    z = (TRI_P - np.asarray(TRI_CAMERA.position)) @ f
    lam = b * z
    lam /= lam.sum(axis=1, keepdims=True)
    affine = lam @ corners
    assert (np.abs(affine - ref["rgb"][mask]) > 1e-2 * np.abs(ref["rgb"][mask])).sum() > 100
    # ... and per-pixel (Phong) shading gives another image.
    phong = R.centre(R.render_reference(scene, [mesh], shading="phong", reflection=reflection))
    assert np.abs(phong["rgb"][mask] - ref["rgb"][mask]).max() > 1e-2 * ref["rgb"][mask].max()


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
@pytest.mark.parametrize("model", ["lambert", "blinn-phong"])
def test_triangle_clipped_at_the_near_plane(model, shading):
    scene, obj = triangle_scene(model, TRI_LIGHTS["point"], shading, camera=TRI_CAMERA_CLIPPING)
    f, _, _ = R.camera_basis(TRI_CAMERA_CLIPPING)
    assert ((TRI_P - np.asarray(TRI_CAMERA_CLIPPING.position)) @ f < 0).sum() == 1   # one vertex behind the eye
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [R.object_mesh(obj, scene)], shading=shading))
    mask = R.assert_matches(image, ref)
    assert mask.sum() > 1000


# ----------------------------------------------------------------------------------------------
# A coarse UV sphere: flat, Gouraud and Phong shading, face and vertex normals

SPHERE_CAMERA = pm.Camera(position=(0.0, 0.8, 3.2), look_at=(0.0, 0.0, 0.0), fov=50.0)
SPHERE_LIGHTS = [pm.PointLight(position=(1.5, 2.0, 2.5), color=(1.0, 0.9, 0.7), intensity=8.0),
                 pm.DirectionalLight(direction=(0.6, -0.2, -0.5), color=(0.3, 0.4, 0.8), intensity=1.5)]


def sphere_scene(shading, normals="auto", model="blinn-phong", p=40.0, segments=12, W=64, H=48):
    obj = pm.Object(shape="sphere", params={"radius": 1.0, "segments": segments}, normals=normals,
                    material=material(model, p))
    scene = pm.Scene(camera=SPHERE_CAMERA, lights=SPHERE_LIGHTS, ambient=AMBIENT, objects=[obj],
                     render=pm.RenderSettings(width=W, height=H, shading=shading))
    return scene, obj


def sphere_mesh(obj, scene, normals):
    """The sphere's triangles; "vertex": its analytic normals P/|P| (centre at the origin)."""
    return R.object_mesh(obj, scene, normals="face" if normals == "face" else (lambda P: P))


@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_sphere_phong_and_gouraud_match_reference(shading):
    scene, obj = sphere_scene(shading)
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [sphere_mesh(obj, scene, "vertex")], shading=shading))
    R.assert_matches(image, ref)
    # Gouraud's normal AOV is the normalized interpolated (flipped) vertex normal, as Phong's.
    hit = ref["hit"] & np.isfinite(image.aovs["depth"])
    np.testing.assert_allclose(image.aovs["normal"][hit], ref["normal"][hit], atol=1e-6)  # float32 components


def test_phong_and_gouraud_differ_on_a_curved_surface_with_a_highlight():
    """Interpolating colours (Gouraud) smears a highlight that falls inside triangles; lighting
    per pixel (Phong) keeps it. The difference is a large fraction of the highlight, not noise."""
    phong = render(sphere_scene("phong")[0])
    gouraud = render(sphere_scene("gouraud")[0])
    spec = phong.aovs["specular"].max(axis=-1)
    assert spec.max() > 0.2 * phong.rgb.max()
    assert np.abs(phong.rgb - gouraud.rgb).max() > 0.2 * spec.max()
    assert np.abs(phong.aovs["specular"] - gouraud.aovs["specular"]).max() > 0.2 * spec.max()


def _per_triangle_constant(values, tri, usable):
    """Every triangle's pixels (among ``usable``) have exactly one value; returns how many
    triangles had at least two pixels (so the check compared something)."""
    checked = 0
    for t in np.unique(tri[usable]):
        sel = usable & (tri == t)
        if sel.sum() < 2:
            continue
        vals = values[sel]
        assert np.all(vals == vals[0]), f"triangle {t} is not constant"
        checked += 1
    return checked


@pytest.mark.parametrize("model", ["lambert", "phong", "blinn-phong"])
def test_flat_is_constant_per_triangle_and_lit_at_the_centroid(model):
    """Flat: one colour per triangle, the formula at its centroid with its face normal (v toward
    the eye from the centroid). Exactly constant; equal to the reference within tolerance."""
    scene, obj = sphere_scene("flat", model=model, p=6.0)
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [sphere_mesh(obj, scene, "face")], shading="flat"))
    skip = ref["edge"] < R.EDGE_EPS
    R.assert_matches(image, ref, skip=skip)
    usable = ref["hit"] & ~skip
    assert _per_triangle_constant(image.rgb, ref["tri"], usable) > 20
    np.testing.assert_allclose(image.aovs["normal"][usable], ref["normal"][usable], atol=1e-6)
    # Not vacuous: lighting at the pixel instead would change the colour inside triangles.
    per_pixel = R.centre(R.render_reference(scene, [sphere_mesh(obj, scene, "face")], shading="phong"))
    assert np.abs(per_pixel["rgb"][usable] - ref["rgb"][usable]).max() > 1e-2 * ref["rgb"][usable].max()


def test_face_normals_give_a_constant_normal_per_triangle():
    """normals = "face" on a sphere (Phong shading): the normal AOV is each triangle's geometric
    normal, constant per triangle. Tolerance 1e-6 absolute: float32 components of a unit vector."""
    scene, obj = sphere_scene("phong", normals="face")
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [sphere_mesh(obj, scene, "face")], shading="phong"))
    skip = ref["edge"] < R.EDGE_EPS
    R.assert_matches(image, ref, skip=skip)
    usable = ref["hit"] & ~skip
    np.testing.assert_allclose(image.aovs["normal"][usable], ref["normal"][usable], atol=1e-6)
    assert _per_triangle_constant(image.aovs["normal"], ref["tri"], usable) > 20


def test_vertex_normals_give_the_interpolated_normal():
    """normals = "vertex" on a sphere: the normal AOV is the renormalized perspective-correct
    interpolation of the vertex normals, so it varies inside each triangle (1e-6: float32)."""
    scene, obj = sphere_scene("phong", normals="vertex")
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [sphere_mesh(obj, scene, "vertex")], shading="phong"))
    R.assert_matches(image, ref)
    hit = ref["hit"] & np.isfinite(image.aovs["depth"])
    np.testing.assert_allclose(image.aovs["normal"][hit], ref["normal"][hit], atol=1e-6)
    # Smooth: inside a triangle the normal changes, unlike with face normals.
    t = np.bincount(ref["tri"][hit]).argmax()
    sel = hit & (ref["tri"] == t)
    assert np.ptp(image.aovs["normal"][sel], axis=0).max() > 1e-2


# ----------------------------------------------------------------------------------------------
# Two-sided shading (docs/conventions.md)

PLANE_ABOVE_CAMERA = pm.Camera(position=(0.0, 2.0, 4.0), look_at=(0.0, 0.0, 0.3), fov=50.0)
PLANE_BELOW_CAMERA = pm.Camera(position=(0.2, -2.0, 3.0), look_at=(0.0, 0.0, 0.0), fov=55.0)
BELOW_LIGHTS = {
    "point": pm.PointLight(position=(0.3, -1.5, 0.5), color=(1.0, 0.8, 0.6), intensity=4.0),
    "directional": pm.DirectionalLight(direction=(0.1, 0.55, 0.8), color=(1.0, 0.8, 0.6), intensity=2.0),
}
ABOVE_LIGHTS = {
    "point": pm.PointLight(position=(0.3, 1.5, 0.5), color=(1.0, 0.8, 0.6), intensity=4.0),
    "directional": pm.DirectionalLight(direction=(0.2, -0.6, -0.7), color=(1.0, 0.8, 0.6), intensity=2.0),
}


def plane_scene(camera, light, shading="phong", shadows=True, segments=1):
    plane = pm.Object(shape="plane", params={"size": 6, "segments": segments}, material=material("phong", 20.0))
    scene = pm.Scene(camera=camera, lights=[light], ambient=AMBIENT, objects=[plane],
                     render=pm.RenderSettings(width=64, height=48, shading=shading, shadows=shadows))
    return scene, plane


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("light_name", list(BELOW_LIGHTS))
def test_plane_seen_from_below_is_lit_by_its_flipped_normal(light_name, shading):
    scene, plane = plane_scene(PLANE_BELOW_CAMERA, BELOW_LIGHTS[light_name], shading, segments=2)
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [R.object_mesh(plane, scene)], shading=shading))
    # Flat: the answer depends on the triangle, so skip pixels on triangle edges.
    R.assert_matches(image, ref, skip=(ref["edge"] < R.EDGE_EPS) if shading == "flat" else None)
    hit = ref["hit"]
    assert np.all(ref["normal"][hit] == [0.0, -1.0, 0.0])          # the reference did flip
    assert (ref["diffuse"][hit].max(axis=-1) > 0).mean() > 0.9
    if shading == "phong":  # (flat and Gouraud light a few points only: their highlight is small)
        assert ref["specular"][hit].max() > 0.05 * ref["diffuse"][hit].max()


@pytest.mark.parametrize("shadows", [True, False])
@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("side", ["camera-above-light-below", "camera-below-light-above"])
@pytest.mark.parametrize("light_name", ["point", "directional"])
def test_light_on_the_other_side_contributes_nothing(light_name, side, shading, shadows):
    """n·l ≤ 0 for the normal flipped toward the viewer: no diffuse, no specular, no illuminance
    (exactly 0), the image is the ambient term alone; with or without shadow rays."""
    if side == "camera-above-light-below":
        camera, light, lit_camera = PLANE_ABOVE_CAMERA, BELOW_LIGHTS[light_name], PLANE_BELOW_CAMERA
    else:
        camera, light, lit_camera = PLANE_BELOW_CAMERA, ABOVE_LIGHTS[light_name], PLANE_ABOVE_CAMERA
    image = render(plane_scene(camera, light, shading, shadows)[0])
    hit = np.isfinite(image.aovs["depth"])
    assert hit.mean() > 0.5
    for name in ("diffuse", "specular", "illuminance"):
        assert np.all(image.aovs[name] == 0), name
    np.testing.assert_array_equal(image.rgb, image.aovs["ambient"])
    assert np.all(image.rgb[hit] > 0)
    # Not vacuous: the same light does light the plane seen from its own side.
    other = render(plane_scene(lit_camera, light, shading, shadows)[0])
    assert (other.aovs["illuminance"].max(axis=-1) > 0).mean() > 0.5


# ----------------------------------------------------------------------------------------------
# Pixel samples (docs/renderers/raster.md): a box filter over the pixel square

def test_samples_average_a_constant_to_itself():
    """A uniformly lit plane (directional light, Lambert: the radiance is the same everywhere)
    covering the whole view: samples = 4 equals samples = 1 and the analytic value
    ka·ca + kd·E·cos/π. Tolerance 1e-6 relative: float32 storage of an average of equal float64s."""
    light = pm.DirectionalLight(direction=(0.3, -1.0, 0.2), color=(1.0, 0.8, 0.6), intensity=2.0)
    plane = pm.Object(shape="plane", params={"size": 200}, material=material("lambert"))
    scene = pm.Scene(camera=PLANE_ABOVE_CAMERA, lights=[light], ambient=AMBIENT, objects=[plane],
                     render=pm.RenderSettings(width=48, height=36))
    one = render(scene, samples=1)
    four = render(scene, samples=4)
    assert np.all(np.isfinite(one.aovs["depth"]))                      # the plane fills the view
    cos = 1.0 / np.linalg.norm([0.3, -1.0, 0.2])
    L = (np.asarray(plane.material.ka) * AMBIENT.radiance
         + np.asarray(plane.material.kd) * np.asarray(light.color) * light.intensity * cos / np.pi)
    np.testing.assert_allclose(one.rgb, np.broadcast_to(L, one.rgb.shape), rtol=1e-6)
    np.testing.assert_allclose(four.rgb, one.rgb, rtol=1e-6)
    np.testing.assert_allclose(four.aovs["illuminance"], one.aovs["illuminance"], rtol=1e-6)


GRID4 = ((0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75))


def test_edge_pixels_average_coverage_with_the_background():
    """A uniformly lit rectangle seen from straight above (orthographic, 0.125 m pixels): with
    samples = 4 an edge pixel is (k·L + (4 − k)·background)/4, k the number of its samples on the
    rectangle. The 4 samples sit on the 2×2 grid (0.25, 0.75)² of the pixel (samples.py documents
    a regular grid for square counts, the stratified box-filter estimate). The edges cross their
    pixels at 0.6 (left edge), 0.3 (right edge) and 0.28 (top and bottom edges, from the row's top)
    of the pixel, so k = 2 along the edges and 1 at the corners — and a grid shifted off-centre,
    (0, 0.5)², would give k = 0 on the left edge. Tolerance 1e-6 relative: float32 of a float64 average."""
    light = pm.DirectionalLight(direction=(0.3, -1.0, 0.2), color=(1.0, 0.8, 0.6), intensity=2.0)
    # x from −0.925 to 1.0375, z from −0.965 to 1.035 (pixel borders lie on multiples of 0.125).
    square = pm.Object(shape="plane", params={"size": 2}, scale=(0.98125, 1.0, 1.0), translate=(0.05625, 0.0, 0.035),
                       material=material("lambert"))
    bg = (0.3, 0.1, 0.2)
    camera = pm.Camera(position=(0.0, 3.0, 0.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                       projection="orthographic", height=3.0)
    scene = pm.Scene(camera=camera, lights=[light], ambient=AMBIENT, objects=[square],
                     render=pm.RenderSettings(width=32, height=24, samples=4, background=bg))
    image = render(scene)
    mesh = R.object_mesh(square, scene)
    ref = R.render_reference(scene, [mesh], offsets=GRID4)
    assert not (ref["edge"] < R.EDGE_EPS).any()                       # no sample on an edge
    k = ref["hit"].sum(axis=-1)                                        # (H, W) samples on the square
    cos = 1.0 / np.linalg.norm([0.3, -1.0, 0.2])
    L = (np.asarray(square.material.ka) * AMBIENT.radiance
         + np.asarray(square.material.kd) * np.asarray(light.color) * light.intensity * cos / np.pi)
    expected = (k[..., None] * L + (4 - k[..., None]) * np.asarray(bg)) / 4.0
    np.testing.assert_allclose(image.rgb, expected, rtol=1e-6)
    assert (k == 2).sum() >= 40 and (k == 1).sum() == 4 and (k == 4).sum() > 100 and (k == 0).sum() > 100
    # With one sample per pixel the same pixels are all square or all background.
    one = render(scene, samples=1)
    ref1 = R.centre(R.render_reference(scene, [mesh]))
    np.testing.assert_allclose(one.rgb, np.where(ref1["hit"][..., None], L, np.asarray(bg)), rtol=1e-6)
