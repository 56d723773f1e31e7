"""The path tracer (docs/renderers/path.md) against closed forms, the raster renderer and its own rules.

Statistical checks state their errors: the renderer's ``variance`` AOV is the variance of each
pixel's mean (per channel); pixels are independent, so the standard error of an average over
pixels is sqrt(Σ variance)/count. Channels are equal in grey scenes and are not averaged
together (they are not independent). Every check uses a fixed seed.

* The white furnace: a closed Lambertian cube of albedo a, emitting L_e everywhere, seen from
  inside, has radiance exactly L_e·Σ_{k≤d} a^k at max_depth d and L_e/(1 − a) without limit.
* Two rectangle lights of different power over a plane (orthographic view from above), with
  Lambert's polygon formula (E = L/2·Σ Θ_i n·Γ_i) for a Lambertian plane and a quadrature of the
  lights' solid angle for a Blinn-Phong one; each sampling strategy alone (light sampling, BRDF
  sampling) and their MIS combination agree with it.
* max_depth = 1 reproduces the raster renderer's normalized image with point, spot and
  directional lights within Monte Carlo noise.
* The ambient light is a constant environment; the background lights nothing.
* Determinism: the same seed gives bit-identical images at 1, 2 and 3 threads.
* Progress, checkpoints and Ctrl-C (the image of the finished samples comes back).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import photometria as pm
from photometria.compile import compile_scene
from photometria.rendering import render
from photometria.trace.path import render_path
from photometria.trace.rays import RayScene

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def trace(scene, strategy="mis", threads=2, **kw):
    """render_path on a scene, returning (rgb, aovs, stats)."""
    st = scene.render.with_overrides(**kw)
    cs = compile_scene(scene, st)
    rs = RayScene(cs.positions, cs.faces) if cs.n_triangles else None
    stats = {}
    rgb, aovs = render_path(cs, rs, threads, strategy=strategy, stats=stats)
    return rgb.astype(np.float64), aovs, stats


def mean_and_error(rgb, aovs, channel=0, mask=None):
    """Mean of one channel over the pixels (or a mask) and its standard error."""
    x = rgb[..., channel]
    var = aovs["variance"][..., channel]
    if mask is not None:
        x, var = x[mask], var[mask]
    return float(x.mean()), float(math.sqrt(var.sum()) / x.size)


# ----------------------------------------------------------------------------------------------
# The white furnace


def furnace(a=0.5, Le=1.0, **kw):
    settings = dict(width=16, height=16, renderer="path", spp=128, max_depth=8, seed=1)
    settings.update(kw)
    return pm.Scene(
        camera=pm.Camera(position=(0.1, 0.2, 0.3), look_at=(0.5, 0.1, -1.0), fov=100),
        objects=(pm.Object(shape="cube", params={"size": 2.0}, normals="face",
                           material=pm.Material(kd=a, emission=Le, two_sided=True)),),
        render=pm.RenderSettings(**settings))


def test_furnace_depth_zero_is_the_emission_exactly():
    rgb, aovs, _ = trace(furnace(Le=1.5), max_depth=0, spp=4)
    assert np.all(rgb == pytest.approx(1.5, abs=1e-6))
    assert np.all(aovs["variance"] == 0)


@pytest.mark.parametrize("depth", [1, 2, 3])
def test_furnace_finite_depth(depth):
    a, Le = 0.5, 1.0
    rgb, aovs, _ = trace(furnace(a, Le), max_depth=depth)
    expected = Le * sum(a ** k for k in range(depth + 1))
    m, se = mean_and_error(rgb, aovs)
    assert abs(m - expected) < 4.0 * se + 1e-6, f"d={depth}: {m:.5f} ± {se:.5f}, expected {expected}"


@pytest.mark.parametrize("strategy", ["mis", "brdf"])
def test_furnace_converges_to_le_over_one_minus_a(strategy):
    a, Le = 0.6, 2.0
    rgb, aovs, stats = trace(furnace(a, Le), max_depth=200, spp=256, strategy=strategy)
    m, se = mean_and_error(rgb, aovs)
    expected = Le / (1.0 - a) * (1.0 - a ** 201)
    assert abs(m - expected) < 4.0 * se, f"{strategy}: {m:.4f} ± {se:.4f}, expected {expected:.4f}"
    assert se < 0.01 * expected
    # Russian roulette ends the paths: far fewer bounces than 200.
    assert stats["rays"] / stats["paths"] < 12


# ----------------------------------------------------------------------------------------------
# A rectangle light over a plane (orthographic camera looking straight down)

# Two rectangle lights facing down (−y): (centre, width along x, depth along z, radiance in nits).
# Different powers, so that picking a light ∝ its power matters.
LIGHTS = [((0.0, 1.0, 0.0), 1.0, 1.0, 10.0), ((0.9, 1.0, 0.3), 0.4, 0.3, 40.0)]   # coplanar: neither shades the other
W_AREA = 12


def light_corners(c, w, d):
    c = np.asarray(c, dtype=np.float64)
    return np.array([c + [-w / 2, 0, -d / 2], c + [w / 2, 0, -d / 2], c + [w / 2, 0, d / 2], c + [-w / 2, 0, d / 2]])


def plane_under_light(material, spp=256, **kw):
    return pm.Scene(
        camera=pm.Camera(position=(0.0, 0.5, 0.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                         projection="orthographic", height=2.0),
        lights=tuple(pm.AreaLight(shape="rectangle", center=c, u=(w, 0.0, 0.0), v=(0.0, 0.0, d), intensity=L)
                     for c, w, d, L in LIGHTS),
        objects=(pm.Object(shape="plane", params={"size": 10.0}, material=material),),
        render=pm.RenderSettings(width=W_AREA, height=W_AREA, renderer="path", spp=spp, max_depth=1, seed=3, **kw))


def pixel_points(W, sub=4):
    """World points of a sub×sub grid in each pixel of the orthographic view: (W, W, sub², 3)."""
    off = (np.arange(sub) + 0.5) / sub
    i = np.arange(W)[:, None] + off[None, :]          # (W, sub)
    x = 2.0 * i / W - 1.0                              # right = +x
    y = 1.0 - 2.0 * i / W                              # up = −z, so z = −y
    X = np.broadcast_to(x[None, :, None, :], (W, W, sub, sub))
    Z = np.broadcast_to(-y[:, None, :, None], (W, W, sub, sub))
    pts = np.stack([X, np.zeros_like(X), Z], axis=-1).reshape(W, W, sub * sub, 3)
    return pts


def polygon_illuminance(x, n, corners, L):
    """Lambert's polygon formula: E = L/2·|Σ Θ_i n·Γ_i| for a polygon wholly above the horizon."""
    r = corners[None, :, :] - x[:, None, :]
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    r1 = np.roll(r, -1, axis=1)
    theta = np.arccos(np.clip(np.sum(r * r1, axis=-1), -1, 1))
    g = np.cross(r, r1)
    g /= np.linalg.norm(g, axis=-1, keepdims=True)
    return 0.5 * L * np.abs(np.sum(theta * (g @ n), axis=1))


@pytest.mark.parametrize("strategy", ["mis", "light", "brdf"])
def test_lambert_plane_under_rectangle_light(strategy):
    kd = 0.8
    rgb, aovs, _ = trace(plane_under_light(pm.Material(kd=kd)), strategy=strategy)
    pts = pixel_points(W_AREA).reshape(-1, 3)
    E = sum(polygon_illuminance(pts, np.array([0.0, 1.0, 0.0]), light_corners(c, w, d), L) for c, w, d, L in LIGHTS)
    expected = (kd / math.pi * E).reshape(W_AREA, W_AREA, -1).mean(axis=2)
    se = np.sqrt(aovs["variance"][..., 0])
    z = (rgb[..., 0] - expected) / np.maximum(se, 1e-12)
    m, sem = mean_and_error(rgb, aovs)
    assert abs(m - expected.mean()) < 4 * sem, f"{strategy}: {m:.4f} ± {sem:.4f} vs {expected.mean():.4f}"
    assert np.mean(np.abs(z) > 4) < 0.01, f"{strategy}: per-pixel |z| max {np.abs(z).max():.1f}"
    # The AOVs of an orthographic view of the plane from 0.5 m up.
    assert np.allclose(aovs["depth"], 0.5, atol=1e-6)
    assert np.allclose(aovs["normal"], [0.0, 1.0, 0.0], atol=1e-9)
    assert np.allclose(aovs["albedo"], kd)


def blinn_reference(kd, ks, p, W, grid=120, sub=2):
    """Σ over the lights of ∫ L·f(l, v)·cos θ·cos θ_l/d² dA (midpoint rule), v = +y, per pixel."""
    pts = pixel_points(W, sub).reshape(-1, 3)
    out = np.zeros(pts.shape[0])
    v = np.array([0.0, 1.0, 0.0])
    norm = (p + 2) * (p + 4) / (8 * math.pi * (2 ** (-p / 2) + p))
    g = (np.arange(grid) + 0.5) / grid - 0.5
    GX, GZ = np.meshgrid(g, g, indexing="ij")
    for c, w, d, L in LIGHTS:
        Y = np.stack([c[0] + w * GX.ravel(), np.full(GX.size, c[1]), c[2] + d * GZ.ravel()], axis=1)
        dA = w * d / grid ** 2
        for q, x in enumerate(pts):
            e = Y - x
            dist2 = np.sum(e * e, axis=1)
            l = e / np.sqrt(dist2)[:, None]
            cos_n = l[:, 1]
            cos_l = l[:, 1]          # the lights face −y
            h = l + v
            h /= np.linalg.norm(h, axis=1, keepdims=True)
            f = kd / math.pi + ks * norm * np.maximum(h[:, 1], 0) ** p
            out[q] += L * np.sum(f * cos_n * cos_l / dist2) * dA
    return out.reshape(W, W, -1).mean(axis=2)


@pytest.mark.parametrize("strategy", ["mis", "light", "brdf"])
def test_blinn_phong_plane_under_rectangle_light(strategy):
    kd, ks, p = 0.3, 0.6, 20.0
    mat = pm.Material(model="blinn-phong", kd=kd, ks=ks, p=p)
    rgb, aovs, _ = trace(plane_under_light(mat, spp=512), strategy=strategy)
    expected = blinn_reference(kd, ks, p, W_AREA)
    m, sem = mean_and_error(rgb, aovs)
    assert abs(m - expected.mean()) < 4 * sem + 1e-3 * expected.mean(), \
        f"{strategy}: {m:.4f} ± {sem:.4f} vs {expected.mean():.4f}"
    z = (rgb[..., 0] - expected) / np.maximum(np.sqrt(aovs["variance"][..., 0]), 1e-12)
    assert np.mean(np.abs(z) > 4) < 0.02, f"{strategy}: per-pixel |z| max {np.abs(z).max():.1f}"


def test_mis_has_less_noise_than_either_strategy_on_a_glossy_plane():
    mat = pm.Material(model="blinn-phong", kd=0.3, ks=0.6, p=20.0)
    se = {s: mean_and_error(*trace(plane_under_light(mat, spp=128), strategy=s)[:2])[1]
          for s in ("mis", "light", "brdf")}
    assert se["mis"] < se["light"] and se["mis"] < se["brdf"], se


# ----------------------------------------------------------------------------------------------
# Direct light: the raster renderer's normalized image


def lit_scene(**kw):
    return pm.Scene(
        camera=pm.Camera(position=(0.5, 1.6, 4.0), look_at=(0.0, 0.4, 0.0), fov=40),
        lights=(pm.PointLight(position=(1.5, 2.5, 1.5), intensity=8, color=(1.0, 0.9, 0.8)),
                pm.SpotLight(position=(-2, 3, 1), direction=(2, -3, -1), intensity=20, inner_angle=15, outer_angle=25),
                pm.DirectionalLight(direction=(0.3, -1.0, -0.4), intensity=0.8, color=(0.6, 0.7, 1.0))),
        objects=(pm.Object(shape="sphere", params={"radius": 0.5, "segments": 32}, translate=(0, 0.5, 0),
                           material=pm.Material(model="blinn-phong", kd=0.5, ks=0.4, p=30)),
                 pm.Object(shape="cube", params={"size": 0.5}, translate=(-0.9, 0.25, 0.3), rotate=(0, 30, 0),
                           material=pm.Material(model="phong", kd=(0.2, 0.6, 0.3), ks=0.3, p=10)),
                 pm.Object(shape="plane", params={"size": 6.0}, material=pm.Material(kd=0.7))),
        render=pm.RenderSettings(width=48, height=36, **kw))


def test_depth_one_matches_the_raster_renderers_normalized_image():
    raster = render(lit_scene(renderer="raster", reflection="normalized", shading="phong", samples=64))
    path = render(lit_scene(renderer="path", spp=64, max_depth=1, seed=5))
    d = path.rgb.astype(np.float64) - raster.rgb
    se = np.sqrt(path.aovs["variance"])
    # Per pixel: within 4 standard errors (plus 0.1% of the brightest pixel for the raster's
    # 8×8 grid against the path tracer's random positions inside the pixel).
    tol = 4.0 * se + 1e-3 * raster.rgb.max()
    assert np.mean(np.abs(d) > tol) < 0.01
    # Over the image, per channel.
    for c in range(3):
        m = float(d[..., c].mean())
        sem = float(math.sqrt(path.aovs["variance"][..., c].sum()) / d[..., c].size)
        assert abs(m) < 4 * sem + 1e-3 * float(raster.rgb[..., c].mean()), (c, m, sem)
    # The first-hit AOVs agree with the raster's.
    # (edge pixels differ: an 8×8 grid against random positions)
    assert np.mean(np.abs(path.aovs["albedo"] - raster.aovs["albedo"]) < 0.05) > 0.95
    finite = np.isfinite(raster.aovs["depth"]) & np.isfinite(path.aovs["depth"])
    assert np.median(np.abs(path.aovs["depth"][finite] - raster.aovs["depth"][finite])) < 1e-2


def test_depth_zero_shows_only_emitters():
    img = render(lit_scene(renderer="path", spp=2, max_depth=0))
    assert np.all(img.rgb == 0)


# ----------------------------------------------------------------------------------------------
# Environment, background, emitters seen directly


def test_ambient_is_an_environment_and_background_lights_nothing():
    """A Lambertian plane under ambient ca reflects kd·ca (each escaping cosine-sampled ray sees ca
    and carries kd exactly); camera rays that miss see the background."""
    scene = pm.Scene(
        camera=pm.Camera(position=(0.0, 1.0, 3.0), look_at=(0.0, 0.6, 0.0), fov=50),
        ambient=pm.AmbientLight(color=(1.0, 0.5, 0.25), intensity=2.0),
        objects=(pm.Object(shape="plane", params={"size": 4.0}, material=pm.Material(kd=0.6)),),
        render=pm.RenderSettings(width=16, height=16, renderer="path", spp=8, max_depth=3,
                                 background=(0.1, 0.2, 0.3)))
    img = render(scene)
    hit = np.isfinite(img.aovs["depth"]) & np.all(img.aovs["albedo"] > 0.599, axis=-1)
    sky = ~np.isfinite(img.aovs["depth"])
    assert hit.sum() > 20 and sky.sum() > 20
    assert np.allclose(img.rgb[hit], [1.2, 0.6, 0.3], rtol=1e-5)
    assert np.allclose(img.rgb[sky], [0.1, 0.2, 0.3], rtol=1e-6)


def _tube_scene(strategy_spp=256, kd=0.5, ca=(1.0, 1.0, 1.0), R=0.5, h=1.0, max_depth=3, segments=256):
    """A grey floor at the bottom of a black open tube (radius R, height h) under ambient light
    only, seen from straight above (orthographic, a patch 0.02 m wide at the axis)."""
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack([R * np.cos(phi), np.zeros_like(phi), R * np.sin(phi)], axis=-1)
    V = np.concatenate([ring, ring + [0.0, h, 0.0]])
    i = np.arange(segments)
    j = (i + 1) % segments
    F = np.concatenate([np.stack([i, j, j + segments], -1), np.stack([i, j + segments, i + segments], -1)])
    tube = pm.Object(vertices=V, faces=F, normals="face", material=pm.Material(kd=0.0, ks=0.0))
    floor = pm.Object(shape="plane", params={"size": 4.0}, material=pm.Material(kd=kd))
    return pm.Scene(
        camera=pm.Camera(position=(0.0, 5.0, 0.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                         projection="orthographic", height=0.02),
        ambient=pm.AmbientLight(color=ca, intensity=1.0),
        objects=(tube, floor),
        render=pm.RenderSettings(width=4, height=4, renderer="path", spp=strategy_spp, max_depth=max_depth, seed=3))


@pytest.mark.parametrize("strategy", ["mis", "light", "brdf"])
def test_environment_through_an_opening_is_kd_ca_times_the_visible_fraction(strategy):
    """At the axis, the bottom of a tube sees the sky through a disk of angular radius α,
    tan α = R/h: the cosine-weighted visible fraction is sin²α = R²/(R² + h²), so
    L = kd·ca·R²/(R² + h²) (the walls are black, the floor flat: no inter-reflection)."""
    kd, R, h = 0.5, 0.5, 1.0
    rgb, aovs, _ = trace(_tube_scene(kd=kd, R=R, h=h), strategy=strategy)
    expected = kd * R * R / (R * R + h * h)
    mean, err = mean_and_error(rgb, aovs)
    assert err > 0
    assert abs(mean - expected) < 4 * err + 2e-4 * expected, (mean, expected, err)


def test_environment_sampling_lowers_the_variance():
    """With light sampling of the environment and MIS, two half-weighted samples per vertex see
    the sky instead of one: half the variance of BRDF sampling alone for a Lambertian floor."""
    scene = _tube_scene(strategy_spp=512)
    _, brdf, _ = trace(scene, strategy="brdf")
    _, mis, _ = trace(scene, strategy="mis")
    v_brdf = float(brdf["variance"][..., 0].mean())
    v_mis = float(mis["variance"][..., 0].mean())
    assert v_brdf > 0 and v_mis < 0.7 * v_brdf, (v_mis, v_brdf)


def test_area_light_seen_directly_from_its_front_and_back():
    scene = pm.Scene(
        camera=pm.Camera(position=(0.0, 0.0, 3.0), look_at=(0.0, 0.0, 0.0), fov=30),
        lights=(pm.AreaLight(shape="rectangle", center=(-0.4, 0.0, 0.0), u=(0.6, 0.0, 0.0), v=(0.0, 0.6, 0.0),
                             color=(1.0, 2.0, 3.0), intensity=2.0),           # faces +z, the camera
                pm.AreaLight(shape="rectangle", center=(0.4, 0.0, 0.0), u=(0.0, 0.6, 0.0), v=(0.6, 0.0, 0.0),
                             intensity=5.0)),                                 # faces −z, away
        render=pm.RenderSettings(width=32, height=16, renderer="path", spp=4, max_depth=4,
                                 background=(0.5, 0.5, 0.5)))
    img = render(scene)
    assert np.allclose(img.rgb[8, 10], [2.0, 4.0, 6.0])        # the front of the left light
    assert np.allclose(img.rgb[8, 21], 0.0)                    # the back of the right one: black
    assert np.allclose(img.rgb[1, 1], 0.5)                     # the background


def test_empty_scene_is_background():
    scene = pm.Scene(render=pm.RenderSettings(width=8, height=6, renderer="path", spp=3, background=(0.2, 0.1, 0.0)))
    img = render(scene)
    assert np.allclose(img.rgb, [0.2, 0.1, 0.0])
    assert np.all(np.isinf(img.aovs["depth"]))


# ----------------------------------------------------------------------------------------------
# Determinism, progress, checkpoints, interruption


def test_same_seed_same_image_at_any_thread_count():
    scene = pm.load_scene(EXAMPLES / "cornell.toml").with_render(width=24, height=24, spp=8)
    a, a_aovs, _ = trace(scene, threads=1)
    for t in (2, 3):
        b, b_aovs, _ = trace(scene, threads=t)
        assert np.array_equal(a, b), t
        for k in a_aovs:
            assert np.array_equal(a_aovs[k], b_aovs[k]), (t, k)
    # and through photometria.render
    assert np.array_equal(render(scene, threads=1).rgb, render(scene, threads=2).rgb)
    c = render(scene, threads=2, seed=7)
    assert not np.array_equal(a, c.rgb)
    assert np.all(np.isfinite(a)) and a.max() > 0


def test_cornell_box_example():
    scene = pm.load_scene(EXAMPLES / "cornell.toml")
    assert scene.render.renderer == "path" and scene.render.width == 256
    img = render(scene.with_render(width=32, height=32, spp=16))
    rgb = img.rgb
    assert np.all(np.isfinite(rgb))
    left, right = rgb[12:20, 1:4].mean(axis=(0, 1)), rgb[12:20, -4:-1].mean(axis=(0, 1))
    assert left[0] > 2 * left[1]      # the red wall on the left
    assert right[1] > 1.5 * right[0]  # the green wall on the right (under a warm light)


def test_progress_checkpoint_and_interrupt():
    scene = furnace(width=8, height=8, spp=32, max_depth=2)
    fractions, checkpoints = [], []
    img = render(scene, progress=lambda stage, f: fractions.append((stage, f)),
                 checkpoint=(0.0, lambda image, n: checkpoints.append((image.rgb.copy(), n))))
    assert len(fractions) >= 4 and fractions[-1][1] == pytest.approx(1.0)
    assert all(b[1] > a[1] for a, b in zip(fractions, fractions[1:]))
    assert checkpoints and all(isinstance(n, int) and 0 < n < 32 for _, n in checkpoints)

    # Ctrl-C after the second batch: the image of the finished samples comes back.
    calls = []

    def interrupt(stage, f):
        calls.append(f)
        if len(calls) == 2:
            raise KeyboardInterrupt

    st = scene.render
    cs = compile_scene(scene, st)
    stats = {}
    rgb, aovs = render_path(cs, RayScene(cs.positions, cs.faces), 2, progress=interrupt, stats=stats)
    assert stats["interrupted"] and 0 < stats["spp"] < 32
    assert np.all(np.isfinite(rgb)) and rgb.mean() > 1.0
    # It is exactly the image of that many samples.
    full = render(scene, spp=stats["spp"])
    assert np.array_equal(full.rgb, rgb)


def test_embree_called_from_kernels_agrees_with_embreex():
    """The kernels' own Embree scene (rtcIntersect1/rtcOccluded1 through numba) finds the same
    triangles and occlusions as embreex's batched queries, on random rays through a sphere."""
    from numba import njit
    from photometria.trace.embree import closest_hit, occluded, ray_buffer

    @njit
    def shoot(h, org, dirs, tfar, prim, blocked):
        buf, ib, b, addr = ray_buffer()
        for r in range(org.shape[0]):
            prim[r] = closest_hit(h, buf, ib, b, addr, org[r, 0], org[r, 1], org[r, 2],
                                  dirs[r, 0], dirs[r, 1], dirs[r, 2], np.float32(1e30))
            blocked[r] = occluded(h, buf, ib, b, addr, org[r, 0], org[r, 1], org[r, 2],
                                  dirs[r, 0], dirs[r, 1], dirs[r, 2], tfar[r])

    scene = pm.Scene(objects=(pm.Object(shape="sphere", params={"radius": 1.0, "segments": 48}),))
    cs = compile_scene(scene, scene.render)
    rs = RayScene(cs.positions, cs.faces)
    rng = np.random.default_rng(4)
    n = 4000
    org = rng.uniform(-2.0, 2.0, (n, 3)).astype(np.float32)
    dirs = rng.normal(size=(n, 3))
    dirs = (dirs / np.linalg.norm(dirs, axis=1, keepdims=True)).astype(np.float32)
    tfar = rng.uniform(0.0, 3.0, n).astype(np.float32)
    prim = np.empty(n, dtype=np.int64)
    blocked = np.empty(n, dtype=np.bool_)
    shoot(rs.embree().handle, org, dirs, tfar, prim, blocked)
    ref_prim = rs.closest(org, dirs, np.full(n, 1e30, dtype=np.float32))
    ref_blocked = rs.occluded(org, dirs, tfar)
    assert 0.1 < np.mean(prim >= 0) < 0.9
    # Rays through a shared edge may name either triangle; those are rare.
    assert np.mean(prim == ref_prim) > 0.999
    assert np.array_equal(prim >= 0, ref_prim >= 0)
    assert np.mean(blocked == ref_blocked) > 0.999 and 0.05 < blocked.mean() < 0.9
    # No triangles: every ray misses.
    empty = RayScene(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32))
    shoot(empty.embree().handle, org[:10], dirs[:10], tfar[:10], prim[:10], blocked[:10])
    assert np.all(prim[:10] == -1) and not blocked[:10].any()


def test_a_fresh_process_path_traces_a_scene_without_triangles_first():
    """The kernels' Embree symbols must be known to numba's linker before a kernel is compiled or
    loaded from the disk cache, also when no Embree scene is ever built (no triangles)."""
    import subprocess
    import sys
    code = ("import photometria as pm, numpy as np, warnings; warnings.simplefilter('ignore');"
            "img = pm.render(pm.Scene(render=pm.RenderSettings(width=8, height=6, renderer='path', spp=2,"
            " background=(0.2, 0.1, 0.0)))); print(np.allclose(img.rgb, [0.2, 0.1, 0.0]))")
    for _ in range(2):   # the second run loads the kernels from the disk cache
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        assert res.stdout.strip() == "True"
