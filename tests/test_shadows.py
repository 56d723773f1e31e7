"""Exact shadows toward point, spot and directional lights (docs/shading.md): a known occluder, no acne,
no light leaks, and ``shadows = false``, against the independent reference in ``reference.py``.

Where a pixel is "lit" the test demands it equal the render with shadows off *exactly*: both
evaluate the same formula with visibility 1, so any difference is a shadow ray that wrongly hit
something (acne). Where it is in shadow it must hold the ambient term alone, exactly.

Pixels whose shadow ray passes within 1e-3 (barycentric) of an occluder's edge are skipped: the
renderer traces float32 rays (Embree) from a point offset 1e-5 of the scene's size off the
surface, which moves the ray by ~1e-4 m, ~1e-4 of the 0.8 m occluder; 1e-3 leaves a 10× margin
and skips only the pixels on a shadow's outline.
"""

import numpy as np
import pytest

import photometria as pm
from photometria import render

import reference as R

W, H = 64, 48
AMBIENT = pm.AmbientLight(color=(0.1, 0.2, 0.15), intensity=0.5)
SHADOW_EDGE = 1e-3
CAMERA = pm.Camera(position=(0.0, 2.5, 4.0), look_at=(0.0, 0.0, 0.0), fov=50.0)


def material(model="phong", p=20.0):
    return pm.Material(model=model, kd=(0.6, 0.5, 0.3), ka=(0.2, 0.3, 0.4), ks=(0.4, 0.35, 0.3), p=p)


def assert_shadow_contract(image, unshadowed, ref, skip, min_shadowed=30, min_lit=300):
    """Shadowed pixels (the reference's visibility 0 for every light that would light them
    otherwise): ambient only, exactly.
    Lit pixels (visibility 1 for every light): identical to the render with shadows off."""
    hit = ref["hit"] & np.isfinite(image.aovs["depth"]) & ~skip & ~(ref["edge"] < R.EDGE_EPS)
    shadowed = hit & np.all(ref["vis"] == 0, axis=-1) & ref["reachable"]
    lit = hit & np.all(ref["vis"] == 1, axis=-1)
    assert shadowed.sum() >= min_shadowed and lit.sum() >= min_lit, (shadowed.sum(), lit.sum())
    for name in ("diffuse", "specular", "illuminance"):
        assert np.all(image.aovs[name][shadowed] == 0), name
    np.testing.assert_array_equal(image.rgb[shadowed], image.aovs["ambient"][shadowed])
    assert np.all(unshadowed.aovs["illuminance"][shadowed].max(axis=-1) > 0)   # the light does reach there
    np.testing.assert_array_equal(image.rgb[lit], unshadowed.rgb[lit])
    for name in ("diffuse", "specular", "illuminance"):
        np.testing.assert_array_equal(image.aovs[name][lit], unshadowed.aovs[name][lit], err_msg=name)


def reference_with_vis(scene, meshes, shadows=True):
    """The reference image, plus ``vis`` (H, W, L): the visibility of each light at each pixel's
    shading point (Phong shading: the pixel's hit point), and ``reachable`` (H, W): some light
    would deliver illuminance there without shadows."""
    ref = R.centre(R.render_reference(scene, meshes, shadows=shadows))
    P, F, _, _ = R.merge(meshes)
    scale = float(np.linalg.norm(np.ptp(P, axis=0)))
    vis = np.ones(ref["hit"].shape + (len(scene.lights),))
    if shadows:
        v, _ = R.shadow_visibility(ref["X"][ref["hit"]], list(scene.lights), P, F, own_tri=ref["tri"][ref["hit"]], scale=scale)
        vis[ref["hit"]] = v
    ref["vis"] = vis
    free = R.centre(R.render_reference(scene, meshes, shadows=False))
    ref["reachable"] = free["illuminance"].max(axis=-1) > 0
    return ref


# ----------------------------------------------------------------------------------------------
# A small square above a plane

SQUARE_C = np.array([0.2, 0.6, 0.1])
SQUARE_P = SQUARE_C + np.array([[-0.4, 0.0, -0.4], [0.4, 0.0, -0.4], [0.4, 0.0, 0.4], [-0.4, 0.0, 0.4]])
SQUARE_F = [[0, 3, 2], [0, 2, 1]]          # counter-clockwise seen from +Y
OCCLUDER_LIGHTS = {
    "point": pm.PointLight(position=(0.5, 2.0, 0.3), color=(1.0, 0.8, 0.6), intensity=4.0),
    "spot-hard": pm.SpotLight(position=(0.5, 2.0, 0.3), direction=(-0.1, -1.0, 0.0), color=(1.0, 0.8, 0.6),
                              intensity=4.0, outer_angle=55.0),
    "spot-soft": pm.SpotLight(position=(0.5, 2.0, 0.3), direction=(-0.1, -1.0, 0.0), color=(1.0, 0.8, 0.6),
                              intensity=4.0, outer_angle=60.0, inner_angle=30.0, exponent=2.0),
    "directional": pm.DirectionalLight(direction=(0.3, -1.0, 0.2), color=(1.0, 0.8, 0.6), intensity=2.0),
}


def occluder_scene(light, shadows=True):
    plane = pm.Object(shape="plane", params={"size": 6}, material=material())
    square = pm.Object(vertices=SQUARE_P, faces=SQUARE_F, vertex_normals=np.tile([0.0, 1.0, 0.0], (4, 1)),
                       material=pm.Material(model="blinn-phong", kd=(0.2, 0.6, 0.7), ks=0.3, p=10))
    scene = pm.Scene(camera=CAMERA, lights=[light], ambient=AMBIENT, objects=[plane, square],
                     render=pm.RenderSettings(width=W, height=H, shadows=shadows))
    return scene, [R.object_mesh(plane, scene), R.object_mesh(square, scene)]


def spot_skip(light, ref):
    """1e-6 rad around a hard cone edge (see test_raster_formulas.spot_skip)."""
    skip = np.zeros(ref["hit"].shape, dtype=bool)
    if isinstance(light, pm.SpotLight) and light.inner_angle == light.outer_angle:
        d = np.full(ref["hit"].shape, np.inf)
        d[ref["hit"]] = R.spot_edge_distance(light, ref["X"][ref["hit"]])
        skip = d < 1e-6
    return skip


@pytest.mark.parametrize("light_name", list(OCCLUDER_LIGHTS))
def test_occluder_casts_its_exact_shadow(light_name):
    light = OCCLUDER_LIGHTS[light_name]
    scene, meshes = occluder_scene(light)
    image = render(scene)
    unshadowed = render(scene, shadows=False)
    ref = reference_with_vis(scene, meshes)
    skip = (ref["shadow_edge"].min(axis=-1) < SHADOW_EDGE) | spot_skip(light, ref)
    R.assert_matches(image, ref, skip=skip)
    assert_shadow_contract(image, unshadowed, ref, skip)


@pytest.mark.parametrize("light_name", list(OCCLUDER_LIGHTS))
def test_shadows_off_lights_everything(light_name):
    """shadows = false: the image is the unshadowed formula everywhere, the occluder's shadow
    included."""
    light = OCCLUDER_LIGHTS[light_name]
    scene, meshes = occluder_scene(light, shadows=False)
    image = render(scene)
    ref = R.centre(R.render_reference(scene, meshes, shadows=False))
    R.assert_matches(image, ref, skip=spot_skip(light, ref))
    shadowed = reference_with_vis(occluder_scene(light)[0], meshes)["vis"][..., 0] == 0
    assert shadowed.sum() > 30 and np.all(image.aovs["illuminance"][shadowed & ref["hit"]].max(axis=-1) > 0)


# ----------------------------------------------------------------------------------------------
# No shadow acne on an unoccluded plane, grazing light included

ACNE_LIGHTS = {
    "point-overhead": pm.PointLight(position=(0.3, 2.0, 0.2), intensity=4.0),
    "point-grazing": pm.PointLight(position=(4.0, 0.03, 0.5), intensity=400.0),        # ~0.5° at 3 m
    "spot-grazing": pm.SpotLight(position=(-4.0, 0.05, 0.0), direction=(1.0, -0.01, 0.0), intensity=400.0,
                                 outer_angle=60.0, inner_angle=40.0),
    "directional-overhead": pm.DirectionalLight(direction=(0.2, -1.0, 0.1), intensity=2.0),
    "directional-grazing": pm.DirectionalLight(direction=(1.0, -0.01, 0.3), intensity=50.0),  # 0.55°
    "directional-very-grazing": pm.DirectionalLight(direction=(-0.7, -1e-3, -1.0), intensity=500.0),  # 0.05°
}
FAR = np.array([50.0, 10.0, -30.0])


def moved(light, offset):
    kw = {f: getattr(light, f) for f in light.__dataclass_fields__}
    if "position" in kw:
        kw["position"] = tuple(np.asarray(kw["position"]) + offset)
    return type(light)(**kw)


@pytest.mark.parametrize("where", ["origin", "far"])
@pytest.mark.parametrize("segments", [1, 8])
@pytest.mark.parametrize("light_name", list(ACNE_LIGHTS))
def test_no_acne_on_an_unoccluded_plane(light_name, segments, where):
    """Nothing occludes the plane, so shadows on must equal shadows off exactly, however grazing
    the light, however many coplanar triangles, and far from the origin (float32 rays there
    carry ~4e-6 m of rounding)."""
    offset = FAR if where == "far" else np.zeros(3)
    camera = pm.Camera(position=tuple(np.asarray(CAMERA.position) + offset), look_at=tuple(offset), fov=50.0)
    plane = pm.Object(shape="plane", params={"size": 6, "segments": segments}, translate=tuple(offset), material=material())
    scene = pm.Scene(camera=camera, lights=[moved(ACNE_LIGHTS[light_name], offset)], ambient=AMBIENT,
                     objects=[plane], render=pm.RenderSettings(width=W, height=H))
    on = render(scene)
    off = render(scene, shadows=False)
    hit = np.isfinite(on.aovs["depth"])
    assert hit.mean() > 0.5 and (off.aovs["illuminance"][hit].max(axis=-1) > 0).mean() > 0.9
    np.testing.assert_array_equal(on.rgb, off.rgb)
    for name in ("diffuse", "specular", "illuminance"):
        np.testing.assert_array_equal(on.aovs[name], off.aovs[name], err_msg=name)


# ----------------------------------------------------------------------------------------------
# A sphere resting on a plane

SPHERE_LIGHTS = {
    "point": pm.PointLight(position=(1.2, 2.5, 0.8), color=(1.0, 0.8, 0.6), intensity=6.0),
    "spot": pm.SpotLight(position=(1.2, 2.5, 0.8), direction=(-1.2, -2.5, -0.8), color=(1.0, 0.8, 0.6), intensity=6.0,
                         outer_angle=40.0, inner_angle=25.0),
    "directional": pm.DirectionalLight(direction=(-0.4, -1.0, -0.3), color=(1.0, 0.8, 0.6), intensity=2.0),
    "directional-low": pm.DirectionalLight(direction=(1.0, -0.25, 0.2), color=(1.0, 0.8, 0.6), intensity=2.0),
}


@pytest.mark.parametrize("light_name", list(SPHERE_LIGHTS))
def test_sphere_on_plane_no_acne_off_the_contact(light_name):
    """Plane and sphere: every pixel as the reference says (shadowed where the mesh blocks the
    light, lit elsewhere), and every lit pixel identical to the render without shadows — on the
    plane right up to the contact region (points within 2 cm of the contact point are skipped)
    and on the sphere wherever its triangle faces the light (|n_g·l| > 1e-3: at the terminator
    the interpolated normal may face the light while the triangle does not, and the answer flips
    with rounding)."""
    light = SPHERE_LIGHTS[light_name]
    plane = pm.Object(shape="plane", params={"size": 6}, material=material())
    sphere = pm.Object(shape="sphere", params={"radius": 0.5, "segments": 24}, translate=(0.0, 0.5, 0.0),
                       material=pm.Material(model="blinn-phong", kd=(0.7, 0.3, 0.2), ks=0.3, p=30))
    camera = pm.Camera(position=(0.0, 2.0, 4.0), look_at=(0.0, 0.3, 0.0), fov=45.0)
    scene = pm.Scene(camera=camera, lights=[light], ambient=AMBIENT, objects=[plane, sphere],
                     render=pm.RenderSettings(width=W, height=H))
    meshes = [R.object_mesh(plane, scene), R.object_mesh(sphere, scene, normals=lambda P: P - [0.0, 0.5, 0.0])]
    image = render(scene)
    unshadowed = render(scene, shadows=False)
    ref = reference_with_vis(scene, meshes)

    P, F, _, _ = R.merge(meshes)
    NG = R.face_normals(P, F)
    hit = ref["hit"]
    near_contact = hit & (np.linalg.norm(ref["X"], axis=-1) < 0.02)
    terminator = np.zeros_like(hit)
    l, _, _ = R.light_arrival(light, ref["X"][hit])
    terminator[hit] = np.abs(R.dot(NG[ref["tri"][hit]], l)) < 1e-3
    skip = near_contact | terminator | (ref["shadow_edge"].min(axis=-1) < SHADOW_EDGE)
    R.assert_matches(image, ref, skip=skip)
    assert_shadow_contract(image, unshadowed, ref, skip, min_shadowed=20)
    on_sphere = hit & ~skip & (ref["tri"] >= 2) & np.all(ref["vis"] == 1, axis=-1)
    assert on_sphere.sum() > 50                       # the lit sphere pixels were compared too


# ----------------------------------------------------------------------------------------------
# A closed box with the light outside: no leak

BOX_LIGHTS = {
    "point-above": pm.PointLight(position=(0.2, 2.6, 0.1), intensity=5.0),
    "point-just-outside-a-wall": pm.PointLight(position=(1.001, 1.0, 0.2), intensity=5.0),
    "point-outside-at-floor-level": pm.PointLight(position=(1.5, 0.002, 0.3), intensity=5.0),
    "spot-outside": pm.SpotLight(position=(-2.0, 1.0, 0.0), direction=(1.0, -0.3, 0.0), intensity=5.0, outer_angle=60.0),
    "directional-above": pm.DirectionalLight(direction=(0.1, -1.0, 0.05), intensity=2.0),
    "directional-grazing": pm.DirectionalLight(direction=(-1.0, -0.02, 0.1), intensity=2.0),
}


@pytest.mark.parametrize("light_name", list(BOX_LIGHTS))
def test_no_light_leaks_into_a_closed_box(light_name):
    """A camera inside a closed cube, the light outside: the inside (floor and walls, seen from
    within and so shaded with their flipped normals) gets the ambient term only, exactly. With
    shadows off the same light does reach much of the inside (so the test is not vacuous)."""
    box = pm.Object(shape="cube", params={"size": 2.0}, translate=(0.0, 1.0, 0.0), material=material())
    camera = pm.Camera(position=(0.3, 1.4, 0.6), look_at=(-0.2, 0.0, -0.4), fov=75.0)
    scene = pm.Scene(camera=camera, lights=[BOX_LIGHTS[light_name]], ambient=AMBIENT, objects=[box],
                     render=pm.RenderSettings(width=W, height=H))
    image = render(scene)
    assert np.all(np.isfinite(image.aovs["depth"]))
    for name in ("diffuse", "specular", "illuminance"):
        assert np.all(image.aovs[name] == 0), f"{name}: {int((image.aovs[name].max(axis=-1) > 0).sum())} pixels lit"
    np.testing.assert_array_equal(image.rgb, image.aovs["ambient"])
    off = render(scene, shadows=False)
    assert (off.aovs["illuminance"].max(axis=-1) > 0).mean() > 0.2


# ----------------------------------------------------------------------------------------------
# Rays not traced because they are provably clear (raster/shadows.py tile_clear)

def test_the_pieces_and_their_kinds():
    """Connected pieces, each flat, convex (as its faces are wound) or neither, with its box."""
    from photometria.geometry.build import build_object
    from photometria.trace.occluders import PIECE_CONVEX_IN, PIECE_CONVEX_OUT, PIECE_FLAT, PIECE_OTHER, occluders
    scene = pm.Scene(objects=[pm.Object(shape="plane", params={"size": 4, "segments": 3}),
                              pm.Object(shape="sphere", params={"radius": 0.5, "segments": 24}, translate=(3, 1, 0)),
                              pm.Object(shape="torus", translate=(-3, 1, 0))])
    meshes = [build_object(o, scene)[0] for o in scene.objects]
    P = np.concatenate([m.positions for m in meshes]).astype(np.float32)
    offsets = np.cumsum([0] + [m.positions.shape[0] for m in meshes])
    F = np.concatenate([m.faces + o for m, o in zip(meshes, offsets)])
    occ = occluders(P, F)
    kinds = [int(occ.kind[occ.piece[o]]) for o in np.cumsum([0] + [m.faces.shape[0] for m in meshes])[:-1]]
    assert kinds == [PIECE_FLAT, PIECE_CONVEX_OUT, PIECE_OTHER]
    assert len(occ.kind) == 3
    sphere = occ.piece[meshes[0].faces.shape[0]]
    np.testing.assert_allclose(occ.box[:, sphere], [2.5, 0.5, -0.5, 3.5, 1.5, 0.5], atol=1e-6)
    # Wound the other way, the sphere is convex inward; a dent makes it neither.
    inward = occluders(P, F[:, ::-1])
    assert inward.kind[sphere] == PIECE_CONVEX_IN and inward.kind[occ.piece[0]] == PIECE_FLAT
    dented = P.copy()
    s0, s1 = offsets[1], offsets[2]
    centre = np.array([3, 1, 0], dtype=np.float32)
    k = s0 + (s1 - s0) // 2
    dented[k] = centre + 0.8 * (dented[k] - centre)
    assert occluders(dented, F).kind[sphere] == PIECE_OTHER


def _traced_both_ways(scene, views=3):
    """vis of every frame of an orbit, with the tile proof and with a proof that clears nothing
    (one piece of kind "neither" whose box holds the whole scene)."""
    import photometria.raster.shadows as sh
    from photometria.trace.occluders import Occluders
    from photometria.viewer.orbit import orbit
    real = sh.trace_phong_shadows
    pairs = []

    def both(*a):
        *head, occ, vis = a
        real(*a)
        big = np.array([[-1e30], [-1e30], [-1e30], [1e30], [1e30], [1e30]])
        never = Occluders(np.zeros_like(occ.piece), occ.normal, np.zeros(1, dtype=np.int64), big, occ.tol, occ.reach)
        other = np.full_like(vis, 7)
        real(*head, never, other)
        j0, j1 = a[0], a[1]
        pairs.append((vis[:, j0:j1].copy(), other[:, j0:j1].copy()))

    r = pm.Renderer(scene)
    sh.trace_phong_shadows = both
    try:
        for _ in range(views):
            r.render()
            r.set("camera.position", orbit(r.scene.camera, 70, 12))
    finally:
        sh.trace_phong_shadows = real
    return pairs


@pytest.mark.parametrize("light_name", list(SPHERE_LIGHTS))
def test_rays_proved_clear_are_the_ones_embree_finds_clear(light_name):
    """The tile proof only skips rays Embree answers "clear": every answer equals the one with
    every ray traced, bit for bit, on a sphere on a plane and on the demo (flat, convex and other
    pieces; point, spot and directional lights)."""
    from photometria.demo import demo_scene
    light = SPHERE_LIGHTS[light_name]
    plane = pm.Object(shape="plane", params={"size": 6}, material=material())
    sphere = pm.Object(shape="sphere", params={"radius": 0.5, "segments": 24}, translate=(0.0, 0.5, 0.0),
                       material=material())
    camera = pm.Camera(position=(0.0, 2.0, 4.0), look_at=(0.0, 0.3, 0.0), fov=45.0)
    scenes = [pm.Scene(camera=camera, lights=[light], ambient=AMBIENT, objects=[plane, sphere],
                       render=pm.RenderSettings(width=W, height=H))]
    if light_name == "point":
        scenes.append(demo_scene().with_values({"render.width": 160, "render.height": 120}))
    for scene in scenes:
        pairs = _traced_both_ways(scene)
        assert pairs
        for proved, traced in pairs:
            np.testing.assert_array_equal(proved, traced)
        assert any((traced == 0).any() for _, traced in pairs)  # there are shadows to get right
