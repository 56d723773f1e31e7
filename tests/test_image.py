"""Image, tone mapping, sRGB and the PNG/EXR/PFM writers (docs/images.md, docs/cli.md, docs/errors.md)."""

import io
import os

import numpy as np
import pytest
from PIL import Image as PILImage

from photometria.errors import PhotometriaError
from photometria.image import (Image, aov_path, aov_to_uint8, srgb_decode, srgb_encode, to_srgb8,
                               tonemap)
from photometria.io.images import (atomic_write, read_exr, read_pfm, read_png, write_exr,
                                   write_pfm, write_png)


def gradient(h=5, w=7):
    """Distinct values everywhere, so a flipped or transposed row order shows."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    return np.stack([x / w, y / h, 0.25 + x * y / (h * w)], axis=-1).astype(np.float32)


# ------------------------------------------------------------------ sRGB

def test_srgb_known_values():
    assert to_srgb8(np.array([0.0]))[0] == 0
    assert to_srgb8(np.array([1.0]))[0] == 255
    # 0.5 → 1.055·0.5^(1/2.4) − 0.055 = 0.7353569..., ×255 = 187.52 → 188
    assert srgb_encode(0.5) == pytest.approx(1.055 * 0.5 ** (1 / 2.4) - 0.055, abs=1e-15)
    assert srgb_encode(0.5) == pytest.approx(0.735357, abs=1e-6)
    assert to_srgb8(np.array([0.5]))[0] == 188
    assert srgb_encode(0.0) == 0.0 and srgb_encode(1.0) == pytest.approx(1.0, abs=1e-15)


def test_srgb_boundary_is_exact_and_continuous():
    t = 0.0031308
    below = np.nextafter(t, 0.0)
    assert srgb_encode(below) == pytest.approx(12.92 * below, abs=0)
    assert srgb_encode(t) == pytest.approx(1.055 * t ** (1 / 2.4) - 0.055, abs=1e-16)
    # the two pieces meet (to about 1e-8, as the standard's rounded constants allow)
    assert abs(srgb_encode(t) - 12.92 * t) < 1e-7
    assert srgb_encode(0.001) == pytest.approx(0.01292, abs=1e-15)


def test_srgb_decode_inverts_encode():
    x = np.linspace(0.0, 1.0, 1001)
    assert np.allclose(srgb_decode(srgb_encode(x)), x, atol=1e-12)
    x32 = x.astype(np.float32)
    assert srgb_encode(x32).dtype == np.float32


# ------------------------------------------------------------------ tone maps

@pytest.mark.parametrize("x", [0.0, 0.05, 0.18, 0.5, 1.0, 2.0, 10.0, 1e6])
def test_tonemaps_match_formulas(x):
    a = np.array([x])
    assert tonemap(a, "clamp")[0] == pytest.approx(min(x, 1.0))
    assert tonemap(a, "reinhard")[0] == pytest.approx(x / (1 + x))
    aces = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    assert tonemap(a, "aces")[0] == pytest.approx(min(max(aces, 0.0), 1.0))


def test_tonemap_infinity_and_negative():
    a = np.array([np.inf, -1.0], dtype=np.float32)
    for m in ("clamp", "reinhard", "aces"):
        out = tonemap(a, m)
        assert out[0] == 1.0 and out[1] == 0.0 and np.isfinite(out).all()
    # huge exposure must not overflow the ACES polynomial into NaN
    assert tonemap(np.array([1e15], dtype=np.float32), "aces", exposure=64)[0] == 1.0


def test_exposure_plus_one_doubles_before_tonemap():
    x = np.array([0.1, 0.3, 0.45, 2.0])
    for m in ("clamp", "reinhard", "aces"):
        assert np.allclose(tonemap(x, m, exposure=1.0), tonemap(2 * x, m))
        assert np.allclose(tonemap(x, m, exposure=-2.0), tonemap(x / 4, m))
    img = Image(np.full((2, 2, 3), 0.25, np.float32), exposure=1.0)
    assert (img.to_uint8() == to_srgb8(np.array([0.5]))[0]).all()


def test_unknown_tonemap_has_did_you_mean():
    with pytest.raises(PhotometriaError, match="reinhard"):
        tonemap(np.zeros(1), "rienhard")


# ------------------------------------------------------------------ file round trips

def test_pfm_round_trip_colour_and_grey(tmp_path):
    g = gradient()
    write_pfm(tmp_path / "c.pfm", g)
    back = read_pfm(tmp_path / "c.pfm")
    assert back.dtype == np.float32 and back.shape == g.shape and np.array_equal(back, g)
    d = g[..., 2].copy()
    d[0, 0] = np.inf
    write_pfm(tmp_path / "d.pfm", d)
    back = read_pfm(tmp_path / "d.pfm")
    assert back.shape == d.shape and np.array_equal(back, d)


def test_pfm_layout_is_bottom_to_top_little_endian(tmp_path):
    g = gradient(2, 3)
    write_pfm(tmp_path / "x.pfm", g)
    raw = (tmp_path / "x.pfm").read_bytes()
    header = b"PF\n3 2\n-1.0\n"
    assert raw.startswith(header)
    data = np.frombuffer(raw[len(header):], dtype="<f4").reshape(2, 3, 3)
    assert np.array_equal(data[0], g[1]) and np.array_equal(data[1], g[0])
    write_pfm(tmp_path / "y.pfm", g[..., 0])
    assert (tmp_path / "y.pfm").read_bytes().startswith(b"Pf\n3 2\n-1.0\n")


def test_read_pfm_big_endian(tmp_path):
    g = gradient(3, 4)[..., 0]
    (tmp_path / "be.pfm").write_bytes(b"Pf\n4 3\n1.0\n" + g[::-1].astype(">f4").tobytes())
    assert np.array_equal(read_pfm(tmp_path / "be.pfm"), g)


def test_exr_round_trip_colour_and_grey(tmp_path):
    g = gradient()
    write_exr(tmp_path / "c.exr", g)
    back = read_exr(tmp_path / "c.exr")
    assert back.dtype == np.float32 and back.shape == g.shape and np.array_equal(back, g)
    d = g[..., 1] * 100
    d[-1, -1] = np.inf
    write_exr(tmp_path / "d.exr", d)
    back = read_exr(tmp_path / "d.exr")
    assert back.shape == d.shape and np.array_equal(back, d)


def test_png_writer_round_trip(tmp_path):
    a = (np.arange(4 * 6 * 3) % 256).astype(np.uint8).reshape(4, 6, 3)
    write_png(tmp_path / "a.png", a)
    assert np.array_equal(read_png(tmp_path / "a.png"), a)


# ------------------------------------------------------------------ Image.save

def make_image(**kw):
    g = gradient()
    depth = 1.0 + g[..., 0] * 3
    depth[0, 0] = np.inf
    aovs = {"diffuse": g * 0.5, "specular": g * 0.1, "normal": np.tile([0.0, 0.0, 1.0], (5, 7, 1)),
            "depth": depth, "albedo": g}
    return Image(g * 2.0, aovs, **kw)


def test_width_height_and_repr_png():
    img = make_image()
    assert (img.width, img.height) == (7, 5)
    data = img._repr_png_()
    assert isinstance(data, bytes)
    with PILImage.open(io.BytesIO(data)) as p:
        assert p.format == "PNG" and p.size == (7, 5) and p.mode == "RGB"
        assert np.array_equal(np.array(p), img.to_uint8())


@pytest.mark.parametrize("ext", [".pfm", ".exr"])
def test_save_float_formats_hold_linear_values(tmp_path, ext):
    img = make_image(exposure=3.0, tonemap="aces")  # neither may touch float output
    written = img.save(tmp_path / f"out{ext}", aovs=["diffuse", "depth"])
    assert sorted(p.name for p in written) == sorted([f"out{ext}", f"out.diffuse{ext}",
                                                      f"out.depth{ext}"])
    assert sorted(os.listdir(tmp_path)) == sorted(p.name for p in written)
    read = read_pfm if ext == ".pfm" else read_exr
    assert np.array_equal(read(tmp_path / f"out{ext}"), img.rgb)
    assert np.array_equal(read(tmp_path / f"out.diffuse{ext}"), img.aovs["diffuse"])
    depth = read(tmp_path / f"out.depth{ext}")
    assert depth.shape == (5, 7) and np.isposinf(depth[0, 0])
    assert np.array_equal(depth, img.aovs["depth"])


def test_aov_naming():
    assert aov_path("out.pfm", "diffuse").name == "out.diffuse.pfm"
    assert str(aov_path("renders/a.b.png", "depth")) == os.path.join("renders", "a.b.depth.png")


def test_save_png_and_aov_pngs(tmp_path):
    img = make_image(tonemap="reinhard")
    img.save(tmp_path / "out.png", aovs=("diffuse", "normal", "depth", "albedo"))
    assert np.array_equal(read_png(tmp_path / "out.png"), img.to_uint8())
    assert np.array_equal(read_png(tmp_path / "out.diffuse.png"),
                          to_srgb8(img.aovs["diffuse"], "reinhard"))
    n = read_png(tmp_path / "out.normal.png")
    assert (n == [128, 128, 255]).all()  # 0.5·(0, 0, 1) + 0.5, no sRGB curve
    d = read_png(tmp_path / "out.depth.png")
    assert d.ndim == 2 and d[0, 0] == 0  # +inf → black
    finite = np.isfinite(img.aovs["depth"])
    near = np.argmin(np.where(finite, img.aovs["depth"], np.inf))
    far = np.argmax(np.where(finite, img.aovs["depth"], -np.inf))
    assert d.flat[near] == 255 and d.flat[far] == 0
    assert np.array_equal(read_png(tmp_path / "out.albedo.png"),
                          aov_to_uint8("albedo", img.aovs["albedo"]))


def test_unknown_extension_raises_and_writes_nothing(tmp_path):
    img = make_image()
    with pytest.raises(PhotometriaError, match=r"unknown output format.*\.png, \.exr or \.pfm"):
        img.save(tmp_path / "out.jpg")
    with pytest.raises(PhotometriaError, match="unknown output format"):
        img.save(tmp_path / "out")
    assert os.listdir(tmp_path) == []


def test_unknown_aov_lists_available_with_did_you_mean(tmp_path):
    img = make_image()
    with pytest.raises(PhotometriaError) as e:
        img.save(tmp_path / "out.png", aovs=["difuse"])
    msg = str(e.value)
    assert 'did you mean "diffuse"' in msg and "available: diffuse, specular" in msg
    assert os.listdir(tmp_path) == []
    with pytest.raises(PhotometriaError, match="available: none"):
        Image(np.zeros((2, 2, 3))).save(tmp_path / "x.pfm", aovs="depth")
    assert os.listdir(tmp_path) == []


def test_missing_folder_raises_with_file(tmp_path):
    target = tmp_path / "no" / "such" / "out.png"
    with pytest.raises(PhotometriaError) as e:
        make_image().save(target)
    assert e.value.file == str(target)
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root ignores permissions")
def test_unwritable_folder_leaves_nothing(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        for name in ("out.png", "out.exr", "out.pfm"):
            with pytest.raises(PhotometriaError) as e:
                make_image().save(folder / name, aovs=["diffuse"])
            assert e.value.file == str(folder / name)
        assert os.listdir(folder) == []
    finally:
        folder.chmod(0o755)


def test_failed_writer_leaves_no_temp_and_keeps_old_file(tmp_path):
    target = tmp_path / "out.pfm"
    target.write_bytes(b"old")

    def broken(tmp):
        with open(tmp, "wb") as f:
            f.write(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(PhotometriaError, match="No space left") as e:
        atomic_write(target, broken)
    assert e.value.file == str(target)
    assert os.listdir(tmp_path) == ["out.pfm"] and target.read_bytes() == b"old"


def test_one_failing_output_writes_none(tmp_path, monkeypatch):
    import photometria.io.images as images

    real = images.WRITERS[".pfm"]
    calls = []

    def flaky(path, data):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(5, "Input/output error")
        real(path, data)

    monkeypatch.setitem(images.WRITERS, ".pfm", flaky)
    with pytest.raises(PhotometriaError):
        make_image().save(tmp_path / "out.pfm", aovs=["diffuse", "specular"])
    assert os.listdir(tmp_path) == []


def test_nan_is_a_bug_not_an_output(tmp_path):
    rgb = np.zeros((2, 2, 3), np.float32)
    rgb[1, 1, 0] = np.nan
    with pytest.raises(RuntimeError, match="bug"):
        Image(rgb).save(tmp_path / "out.png")
    rgb[1, 1, 0] = np.inf
    with pytest.raises(RuntimeError, match="bug"):
        Image(rgb).save(tmp_path / "out.exr")
    with pytest.raises(RuntimeError):
        Image(rgb)._repr_png_()
    depth = np.full((2, 2), np.nan, np.float32)
    with pytest.raises(RuntimeError):
        Image(np.zeros((2, 2, 3)), {"depth": depth}).save(tmp_path / "o.pfm", aovs=["depth"])
    assert os.listdir(tmp_path) == []


def test_bad_shapes_rejected():
    with pytest.raises(PhotometriaError):
        Image(np.zeros((4, 4)))
    with pytest.raises(PhotometriaError):
        Image(np.zeros((4, 4, 3)), {"diffuse": np.zeros((3, 4, 3))})


def test_parent_is_a_file_or_target_is_a_folder(tmp_path):
    (tmp_path / "file").write_bytes(b"x")
    with pytest.raises(PhotometriaError) as e:
        make_image().save(tmp_path / "file" / "out.png")
    assert e.value.file == str(tmp_path / "file" / "out.png")
    (tmp_path / "dir.png").mkdir()
    with pytest.raises(PhotometriaError, match="folder"):
        make_image().save(tmp_path / "dir.png")
    # an AOV target that is a folder stops the main output too: nothing is written
    (tmp_path / "out.diffuse.exr").mkdir()
    with pytest.raises(PhotometriaError):
        make_image().save(tmp_path / "out.exr", aovs=["diffuse"])
    assert sorted(os.listdir(tmp_path)) == ["dir.png", "file", "out.diffuse.exr"]


def test_permission_denied_paths_even_as_root(tmp_path, monkeypatch):
    """The chmod test above cannot run as root; simulate both places a denial can surface."""
    import photometria.io.images as images

    monkeypatch.setattr(images.os, "access", lambda *a, **k: False)
    with pytest.raises(PhotometriaError, match="not writable") as e:
        make_image().save(tmp_path / "out.png")
    assert e.value.file == str(tmp_path / "out.png")
    monkeypatch.undo()

    def denied(path):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(images, "_make_temp", denied)
    with pytest.raises(PhotometriaError, match="Permission denied"):
        make_image().save(tmp_path / "out.exr", aovs=["depth"])
    assert os.listdir(tmp_path) == []
