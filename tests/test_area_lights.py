"""Area lights against closed forms and independent numerical integrals (docs/lights/point.md, docs/models/lambert.md; issue 3).

The raster renderer's area-light terms claim to be exact (diffuse: Lambert's polygon formula,
disks by their contour integral; Phong: Arvo's moments) or within 1% (Blinn-Phong: adaptive
quadrature). These tests hold them to that with references written here from the definitions:
the parallel-rectangle form factor (Hottel's corner formula), the disk on its axis
E = πL·sin²α, and brute-force midpoint integration over the light's area.
"""

import math

import numpy as np
import pytest

import photometria as pm
from photometria.shading.lights.area import AreaLightBuilder
from photometria.shading import area_exact as AE
from photometria.shading.records import MODEL_BLINN_PHONG, MODEL_PHONG


# ---------------------------------------------------------------- references (numpy, independent)

def corner_form_factor(a, b, h):
    """Differential area to a parallel a×b rectangle with one corner above it at height h."""
    A, B = a / h, b / h
    return (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
            + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B))) / (2 * math.pi)


def rectangle_illuminance(x, z, x0, x1, z0, z1, h, L):
    """E at (x, 0, z) from a downward rectangle [x0, x1]×[z0, z1] at height h (superposed corners)."""
    def g(a, b):
        return math.copysign(1, a) * math.copysign(1, b) * corner_form_factor(abs(a), abs(b), h)
    return math.pi * L * (g(x1 - x, z1 - z) - g(x0 - x, z1 - z) - g(x1 - x, z0 - z) + g(x0 - x, z0 - z))


def clip(P, x, m):
    """The part of polygon P (world points) where m·(y − x) ≥ 0."""
    out = []
    for k in range(len(P)):
        a, b = P[k], P[(k + 1) % len(P)]
        da, db = m @ (a - x), m @ (b - x)
        if da >= 0:
            out.append(a)
        if (da >= 0) != (db >= 0):
            out.append(a + da / (da - db) * (b - a))
    return np.array(out)


def brute_integrals(poly, x, n, v, model, p, normalized, m=1200):
    """∫ max(0, n·u) dω and the specular integral over a planar polygon, by midpoint rule on m²
    sub-triangles of each fan triangle (area measure, Jacobian |N·u|/d²). The polygon is first
    cut where the integrands switch off (the horizon; for Phong also r·u = 0), so the midpoint
    rule only ever sees smooth integrands."""
    P = clip(np.asarray(poly, dtype=float), x, n)
    if len(P) < 3:
        return 0.0, 0.0
    d_only, _ = _midpoint(P, x, n, v, model, p, normalized, m)
    if model == "phong":
        P = clip(P, x, 2 * (n @ v) * n - v)
        if len(P) < 3:
            return d_only, 0.0
    _, s_only = _midpoint(P, x, n, v, model, p, normalized, m)
    return d_only, s_only


def _midpoint(P, x, n, v, model, p, normalized, m):
    i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    lower = i + j < m
    upper = i + j < m - 1
    s = np.concatenate([(i[lower] + 1 / 3) / m, (i[upper] + 2 / 3) / m])
    t = np.concatenate([(j[lower] + 1 / 3) / m, (j[upper] + 2 / 3) / m])
    tot_d = tot_s = 0.0
    for k in range(1, len(P) - 1):
        A, B, C = P[0], P[k], P[k + 1]
        y = A + s[:, None] * (B - A) + t[:, None] * (C - A)
        nl = np.cross(B - A, C - A)
        area = 0.5 * np.linalg.norm(nl)
        nl /= 2 * area
        d = y - x
        dist = np.linalg.norm(d, axis=1)
        u = d / dist[:, None]
        w = np.abs(u @ nl) / dist ** 2 * (area / len(s))
        cn = u @ n
        up = cn > 0
        tot_d += np.sum((cn * w)[up])
        if model == "phong":
            r = 2 * (n @ v) * n - v
            lobe = np.maximum(u @ r, 0) ** p * (u @ r > 0)
        else:
            h = u + v
            h /= np.linalg.norm(h, axis=1)[:, None]
            lobe = np.maximum(h @ n, 0) ** p * (h @ n > 0)
        f = lobe * (cn if normalized else 1.0)
        tot_s += np.sum((f * w)[up])
    return tot_d, tot_s


def camera_hits_floor(cam, W, H):
    """World hit points on y = 0 of every pixel centre's ray (docs/renderers/raster.md mapping)."""
    f, r, u = (np.asarray(a) for a in cam.basis())
    t = math.tan(math.radians(cam.fov) / 2)
    i, j = np.meshgrid(np.arange(W), np.arange(H))
    px = (2 * (i + 0.5) / W - 1) * t * W / H
    py = (1 - 2 * (j + 0.5) / H) * t
    d = f + px[..., None] * r + py[..., None] * u
    eye = np.asarray(cam.position)
    s = -eye[1] / d[..., 1]
    return eye + s[..., None] * d


def one_light(light, **rec_only):
    b = AreaLightBuilder()
    b.add_light(light)
    arrays = b.arrays()
    return arrays["area_lights"][0], arrays["area_vertices"], arrays["area_tris"]


# ---------------------------------------------------------------- end to end, exact diffuse

FLOOR = pm.Object(shape="plane", params={"size": 6.0}, material=pm.Material(kd=0.5))
SIDE_CAMERA = pm.Camera(position=(0.3, 1.2, 3.0), look_at=(0.0, 0.0, 0.0), fov=60)


@pytest.mark.parametrize("shadows", [True, False])
def test_rectangle_illuminance_equals_the_form_factor_at_every_pixel(shadows):
    L = 3.0
    h = 2.0
    light = pm.AreaLight(shape="rectangle", center=(0.2, h, -0.1), u=(1.4, 0, 0), v=(0, 0, 0.8), intensity=L)
    scene = pm.Scene(camera=SIDE_CAMERA, lights=[light], objects=[FLOOR],
                     render=pm.RenderSettings(width=40, height=30, shadows=shadows))
    img = pm.render(scene)
    X = camera_hits_floor(scene.camera, 40, 30)
    E = img.aovs["illuminance"][..., 0]
    checked = 0
    for j in range(30):
        for i in range(40):
            x, z = X[j, i, 0], X[j, i, 2]
            if not (np.isfinite(x) and abs(x) < 2.9 and abs(z) < 2.9) or X[j, i, 1] != X[j, i, 1]:
                continue
            ref = rectangle_illuminance(x, z, 0.2 - 0.7, 0.2 + 0.7, -0.1 - 0.4, -0.1 + 0.4, h, L)
            # float32 output: 1e-4 relative is far above its rounding (6e-8).
            assert E[j, i] == pytest.approx(ref, rel=1e-4), (i, j)
            assert img.rgb[j, i, 0] == pytest.approx(0.5 / math.pi * ref, rel=1e-4)
            checked += 1
    assert checked > 300


def test_rectangle_light_is_a_lambert_first_law_light():
    light = pm.AreaLight(shape="rectangle", center=(0, 2, 0), u=(1, 0, 0), v=(0, 0, 1), intensity=2.0)
    base = dict(camera=SIDE_CAMERA, objects=[FLOOR], render=pm.RenderSettings(width=24, height=18))
    one = pm.render(pm.Scene(lights=[light], **base)).aovs["illuminance"]
    two = pm.render(pm.Scene(lights=[light, light], **base)).aovs["illuminance"]
    np.testing.assert_allclose(two, 2 * one, rtol=1e-6)


@pytest.mark.parametrize("h,R", [(1.0, 0.5), (0.3, 2.0), (2.0, 0.1)])
def test_disk_on_its_axis(h, R):
    rec, verts, tris = one_light(pm.AreaLight(shape="disk", center=(0, h, 0), normal=(0, -1, 0), radius=R))
    I1 = AE.disk_projected_solid_angle(rec, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    sin2 = R * R / (R * R + h * h)
    assert I1 == pytest.approx(math.pi * sin2, rel=1e-10)  # E/L = π sin²α


def test_disk_off_axis_and_tilted_matches_a_numerical_integral():
    R = 0.6
    rec, verts, tris = one_light(pm.AreaLight(shape="disk", center=(0.3, 1.0, -0.2), normal=(0.4, -1, 0.3), radius=R))
    c = np.array([0.3, 1.0, -0.2])
    nl = np.array([0.4, -1, 0.3]) / np.linalg.norm([0.4, -1, 0.3])
    e1 = np.cross([1.0, 0, 0], nl); e1 /= np.linalg.norm(e1)
    e2 = np.cross(nl, e1)
    # Polar midpoint rule on the disk itself (no polygon): fine enough for 1e-5.
    nr, nt = 1200, 1200
    rr = (np.arange(nr) + 0.5) / nr * R
    tt = (np.arange(nt) + 0.5) / nt * 2 * np.pi
    Rg, Tg = np.meshgrid(rr, tt)
    y = c + Rg[..., None] * (np.cos(Tg)[..., None] * e1 + np.sin(Tg)[..., None] * e2)
    dA = Rg * (R / nr) * (2 * np.pi / nt)
    rng = np.random.default_rng(3)
    for _ in range(4):
        x = np.array([rng.uniform(-1, 1), 0.0, rng.uniform(-1, 1)])
        n = rng.normal(size=3); n[1] = abs(n[1]) + 0.2; n /= np.linalg.norm(n)
        d = y - x
        dist = np.linalg.norm(d, axis=-1)
        u = d / dist[..., None]
        cos_l = -(u @ nl)
        ref = np.sum(np.maximum(u @ n, 0) * np.maximum(cos_l, 0) / dist ** 2 * dA)
        got = AE.disk_projected_solid_angle(rec, *x, *n)
        assert got == pytest.approx(ref, rel=1e-4)


# ---------------------------------------------------------------- horizon clipping and specular terms

RECT = pm.AreaLight(shape="rectangle", center=(0.3, 1.0, 0.2), u=(1.2, 0, 0.3), v=(0, 0.2, 0.8))
# A vertical light standing on the floor, half of it below a tilted receiver's horizon.
STANDING = pm.AreaLight(shape="rectangle", center=(0.0, 0.3, -1.0), u=(1.0, 0, 0), v=(0, 1.2, 0))


def _cases(seed, count):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        x = rng.normal(size=3) * 0.4
        x[1] = 0.0
        n = rng.normal(size=3); n[1] = abs(n[1]) + 0.3; n /= np.linalg.norm(n)
        v = rng.normal(size=3); v[1] = abs(v[1]); v /= np.linalg.norm(v)
        if n @ v < 0:
            v = -v
        out.append((x, n, v))
    return out


@pytest.mark.parametrize("light", [RECT, STANDING], ids=["above", "straddling-horizon"])
@pytest.mark.parametrize("model,p,normalized,tol", [
    ("phong", 1, False, 1e-4), ("phong", 8, True, 1e-4), ("phong", 20, False, 1e-4), ("phong", 20, True, 1e-4),
    ("phong", 12.5, True, 1e-3),          # non-integer exponent: quadrature, documented 0.1%
    # Blinn-Phong by quadrature: the issue asks 1%; the error budget is 0.1% (QUAD_TOL), plus the
    # reference's 2e-5, so 2e-3 catches a quadrature that lost its accuracy.
    ("blinn-phong", 8, False, 2e-3), ("blinn-phong", 30, True, 2e-3),
])
def test_area_terms_match_brute_force(light, model, p, normalized, tol):
    rec, verts, tris = one_light(light)
    sc = AE.make_scratch(64, 4)
    code = MODEL_PHONG if model == "phong" else MODEL_BLINN_PHONG
    poly = verts
    for x, n, v in _cases(7, 3):
        d, s = AE.area_light_integrals(rec, verts, tris, *x, *n, *v, code, float(p), normalized, sc)
        bd, bs = brute_integrals(poly, x, n, v, model, p, normalized)
        if bd == 0:
            assert d == 0
            continue
        # The midpoint reference (m = 1200) converges as 1/m²: measured within 2e-5 of its limit.
        assert d == pytest.approx(bd, rel=1e-4)
        if bs > 1e-9:
            assert s == pytest.approx(bs, rel=tol)


# ---------------------------------------------------------------- shadows, visibility, emitters

def _occluder_scene(**render):
    light = pm.AreaLight(shape="rectangle", center=(0, 2.0, 0), u=(0.6, 0, 0), v=(0, 0, 0.6), intensity=4.0)
    blocker = pm.Object(shape="plane", params={"size": 0.8}, translate=(0, 1.0, 0), material=pm.Material(kd=0.0, ka=0.0))
    cam = pm.Camera(position=(0, 0.5, 2.5), look_at=(0, 0, 0), fov=70)  # under the blocker
    return pm.Scene(camera=cam, lights=[light], objects=[FLOOR, blocker], ambient=pm.AmbientLight(intensity=0.1),
                    render=pm.RenderSettings(width=48, height=48, **render))


def test_umbra_gets_only_ambient_and_far_floor_is_unshadowed():
    img = pm.render(_occluder_scene())
    free = pm.render(_occluder_scene(shadows=False))
    X = camera_hits_floor(_occluder_scene().camera, 48, 48)
    diffuse, ambient = img.aovs["diffuse"][..., 0], img.aovs["ambient"][..., 0]
    # A floor point is in the umbra when every segment to the light (half-size 0.3, height 2)
    # crosses the blocker (half-size 0.4, height 1): |x|, |z| < 2·0.4 − 0.3 = 0.5.
    umbra = (np.abs(X[..., 0]) < 0.45) & (np.abs(X[..., 2]) < 0.45)
    assert umbra.sum() >= 4
    assert np.all(diffuse[umbra] == 0.0)
    assert np.allclose(ambient[umbra], 0.5 * 0.1)
    # Beyond |x| or |z| = 0.4 + (0.4 + 0.3) = 1.1 no segment meets the blocker: the ratio is exactly 1.
    lit = np.maximum(np.abs(X[..., 0]), np.abs(X[..., 2])) > 1.15
    visible_floor = lit & (np.abs(X[..., 0]) < 2.9) & (np.abs(X[..., 2]) < 2.9)
    assert visible_floor.sum() > 30
    np.testing.assert_array_equal(img.rgb[visible_floor], free.rgb[visible_floor])


def test_soft_shadows_are_deterministic_and_thread_independent():
    a = pm.render(_occluder_scene(threads=1)).rgb
    b = pm.render(_occluder_scene(threads=2)).rgb
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("two_sided", [False, True])
def test_area_light_is_seen_with_its_radiance_and_is_black_behind(two_sided):
    light = pm.AreaLight(shape="rectangle", center=(0, 0, 0), u=(2, 0, 0), v=(0, 2, 0), intensity=5.0,
                         color=(1, 0.5, 0.25), two_sided=two_sided)  # normal u × v = +Z
    front = pm.Scene(camera=pm.Camera(position=(0, 0, 3), look_at=(0, 0, 0)), lights=[light],
                     render=pm.RenderSettings(width=9, height=9))
    back = pm.Scene(camera=pm.Camera(position=(0, 0, -3), look_at=(0, 0, 0)), lights=[light],
                    render=pm.RenderSettings(width=9, height=9))
    np.testing.assert_allclose(pm.render(front).rgb[4, 4], [5.0, 2.5, 1.25], rtol=1e-7)
    expect_back = [5.0, 2.5, 1.25] if two_sided else [0, 0, 0]
    np.testing.assert_allclose(pm.render(back).rgb[4, 4], expect_back, rtol=1e-7)


def test_emitting_object_lights_like_the_same_area_light():
    """A plane of emission L facing down equals a [[lights]] rectangle of the same place and radiance."""
    emitter = pm.Object(shape="plane", params={"size": 1.0}, rotate=(180, 0, 0), translate=(0, 2, 0),
                        material=pm.Material(kd=0.0, ka=0.0, emission=3.0))
    rect = pm.AreaLight(shape="rectangle", center=(0, 2, 0), u=(1, 0, 0), v=(0, 0, 1), intensity=3.0)
    base = dict(camera=SIDE_CAMERA, render=pm.RenderSettings(width=32, height=24))
    a = pm.render(pm.Scene(objects=[FLOOR, emitter], **base)).aovs["illuminance"]
    b = pm.render(pm.Scene(objects=[FLOOR], lights=[rect], **base)).aovs["illuminance"]
    floor = b[..., 0] > 0
    assert floor.sum() > 200
    np.testing.assert_allclose(a[floor], b[floor], rtol=1e-9)


@pytest.mark.parametrize("sides,model", [(110, None), (400, None), (20, "phong"), (20, "blinn-phong")])
def test_many_sided_polygon_lights_render(sides, model):
    """Polygons of any vertex count fit the work arrays (a 110-gon once overflowed them), and the
    light's own black surface under a model override costs nothing and divides by nothing."""
    ang = 2 * np.pi * np.arange(sides) / sides
    verts = [(0.6 * math.cos(a), 2.0, -0.6 * math.sin(a)) for a in ang]  # clockwise from above: faces down
    light = pm.AreaLight(shape="polygon", vertices=verts, intensity=2.0)
    scene = pm.Scene(camera=pm.Camera(position=(0, 1, 5), look_at=(0, 0, 0)), lights=[light], objects=[FLOOR],
                     render=pm.RenderSettings(width=24, height=18))
    overrides = {"model": model} if model else {}
    img = pm.render(scene, **overrides)
    assert np.isfinite(img.rgb).all()
    # Straight below the centre the inscribed N-gon gives about the circumscribing disk's
    # πL·sin²α scaled by their area ratio N·sin(2π/N)/(2π); the area it lacks lies at the rim,
    # where it counts a little less, hence 3e-3 (1.4e-3 measured at N = 20).
    rec, verts_, tris = one_light(light)
    I1 = AE.projected_solid_angle(verts_ - 0.0, len(verts_), 0.0, 1.0, 0.0)
    disk = math.pi * 0.36 / (0.36 + 4.0) * sides * math.sin(2 * math.pi / sides) / (2 * math.pi)
    assert I1 == pytest.approx(disk, rel=3e-3)


def test_degenerate_emitter_triangles_emit_nothing_and_divide_by_nothing():
    """A torus emitter of (almost) zero major radius has zero-area triangles (found by fuzzing):
    they must neither emit nor raise, in either renderer."""
    torus = pm.Object(shape="torus", params={"major_radius": 6e-96, "minor_radius": 0.1, "segments": 8},
                      translate=(0, 0.5, 0), material=pm.Material(kd=0.3, emission=2.0, model="blinn-phong", p=50))
    scene = pm.Scene(camera=pm.Camera(position=(0, 1, 3), look_at=(0, 0.3, 0)), objects=[FLOOR, torus],
                     render=pm.RenderSettings(width=16, height=12))
    for renderer in ("raster", "path"):
        img = pm.render(scene, renderer=renderer, spp=4)
        assert np.isfinite(img.rgb).all() and img.rgb.max() > 0
