"""The raster renderer's pixels against docs/lights/point.md, docs/models/lambert.md, docs/renderers/raster.md, computed independently in ``reference.py``.

Every pixel of a plane (normal +Y) seen obliquely, so v varies per pixel, is compared with the
formula evaluated at the exact hit point of the pixel centre's ray, for every light type and
falloff, every model, classic and normalized; then Lambert's three laws on the illuminance AOV and
the AOVs' own contract (docs/cli.md).

Tolerances: see ``reference.RTOL`` / ``reference.FLOOR`` (1e-4 relative, an absolute floor of 1e-6
of the output's maximum where a value is ~0) unless a test says otherwise.
"""

import math

import numpy as np
import pytest

import photometria as pm
from photometria import render

import reference as R

W, H = 64, 48

# Colours differ per channel so that a channel mix-up or a grey shortcut shows.
AMBIENT = pm.AmbientLight(color=(0.1, 0.2, 0.15), intensity=0.5)
LIGHT_COLOR = (1.0, 0.8, 0.6)


def material(model, p=20.5):
    # A non-integer p catches an integer power; ks·p chosen to give a visible highlight.
    return pm.Material(model=model, kd=(0.6, 0.5, 0.3), ka=(0.2, 0.3, 0.4), ks=(0.4, 0.35, 0.3), p=p)


SPOT_AT = dict(position=(0.4, 1.5, -0.5), direction=(0.1, -1.0, 0.9), color=LIGHT_COLOR, intensity=4.0)
LIGHTS = {
    "point-inverse-square": pm.PointLight(position=(0.4, 1.5, -0.5), color=LIGHT_COLOR, intensity=4.0),
    "point-none": pm.PointLight(position=(0.4, 1.5, -0.5), color=LIGHT_COLOR, intensity=0.5, falloff="none"),
    "point-polynomial": pm.PointLight(position=(0.4, 1.5, -0.5), color=LIGHT_COLOR, intensity=2.0,
                                      falloff=(0.5, 0.3, 0.2)),
    # range 3 m: the plane's visible points lie 1.5 to ~6 m from the light, so the window is 1, in
    # between and 0 in the image (checked in test_scenes_exercise_the_formulas).
    "point-inverse-square-range": pm.PointLight(position=(0.4, 1.5, -0.5), color=LIGHT_COLOR, intensity=4.0,
                                                range=3.0),
    "point-none-range": pm.PointLight(position=(0.4, 1.5, -0.5), color=LIGHT_COLOR, intensity=0.5,
                                      falloff="none", range=2.5),
    "point-polynomial-range": pm.PointLight(position=(0.4, 1.5, -0.5), color=LIGHT_COLOR, intensity=2.0,
                                            falloff=(0.5, 0.3, 0.2), range=3.5),
    "spot-hard": pm.SpotLight(**SPOT_AT, outer_angle=30.0),                       # inner defaults to outer
    "spot-hard-exponent": pm.SpotLight(**SPOT_AT, outer_angle=30.0, inner_angle=30.0, exponent=4.0),
    "spot-soft": pm.SpotLight(**SPOT_AT, outer_angle=35.0, inner_angle=12.0),
    "spot-soft-exponent": pm.SpotLight(**SPOT_AT, outer_angle=35.0, inner_angle=12.0, exponent=6.0),
    "spot-soft-polynomial-range": pm.SpotLight(**SPOT_AT, outer_angle=35.0, inner_angle=20.0,
                                               falloff=(0.5, 0.3, 0.2), range=3.0),
    "directional": pm.DirectionalLight(direction=(0.2, -0.5, 0.85), color=LIGHT_COLOR, intensity=2.0),
}
MODELS = ("lambert", "phong", "blinn-phong")
REFLECTIONS = ("classic", "normalized")

PERSPECTIVE = pm.Camera(position=(0.0, 2.0, 4.0), look_at=(0.0, 0.0, 0.3), fov=50.0)
ORTHOGRAPHIC = pm.Camera(position=(0.0, 3.0, 4.0), look_at=(0.0, 0.0, 0.3), projection="orthographic", height=4.0)


def plane_scene(light, model, reflection, camera=PERSPECTIVE, lights=None, size=6.0, ambient=AMBIENT, p=20.5):
    plane = pm.Object(shape="plane", params={"size": size}, material=material(model, p))
    scene = pm.Scene(camera=camera, lights=[light] if lights is None else lights, ambient=ambient,
                     objects=[plane], render=pm.RenderSettings(width=W, height=H, reflection=reflection))
    return scene, plane


def reference_of(scene, plane, **kw):
    return R.centre(R.render_reference(scene, [R.object_mesh(plane, scene)], **kw))


def spot_skip(light, ref):
    """A hard cone edge is discontinuous: skip pixels whose hit point lies within 1e-6 rad of it
    (the hit point is exact to ~1e-12 m, so 1e-6 rad is a generous margin, a handful of pixels at
    most, and nothing else is loosened)."""
    if isinstance(light, pm.SpotLight) and light.inner_angle == light.outer_angle:
        d = np.full(ref["hit"].shape, np.inf)
        d[ref["hit"]] = R.spot_edge_distance(light, ref["X"][ref["hit"]])
        return d < 1e-6
    return np.zeros(ref["hit"].shape, dtype=bool)


def test_render_stays_callable():
    """``photometria.render`` is a function, also after a first render: the first call imports
    the renderer's submodule, which must not replace the package attribute (it once did, when the
    submodule was itself called ``photometria.render``: a second ``pm.render(scene)`` raised
    TypeError: 'module' object is not callable)."""
    scene, _ = plane_scene(LIGHTS["directional"], "lambert", "classic")
    first = pm.render(scene)
    assert callable(pm.render), f"photometria.render is {pm.render!r} after one render"
    np.testing.assert_array_equal(pm.render(scene).rgb, first.rgb)


def lobe_skip(light, ref, model, p, camera):
    """p = 0 makes max(0, v·r)^0 a step at v·r = 0 (docs/models/lambert.md: 0 where v·r ≤ 0): skip pixels within
    1e-6 of the step, as for a hard spot edge (the hit point is exact to ~1e-12). Blinn-Phong's
    n·h is > 0 wherever n·l > 0 and n·v > 0, so it has no step on a lit plane."""
    skip = np.zeros(ref["hit"].shape, dtype=bool)
    if p == 0 and model == "phong":
        X = ref["X"][ref["hit"]]
        l, _, _ = R.light_arrival(light, X)
        n = np.array([0.0, 1.0, 0.0])
        r = 2.0 * (l @ n)[:, None] * n - l
        skip[ref["hit"]] = np.abs(R.dot(R.view_vectors(camera, X), r)) < 1e-6
    return skip


# p: a sharp highlight (20.5, non-integer to catch an integer power), a broad one (2.5, where
# Blinn-Phong's 2^(−p/2) term in the normalization weighs ~10%), and p = 0 (a step lobe).
MODEL_P = [("lambert", 20.5)] + [(m, p) for m in ("phong", "blinn-phong") for p in (20.5, 2.5, 0.0)]


@pytest.mark.parametrize("reflection", REFLECTIONS)
@pytest.mark.parametrize("model,p", MODEL_P)
@pytest.mark.parametrize("light_name", list(LIGHTS))
def test_plane_every_pixel_perspective(light_name, model, p, reflection):
    light = LIGHTS[light_name]
    scene, plane = plane_scene(light, model, reflection, p=p)
    image = render(scene)
    ref = reference_of(scene, plane, reflection=reflection)
    mask = R.assert_matches(image, ref, skip=spot_skip(light, ref) | lobe_skip(light, ref, model, p, PERSPECTIVE))
    # The comparison has teeth: most pixels are compared, the plane is lit, and with a specular
    # model the highlight is well above zero in many pixels.
    assert mask.sum() > 0.6 * W * H
    assert (ref["diffuse"][mask].max(axis=-1) > 0).sum() > 0.1 * W * H
    if model != "lambert":
        spec = ref["specular"][mask].max(axis=-1)
        assert spec.max() > 0.1 * ref["diffuse"][mask].max()
        assert (spec > 0.1 * spec.max()).sum() >= 100


@pytest.mark.parametrize("reflection", REFLECTIONS)
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("light_name", ["point-inverse-square", "spot-soft-exponent", "spot-hard", "directional"])
def test_plane_every_pixel_orthographic(light_name, model, reflection):
    """Orthographic camera: v is the constant −forward (docs/conventions.md), not the direction to the eye."""
    light = LIGHTS[light_name]
    scene, plane = plane_scene(light, model, reflection, camera=ORTHOGRAPHIC)
    image = render(scene)
    ref = reference_of(scene, plane, reflection=reflection)
    mask = R.assert_matches(image, ref, skip=spot_skip(light, ref))
    assert mask.sum() > 0.6 * W * H
    if model != "lambert":
        spec = ref["specular"][mask].max(axis=-1)
        assert (spec > 0.1 * spec.max()).sum() >= 50
        # With v taken toward the eye point instead, the specular term would differ a lot here.
        X = ref["X"][mask]
        v_eye = R.unit(np.asarray(ORTHOGRAPHIC.position) - X)
        wrong = R.shade(X, np.tile([0.0, 1.0, 0.0], (X.shape[0], 1)), v_eye, plane.material, [light],
                        AMBIENT.radiance, reflection)
        assert np.abs(wrong["specular"] - ref["specular"][mask]).max() > 0.1 * spec.max()


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
@pytest.mark.parametrize("light_name", ["point-polynomial-range", "spot-soft-exponent", "directional"])
def test_plane_reaching_behind_the_camera(light_name, model):
    """A 20 m plane that extends behind the eye: its triangles are clipped at the near plane, and
    the pieces' barycentrics must map back to the original triangle (every pixel still hits the
    exact point of its ray)."""
    light = LIGHTS[light_name]
    scene, plane = plane_scene(light, model, "classic", size=20.0)
    image = render(scene)
    ref = reference_of(scene, plane)
    f, _, _ = R.camera_basis(PERSPECTIVE)
    corners = R.object_mesh(plane, scene).P
    assert ((corners - np.asarray(PERSPECTIVE.position)) @ f < 0).any()       # really crosses the eye plane
    mask = R.assert_matches(image, ref, skip=spot_skip(light, ref))
    assert mask.sum() > 0.8 * W * H


def test_scenes_exercise_the_formulas():
    """The light set is not vacuous: the range window is partly 0, partly in (0, 1); a spot's cone
    leaves dark and lit pixels; the soft edge has pixels strictly between 0 and 1. (The reference
    reads the lights' resolved angles, so the docs' default inner = outer is checked here.)"""
    assert LIGHTS["spot-hard"].inner_angle == LIGHTS["spot-hard"].outer_angle == 30.0
    scene, plane = plane_scene(LIGHTS["point-inverse-square"], "lambert", "classic")
    ref = reference_of(scene, plane)
    X = ref["X"][ref["hit"]]
    for name in ("point-inverse-square-range", "point-none-range", "point-polynomial-range", "spot-soft-polynomial-range"):
        light = LIGHTS[name]
        d = np.linalg.norm(np.asarray(light.position) - X, axis=1)
        w = np.clip(1 - (d / light.range) ** 4, 0, 1)
        assert (w == 0).sum() > 50 and ((w > 0.05) & (w < 0.95)).sum() > 300, name
    for name in ("spot-hard", "spot-soft", "spot-soft-exponent"):
        light = LIGHTS[name]
        s = R.spot_factor(light, R.unit(np.asarray(light.position) - X))
        assert (s == 0).sum() > 300 and (s > 0).sum() > 300, name
        if light.inner_angle < light.outer_angle:
            assert ((s > 0.05) & (s < 0.95)).sum() > 100, name


@pytest.mark.parametrize("light_name", ["point-inverse-square", "spot-soft", "directional"])
def test_classic_and_normalized_lambert_identical(light_name):
    """docs/models/lambert.md: the 1/π makes classic and normalized Lambert images identical. Tolerance: 1e-6
    relative, float32 rounding of the same product taken in another order."""
    a = render(plane_scene(LIGHTS[light_name], "lambert", "classic")[0])
    b = render(plane_scene(LIGHTS[light_name], "lambert", "normalized")[0])
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-6, atol=0)
    assert a.rgb.max() > 0


# ----------------------------------------------------------------------------------------------
# Lambert's three laws, on the illuminance AOV (docs/lights/point.md, docs/cli.md)


@pytest.mark.parametrize("light_name", ["point-inverse-square", "spot-soft-exponent", "directional"])
def test_first_law_two_identical_lights_give_exactly_twice(light_name):
    """Lights add. x + x = 2x exactly in floating point, and float32(2x) = 2·float32(x) for every
    normal float32, so the illuminance, diffuse and specular AOVs (and the image without ambient)
    are exactly 2×. Only subnormal float32 values (< 1.2e-38, a specular lobe's far tail) round
    on a coarser absolute grid: there the difference may be one subnormal step (1.4e-45)."""
    light = LIGHTS[light_name]
    one = render(plane_scene(light, "phong", "classic", ambient=None)[0])
    two = render(plane_scene(None, "phong", "classic", lights=[light, light], ambient=None)[0])
    tiny = np.finfo(np.float32).tiny
    step = np.finfo(np.float32).smallest_subnormal
    for name, a, b in [(k, one.aovs[k], two.aovs[k]) for k in ("illuminance", "diffuse", "specular")] + [("rgb", one.rgb, two.rgb)]:
        normal = np.abs(2 * a.astype(np.float64)) >= tiny
        np.testing.assert_array_equal(b[normal], 2 * a[normal], err_msg=name)
        assert np.all(np.abs(b[~normal].astype(np.float64) - 2 * a[~normal].astype(np.float64)) <= step), name
    assert one.aovs["illuminance"].max() > 0 and one.aovs["specular"].max() > 0


def test_second_law_double_distance_gives_a_quarter():
    """Inverse-square point light at the eye, looking down on a plane 1 m and then 2 m below: each
    pixel's ray meets the plane at the same angle, at twice the distance, so E·cos is exactly ¼.
    Tolerance 1e-6 relative: float32 rounding of the two images (the geometry differs only by the
    float64 rounding of the hit points)."""
    eye = (0.3, 1.0, -0.2)
    cam = pm.Camera(position=eye, look_at=(0.5, 0.0, -0.1), up=(0.0, 0.0, -1.0), fov=70.0)
    light = pm.PointLight(position=eye, color=LIGHT_COLOR, intensity=3.0)

    def illum(drop):
        plane = pm.Object(shape="plane", params={"size": 20}, translate=(0.0, -drop, 0.0), material=material("lambert"))
        scene = pm.Scene(camera=cam, lights=[light], objects=[plane], render=pm.RenderSettings(width=48, height=36))
        return render(scene).aovs["illuminance"]

    near, far = illum(0.0), illum(1.0)
    assert np.all(near > 0)
    np.testing.assert_allclose(far, 0.25 * near, rtol=1e-6, atol=0)
    # And the value itself: at the pixel nearest the foot of the light, E·cos ≈ I/h² (h = 1 m)
    # up to the cos³ of that pixel's small off-axis angle.
    assert near.max() <= 3.0 * 1.0 + 1e-5 and near.max() > 3.0 * 0.9


@pytest.mark.parametrize("how", ["tilt-surface", "tilt-light"])
def test_third_law_sixty_degrees_gives_half(how):
    """Directional light: a surface tilted 60° from the light direction receives E·cos 60° = E/2.
    Tolerance 1e-6 relative: cos(60°) in float64 and a rotated normal, then float32 storage."""
    cam = pm.Camera(position=(0.0, 3.0, 4.0), look_at=(0.0, 0.0, 0.0))
    straight = pm.DirectionalLight(direction=(0.0, -1.0, 0.0), color=LIGHT_COLOR, intensity=2.0)
    c, s = math.cos(math.radians(60)), math.sin(math.radians(60))

    def illum(rotate, light):
        plane = pm.Object(shape="plane", params={"size": 3}, rotate=rotate, material=material("lambert"))
        scene = pm.Scene(camera=cam, lights=[light], objects=[plane], render=pm.RenderSettings(width=40, height=30))
        return render(scene).aovs["illuminance"]

    flat = illum((0.0, 0.0, 0.0), straight)
    if how == "tilt-surface":
        tilted = illum((60.0, 0.0, 0.0), straight)     # normal (0, cos 60°, sin 60°)
    else:
        tilted = illum((0.0, 0.0, 0.0), pm.DirectionalLight(direction=(0.0, -c, -s), color=LIGHT_COLOR, intensity=2.0))
    hit_flat = flat.max(axis=-1) > 0
    hit_tilt = tilted.max(axis=-1) > 0
    assert hit_flat.sum() > 200 and hit_tilt.sum() > 200
    np.testing.assert_allclose(flat[hit_flat], np.broadcast_to(np.asarray(LIGHT_COLOR) * 2.0, flat[hit_flat].shape), rtol=1e-6)
    np.testing.assert_allclose(tilted[hit_tilt], np.broadcast_to(np.asarray(LIGHT_COLOR) * 1.0, tilted[hit_tilt].shape),
                               rtol=1e-6)


# ----------------------------------------------------------------------------------------------
# The AOVs' contract (docs/cli.md)


def busy_scene(samples=1):
    """Several materials, shapes, lights and background pixels."""
    objects = [
        pm.Object(shape="plane", params={"size": 5}, material=material("blinn-phong")),
        pm.Object(shape="sphere", params={"radius": 0.6, "segments": 24}, translate=(-0.5, 0.6, 0.0),
                  material=pm.Material(model="phong", kd=(0.1, 0.7, 0.2), ka=(0.05, 0.1, 0.3), ks=0.5, p=12)),
        pm.Object(shape="cube", params={"size": 0.7}, translate=(0.9, 0.35, 0.4), rotate=(0, 30, 0),
                  material=pm.Material(model="lambert", kd=(0.9, 0.2, 0.1))),
    ]
    lights = [LIGHTS["point-inverse-square"], LIGHTS["spot-soft"], LIGHTS["directional"]]
    return pm.Scene(camera=pm.Camera(position=(0.0, 2.5, 4.0), look_at=(0.0, 0.3, 0.0), fov=55), lights=lights,
                    ambient=AMBIENT, objects=objects,
                    render=pm.RenderSettings(width=W, height=H, samples=samples)), objects


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_aov_terms_sum_to_the_image(samples, shading):
    """ambient + diffuse + specular = rgb on a black background. Tolerance: each AOV and the image
    are float32 roundings (½ ulp each) of float64 sums, plus two float32 additions: at most
    3 ulp of the sum of the terms' magnitudes; 4·eps32 of it is used."""
    scene, _ = busy_scene(samples)
    image = render(scene, shading=shading)
    a, d, s = (image.aovs[k].astype(np.float64) for k in ("ambient", "diffuse", "specular"))
    total = a + d + s
    bound = 4 * np.finfo(np.float32).eps * (np.abs(a) + np.abs(d) + np.abs(s))
    assert np.all(np.abs(total - image.rgb) <= bound)
    # Not vacuous: every term is present in many pixels (flat shading lights each triangle at its
    # centroid only, so a plane triangle whose centroid is in shadow has no diffuse at all).
    assert (d.max(axis=-1) > 0).sum() > 200 and (s.max(axis=-1) > 1e-3).sum() > 50 and (a.max(axis=-1) > 0).sum() > 1000


def test_albedo_depth_normal_aovs():
    """albedo = kd of the surface hit (exactly, as float32); depth = distance along the camera ray
    to the hit point (1e-6 relative: float32 storage of a float64 distance), +inf where nothing
    is hit; the normal AOV is unit length (1e-6: float32 components) and, for Phong shading of the
    sphere's analytic vertex normals, the interpolated normal (checked in test_shading_modes)."""
    scene, objects = busy_scene(1)
    image = render(scene)
    meshes = [R.object_mesh(objects[0], scene),
              R.object_mesh(objects[1], scene, normals=lambda P: P - np.asarray(objects[1].translate)),
              R.object_mesh(objects[2], scene, normals="face")]
    ref = R.centre(R.render_reference(scene, meshes))
    hit = ref["hit"] & ~(ref["edge"] < R.EDGE_EPS)
    depth = image.aovs["depth"]
    assert depth.dtype == np.float32 and depth.shape == (H, W)
    np.testing.assert_allclose(depth[hit], ref["depth"][hit], rtol=1e-6)
    miss = ~ref["hit"] & ~(ref["edge"] < R.EDGE_EPS)
    assert miss.sum() > 50 and np.all(np.isposinf(depth[miss]))
    # Albedo: each object's kd, which differs per object, so a wrong triangle→material map shows.
    np.testing.assert_array_equal(image.aovs["albedo"][hit], ref["albedo"][hit].astype(np.float32))
    assert np.all(image.aovs["albedo"][miss] == 0)
    n = np.linalg.norm(image.aovs["normal"][np.isfinite(depth)].astype(np.float64), axis=-1)
    np.testing.assert_allclose(n, 1.0, atol=1e-6)
    for name in ("ambient", "diffuse", "specular", "illuminance", "normal", "albedo"):
        assert image.aovs[name].shape == (H, W, 3) and image.aovs[name].dtype == np.float32, name
    assert image.rgb.shape == (H, W, 3) and image.rgb.dtype == np.float32


def test_closed_pieces_and_their_smallest_vertices():
    """raster/topology.py: pieces through shared vertices; closed = watertight, consistently
    wound, outward (positive volume). Three tetrahedra (outward, inward, one face missing) and
    a lone triangle."""
    from photometria.raster.topology import closed_components, smallest_connected

    np.testing.assert_array_equal(smallest_connected(6, np.array([4, 1, 5]), np.array([2, 4, 3])),
                                  [0, 1, 1, 3, 1, 3])
    tet_p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    tet_f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    P = np.concatenate([tet_p, tet_p + 3.0, tet_p + 6.0, tet_p[:3] + 9.0])
    F = np.concatenate([tet_f, tet_f[:, ::-1] + 4, tet_f[:3] + 8, [[12, 13, 14]]]).astype(np.int32)
    tri_comp, vert_comp, closed = closed_components(P, F)
    np.testing.assert_array_equal(tri_comp, [0] * 4 + [1] * 4 + [2] * 3 + [3])
    np.testing.assert_array_equal(vert_comp, [0] * 4 + [1] * 4 + [2] * 4 + [3] * 3)
    np.testing.assert_array_equal(closed, [True, False, False, False])
