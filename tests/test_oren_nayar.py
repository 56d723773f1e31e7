"""Oren-Nayar (docs/models/oren-nayar.md) in both renderers, against its formula.

* the coefficients A, B and the factor A + B·max(0, cos(φ_v − φ_l))·sin α·tan β of the kernels
  against ``reference.oren_nayar_factor``, written independently from the angles;
* every pixel of a plane under every punctual light (point, spot, directional; classic and
  normalized, which are the same BRDF), a sphere flat- and Gouraud-shaded, against ``reference``;
* σ = 0 is Lambert, bit for bit;
* the white furnace: a kd = 1 sphere in a uniform environment has, per pixel, the directional
  albedo ρ(θ_v) = ∫ f cos θ_l dω (integrated numerically here), within the path tracer's stated
  standard errors;
* the raster renderer (area light by A·Lambert's formula + B·quadrature) against the path
  tracer at max_depth 1;
* ``pick`` of a pixel equals the image.
"""

import math

import numpy as np
import pytest

import photometria as pm
from photometria import render
from photometria.shading.models import oren_nayar
from photometria.shading.models.dispatch import diffuse_factor
from photometria.shading.records import MODEL_OREN_NAYAR

import reference as R
from test_raster_formulas import LIGHTS, PERSPECTIVE, plane_scene, spot_skip
from test_shading_modes import sphere_mesh, sphere_scene

SIGMA = 20.0  # the default roughness, which the scenes borrowed from other tests leave as it is


def test_coefficients_by_hand():
    s2 = math.radians(30.0) ** 2          # 0.274156
    a, b = oren_nayar.coefficients(30.0)
    assert a == pytest.approx(1 - 0.5 * 0.2741557 / (0.2741557 + 0.33), rel=1e-6)
    assert b == pytest.approx(0.45 * 0.2741557 / (0.2741557 + 0.09), rel=1e-6)
    assert (a, b) == pytest.approx((1 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09)))
    assert oren_nayar.coefficients(0.0) == (1.0, 0.0)


def test_factor_against_the_angles():
    rng = np.random.default_rng(7)
    n = np.array([0.0, 0.0, 1.0])
    got, want = [], []
    for sigma in (5.0, 20.0, 60.0, 90.0):
        a, b = oren_nayar.coefficients(sigma)
        for _ in range(300):
            l = R.unit(rng.normal(size=3) * [1, 1, 0.3] + [0, 0, 0.6])
            v = R.unit(rng.normal(size=3) * [1, 1, 0.3] + [0, 0, 0.6])
            if l[2] <= 0 or v[2] <= 0:
                continue
            got.append(diffuse_factor(MODEL_OREN_NAYAR, *n, *l, *v, a, b))
            want.append(float(R.oren_nayar_factor(n[None], l[None], v[None], sigma)[0]))
    assert len(got) > 800
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    # Retro-reflection (l = v) is where the rough surface is brightest: B·sin θ·tan θ on top of A.
    a, b = oren_nayar.coefficients(40.0)
    th = math.radians(60.0)
    l = (math.sin(th), 0.0, math.cos(th))
    assert diffuse_factor(MODEL_OREN_NAYAR, *n, *l, *l, a, b) == pytest.approx(a + b * math.sin(th) * math.tan(th))
    # Opposite azimuths: max(0, cos φ) = 0, only A; l along n: no azimuth, only A.
    v = (-math.sin(th), 0.0, math.cos(th))
    assert diffuse_factor(MODEL_OREN_NAYAR, *n, *l, *v, a, b) == a
    assert diffuse_factor(MODEL_OREN_NAYAR, *n, 0.0, 0.0, 1.0, *v, a, b) == a


def _on_plane(light_name, reflection, roughness=SIGMA):
    scene, plane = plane_scene(LIGHTS[light_name], "oren-nayar", reflection)
    if roughness != SIGMA:
        scene = scene.with_values({"objects.0.material.roughness": roughness})
        plane = scene.objects[0]
    return scene, plane


@pytest.mark.parametrize("reflection", ["classic", "normalized"])
@pytest.mark.parametrize("light_name", list(LIGHTS))
def test_plane_every_pixel_under_every_punctual_light(light_name, reflection):
    scene, plane = _on_plane(light_name, reflection)
    image = render(scene)
    ref = R.centre(R.render_reference(scene, [R.object_mesh(plane, scene)], reflection=reflection))
    mask = R.assert_matches(image, ref, skip=spot_skip(LIGHTS[light_name], ref))
    assert mask.sum() > 0.6 * image.rgb.shape[0] * image.rgb.shape[1]
    lit = mask & (ref["diffuse"].max(axis=-1) > 0)
    assert lit.sum() > 0.1 * mask.size
    # Teeth: the model is not Lambert here (the B term changes many pixels by more than 1%).
    lam_scene = scene.with_values({"objects.0.material.model": "lambert"})
    lam = R.centre(R.render_reference(lam_scene, [R.object_mesh(lam_scene.objects[0], lam_scene)],
                                      reflection=reflection))
    rel = np.abs(ref["diffuse"] - lam["diffuse"]).max(axis=-1) / np.maximum(lam["diffuse"].max(axis=-1), 1e-30)
    assert (rel[lit] > 0.01).sum() > 0.1 * lit.sum()
    assert np.all(image.aovs["specular"][mask] == 0.0)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_sphere_in_each_shading_mode(shading):
    scene, obj = sphere_scene(shading, model="oren-nayar")
    image = render(scene)
    normals = "face" if shading == "flat" else "vertex"
    ref = R.centre(R.render_reference(scene, [sphere_mesh(obj, scene, normals)], shading=shading))
    skip = ref["edge"] < R.EDGE_EPS if shading == "flat" else None
    mask = R.assert_matches(image, ref, skip=skip)
    assert mask.sum() > 500


@pytest.mark.parametrize("renderer", ["raster", "path"])
def test_sigma_zero_is_lambert_exactly(renderer):
    scene, _ = _on_plane("spot-soft", "normalized", roughness=0.0)
    if renderer == "path":
        scene = scene.with_values({"render.renderer": "path", "render.spp": 4, "render.max_depth": 2})
    lam = scene.with_values({"objects.0.material.model": "lambert"})
    np.testing.assert_array_equal(render(scene).rgb, render(lam).rgb)


def directional_albedo(roughness, cos_v, n_theta=400, n_phi=400):
    """ρ(θ_v) = ∫ (1/π)·(A + B·max(0, cos φ)·sin α·tan β)·cos θ_l dω, kd = 1, by the midpoint rule
    in (cos θ_l, φ) (the kinks at φ = ±π/2 and θ_l = θ_v make a fine grid the honest choice)."""
    n = np.array([0.0, 0.0, 1.0])
    mu = (np.arange(n_theta) + 0.5) / n_theta
    phi = (np.arange(n_phi) + 0.5) / n_phi * 2 * math.pi - math.pi
    MU, PHI = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(1 - MU ** 2)
    l = np.stack([s * np.cos(PHI), s * np.sin(PHI), MU], axis=-1).reshape(-1, 3)
    v = np.array([math.sqrt(1 - cos_v ** 2), 0.0, cos_v])
    g = R.oren_nayar_factor(np.broadcast_to(n, l.shape), l, np.broadcast_to(v, l.shape), roughness)
    return float(np.sum(g * l[:, 2]) / math.pi * (1.0 / n_theta) * (2 * math.pi / n_phi))


def test_directional_albedo_integral_is_converged():
    # A = ρ at normal view (B's term vanishes there) and the grid halves agree.
    a, _ = oren_nayar.coefficients(40.0)
    assert directional_albedo(40.0, 1.0) == pytest.approx(a, rel=1e-4)
    assert directional_albedo(40.0, 0.3) == pytest.approx(directional_albedo(40.0, 0.3, 800, 800), rel=2e-3)


def test_white_furnace():
    """A kd = 1 Oren-Nayar sphere under a uniform environment (ca = 1 nit): each pixel sees ρ(θ_v).

    Orthographic view, so v is the same everywhere and θ_v is the angle of the pixel's normal
    from it; the sphere is convex, so nothing but the environment lights it (any max_depth).
    Pixels are binned by cos θ_v; each bin's mean is compared with the mean of ρ over its pixels,
    within 4 standard errors of the mean (from the renderer's per-pixel variance), plus the
    spread of ρ across a pixel (its normal varies over the pixel square).
    """
    sigma = 40.0
    W = 64
    scene = pm.Scene(
        camera=pm.Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0), projection="orthographic", height=2.2),
        ambient=pm.AmbientLight(intensity=1.0),
        objects=[pm.Object(shape="sphere", params={"radius": 1.0, "segments": 256},
                           material=pm.Material(model="oren-nayar", kd=1.0, roughness=sigma))],
        render=pm.RenderSettings(width=W, height=W, renderer="path", spp=64, max_depth=3, seed=11))
    img = render(scene)
    rgb = img.rgb[..., 0].astype(np.float64)
    var = img.aovs["variance"][..., 0].astype(np.float64)
    # The pixel centre's normal, from the geometry of the orthographic view (not from the renderer).
    c = (np.arange(W) + 0.5) / W * 2.2 - 1.1
    X, Y = np.meshgrid(c, -c)
    r2 = X ** 2 + Y ** 2
    inner = r2 < 0.9 ** 2                 # away from the silhouette, where a pixel is partly background
    cos_v = np.sqrt(np.clip(1 - r2, 0, 1))
    edges = np.linspace(math.sqrt(1 - 0.81), 1.0, 7)
    table_mu = np.linspace(edges[0] - 0.02, 1.0, 60)
    table = np.array([directional_albedo(sigma, m, 200, 200) for m in table_mu])
    rho = np.interp(cos_v, table_mu, table)
    checked = 0
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = inner & (cos_v >= lo) & (cos_v < hi)
        if sel.sum() < 20:
            continue
        got = rgb[sel].mean()
        want = rho[sel].mean()
        sem = math.sqrt(var[sel].sum()) / sel.sum()
        assert abs(got - want) < 4 * sem + 2e-3 * want, (lo, hi, got, want, sem)
        checked += 1
    assert checked >= 5
    # Not Lambert's furnace (which is 1 everywhere): grazing pixels are darker by several percent.
    assert table[0] < 0.95 and abs(table[-1] - oren_nayar.coefficients(sigma)[0]) < 1e-3


def _area_scene(renderer, **kw):
    return pm.Scene(
        # Looking down steeply enough that the plane's edge stays out of view (partly covered
        # edge pixels are where a raster's sample grid and the path tracer's jitter differ).
        camera=pm.Camera(position=(0.0, 2.4, 1.8), look_at=(0.0, 0.0, -0.2), fov=45),
        lights=[pm.AreaLight(shape="rectangle", center=(0.6, 1.0, -0.2), u=(0.8, 0.0, 0.0), v=(0.0, 0.3, 0.6),
                             intensity=6.0, color=(1.0, 0.9, 0.8)),
                pm.AreaLight(shape="disk", center=(-0.8, 0.9, 0.6), normal=(0.6, -1.0, -0.4), radius=0.3,
                             intensity=8.0)],
        objects=[pm.Object(shape="plane", params={"size": 10.0},
                           material=pm.Material(model="oren-nayar", kd=(0.8, 0.6, 0.4), roughness=60.0)),
                 pm.Object(shape="sphere", params={"radius": 0.35, "segments": 48}, translate=(0.0, 0.35, 0.0),
                           material=pm.Material(model="oren-nayar", kd=0.7, roughness=30.0))],
        render=pm.RenderSettings(width=40, height=30, renderer=renderer, **kw))


def test_raster_area_light_matches_the_path_tracer_at_depth_one():
    raster = render(_area_scene("raster", reflection="normalized", samples=16, area_samples=64))
    path = render(_area_scene("path", spp=256, max_depth=1, seed=2))
    d = path.rgb.astype(np.float64) - raster.rgb
    se = np.sqrt(path.aovs["variance"])
    tol = 4.0 * se + 2e-3 * raster.rgb.max()
    assert np.mean(np.abs(d) > tol) < 0.01
    for c in range(3):
        m = float(d[..., c].mean())
        sem = float(math.sqrt(path.aovs["variance"][..., c].sum()) / d[..., c].size)
        assert abs(m) < 4 * sem + 1e-3 * float(raster.rgb[..., c].mean()), (c, m, sem)
    # Teeth: Lambert's raster image of the same scene is off by far more than that.
    lam = render(_area_scene("raster", reflection="normalized", samples=16, area_samples=64).with_values(
        {"objects.0.material.model": "lambert", "objects.1.material.model": "lambert"}))
    assert abs(float(lam.rgb.mean() - raster.rgb.mean())) > 10 * float(
        math.sqrt(path.aovs["variance"].sum()) / path.rgb.size)


def test_pick_equals_the_image():
    scene = _area_scene("raster").with_values({"lights.0.intensity": 3.0})
    scene = pm.Scene(camera=scene.camera, lights=list(scene.lights) + [LIGHTS["spot-soft"], LIGHTS["directional"]],
                     ambient=pm.AmbientLight(intensity=0.2), objects=scene.objects, render=scene.render)
    r = pm.Renderer(scene)
    img = r.render()
    checked = 0
    for x, y in [(20, 20), (5, 25), (33, 18), (20, 12), (10, 8)]:
        e = r.pick(x, y)
        if "background" in e:
            continue
        assert e["material"]["model"] == "oren-nayar"
        assert e["material"]["roughness"] in (60.0, 30.0)
        np.testing.assert_allclose(e["radiance"], img.rgb[y, x], rtol=1e-5, atol=1e-6)
        total = np.asarray(e["ambient"]) + sum(np.asarray(l["diffuse"]) + np.asarray(l["specular"])
                                               for l in e["lights"])
        np.testing.assert_allclose(total, e["radiance"], rtol=1e-5, atol=1e-6)
        assert all(np.all(np.asarray(l["specular"]) == 0.0) for l in e["lights"])
        checked += 1
    assert checked >= 4
