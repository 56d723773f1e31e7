"""Render sessions, parameters by name, AOVs on demand and "explain this pixel" (docs/sessions.md,
docs/parameters.md, docs/aovs.md).

``pick`` must agree with the image it explains: its ``radiance`` equals ``Image.rgb[y, x]`` of a
1-sample render and the sum of its terms, to 1e-5 relative (float32 images: the floor is 1e-6
of the value), for every light type, model, reflection and shading mode; and its per-light
quantities are checked against the closed forms of Lambert's laws on a plane.
"""

import dataclasses
import math

import numpy as np
import pytest

import photometria as pm
from photometria.errors import PhotometriaError
from photometria.io.load import load_any
from photometria.scene.paths import parameter_paths, parse_assignment, parse_value

W, H = 48, 36
RTOL = 1e-5


def plane_scene(lights, model="blinn-phong", shading="phong", reflection="classic", ambient=0.3, shadows=True):
    mat = pm.Material(model=model, kd=(0.6, 0.5, 0.3), ka=(0.2, 0.3, 0.4), ks=(0.4, 0.35, 0.3), p=20.5)
    objects = (pm.Object(shape="plane", params={"size": 6.0, "segments": 4}, material="m"),
               pm.Object(shape="sphere", params={"radius": 0.5, "segments": 12}, material="m", translate=(0.3, 0.5, 0.2)))
    return pm.Scene(camera=pm.Camera(position=(0.0, 2.5, 4.0), look_at=(0.0, 0.2, 0.0), fov=50.0),
                    lights=tuple(lights), ambient=pm.AmbientLight(color=(0.1, 0.2, 0.15), intensity=ambient),
                    materials={"m": mat}, objects=objects,
                    render=pm.RenderSettings(width=W, height=H, shading=shading, reflection=reflection,
                                             shadows=shadows, area_samples=16))


POINT = pm.PointLight(position=(0.8, 2.0, 1.0), color=(1.0, 0.8, 0.6), intensity=6.0)
SPOT = pm.SpotLight(position=(-0.5, 2.5, 0.5), direction=(0.2, -1.0, -0.1), intensity=8.0, outer_angle=35.0,
                    inner_angle=15.0, exponent=2.0)
SUN = pm.DirectionalLight(direction=(0.3, -1.0, -0.4), color=(0.9, 0.9, 1.0), intensity=1.5)
RECT = pm.AreaLight(shape="rectangle", center=(0.0, 2.0, 0.0), u=(0.8, 0.0, 0.0), v=(0.0, 0.0, 0.6), intensity=3.0)
DISK = pm.AreaLight(shape="disk", center=(-1.0, 1.5, 1.0), normal=(0.3, -1.0, 0.0), radius=0.3, intensity=4.0)
LIGHTS = {"point": POINT, "spot": SPOT, "directional": SUN, "rectangle": RECT, "disk": DISK}


def _sum_terms(e):
    total = np.array(e["ambient"]) + np.array(e["emission"])
    for light in e["lights"]:
        total = total + np.array(light["diffuse"]) + np.array(light["specular"])
    return total


def _close(a, b, rtol=RTOL):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return np.allclose(a, b, rtol=rtol, atol=1e-6 * max(1e-3, float(np.abs(b).max())))


def _surface_pixels(img, n=6):
    depth = img.aovs["depth"]
    ys, xs = np.nonzero(np.isfinite(depth))
    pick = np.linspace(0, len(xs) - 1, n).astype(int)
    return [(int(xs[k]), int(ys[k])) for k in pick]


# ---------------------------------------------------------------------------------------------
# pick agrees with the image, for every light type × model × reflection and every shading mode
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("light", sorted(LIGHTS))
@pytest.mark.parametrize("model", ["lambert", "phong", "blinn-phong"])
@pytest.mark.parametrize("reflection", ["classic", "normalized"])
def test_pick_equals_the_image_and_the_sum_of_its_terms(light, model, reflection):
    r = pm.Renderer(plane_scene([LIGHTS[light], POINT], model=model, reflection=reflection))
    img = r.render(aovs=["depth"])
    checked = 0
    for x, y in _surface_pixels(img):
        e = r.pick(x, y)
        assert "background" not in e
        assert _close(e["radiance"], img.rgb[y, x]), (x, y, e["radiance"], img.rgb[y, x])
        assert _close(_sum_terms(e), e["radiance"]), (x, y)
        assert [l["index"] for l in e["lights"]] == ([1, 0] if light in ("rectangle", "disk") else [0, 1])
        assert e["material"]["model"] == model or e["material"]["name"] == "(area light)"
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_pick_in_every_shading_mode(shading):
    r = pm.Renderer(plane_scene([POINT, SPOT, SUN], shading=shading))
    img = r.render(aovs=["depth"])
    for x, y in _surface_pixels(img, 8):
        e = r.pick(x, y)
        assert e["shading"] == shading
        assert len(e["shading_points"]) == (3 if shading == "gouraud" else 1)
        assert _close(e["radiance"], img.rgb[y, x]) and _close(_sum_terms(e), e["radiance"])


def test_pick_off_the_surface_is_the_background():
    scene = plane_scene([POINT]).with_values({"render.background": [0.1, 0.2, 0.3], "camera.look_at": [0, 5, 0]})
    r = pm.Renderer(scene)
    img = r.render(aovs=["depth"])
    ys, xs = np.nonzero(np.isinf(img.aovs["depth"]))
    assert len(xs)
    assert r.pick(int(xs[0]), int(ys[0])) == {"background": [0.1, 0.2, 0.3], "pixel": [int(xs[0]), int(ys[0])]}


def test_pick_outside_the_image_is_an_error():
    r = pm.Renderer(plane_scene([POINT]))
    with pytest.raises(PhotometriaError, match="outside"):
        r.pick(W, 0)


def test_pick_terms_follow_lamberts_laws():
    """A Lambert plane under one point light, no ambient, no shadows: at every picked pixel
    E = I/d², n·l = cos θ, and the diffuse radiance is kd·E·cos θ/π (classic)."""
    mat = pm.Material(model="lambert", kd=(0.5, 0.4, 0.3))
    scene = pm.Scene(camera=pm.Camera(position=(0, 3, 3), look_at=(0, 0, 0), fov=60),
                     lights=(pm.PointLight(position=(0.5, 1.2, -0.3), intensity=7.0),),
                     materials={"m": mat}, objects=(pm.Object(shape="plane", params={"size": 8}, material="m"),),
                     render=pm.RenderSettings(width=W, height=H, shadows=False))
    r = pm.Renderer(scene)
    img = r.render(aovs=["depth"])
    for x, y in _surface_pixels(img):
        e = r.pick(x, y)
        p = np.array(e["position"])
        assert abs(p[1]) < 1e-9
        to_light = np.array([0.5, 1.2, -0.3]) - p
        d = np.linalg.norm(to_light)
        cos = to_light[1] / d
        light = e["lights"][0]
        assert light["n_dot_l"] == pytest.approx(cos, rel=1e-9)
        assert light["E"] == pytest.approx([7.0 / d ** 2] * 3, rel=1e-9)
        assert light["diffuse"] == pytest.approx(list(np.array(mat.kd) * 7.0 / d ** 2 * cos / math.pi), rel=1e-6)
        assert light["specular"] == [0.0, 0.0, 0.0]
        assert e["ambient"] == [0.0, 0.0, 0.0]
        r_vec, l_vec, n = np.array(light["r"]), np.array(light["l"]), np.array(e["n"])
        assert np.allclose(r_vec, 2 * np.dot(n, l_vec) * n - l_vec)
        assert np.allclose(light["h"], (np.array(e["v"]) + l_vec) / np.linalg.norm(np.array(e["v"]) + l_vec))


def test_pick_reports_shadowed_lights_as_not_visible():
    # The sphere shadows the plane below it from a light straight above.
    above = pm.PointLight(position=(0.3, 3.0, 0.2), intensity=5.0)
    scene = plane_scene([above], ambient=0.0).with_values({"camera.position": [0, 6, 0.01], "camera.look_at": [0, 0, 0]})
    r = pm.Renderer(scene)
    img = r.render(aovs=["depth"])
    # The pixel under the sphere's centre sees the sphere; look just beside its rim on the plane instead.
    found = 0
    for x in range(W):
        for y in range(H):
            if not np.isfinite(img.aovs["depth"][y, x]):
                continue
            e = r.pick(x, y)
            if abs(e["position"][1]) < 1e-9 and e["lights"][0]["visible"] == 0.0:
                assert e["lights"][0]["diffuse"] == [0.0, 0.0, 0.0] and e["lights"][0]["E"] == [0.0, 0.0, 0.0]
                assert _close(e["radiance"], img.rgb[y, x])
                found += 1
    assert found > 0


# ---------------------------------------------------------------------------------------------
# sessions: set re-shades, keeps geometry, equals a fresh render
# ---------------------------------------------------------------------------------------------

def test_set_then_render_equals_a_fresh_render_of_the_changed_scene():
    scene = plane_scene([POINT, SPOT, RECT])
    r = pm.Renderer(scene)
    r.render()
    changes = {"materials.m.p": 7.0, "lights.0.position": [1.0, 2.5, 0.5], "lights.1.intensity": 3.0,
               "lights.2.intensity": 1.0, "ambient.intensity": 0.1, "camera.fov": 40.0}
    r.set(changes)
    fresh = pm.Renderer(scene.with_values(changes)).render()
    np.testing.assert_array_equal(r.render().rgb, fresh.rgb)


def test_material_light_and_camera_changes_keep_the_geometry():
    r = pm.Renderer(plane_scene([POINT, SPOT]))
    r.render()
    positions = r._build.joined[1]["positions"]
    rays = r._rays[2]
    for path, value in [("materials.m.kd", [0.2, 0.3, 0.4]), ("lights.0.intensity", 2.0),
                        ("ambient.color", [1, 0, 0]), ("camera.position", [0.5, 2.0, 4.0]),
                        ("render.reflection", "normalized"), ("lights.1.outer_angle", 20.0)]:
        before = r.render().rgb
        r.set(path, value)
        after = r.render().rgb
        assert not np.array_equal(before, after), path
        assert r._build.joined[1]["positions"] is positions, path  # no geometry rebuilt, no new BVH
        assert r._rays[2] is rays, path


# The layers a session keeps between raster frames (raster/frame_cache.py): every change, in turn,
# against a fresh session of the scene as it is then; images bit for bit.
KEPT_CHANGES = [("materials.m.kd", [0.2, 0.3, 0.4]), ("materials.m.p", 7.0), ("lights.0.intensity", 2.0),
                ("lights.1.color", [0.2, 1.0, 0.5]), ("lights.0.position", [1.0, 2.5, 0.5]),
                ("lights.1.outer_angle", 20.0), ("ambient.intensity", 0.1), ("lights.2.intensity", 0.0),
                ("lights.2.intensity", 1.2), ("camera.position", [0.5, 2.0, 4.0]), ("materials.m.model", "phong"),
                ("render.reflection", "normalized"), ("objects.1.translate", [0.0, 1.0, 0.0]),
                ("camera.fov", 40.0), ("render.samples", 4), ("render.shadows", False), ("render.shadows", True)]


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("extra", [None, "rectangle"])
def test_kept_frame_layers_equal_a_fresh_render(shading, extra):
    lights = [POINT, SPOT, SUN] + ([LIGHTS[extra]] if extra else [])
    r = pm.Renderer(plane_scene(lights, shading=shading))
    r.render()
    for path, value in KEPT_CHANGES:
        r.set(path, value)
        kept = r.render(aovs=["illuminance", "depth"])
        fresh = pm.Renderer(r.scene).render(aovs=["illuminance", "depth"])
        np.testing.assert_array_equal(kept.rgb, fresh.rgb, err_msg=path)
        np.testing.assert_array_equal(kept.aovs["illuminance"], fresh.aovs["illuminance"], err_msg=path)
        np.testing.assert_array_equal(kept.aovs["depth"], fresh.aovs["depth"], err_msg=path)


def test_a_material_change_reuses_the_zbuffer_and_the_shadow_rays(monkeypatch):
    import photometria.raster.renderer as renderer
    import photometria.raster.shadows as shadows
    drawn, traced = [], []
    real_rasterize, real_trace = renderer.rasterize, shadows.trace_phong_shadows

    def rasterize(*a, **k):
        drawn.append(1)
        return real_rasterize(*a, **k)

    def trace(*a):
        traced.append(tuple(bool(x) for x in a[5]))  # the trace flags, one per light
        return real_trace(*a)

    monkeypatch.setattr(renderer, "rasterize", rasterize)
    monkeypatch.setattr(shadows, "trace_phong_shadows", trace)
    r = pm.Renderer(plane_scene([POINT, SPOT, SUN]))
    r.render()
    assert drawn and traced and all(t == (True, True, True) for t in traced)

    def frame(path, value):
        drawn.clear()
        traced.clear()
        r.set(path, value)
        r.render()
        return len(drawn), set(traced)

    assert frame("materials.m.kd", [0.2, 0.3, 0.4]) == (0, set())      # nothing drawn or traced
    assert frame("lights.0.intensity", 3.0) == (0, set())               # shadows do not depend on it
    assert frame("lights.1.position", [-0.4, 2.4, 0.6]) == (0, {(False, True, False)})  # that light alone
    assert frame("camera.position", [0.5, 2.0, 4.0]) == (1, {(True, True, True)})


def test_an_object_change_rebuilds_only_that_object():
    r = pm.Renderer(plane_scene([POINT]))
    r.render()
    built = {id(o): m for o, m in r._build.built.values()}
    plane = r.scene.objects[0]
    r.set("objects.1.translate", [0.0, 1.0, 0.0])
    r.render()
    now = {id(o): m for o, m in r._build.built.values()}
    assert now[id(plane)] is built[id(plane)]
    assert len(now) == 2


def test_an_old_images_aov_keeps_the_current_geometry():
    r = pm.Renderer(plane_scene([POINT]))
    old = r.render()
    r.set("objects.1.translate", [0.0, 1.0, 0.0])
    r.render()
    positions, built = r._build.joined[1]["positions"], dict(r._build.built)
    fresh = pm.Renderer(plane_scene([POINT])).render(aovs=["depth"])
    np.testing.assert_array_equal(old.aovs["depth"], fresh.aovs["depth"])  # the old frame's own depth
    assert r._build.joined[1]["positions"] is positions and r._build.built == built


def test_a_mesh_file_changed_on_disk_is_read_again(tmp_path):
    mesh = tmp_path / "tri.obj"
    mesh.write_text("v -1 0 -1\nv 1 0 -1\nv 0 0 1\nf 1 3 2\n")
    scene = pm.Scene(camera=pm.Camera(position=(0, 3, 0.01), look_at=(0, 0, 0)),
                     lights=(pm.DirectionalLight(direction=(0, -1, 0)),),
                     objects=(pm.Object(mesh=str(mesh)),), render=pm.RenderSettings(width=W, height=H))
    first = pm.render(scene).rgb
    mesh.write_text("v -2 0 -2\nv 2 0 -2\nv 0 0 2\nf 1 3 2\n# a bigger triangle\n")
    second = pm.render(scene).rgb
    assert (second > 0).sum() > (first > 0).sum()


def test_a_bad_value_leaves_the_session_unchanged():
    r = pm.Renderer(plane_scene([POINT]))
    before = r.render().rgb
    scene = r.scene
    with pytest.raises(PhotometriaError, match="lights.0.intensity"):
        r.set({"materials.m.p": 3.0, "lights.0.intensity": -1.0})
    assert r.scene is scene
    np.testing.assert_array_equal(r.render().rgb, before)


def test_render_keeps_the_last_session_for_the_same_scene():
    scene = plane_scene([POINT])
    a = pm.render(scene)
    b = pm.render(scene, shading="gouraud")
    c = pm.render(scene)
    np.testing.assert_array_equal(a.rgb, c.rgb)
    assert not np.array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(b.rgb, pm.Renderer(scene, shading="gouraud").render().rgb)


def test_a_frame_never_writes_into_an_image_the_caller_still_holds(monkeypatch):
    # Every output is lent from the session's pool (raster/outputs.py) even at this size.
    import photometria.raster.outputs as outputs
    monkeypatch.setattr(outputs, "MAP_BYTES", 1)
    r = pm.Renderer(plane_scene([POINT], shadows=False))
    first = r.render(aovs=["depth"])
    kept, kept_depth = first.rgb.copy(), first.aovs["depth"].copy()
    view = first.rgb[5:9]          # a view outlives its image: it keeps the memory lent
    r.set("lights.0.intensity", 12.0)
    second = r.render(aovs=["depth"])
    np.testing.assert_array_equal(first.rgb, kept)
    np.testing.assert_array_equal(first.aovs["depth"], kept_depth)
    assert not np.array_equal(second.rgb, kept)
    del first
    r.set("lights.0.intensity", 3.0)
    third = r.render(aovs=["depth"])
    np.testing.assert_array_equal(view, kept[5:9])
    assert not np.shares_memory(third.rgb, view)
    np.testing.assert_array_equal(third.rgb, pm.render(plane_scene([r.scene.lights[0]], shadows=False)).rgb)


def test_a_dropped_frames_memory_is_lent_to_the_next_frame(monkeypatch):
    import photometria.raster.outputs as outputs
    monkeypatch.setattr(outputs, "MAP_BYTES", 1)
    r = pm.Renderer(plane_scene([POINT], shadows=False))
    img = r.render()
    address = img.rgb.ctypes.data
    del img
    r.set("lights.0.intensity", 12.0)
    again = r.render()
    assert again.rgb.ctypes.data == address
    np.testing.assert_array_equal(again.rgb, pm.Renderer(r.scene).render().rgb)


@pytest.mark.parametrize("background", [(0.0, 0.0, 0.0), (0.25, 0.25, 0.25), (0.1, 0.2, 0.3)])
def test_a_frame_larger_than_the_caches_equals_the_same_frame_summed_per_pixel(background):
    # At 1920×1080 the Phong rows write each pixel once, the background and depth with streaming
    # stores where it is grey (raster/streaming.py); with an AOV asked for they sum per pixel
    # and store plainly. Both must give the same numbers.
    from photometria.raster.streaming import STREAM_BYTES
    scene = plane_scene([POINT, SUN], shadows=False)
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, width=1920, height=1080,
                                                                  background=background))
    assert 1920 * 1080 * 3 * 4 >= STREAM_BYTES
    r = pm.Renderer(scene)
    direct = r.render(aovs=["depth"])
    summed = r.render(aovs=["depth", "normal"])
    depth = direct.aovs["depth"]
    miss = ~np.isfinite(depth)
    assert 0.05 < miss.mean() < 0.95
    np.testing.assert_array_equal(direct.rgb, summed.rgb)
    np.testing.assert_array_equal(depth, summed.aovs["depth"])
    np.testing.assert_array_equal(direct.rgb[miss], np.broadcast_to(np.float32(background), (int(miss.sum()), 3)))
    assert np.all(np.isposinf(depth[miss]))


@pytest.mark.parametrize("a, b", [(0, 64), (3, 1000), (5, 12), (7, 7), (1, 9)])
def test_stream_fill_writes_exactly_its_range(a, b):
    from photometria.raster.streaming import stream_fill
    got = np.arange(1024, dtype=np.float32)
    want = got.copy()
    want[a:b] = 2.5
    stream_fill(got, a, b, 2.5)
    np.testing.assert_array_equal(got, want)


# ---------------------------------------------------------------------------------------------
# AOVs: only when asked for, lazily on access, unknown names refused
# ---------------------------------------------------------------------------------------------

def test_aovs_are_computed_only_when_asked_for():
    scene = plane_scene([POINT, SUN])
    img = pm.render(scene)
    assert img.aovs.computed == ()
    assert "illuminance" in img.aovs and "variance" not in img.aovs
    eager = pm.render(scene, aovs=["illuminance", "depth"])
    assert eager.aovs.computed == ("illuminance", "depth")
    np.testing.assert_array_equal(img.aovs["illuminance"], eager.aovs["illuminance"])
    assert img.aovs.computed == ("illuminance",)
    np.testing.assert_array_equal(img.aovs["depth"], eager.aovs["depth"])


def test_a_lazy_aov_belongs_to_its_own_frame():
    r = pm.Renderer(plane_scene([POINT]))
    img = r.render()
    r.set("lights.0.intensity", 20.0)
    later = r.render(aovs=["diffuse"])
    fresh = pm.Renderer(plane_scene([POINT])).render(aovs=["diffuse"])
    np.testing.assert_array_equal(img.aovs["diffuse"], fresh.aovs["diffuse"])
    assert not np.array_equal(later.aovs["diffuse"], fresh.aovs["diffuse"])


def test_the_aov_sum_is_the_image():
    img = pm.render(plane_scene([POINT, RECT]))
    total = img.aovs["ambient"] + img.aovs["diffuse"] + img.aovs["specular"] + img.aovs["emission"]
    np.testing.assert_allclose(total, img.rgb, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("bad", [["bogus"], ["depth", "diffuse", "speculr"], [3]])
def test_unknown_aov_names_are_errors(bad):
    with pytest.raises(PhotometriaError, match="aov"):
        pm.render(plane_scene([POINT]), aovs=bad)


def test_a_single_aov_name_is_one_name():
    img = pm.render(plane_scene([POINT]), aovs="depth")
    assert img.aovs.computed == ("depth",)


def test_an_aov_the_renderer_does_not_make_is_an_error():
    with pytest.raises(PhotometriaError, match="not produced by the raster renderer"):
        pm.render(plane_scene([POINT]), aovs=["variance"])
    with pytest.raises(PhotometriaError, match="not produced by the path renderer"):
        pm.render(plane_scene([POINT]), renderer="path", spp=1, aovs=["diffuse"])


# ---------------------------------------------------------------------------------------------
# parameters by name
# ---------------------------------------------------------------------------------------------

def test_with_values_sets_every_table():
    scene = plane_scene([POINT, SPOT])
    new = scene.with_values({"camera.fov": 30, "render.width": 20, "ambient.intensity": 2.0,
                             "lights.1.outer_angle": 40, "materials.m.p": 5, "objects.0.size": 3.0,
                             "objects.1.translate": [0, 1, 0], "objects.1.shading": "flat"})
    assert new.camera.fov == 30 and new.render.width == 20 and new.ambient.intensity == 2.0
    assert new.lights[1].outer_angle == 40 and new.materials["m"].p == 5
    assert new.objects[0].params["size"] == 3.0 and new.objects[1].translate == (0, 1, 0)
    assert new.objects[1].shading == "flat"
    assert scene.camera.fov == 50 and scene.materials["m"].p == 20.5  # the original is unchanged
    assert new.lights[0] is scene.lights[0]  # what a change does not touch keeps its identity


def test_kd_left_at_its_default_ka_follows_it():
    scene = pm.Scene(materials={"a": pm.Material(kd=0.5), "b": pm.Material(kd=0.5, ka=0.1)})
    new = scene.with_values({"materials.a.kd": [0.1, 0.2, 0.3], "materials.b.kd": 0.9})
    assert new.materials["a"].ka == (0.1, 0.2, 0.3)
    assert new.materials["b"].ka == (0.1, 0.1, 0.1)
    # Still the default after other keys change; an explicit ka never follows, even once equal to kd.
    again = new.with_values({"materials.a.p": 4, "materials.b.kd": 0.1}).with_values(
        {"materials.a.kd": 0.7, "materials.b.kd": 0.6})
    assert again.materials["a"].ka == (0.7, 0.7, 0.7)
    assert again.materials["b"].ka == (0.1, 0.1, 0.1)


def test_a_light_can_change_type():
    scene = plane_scene([POINT])
    new = scene.with_values({"lights.0.type": "spot"})
    assert isinstance(new.lights[0], pm.SpotLight) and new.lights[0].position == POINT.position
    with pytest.raises(PhotometriaError, match="cannot become"):
        scene.with_values({"lights.0.type": "area"})


def test_an_object_can_change_shape_keeping_the_size_keys_both_have():
    scene = pm.Scene(objects=(pm.Object(shape="sphere", params={"radius": 0.6, "segments": 12}),))
    cylinder = scene.with_values({"objects.0.shape": "cylinder"}).objects[0]
    assert cylinder.shape == "cylinder" and cylinder.params == {"radius": 0.6, "height": 1.0, "segments": 12}
    cube = scene.with_values({"objects.0.shape": "cube"}).objects[0]
    assert cube.params == {"size": 1.0}
    # Back to a sphere: the radius the cube never had is the sphere's default again.
    assert scene.with_values({"objects.0.shape": "cube"}).with_values(
        {"objects.0.shape": "sphere"}).objects[0].params == {"radius": 1.0, "segments": 64}
    # A plane's one segment is too few for a cylinder: it gets the cylinder's default.
    plane = pm.Scene(objects=(pm.Object(shape="plane", params={"size": 2.0, "segments": 1}),))
    assert plane.with_values({"objects.0.shape": "cylinder"}).objects[0].params["segments"] == 64
    with pytest.raises(PhotometriaError, match="unknown shape 'blob'"):
        scene.with_values({"objects.0.shape": "blob"})


def test_an_area_light_can_change_shape_and_a_polygon_starts_as_the_rectangle():
    rect = pm.AreaLight(shape="rectangle", center=(0.5, 2.0, 0.5), u=(1.0, 0.0, 0.0), v=(0.0, 0.0, 2.0),
                        intensity=3.0)
    scene = pm.Scene(lights=(rect,))
    poly = scene.with_values({"lights.0.shape": "polygon"}).lights[0]
    # The corners center ± u/2 ± v/2, counter-clockwise about u × v = (0, −2, 0): the same emitter.
    assert poly.shape == "polygon" and np.allclose(poly.vertices, [(0, 2, -0.5), (1, 2, -0.5), (1, 2, 1.5), (0, 2, 1.5)])
    e1, e2 = np.subtract(poly.vertices[1], poly.vertices[0]), np.subtract(poly.vertices[2], poly.vertices[1])
    assert np.cross(e1, e2) @ np.cross(rect.u, rect.v) > 0
    back = scene.with_values({"lights.0.shape": "polygon"}).with_values({"lights.0.shape": "disk"}).lights[0]
    assert back.shape == "disk" and back.vertices is None


@pytest.mark.parametrize("path, value, message", [
    ("materials.m.pp", 3, 'did you mean "p"'),
    ("materials.jad.p", 3, "unknown material 'jad'"),
    ("lights.5.intensity", 1, "there is no light 5"),
    ("lights.x.intensity", 1, "not a light number"),
    ("lights.0.intensty", 1, 'did you mean "intensity"'),
    ("lights.0.intensity", -1, "lights.0.intensity = -1"),
    ("camra.fov", 30, 'did you mean "camera"'),
    ("camera.fov", 180, "camera.fov"),
    ("render.shading", "gourd", "gouraud"),
    ("objects.0.radius", 1, "unknown object key"),
    ("objects.1.material", "nope", "unknown material"),
    ("materials.m", 1, "materials.NAME.KEY"),
    ("render..width", 1, "not a parameter path"),
    ("lights.0.position", [1, 2], "lights.0.position"),
    ("lights.0.type", [1], "unknown light type"),
    ("objects.0.material", {"bogus": 1}, "unknown key 'bogus'"),
    ("objects.0.material", {"kd": -1}, "objects.0.material.kd"),
])
def test_bad_paths_and_values_are_errors(path, value, message):
    with pytest.raises(PhotometriaError, match=message.replace("(", r"\(").replace(".", r"\.")):
        plane_scene([POINT]).with_values({path: value})


def test_parse_value_reads_toml_and_bare_words():
    assert parse_value("[1, 2, 3]") == [1, 2, 3]
    assert parse_value("40") == 40 and parse_value("0.5") == 0.5 and parse_value("true") is True
    assert parse_value('"phong"') == "phong" and parse_value("blinn-phong") == "blinn-phong"
    assert parse_assignment("lights.0.position=[1,2,3]") == ("lights.0.position", [1, 2, 3])
    with pytest.raises(PhotometriaError, match="PATH=VALUE"):
        parse_assignment("lights.0.position")
    with pytest.raises(PhotometriaError, match="not a value"):
        parse_value("[1, 2")


def test_every_listed_path_can_be_set_to_its_own_value():
    scene = load_any(None)
    paths = parameter_paths(scene)
    assert "materials.jade.p" in paths and "lights.0.position" in paths and "render.shading" in paths
    for path, value in paths.items():
        if path.endswith(".mesh") or value is None:
            continue
        again = scene.with_values({path: value})
        assert parameter_paths(again)[path] == value, path


# ---------------------------------------------------------------------------------------------
# --set on the command line
# ---------------------------------------------------------------------------------------------

def _cli(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "photometria", *args], capture_output=True, text=True)


def test_cli_set_changes_the_render(tmp_path):
    from photometria.io.images import read_pfm
    a, b = tmp_path / "a.pfm", tmp_path / "b.pfm"
    base = ["render", "--width", "40", "--height", "30", "-q"]
    assert _cli(*base, "-o", str(a)).returncode == 0
    run = _cli(*base, "--set", "lights.0.intensity=0", "--set", "lights.1.intensity=0", "--set",
               "lights.2.intensity=0", "--set", "render.background=[0,0,0]", "-o", str(b))
    assert run.returncode == 0, run.stderr
    lit, dark = read_pfm(a), read_pfm(b)
    # With every light off, only the ambient term ka·ca is left: less light everywhere, none added.
    assert (dark <= lit + 1e-7).all() and dark.sum() < 0.5 * lit.sum()
    expected = pm.render(load_any(None).with_values({f"lights.{i}.intensity": 0 for i in range(3)} |
                                                    {"render.background": [0, 0, 0]}), width=40, height=30)
    np.testing.assert_allclose(dark, expected.rgb, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("arg, message", [
    ("lights.0.intensity=-1", "lights.0.intensity = -1"),
    ("materials.jde.p=3", 'did you mean "jade"'),
    ("lights.0.position", "PATH=VALUE"),
    ("render.width=[1,", "not a value"),
    ("objects.0.material={bogus=1}", "unknown key 'bogus'"),
    ("lights.0.type=[1]", "unknown light type"),
])
def test_cli_bad_set_is_one_line_and_exit_2(tmp_path, arg, message):
    out = tmp_path / "x.png"
    run = _cli("render", "--set", arg, "-q", "-o", str(out))
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert lines[-1].startswith("photometria: error: ") and message in lines[-1], lines
    assert "Traceback" not in run.stderr and not out.exists()
