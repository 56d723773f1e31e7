"""Diffuse textures (OBJ map_Kd, glTF baseColorTexture): bilinear lookups with wrap modes, sRGB
decoding, and the raster renderer's albedo/diffuse AOVs against an independent per-pixel
reference (the pixel's ray hit on the quad → its perspective-correct (u, v) → a numpy bilinear
lookup)."""

import base64
import io
import json
import math

import numpy as np
import pytest
from PIL import Image as PILImage

import photometria as pm
from photometria.errors import PhotometriaError, PhotometriaWarning
from photometria.image import srgb_decode
from photometria.io.meshes import load_mesh
from photometria.shading.texture import (WRAP_CLAMP, WRAP_MIRRORED, WRAP_REPEAT, Texture, pack_textures,
                                         sample_texture, texture_kd)


# ------------------------------------------------------------------------- an independent reference

def ref_wrap(i, n, mode):
    if mode == WRAP_CLAMP:
        return np.clip(i, 0, n - 1)
    if mode == WRAP_MIRRORED:
        m = np.mod(i, 2 * n)
        return np.where(m < n, m, 2 * n - 1 - m)
    return np.mod(i, n)


def ref_bilinear(rgb, u, v, ws=WRAP_REPEAT, wt=WRAP_REPEAT):
    """OpenGL GL_LINEAR at (u, v) arrays, (0, 0) the top-left corner of ``rgb`` (H, W, 3)."""
    H, W = rgb.shape[:2]
    x = np.asarray(u, dtype=np.float64) * W - 0.5
    y = np.asarray(v, dtype=np.float64) * H - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    i0, i1 = ref_wrap(x0, W, ws), ref_wrap(x0 + 1, W, ws)
    j0, j1 = ref_wrap(y0, H, wt), ref_wrap(y0 + 1, H, wt)
    c = rgb.astype(np.float64)
    return ((1 - fx) * (1 - fy) * c[j0, i0] + fx * (1 - fy) * c[j0, i1]
            + (1 - fx) * fy * c[j1, i0] + fx * fy * c[j1, i1])


def lookup(tex, u, v):
    textures, info = pack_textures([tex])
    return np.array(sample_texture(textures, info, 0, u, v))


TEX2 = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                 [[0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]], dtype=np.float32)  # top row red, green


# ------------------------------------------------------------------------- sampling

def test_bilinear_is_exact_on_a_2x2_texture():
    t = Texture(TEX2, WRAP_CLAMP, WRAP_CLAMP)
    # Texel centres give the texels themselves; (0, 0) is the top-left.
    assert np.allclose(lookup(t, 0.25, 0.25), [1, 0, 0])
    assert np.allclose(lookup(t, 0.75, 0.25), [0, 1, 0])
    assert np.allclose(lookup(t, 0.25, 0.75), [0, 0, 1])
    assert np.allclose(lookup(t, 0.75, 0.75), [1, 1, 1])
    # The centre of the image is the mean of the four; half-way along the top row, red + green.
    assert np.allclose(lookup(t, 0.5, 0.5), [0.5, 0.5, 0.5])
    assert np.allclose(lookup(t, 0.5, 0.25), [0.5, 0.5, 0.0])
    # A quarter of the way from the red centre to the green one and to the blue one.
    w = np.array([0.75 * 0.75, 0.25 * 0.75, 0.75 * 0.25, 0.25 * 0.25])
    expect = w[0] * TEX2[0, 0] + w[1] * TEX2[0, 1] + w[2] * TEX2[1, 0] + w[3] * TEX2[1, 1]
    assert np.allclose(lookup(t, 0.375, 0.375), expect, atol=1e-12)
    # Clamped: outside the image the edge texels hold.
    assert np.allclose(lookup(t, -3.0, 0.25), [1, 0, 0])
    assert np.allclose(lookup(t, 0.1, 0.1), [1, 0, 0])


@pytest.mark.parametrize("mode", [WRAP_REPEAT, WRAP_CLAMP, WRAP_MIRRORED])
def test_wrap_modes_match_the_reference(mode):
    rng = np.random.default_rng(1)
    rgb = rng.random((3, 5, 3)).astype(np.float32)
    t = Texture(rgb, mode, mode)
    u = rng.uniform(-3, 4, 200)
    v = rng.uniform(-3, 4, 200)
    got = np.array([lookup(t, a, b) for a, b in zip(u, v)])
    assert np.allclose(got, ref_bilinear(rgb, u, v, mode, mode), atol=1e-6)


def test_wrap_mode_values():
    t_rep = Texture(TEX2, WRAP_REPEAT, WRAP_REPEAT)
    t_mir = Texture(TEX2, WRAP_MIRRORED, WRAP_MIRRORED)
    t_cl = Texture(TEX2, WRAP_CLAMP, WRAP_CLAMP)
    # Repeat: period 1; at u = 0 (the left edge) the blend of the right and left columns.
    assert np.allclose(lookup(t_rep, 1.25, 2.25), [1, 0, 0])
    assert np.allclose(lookup(t_rep, 0.0, 0.25), [0.5, 0.5, 0])
    # Mirrored: the image flipped in [1, 2] — u = 1.25 is the right column; u = 0 the left one.
    assert np.allclose(lookup(t_mir, 1.25, 0.25), [0, 1, 0])
    assert np.allclose(lookup(t_mir, 0.0, 0.25), [1, 0, 0])
    assert np.allclose(lookup(t_mir, -0.25, 0.25), [1, 0, 0])
    assert np.allclose(lookup(t_cl, 1.0, 0.25), [0, 1, 0])
    # Different modes per axis (wrap_s for u, wrap_t for v).
    t_mixed = Texture(TEX2, WRAP_CLAMP, WRAP_REPEAT)
    assert np.allclose(lookup(t_mixed, 5.0, 1.25), [0, 1, 0])
    # Huge and non-finite coordinates stay finite.
    assert np.all(np.isfinite(lookup(t_rep, 1e300, -1e300)))
    assert np.all(np.isfinite(lookup(t_mir, float("nan"), float("inf"))))


def test_texture_kd_hook():
    textures, info = pack_textures([Texture(TEX2), Texture(TEX2[::-1].copy())])
    out = np.zeros(3)
    texture_kd(textures, info, 1, 0.25, 0.25, out)
    assert np.allclose(out, [0, 0, 1])
    texture_kd(textures, info, -1, 0.25, 0.25, out)
    assert np.allclose(out, [1, 1, 1])


def png_bytes(rgb8) -> bytes:
    buf = io.BytesIO()
    PILImage.fromarray(np.asarray(rgb8, dtype=np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def test_srgb_is_decoded_at_load(tmp_path):
    from photometria.shading.texture import load_texture
    p = tmp_path / "grey.png"
    p.write_bytes(png_bytes(np.full((2, 2, 3), 188)))
    t = load_texture(p)
    assert t.rgb.dtype == np.float32
    assert np.allclose(t.rgb, 0.5, atol=0.005)  # sRGB 188/255 is linear 0.5029
    assert np.allclose(t.rgb, srgb_decode(188 / 255.0), atol=1e-6)
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    with pytest.raises(PhotometriaError) as e:
        load_texture(bad)
    assert "bad.png" in str(e.value.file)


# ------------------------------------------------------------------------- an OBJ quad, rendered

# A square in z = 0 with vt spanning 2 periods in u and 1.5 in v (repeat), seen obliquely.
QUAD_OBJ = """mtllib quad.mtl
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 2 0
vt 2 1.5
vt 0 1.5
vn 0 0 1
usemtl tex
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""
TEX8 = np.array([[[200, 30, 10], [10, 220, 40], [90, 90, 250], [255, 255, 255]],
                 [[0, 0, 0], [120, 60, 200], [30, 250, 130], [180, 180, 20]],
                 [[60, 140, 10], [250, 100, 100], [5, 5, 60], [128, 200, 255]]], dtype=np.uint8)
CAMERA = pm.Camera(position=(0.8, -0.6, 2.2), look_at=(0.0, 0.1, 0.0), fov=70.0)
E = 2.5


def quad_files(tmp_path, mtl_extra="Kd 1 1 1\nKa 0 0 0\n", texture="checker.png"):
    (tmp_path / "quad.obj").write_text(QUAD_OBJ)
    (tmp_path / "quad.mtl").write_text(f"newmtl tex\n{mtl_extra}illum 1\nmap_Kd -s 1 1 1 {texture}\n")
    (tmp_path / "checker.png").write_bytes(png_bytes(TEX8))
    return tmp_path / "quad.obj"


def pixel_rays(camera, W, H):
    f, r, u = (np.asarray(a) for a in camera.basis())
    t = math.tan(math.radians(camera.fov) / 2)
    i, j = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    x = (2 * i / W - 1) * t * W / H
    y = (1 - 2 * j / H) * t
    d = f + x[..., None] * r + y[..., None] * u
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def quad_scene(obj_path, shading="phong", W=56, H=44):
    return pm.Scene(camera=CAMERA, lights=[pm.DirectionalLight(direction=(0, 0, -1), intensity=E)],
                    objects=[pm.Object(mesh=str(obj_path))],
                    render=pm.RenderSettings(width=W, height=H, shading=shading, shadows=False))


def test_obj_map_kd_albedo_and_diffuse_follow_the_texture(tmp_path):
    with pytest.warns(PhotometriaWarning, match="map_Kd options"):
        scene = quad_scene(quad_files(tmp_path))
        image = pm.render(scene)
    W, H = scene.render.width, scene.render.height
    d = pixel_rays(CAMERA, W, H)
    eye = np.asarray(CAMERA.position)
    t = -eye[2] / d[..., 2]
    X = eye + t[..., None] * d
    inside = (np.abs(X[..., 0]) < 0.97) & (np.abs(X[..., 1]) < 0.97) & (t > 0)
    assert inside.sum() > 500
    # The perspective-correct (u, v) of the hit point, in the top-left convention (v flipped).
    u = X[..., 0] + 1.0
    v = 1.0 - 0.75 * (X[..., 1] + 1.0)
    expect = ref_bilinear(srgb_decode(TEX8 / 255.0), u, v)
    albedo = image.aovs["albedo"]
    assert np.allclose(albedo[inside], expect[inside], rtol=1e-4, atol=1e-5)
    # Diffuse (classic Lambert, the light along −n): kd·tex·E/π.
    assert np.allclose(image.aovs["diffuse"][inside], expect[inside] * E / math.pi, rtol=1e-4, atol=1e-5)
    assert np.allclose(image.rgb[inside], expect[inside] * E / math.pi, rtol=1e-4, atol=1e-5)
    # The texture really varies over the image (not a constant kd).
    assert albedo[inside].std(axis=0).min() > 0.05
    # Off the quad: no albedo.
    miss = ~np.isfinite(image.aovs["depth"])
    assert miss.any() and np.all(albedo[miss] == 0)


def test_flat_and_gouraud_shading_use_the_texture(tmp_path):
    obj = quad_files(tmp_path)
    with pytest.warns(PhotometriaWarning):
        flat = pm.render(quad_scene(obj, "flat"))
        gouraud = pm.render(quad_scene(obj, "gouraud"))
    tex = srgb_decode(TEX8 / 255.0)
    # Flat: each triangle's albedo is the texture at its centroid's (u, v).
    cu = np.array([(0 + 2 + 2) / 3, (0 + 2 + 0) / 3])
    cv = 1.0 - np.array([(0 + 0 + 1.5) / 3, (0 + 1.5 + 1.5) / 3])
    centroid_kd = ref_bilinear(tex, cu, cv)
    hit = np.isfinite(flat.aovs["depth"])
    colours = np.unique(np.round(flat.aovs["albedo"][hit], 5), axis=0)
    assert len(colours) == 2
    assert all(np.abs(colours - c).max(axis=1).min() < 1e-4 for c in np.round(centroid_kd, 5))
    # Gouraud: lit at the vertices with their texels, interpolated.
    g = gouraud.aovs["albedo"][np.isfinite(gouraud.aovs["depth"])]
    corners = ref_bilinear(tex, np.array([0, 2, 2, 0.0]), 1.0 - np.array([0, 0, 1.5, 1.5]))
    assert g.min() >= corners.min() - 1e-5 and g.max() <= corners.max() + 1e-5


@pytest.mark.filterwarnings("ignore:.*map_Kd options")
def test_a_missing_map_kd_file_is_an_error(tmp_path):
    """A missing file is bad input (docs/errors.md); it used to be only a warning, easy to miss."""
    obj = quad_files(tmp_path, mtl_extra="Kd 0.3 0.6 0.9\n", texture="nowhere.png")
    with pytest.raises(PhotometriaError, match="map_Kd texture 'nowhere.png' not found") as e:
        load_mesh(obj)
    assert e.value.file.endswith(".mtl") and e.value.line is not None
    (tmp_path / "nowhere.png").mkdir()
    with pytest.raises(PhotometriaError, match="map_Kd texture 'nowhere.png' is a folder"):
        load_mesh(obj)


@pytest.mark.filterwarnings("ignore:.*map_Kd options")
def test_an_unreadable_map_kd_file_is_an_error(tmp_path):
    obj = quad_files(tmp_path)
    (tmp_path / "checker.png").write_bytes(b"\x89PNG broken")
    with pytest.raises(PhotometriaError) as e:
        load_mesh(obj)
    assert "checker.png" in str(e.value.file)


def test_obj_vertices_split_by_vt_and_kd_multiplies(tmp_path):
    # One position used with two texture coordinates becomes two vertices; Kd scales the texture.
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                    "vt 1 1\nvt 0.5 0.5\nusemtl a\nf 1/1 2/2 3/3\nf 2/5 4/4 3/3\n")
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 0.5 0.5 0.5\nmap_Kd t.png\n")
    (tmp_path / "t.png").write_bytes(png_bytes(TEX8))
    (part,) = load_mesh(tmp_path / "m.obj")
    assert part.vertices.shape == (5, 3) and part.uvs.shape == (5, 2)
    assert part.material.kd == (0.5, 0.5, 0.5) and part.material.kd_texture.width == 4
    # v flipped: vt (0, 1) is the top-left of the image.
    i = int(np.flatnonzero((part.vertices == [0, 1, 0]).all(axis=1))[0])
    assert np.allclose(part.uvs[i], [0, 0])


@pytest.mark.parametrize("normals", ["auto", "vertex"])
def test_texture_seams_do_not_split_computed_normals(tmp_path, normals):
    # Two triangles folded by 20° along a shared edge whose corners have different vt on each side:
    # the computed smooth normals are the same on both sides of the seam.
    (tmp_path / "s.obj").write_text("mtllib s.mtl\nv 0 0 0\nv 0 1 0\nv -1 0 0\nv 0.94 0 -0.34\n"
                                    "vt 0 0\nvt 0 1\nvt 1 0\nvt 0.5 0\nvt 0.5 1\nvt 1 1\nusemtl a\n"
                                    "f 3/3 1/1 2/2\nf 1/4 4/6 2/5\n")
    (tmp_path / "s.mtl").write_text("newmtl a\nmap_Kd t.png\n")
    (tmp_path / "t.png").write_bytes(png_bytes(TEX8))
    from photometria.geometry.build import build_object
    scene = pm.Scene(camera=CAMERA, objects=[pm.Object(mesh=str(tmp_path / "s.obj"), normals=normals)])
    (mesh,) = build_object(scene.objects[0], scene)
    assert mesh.positions.shape[0] == 6 and mesh.uvs.shape == (6, 2)
    for p in ([0, 0, 0], [0, 1, 0]):
        at = np.flatnonzero(np.abs(mesh.positions - p).max(axis=1) < 1e-12)
        assert len(at) == 2
        assert np.allclose(mesh.normals[at[0]], mesh.normals[at[1]])
        assert not np.allclose(mesh.uvs[at[0]], mesh.uvs[at[1]])


# ------------------------------------------------------------------------- glTF

def gltf_quad(tmp_path, wrap=(33071, 10497), factor=(1, 1, 1, 1), tex_coord=0):
    P = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float32)
    N = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    UV = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=np.float32)  # glTF: v = 0 at the top
    I = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint16)
    blob = P.tobytes() + N.tobytes() + UV.tobytes() + I.tobytes()
    views = [dict(buffer=0, byteOffset=0, byteLength=48), dict(buffer=0, byteOffset=48, byteLength=48),
             dict(buffer=0, byteOffset=96, byteLength=32), dict(buffer=0, byteOffset=128, byteLength=12)]
    acc = [dict(bufferView=0, componentType=5126, count=4, type="VEC3", min=[-1, -1, 0], max=[1, 1, 0]),
           dict(bufferView=1, componentType=5126, count=4, type="VEC3"),
           dict(bufferView=2, componentType=5126, count=4, type="VEC2"),
           dict(bufferView=3, componentType=5123, count=6, type="SCALAR")]
    png = "data:image/png;base64," + base64.b64encode(png_bytes(TEX8)).decode()
    doc = dict(asset=dict(version="2.0"), scene=0, scenes=[dict(nodes=[0])], nodes=[dict(mesh=0)],
               meshes=[dict(primitives=[dict(attributes=dict(POSITION=0, NORMAL=1, TEXCOORD_0=2), indices=3,
                                             material=0)])],
               materials=[dict(pbrMetallicRoughness=dict(baseColorFactor=list(factor),
                                                         baseColorTexture=dict(index=0, texCoord=tex_coord)))],
               textures=[dict(source=0, sampler=0)], images=[dict(uri=png)],
               samplers=[dict(wrapS=wrap[0], wrapT=wrap[1])],
               buffers=[dict(byteLength=len(blob), uri="data:application/octet-stream;base64,"
                             + base64.b64encode(blob).decode())],
               bufferViews=views, accessors=acc)
    path = tmp_path / "quad.gltf"
    path.write_text(json.dumps(doc))
    return path


def test_gltf_base_color_texture_from_a_data_uri(tmp_path):
    path = gltf_quad(tmp_path, factor=(0.5, 1.0, 1.0, 1.0))
    (part,) = load_mesh(path)
    tex = part.material.kd_texture
    assert tex is not None and (tex.width, tex.height) == (4, 3)
    assert (tex.wrap_s, tex.wrap_t) == (WRAP_CLAMP, WRAP_REPEAT)
    assert part.material.kd == (0.5, 1.0, 1.0)
    assert np.allclose(part.uvs, [[0, 1], [1, 1], [1, 0], [0, 0]])
    scene = pm.Scene(camera=CAMERA, lights=[pm.DirectionalLight(direction=(0, 0, -1), intensity=E)],
                     objects=[pm.Object(mesh=str(path))],
                     render=pm.RenderSettings(width=48, height=40, shading="phong", shadows=False))
    image = pm.render(scene)
    d = pixel_rays(CAMERA, 48, 40)
    eye = np.asarray(CAMERA.position)
    X = eye + (-eye[2] / d[..., 2])[..., None] * d
    inside = (np.abs(X[..., 0]) < 0.97) & (np.abs(X[..., 1]) < 0.97)
    u, v = (X[..., 0] + 1) / 2, 1 - (X[..., 1] + 1) / 2
    expect = ref_bilinear(srgb_decode(TEX8 / 255.0), u, v, WRAP_CLAMP, WRAP_REPEAT) * [0.5, 1.0, 1.0]
    assert np.allclose(image.aovs["albedo"][inside], expect[inside], rtol=1e-4, atol=1e-5)
    # The whole file as a scene (render scene.gltf) carries the texture too.
    from photometria.io.gltf_scene import load_gltf_scene
    gscene = load_gltf_scene(path)
    assert gscene.objects[0].material.kd_texture is tex or gscene.objects[0].material.kd_texture is not None
    assert gscene.objects[0].uvs is not None
    gimage = pm.render(gscene, width=48, height=40)
    assert gimage.aovs["albedo"][np.isfinite(gimage.aovs["depth"])].std(axis=0).min() > 0.02


def test_gltf_other_tex_coord_warns_untextured(tmp_path):
    path = gltf_quad(tmp_path, tex_coord=1)
    with pytest.warns(PhotometriaWarning, match="TEXCOORD_1"):
        (part,) = load_mesh(path)
    assert part.material.kd_texture is None and part.uvs is None


def test_gltf_bad_wrap_mode_is_an_error(tmp_path):
    path = gltf_quad(tmp_path, wrap=(1234, 10497))
    with pytest.raises(PhotometriaError, match="wrap"):
        load_mesh(path)


def test_path_tracer_uses_the_texture(tmp_path):
    """At max_depth = 1 the path tracer's image is the raster renderer's normalized one within
    Monte Carlo error; with a textured kd both must follow the texture (the mean over the quad
    and the bright/dark texels)."""
    with pytest.warns(PhotometriaWarning, match="map_Kd options"):
        scene = quad_scene(quad_files(tmp_path), W=28, H=22)
        raster = pm.render(scene, reflection="normalized")
        path = pm.render(scene, renderer="path", spp=64, max_depth=1, seed=3)
    hit = np.isfinite(raster.aovs["depth"])
    # Interior pixels only: the path tracer samples the whole pixel square, so a pixel on the quad's
    # outline is partly background there.
    inside = hit.copy()
    inside[1:-1, 1:-1] = (hit[1:-1, 1:-1] & hit[:-2, 1:-1] & hit[2:, 1:-1] & hit[1:-1, :-2] & hit[1:-1, 2:])
    inside[[0, -1], :] = False
    inside[:, [0, -1]] = False
    # A directional light and a Lambertian quad: every path sample of a pixel sees the same light,
    # so the only difference is where in the pixel the texture is read (the raster renderer at the
    # centre, the path tracer over the square). Over the quad's interior those average out to well
    # under 2%; an untextured kd of 1 would be off by the texture's mean, a factor of about 2.
    r = raster.rgb[inside].mean(axis=0)
    p = path.rgb[inside].mean(axis=0)
    np.testing.assert_allclose(p, r, rtol=0.02)
    # And per pixel the path albedo (first-hit kd, averaged over the pixel) is the texture's
    # average over the pixel: it must correlate strongly with the raster's centre lookup.
    a = raster.aovs["albedo"][inside][:, 0]
    b = path.aovs["albedo"][inside][:, 0]
    assert np.corrcoef(a, b)[0, 1] > 0.9
