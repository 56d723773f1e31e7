"""``photometria figures`` (docs/figures.md): every figure's files, and every CSV number against
its closed form or against the renders it was measured on.

The figures are rendered once per test session (module fixture) and written to a temporary
folder through the same code the command uses. Tolerances: the AOVs are float32, so a value
read from one pixel carries a relative rounding error of about 1e-7; "1e-6 relative" below leaves
a factor of ten for the few float32 operations in between.
"""

import csv
import math
import sys

import numpy as np
import pytest
from PIL import Image as PILImage

import photometria as pm
from photometria.cli import main
from photometria.figures import FIGURES, write_figures
from photometria.geometry.build import build_object

# the docs' names and the columns the figures document (docs/figures.md).
COLUMNS = {
    "lambert-sum": ["lights", "E_lx"],
    "inverse-square": ["d_m", "E_lx"],
    "cosine-law": ["theta_deg", "E_lx"],
    "models": ["model", "mean_radiance"],
    "phong-exponents": ["p", "highlight_halfwidth_deg"],
    "phong-vs-blinn": ["p_phong", "p_blinn_matched"],
    "oren-nayar": ["roughness_deg", "limb_ratio"],
    "shading-modes": ["mode", "peak_radiance"],
    "normals": ["normals", "distinct_normals", "mean_radiance"],
    "lights": ["light", "E_lx"],
    "aovs": ["aov", "mean_radiance"],
    "local-vs-global": ["image", "mean_radiance"],
}
REL = 1e-6


@pytest.fixture(scope="module")
def figs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("figs")
    return folder, write_figures(folder)


def read_csv(folder, name):
    with open(folder / f"{name}.csv", encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def table(figs, name):
    """{first column: the other columns as floats} from the CSV written."""
    folder, _ = figs
    _, rows = read_csv(folder, name)
    return {r[0]: [float(x) for x in r[1:]] for r in rows}


def test_every_figure_is_written_with_its_csv_and_the_gallery(figs):
    folder, data = figs
    assert list(data) == list(FIGURES) == list(COLUMNS)
    index = (folder / "index.html").read_text(encoding="utf-8")
    for name, columns in COLUMNS.items():
        header, rows = read_csv(folder, name)
        assert header == columns, name
        assert rows and all(len(r) == len(columns) for r in rows), name
        numbers = [float(x) for r in rows for x in r[1:]] + [float(r[0]) for r in rows if r[0][:1].isdigit()]
        assert all(math.isfinite(x) for x in numbers), name
        with PILImage.open(folder / f"{name}.png") as im:
            assert im.format == "PNG" and im.width >= 400 and im.height >= 150, name
        assert f'src="{name}.png"' in index and f'href="{name}.csv"' in index, name
    assert not list(folder.glob(".*.tmp")), "a temporary file was left behind"


def test_gallery_is_html_whose_every_link_resolves(figs):
    from html.parser import HTMLParser
    folder, _ = figs

    class Links(HTMLParser):
        def __init__(self):
            super().__init__()
            self.targets, self.ids, self.open = [], set(), []

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            self.targets += [a[k] for k in ("src", "href") if k in a]
            if "id" in a:
                self.ids.add(a["id"])
            if tag not in ("img", "meta"):
                self.open.append(tag)

        def handle_endtag(self, tag):
            assert self.open and self.open.pop() == tag, f"</{tag}> does not close the last open tag"

    parser = Links()
    parser.feed((folder / "index.html").read_text(encoding="utf-8"))
    assert parser.open == [], "unclosed tags"
    assert len(parser.targets) == 3 * len(FIGURES)      # the image, the CSV and the section's own anchor
    for target in parser.targets:
        if target.startswith("#"):
            assert target[1:] in parser.ids, target
        else:
            assert (folder / target).is_file(), target


def test_csv_holds_exactly_the_measured_numbers(figs):
    folder, data = figs
    for name, d in data.items():
        _, rows = read_csv(folder, name)
        for written, measured in zip(rows, d.rows, strict=True):
            assert [type(m)(w) if not isinstance(m, str) else w for w, m in zip(written, measured)] == list(measured)


# --------------------------------------------------------------------------- Lambert's laws

def test_lambert_sum_is_n_times_one_light(figs):
    from photometria.figures import laws
    t = table(figs, "lambert-sum")
    i, h, r = laws.SUM_INTENSITY, laws.SUM_HEIGHT, laws.SUM_RADIUS
    one = i * h / (r * r + h * h) ** 1.5          # I·cos θ/d² with cos θ = h/d
    assert len(t) == laws.SUM_COUNT
    for n, (e,) in t.items():
        assert e == pytest.approx(int(n) * one, rel=REL)
        assert e == pytest.approx(int(n) * t["1"][0], rel=REL)


def test_inverse_square(figs):
    from photometria.figures import laws
    t = table(figs, "inverse-square")
    assert len(t) >= 5
    for d, (e,) in t.items():
        assert e == pytest.approx(laws.SQUARE_INTENSITY / float(d) ** 2, rel=REL)
    assert t["2.0"][0] == pytest.approx(t["1.0"][0] / 4, rel=REL)


def test_cosine_law(figs):
    from photometria.figures import laws
    t = table(figs, "cosine-law")
    e0 = laws.COSINE_INTENSITY / laws.COSINE_DISTANCE ** 2
    for theta, (e,) in t.items():
        assert e == pytest.approx(e0 * math.cos(math.radians(float(theta))), rel=REL, abs=REL * e0)
    assert t["60"][0] == pytest.approx(0.5 * t["0"][0], rel=REL)


# --------------------------------------------------------------------------- models and lobes

def test_models_differ_by_the_ambient_and_specular_terms(figs):
    from photometria.figures import models
    _, data = figs
    t = table(figs, "models")
    images = data["models"].images
    for name, (mean,) in t.items():
        assert mean == pytest.approx(images[name].rgb.astype(np.float64).mean(), rel=REL)
    # ka·ca is added to every pixel that sees the sphere (one sample per pixel), nothing else changes.
    depth = images["lambert"].aovs["depth"]
    coverage = np.isfinite(depth).mean()
    ka_ca = np.mean(models.KD) * models.AMBIENT.intensity
    assert 0.2 < coverage < 0.8
    assert t["lambert-ambient"][0] - t["lambert"][0] == pytest.approx(ka_ca * coverage, rel=1e-5)
    # Phong and Blinn-Phong add their specular AOV to the same diffuse and ambient terms.
    for name in ("phong", "blinn-phong"):
        spec = images[name].aovs["specular"].astype(np.float64).mean()
        assert spec > 1e-4
        assert t[name][0] - t["lambert-ambient"][0] == pytest.approx(spec, rel=1e-4)
        np.testing.assert_allclose(images[name].aovs["diffuse"], images["lambert-ambient"].aovs["diffuse"],
                                   rtol=1e-6, atol=1e-7)


def test_phong_exponent_half_width_is_arccos_of_two_to_minus_one_over_p(figs):
    t = table(figs, "phong-exponents")
    assert len(t) >= 6
    # Linear interpolation between pixels 0.16° apart in α (0.31° in v·r's angle): its error is
    # second order in the spacing, under 0.005° for these lobes.
    for p, (w,) in t.items():
        assert w == pytest.approx(math.degrees(math.acos(2.0 ** (-1.0 / float(p)))), abs=0.005), p
    widths = [w for (w,) in t.values()]
    assert widths == sorted(widths, reverse=True)


def test_blinn_exponent_matching_a_phong_highlight_is_about_four_times(figs):
    t = table(figs, "phong-vs-blinn")
    for p, (b,) in t.items():
        p = float(p)
        # Same half-width on the sphere, l = v: cos(2α)^p = 1/2 and cos(α)^b = 1/2 at the same α.
        alpha = 0.5 * math.acos(2.0 ** (-1.0 / p))
        assert b == pytest.approx(math.log(0.5) / math.log(math.cos(alpha)), rel=1e-3), p
    ratios = [b / float(p) for p, (b,) in t.items()]
    assert all(r > 4.0 for r in ratios) and ratios == sorted(ratios, reverse=True)
    assert ratios[-1] == pytest.approx(4.0, rel=0.005)


# --------------------------------------------------------------------------- shading and normals

def _low_poly_mesh():
    from photometria.figures import shading
    scene = shading.low_poly_scene()
    (mesh,) = build_object(scene.objects[0], scene)
    return mesh


def _phong_model(nz):
    """c·(kd·n·l + ks·max(0, v·r)^p) for l = v = +Z: n·l = n_z, v·r = 2n_z² − 1."""
    from photometria.figures import shading as s
    c = s.E / math.pi
    return c * (s.KD * np.maximum(nz, 0.0) + s.KS * np.maximum(2.0 * nz * nz - 1.0, 0.0) ** s.P)


def test_oren_nayar_limb_ratio_is_the_closed_form(figs):
    """Headlit (l = v): L(θ) ∝ A cos θ + B sin²θ, so L(60°)/L(0) = (A/2 + 3B/4)/A; Lambert's 0.5 at σ = 0.
    1e-4 covers the linear interpolation between the row's pixels (measured: within 3e-6)."""
    rows = sorted((float(k), v) for k, v in table(figs, "oren-nayar").items())
    assert len(rows) >= 5 and rows[0][0] == 0.0
    assert rows[0][1][0] == pytest.approx(0.5, abs=1e-4)   # Lambert: cos 60°
    prev = 0.0
    for sigma, (ratio,) in rows:
        s2 = math.radians(sigma) ** 2
        A, B = 1 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09)
        assert ratio == pytest.approx((A / 2 + 0.75 * B) / A, abs=1e-4), sigma
        assert ratio > prev
        prev = ratio


def test_shading_modes_peaks(figs):
    from photometria.figures import shading as s
    _, data = figs
    t = table(figs, "shading-modes")
    images = data["shading-modes"].images
    for mode, (peak,) in t.items():
        assert peak == pytest.approx(images[mode].rgb.astype(np.float64).mean(axis=2).max(), rel=REL)
    exact_peak = s.E / math.pi * (s.KD + s.KS)
    mesh = _low_poly_mesh()
    # Phong: the brightest pixel is the model at that pixel's own (interpolated) normal, and it
    # finds the highlight the true sphere has.
    phong = images["phong"]
    y, x = np.unravel_index(np.argmax(phong.rgb.mean(axis=2)), phong.rgb.shape[:2])
    assert t["phong"][0] == pytest.approx(float(_phong_model(phong.aovs["normal"][y, x, 2])), rel=1e-5)
    assert t["phong"][0] > 0.99 * exact_peak
    # Gouraud: colours interpolated between vertices, so no pixel beats the brightest vertex,
    # and the highlight between them is missed.
    vertex_best = _phong_model(mesh.normals[:, 2]).max()
    assert t["gouraud"][0] <= vertex_best * (1 + REL)
    assert t["gouraud"][0] < 0.5 * exact_peak
    # Flat: each triangle lit once with its face normal; the brightest is the facet facing the light.
    p = mesh.positions[mesh.faces]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    fn /= np.linalg.norm(fn, axis=1)[:, None]
    assert t["flat"][0] == pytest.approx(_phong_model(fn[:, 2]).max(), rel=1e-5)


def test_face_normals_are_the_triangles_and_vertex_normals_vary(figs):
    _, data = figs
    t = table(figs, "normals")
    mesh = _low_poly_mesh()
    p = mesh.positions[mesh.faces]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    fn /= np.linalg.norm(fn, axis=1)[:, None]
    face = data["normals"].images["face"]
    hit = np.isfinite(face.aovs["depth"])
    n = face.aovs["normal"][hit].astype(np.float64)
    nearest = (n @ fn.T).max(axis=1)          # cosine to the closest face normal
    assert nearest.min() > 1 - 1e-6
    assert 10 < t["face"][0] <= len(mesh.faces)
    assert t["vertex"][0] > 50 * t["face"][0]
    for mode, (_, mean) in t.items():
        assert mean == pytest.approx(data["normals"].images[mode].rgb.astype(np.float64).mean(), rel=REL)


# --------------------------------------------------------------------------- lights, AOVs, global

def test_light_types_at_the_metered_point(figs):
    t = table(figs, "lights")
    assert t["point"][0] == pytest.approx(8.0 / 2.0 ** 2, rel=REL)              # I/d²
    assert t["spot"][0] == pytest.approx(8.0 / 2.0 ** 2, rel=REL)               # inside the inner cone
    assert t["directional"][0] == pytest.approx(2.0 * 2.0 / math.sqrt(1 + 4 + 0.25), rel=REL)   # E·cos θ
    assert t["area"][0] == pytest.approx(math.pi * 8.0 * 0.25 / (0.25 + 4.0), rel=1e-5)     # πL·sin²α


def test_aovs_sum_to_the_image(figs):
    _, data = figs
    t = table(figs, "aovs")
    image = data["aovs"].images["image"]
    total = sum(image.aovs[k].astype(np.float64) for k in ("ambient", "diffuse", "specular"))
    np.testing.assert_allclose(total, image.rgb, rtol=1e-5, atol=1e-6 * image.rgb.max())
    assert t["sum"][0] == pytest.approx(t["ambient"][0] + t["diffuse"][0] + t["specular"][0], rel=1e-12)
    assert t["sum"][0] == pytest.approx(t["image"][0], rel=1e-5)
    assert min(t["ambient"][0], t["diffuse"][0], t["specular"][0]) > 0


def test_local_vs_global_difference_is_the_inter_reflected_light(figs):
    _, data = figs
    t = table(figs, "local-vs-global")
    d = data["local-vs-global"]
    raster, path = d.images["raster"].rgb.astype(np.float64), d.images["path"].rgb.astype(np.float64)
    assert t["raster"][0] == pytest.approx(raster.mean(), rel=REL)
    assert t["path"][0] == pytest.approx(path.mean(), rel=REL)
    assert t["difference"][0] == pytest.approx(t["path"][0] - t["raster"][0], rel=1e-9)
    # The standard error of the path-traced mean, from its per-pixel variance AOV.
    var = d.images["path"].aovs["variance"].astype(np.float64)
    se = math.sqrt(var.sum()) / var.size
    assert t["difference"][0] > 20 * se


# --------------------------------------------------------------------------- the command

def test_command_only_some_figures_and_the_gallery_keeps_the_others(figs, tmp_path, capsys):
    assert main(["figures", "-o", str(tmp_path), "--only", "cosine-law", "inverse-square", "-q"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "cosine-law.csv", "cosine-law.png", "index.html", "inverse-square.csv", "inverse-square.png"]
    index = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert index.index('id="inverse-square"') < index.index('id="cosine-law"')   # gallery order
    assert main(["figures", "-o", str(tmp_path), "--only", "aovs", "-q"]) == 0
    index = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert 'id="cosine-law"' in index and 'id="aovs"' in index


def test_unknown_figure_is_an_error_with_a_did_you_mean(tmp_path, capsys):
    assert main(["figures", "-o", str(tmp_path / "out"), "--only", "cosine"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("photometria: error: --only: unknown figure 'cosine', did you mean \"cosine-law\"?")
    assert not (tmp_path / "out").exists()


def test_output_that_is_a_file_is_an_error(tmp_path, capsys):
    target = tmp_path / "figs"
    target.write_text("not a folder")
    assert main(["figures", "-o", str(target), "--only", "aovs"]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert target.read_text() == "not a folder"


def test_unwritable_folder_is_refused_before_any_render(tmp_path, monkeypatch, capsys):
    import os
    from photometria.figures import laws
    target = tmp_path / "ro"
    target.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if str(p) == str(target) else real_access(p, mode))
    monkeypatch.setattr(laws, "lambert_sum", lambda: pytest.fail("rendered before checking the folder"))
    monkeypatch.setitem(FIGURES, "lambert-sum", FIGURES["lambert-sum"].__class__(
        "lambert-sum", laws.lambert_sum, laws.plot_lambert_sum, FIGURES["lambert-sum"].caption))
    assert main(["figures", "-o", str(target), "--only", "lambert-sum"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"photometria: error: {target}: cannot write figures: the folder is not writable (a writable folder)")
    assert list(target.iterdir()) == []


def test_missing_matplotlib_names_the_extra(tmp_path, monkeypatch, capsys):
    for mod in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "matplotlib", None)      # import matplotlib → ImportError
    assert main(["figures", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == ("photometria: error: the figures need matplotlib, which is not installed "
                   "(pip install 'photometria[figures]')")
    assert not (tmp_path / "out").exists()


def test_the_docs_figures_are_current(figs):
    """docs/figures/ holds the output of `photometria figures`: its CSVs must be what the figures
    measure now (regenerate with `photometria figures -o docs/figures` when a figure changes).
    1e-4 relative allows for float32 rounding that may differ between CPUs."""
    from pathlib import Path
    folder, data = figs
    docs = Path(__file__).resolve().parents[1] / "docs" / "figures"
    for name in data:
        header, rows = read_csv(docs, name)
        fresh_header, fresh = read_csv(folder, name)
        assert header == fresh_header and len(rows) == len(fresh), name
        for old, new in zip(rows, fresh):
            assert old[0] == new[0], name
            assert [float(x) for x in old[1:]] == pytest.approx([float(x) for x in new[1:]], rel=1e-4), name
