"""Statistical and analytic tests of the path tracer's sampling (photometria.trace.sampling).

* Pearson χ² tests (fixed seeds, significance 1e-3) of every warp against its pdf: the cosine
  hemisphere, the Phong lobe, the Blinn-Phong lobe in l, the BRDF mixtures the path tracer uses,
  and uniform area sampling of a rectangle, a disk and a triangle. Directions are binned on the
  sphere in cells of equal solid angle (uniform in z = cos θ and in φ); each cell's expected count
  is N × the pdf integrated over the cell numerically. Cells expecting fewer than 5 are pooled
  (as Mitsuba's χ² test does); failed samples form one more cell, expecting N × (1 − ∫pdf).
* The pdfs integrate to 1 (or to 1 − the failure probability).
* Energy: the normalized BRDFs' albedo ∫ f·cos θ dω ≤ 1 where kd + ks ≤ 1, and the specular
  lobes' normalization factors make the lobe integrate to exactly 1 at normal incidence (docs/models/normalized.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from photometria.shading.lights.area import AreaLightBuilder
from photometria.scene import AreaLight
from photometria.shading import records as R
from photometria.shading.area import sample_area_light
from photometria.shading.models import brdf_normalized
from photometria.trace.rng import pixel_key, sobol2, stratified2
from photometria.trace import sampling as S

ALPHA = 1e-3          # significance level of the χ² tests
N_SAMPLES = 400_000
NZ, NPHI = 24, 48     # sphere cells: uniform in z ∈ [−1, 1] and φ ∈ [0, 2π)
SUB = 10              # midpoint sub-cells per cell side for the expected counts


# ----------------------------------------------------------------------------------------------
# χ² machinery


def _gamma_q(a: float, x: float) -> float:
    """The regularized upper incomplete gamma function Q(a, x) (series below a + 1, else a continued fraction)."""
    if x <= 0.0:
        return 1.0
    lg = math.lgamma(a)
    if x < a + 1.0:
        term = total = 1.0 / a
        ap = a
        for _ in range(100000):
            ap += 1.0
            term *= x / ap
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        return max(0.0, 1.0 - total * math.exp(-x + a * math.log(x) - lg))
    # Lentz's method for the continued fraction of Γ(a, x).
    tiny = 1e-300
    b = x + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 100000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return math.exp(-x + a * math.log(x) - lg) * h


def chi2_sf(x: float, dof: int) -> float:
    """P(χ²_dof ≥ x)."""
    return _gamma_q(0.5 * dof, 0.5 * x)


def pearson(observed, expected, min_expected=5.0):
    """(statistic, dof, p-value) of Pearson's test, pooling the cells that expect < min_expected."""
    observed = np.asarray(observed, dtype=np.float64).ravel()
    expected = np.asarray(expected, dtype=np.float64).ravel()
    small = expected < min_expected
    obs = list(observed[~small])
    exp = list(expected[~small])
    if small.any():
        obs.append(observed[small].sum())
        exp.append(expected[small].sum())
    obs = np.array(obs)
    exp = np.array(exp)
    # A sample in a cell that expects nothing is an outright failure.
    assert not np.any((exp <= 0) & (obs > 0)), "samples where the pdf is zero"
    keep = exp > 0
    stat = float(np.sum((obs[keep] - exp[keep]) ** 2 / exp[keep]))
    dof = int(keep.sum()) - 1
    return stat, dof, chi2_sf(stat, dof)


def test_chi2_sf_matches_known_values():
    # Quantiles of the χ² distribution (tables): P(χ²_1 ≥ 3.841) = 0.05, P(χ²_10 ≥ 23.209) = 0.01,
    # P(χ²_100 ≥ 124.342) = 0.05.
    assert chi2_sf(3.841459, 1) == pytest.approx(0.05, rel=1e-4)
    assert chi2_sf(23.209251, 10) == pytest.approx(0.01, rel=1e-4)
    assert chi2_sf(124.342113, 100) == pytest.approx(0.05, rel=1e-4)
    assert chi2_sf(0.5, 3) == pytest.approx(0.918891, rel=1e-5)


def sphere_cells(dirs):
    z = np.clip(dirs[:, 2], -1.0, 1.0 - 1e-15)
    phi = np.mod(np.arctan2(dirs[:, 1], dirs[:, 0]), 2 * math.pi)
    iz = np.minimum(((z + 1.0) * 0.5 * NZ).astype(np.int64), NZ - 1)
    ip = np.minimum((phi / (2 * math.pi) * NPHI).astype(np.int64), NPHI - 1)
    return np.bincount(iz * NPHI + ip, minlength=NZ * NPHI).reshape(NZ, NPHI)


def sphere_grid(nz, nphi):
    """Midpoints (nz·nphi, 3) of equal-solid-angle cells and the solid angle of each."""
    z = -1.0 + (np.arange(nz) + 0.5) * 2.0 / nz
    phi = (np.arange(nphi) + 0.5) * 2 * math.pi / nphi
    Z, PHI = np.meshgrid(z, phi, indexing="ij")
    s = np.sqrt(np.maximum(0.0, 1.0 - Z * Z))
    d = np.stack([s * np.cos(PHI), s * np.sin(PHI), Z], axis=-1).reshape(-1, 3)
    return np.ascontiguousarray(d), (2.0 / nz) * (2 * math.pi / nphi)


def expected_cells(pdf_values, n):
    """Integrate pdf values on the fine (NZ·SUB, NPHI·SUB) grid over each cell, times n."""
    grid, dw = sphere_grid(NZ * SUB, NPHI * SUB)
    per = pdf_values.reshape(NZ, SUB, NPHI, SUB).sum(axis=(1, 3)) * dw
    return per * n


# ----------------------------------------------------------------------------------------------
# numba loops over the routines under test


@njit(cache=True)
def _cosine_samples(U):
    out = np.empty((U.shape[0], 3))
    for i in range(U.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = S.cosine_hemisphere(U[i, 0], U[i, 1])
    return out


@njit(cache=True)
def _phong_samples(r, p, U):
    out = np.empty((U.shape[0], 3))
    for i in range(U.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = S.phong_lobe_dir(r[0], r[1], r[2], p, U[i, 0], U[i, 1])
    return out


@njit(cache=True)
def _brdf_samples(mat, n, v, U):
    out = np.empty((U.shape[0], 3))
    ok = np.empty(U.shape[0], dtype=np.bool_)
    pdfs = np.empty(U.shape[0])
    for i in range(U.shape[0]):
        l0, l1, l2, pdf, good = S.sample_brdf(mat, n[0], n[1], n[2], v[0], v[1], v[2], U[i, 0], U[i, 1], U[i, 2])
        out[i, 0] = l0
        out[i, 1] = l1
        out[i, 2] = l2
        ok[i] = good
        pdfs[i] = pdf
    return out, ok, pdfs


@njit(cache=True)
def _brdf_pdfs(mat, n, v, L):
    out = np.empty(L.shape[0])
    for i in range(L.shape[0]):
        out[i] = S.brdf_pdf(mat, n[0], n[1], n[2], v[0], v[1], v[2], L[i, 0], L[i, 1], L[i, 2])
    return out


@njit(cache=True)
def _albedo(mat, n, v, L, dw):
    """∫ f(l, v)·max(0, n·l) dω over the directions L (cells of solid angle dw), per channel."""
    acc = np.zeros(3)
    for i in range(L.shape[0]):
        c = n[0] * L[i, 0] + n[1] * L[i, 1] + n[2] * L[i, 2]
        if c <= 0.0:
            continue
        f0, f1, f2 = brdf_normalized(mat, n[0], n[1], n[2], L[i, 0], L[i, 1], L[i, 2], v[0], v[1], v[2])
        acc[0] += f0 * c * dw
        acc[1] += f1 * c * dw
        acc[2] += f2 * c * dw
    return acc


@njit(cache=True)
def _area_samples(rec, tris, cdf, U):
    out = np.empty((U.shape[0], 3))
    pdfs = np.empty(U.shape[0])
    for i in range(U.shape[0]):
        y0, y1, y2, m0, m1, m2, pdf = sample_area_light(rec, tris, cdf, U[i, 0], U[i, 1])
        out[i, 0] = y0
        out[i, 1] = y1
        out[i, 2] = y2
        pdfs[i] = pdf
    return out, pdfs


def material(model="lambert", kd=0.8, ks=0.0, p=32.0):
    row = np.zeros(R.MATERIAL_COLS)
    row[R.M_MODEL] = R.MODEL_CODES[model]
    row[R.M_KD:R.M_KD + 3] = kd
    row[R.M_KS:R.M_KS + 3] = ks
    row[R.M_P] = p
    return row


def unit(*a):
    a = np.asarray(a, dtype=np.float64)
    return a / np.linalg.norm(a)


def uniforms(n, dims, seed):
    return np.random.default_rng(seed).random((n, dims))


# ----------------------------------------------------------------------------------------------
# Warps


def test_orthonormal_basis_is_orthonormal_and_right_handed():
    rng = np.random.default_rng(3)
    for n in list(rng.normal(size=(200, 3))) + [np.array([0, 0, -1.0]), np.array([0, 0, 1.0])]:
        n = n / np.linalg.norm(n)
        t0, t1, t2, b0, b1, b2 = S.orthonormal_basis(*n)
        t, b = np.array([t0, t1, t2]), np.array([b0, b1, b2])
        assert abs(np.dot(t, n)) < 1e-12 and abs(np.dot(b, n)) < 1e-12 and abs(np.dot(t, b)) < 1e-12
        assert np.linalg.norm(t) == pytest.approx(1, abs=1e-12) and np.linalg.norm(b) == pytest.approx(1, abs=1e-12)
        assert np.allclose(np.cross(t, b), n, atol=1e-12)


def test_cosine_hemisphere_chi2():
    dirs = _cosine_samples(uniforms(N_SAMPLES, 2, 11))
    assert np.all(dirs[:, 2] >= 0) and np.allclose(np.linalg.norm(dirs, axis=1), 1)
    grid, _ = sphere_grid(NZ * SUB, NPHI * SUB)
    pdf = np.maximum(grid[:, 2], 0.0) / math.pi
    stat, dof, p = pearson(sphere_cells(dirs), expected_cells(pdf, N_SAMPLES))
    assert p > ALPHA, f"cosine hemisphere: χ² = {stat:.1f} (dof {dof}), p = {p:.2e}"


@pytest.mark.parametrize("p_exp", [0.0, 1.0, 3.0, 25.0])
def test_phong_lobe_chi2(p_exp):
    # p = 0 is a uniform hemisphere, whose edge must lie on cell edges: about +z.
    r = unit(0.0, 0.0, 1.0) if p_exp == 0 else unit(0.5, -0.3, 0.6)
    dirs = _phong_samples(r, p_exp, uniforms(N_SAMPLES, 2, 12))
    grid, _ = sphere_grid(NZ * SUB, NPHI * SUB)
    pdf = np.array([S.cosine_power_pdf(c, p_exp) for c in grid @ r])
    stat, dof, p = pearson(sphere_cells(dirs), expected_cells(pdf, N_SAMPLES))
    assert p > ALPHA, f"Phong lobe p={p_exp}: χ² = {stat:.1f} (dof {dof}), p = {p:.2e}"


BRDF_CASES = [
    # (model, kd, ks, p, view angle from n in degrees)
    ("blinn-phong", 0.0, 1.0, 20.0, 40.0),    # the Blinn-Phong lobe alone, in l
    ("blinn-phong", 0.0, 1.0, 4.0, 75.0),
    ("phong", 0.0, 1.0, 15.0, 60.0),          # the Phong lobe alone, through sample_brdf
    ("lambert", 0.7, 0.0, 32.0, 30.0),        # the diffuse lobe alone
    ("phong", 0.5, 0.4, 20.0, 50.0),          # the mixtures the path tracer uses
    ("blinn-phong", 0.3, 0.6, 40.0, 30.0),
]


def blinn_reflect_probability(v, p_exp, m=200_000):
    """P(v·h > 0) for h drawn with pdf (p+1)/(2π)·cos^p θ_h about n = +z.

    In the variable w = cos^(p+1) θ_h, uniform on [0, 1], and with the fraction of azimuths φ
    where v·h = cos θ_v cos θ_h + sin θ_v sin θ_h cos φ > 0 in closed form.
    """
    w = (np.arange(m) + 0.5) / m
    c = w ** (1.0 / (p_exp + 1.0))
    s = np.sqrt(np.maximum(0.0, 1.0 - c * c))
    a = v[2] * c
    b = math.hypot(v[0], v[1]) * s
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(b > 0, -a / b, np.where(a > 0, -np.inf, np.inf))
    frac = np.where(x <= -1, 1.0, np.where(x >= 1, 0.0, np.arccos(np.clip(x, -1, 1)) / math.pi))
    return float(frac.mean())


@pytest.mark.parametrize("model,kd,ks,p_exp,theta_v", BRDF_CASES)
def test_sample_brdf_chi2(model, kd, ks, p_exp, theta_v):
    """sample_brdf draws l with the density brdf_pdf says (failed samples: the missing mass).

    The Blinn-Phong pdf in l, pdf_h/(4 v·h), has an integrable singularity at l = −v (h ⊥ v),
    which a midpoint rule cannot integrate; the cells within 20° of −v are pooled into one that
    expects the rest of the lobe's exact mass, N·(1 − ps·P(v·h ≤ 0)) minus the other cells.
    """
    mat = material(model, kd, ks, p_exp)
    n = np.array([0.0, 0.0, 1.0])
    t = math.radians(theta_v)
    v = np.array([math.sin(t), 0.0, math.cos(t)])
    dirs, ok, pdfs = _brdf_samples(mat, n, v, uniforms(N_SAMPLES, 3, 13))
    # the returned pdf is brdf_pdf of the returned direction
    check = _brdf_pdfs(mat, n, v, np.ascontiguousarray(dirs[ok][:1000]))
    assert np.allclose(pdfs[ok][:1000], check, rtol=1e-9)
    grid, dw = sphere_grid(NZ * SUB, NPHI * SUB)
    expected = expected_cells(_brdf_pdfs(mat, n, v, grid), N_SAMPLES).ravel()
    observed = sphere_cells(dirs[ok]).ravel().astype(np.float64)
    ps = S.specular_probability(mat)
    total = 1.0
    if model == "blinn-phong":
        total = (1.0 - ps) + ps * blinn_reflect_probability(v, p_exp)
        centres, _ = sphere_grid(NZ, NPHI)
        near = centres @ (-v) > math.cos(math.radians(20.0))
        observed = np.append(observed[~near], observed[near].sum())
        expected = np.append(expected[~near], 0.0)
        expected[-1] = N_SAMPLES * total - expected[:-1].sum()
    assert expected.sum() <= N_SAMPLES * (1.0 + 2e-3)
    observed = np.append(observed, np.count_nonzero(~ok))
    expected = np.append(expected, N_SAMPLES * (1.0 - total))
    stat, dof, p = pearson(observed, expected)
    assert p > ALPHA, f"{model} kd={kd} ks={ks} p={p_exp}: χ² = {stat:.1f} (dof {dof}), p = {p:.2e}"


def test_pdfs_integrate_to_one():
    grid, dw = sphere_grid(1200, 2400)
    # The warps' own pdfs.
    assert (np.maximum(grid[:, 2], 0) / math.pi).sum() * dw == pytest.approx(1.0, abs=1e-4)
    for p_exp in (0.0, 1.0, 10.0, 100.0):
        c = grid[:, 2]
        pdf = np.where(c > 0, (p_exp + 1) / (2 * math.pi) * np.maximum(c, 0) ** p_exp, 0.0)
        assert pdf.sum() * dw == pytest.approx(1.0, abs=2e-3), p_exp
    n = np.array([0.0, 0.0, 1.0])
    for theta_v in (0.0, 30.0, 70.0):
        t = math.radians(theta_v)
        v = np.array([math.sin(t), 0.0, math.cos(t)])
        # Phong: every sample is returned, so the mixture's pdf integrates to 1.
        assert _brdf_pdfs(material("phong", 0.4, 0.5, 20.0), n, v, grid).sum() * dw == pytest.approx(1.0, abs=2e-3)
        assert _brdf_pdfs(material("lambert", 0.4), n, v, grid).sum() * dw == pytest.approx(1.0, abs=1e-4)
        # Blinn-Phong: the lobe's pdf integrates to P(v·h > 0), the half vectors that reflect v.
        mat = material("blinn-phong", 0.0, 1.0, 20.0)
        p_ok = blinn_reflect_probability(v, 20.0)
        assert _brdf_pdfs(mat, n, v, grid).sum() * dw == pytest.approx(p_ok, abs=2e-3)
        if theta_v == 0.0:
            assert p_ok == pytest.approx(1.0, abs=1e-3)


# ----------------------------------------------------------------------------------------------
# Energy of the normalized BRDFs (docs/models/normalized.md)


def hemisphere_grid(nz=1500, nphi=720):
    z = (np.arange(nz) + 0.5) / nz
    phi = (np.arange(nphi) + 0.5) * 2 * math.pi / nphi
    Z, PHI = np.meshgrid(z, phi, indexing="ij")
    s = np.sqrt(1.0 - Z * Z)
    d = np.stack([s * np.cos(PHI), s * np.sin(PHI), Z], axis=-1).reshape(-1, 3)
    return np.ascontiguousarray(d), (1.0 / nz) * (2 * math.pi / nphi)


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
@pytest.mark.parametrize("p_exp", [0.0, 1.0, 10.0, 100.0])
def test_specular_lobe_integrates_to_one_at_normal_incidence(model, p_exp):
    L, dw = hemisphere_grid()
    n = np.array([0.0, 0.0, 1.0])
    a = _albedo(material(model, 0.0, 1.0, p_exp), n, n, L, dw)
    assert a[0] == pytest.approx(1.0, abs=2e-3)


def test_lambert_albedo_is_kd():
    L, dw = hemisphere_grid()
    n = np.array([0.0, 0.0, 1.0])
    for theta_v in (0.0, 45.0, 89.0):
        t = math.radians(theta_v)
        v = np.array([math.sin(t), 0.0, math.cos(t)])
        assert _albedo(material("lambert", 0.6), n, v, L, dw) == pytest.approx([0.6] * 3, abs=1e-4)


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
@pytest.mark.parametrize("p_exp", [1.0, 10.0, 100.0])
def test_albedo_at_most_one_when_kd_plus_ks_at_most_one(model, p_exp):
    L, dw = hemisphere_grid()
    n = np.array([0.0, 0.0, 1.0])
    for kd, ks in ((0.0, 1.0), (0.5, 0.5), (0.8, 0.2)):
        for theta_v in (0.0, 20.0, 45.0, 70.0, 85.0):
            t = math.radians(theta_v)
            v = np.array([math.sin(t), 0.0, math.cos(t)])
            a = _albedo(material(model, kd, ks, p_exp), n, v, L, dw)[0]
            assert a <= 1.0 + 2e-3, (model, p_exp, kd, ks, theta_v, a)


# ----------------------------------------------------------------------------------------------
# Uniform area sampling of the area lights (docs/lights/area.md)


def _light(**kw):
    b = AreaLightBuilder()
    b.add_light(AreaLight(**kw))
    arr = b.arrays()
    return arr["area_lights"][0], arr["area_tris"], arr["area_tri_cdf"]


def test_uniform_rectangle_chi2():
    c, u, v = np.array([0.3, 1.0, -0.2]), np.array([2.0, 0.0, 0.5]), np.array([0.0, 1.0, 0.0])
    rec, tris, cdf = _light(shape="rectangle", center=tuple(c), u=tuple(u), v=tuple(v))
    y, pdfs = _area_samples(rec, tris, cdf, uniforms(N_SAMPLES, 2, 21))
    area = np.linalg.norm(np.cross(u, v))
    assert np.allclose(pdfs, 1.0 / area)
    a = (y - c) @ u / (u @ u) + 0.5
    b = (y - c) @ v / (v @ v) + 0.5
    assert np.all((a > -1e-9) & (a < 1 + 1e-9) & (b > -1e-9) & (b < 1 + 1e-9))
    k = 16
    obs = np.bincount(np.minimum((a * k).astype(int), k - 1) * k + np.minimum((b * k).astype(int), k - 1),
                      minlength=k * k)
    stat, dof, p = pearson(obs, np.full(k * k, N_SAMPLES / (k * k)))
    assert p > ALPHA, f"rectangle: χ² = {stat:.1f} (dof {dof}), p = {p:.2e}"


def test_uniform_disk_chi2():
    c, nrm, radius = np.array([0.0, 2.0, 0.0]), unit(0.2, -1.0, 0.1), 0.7
    rec, tris, cdf = _light(shape="disk", center=tuple(c), normal=tuple(nrm), radius=radius)
    y, pdfs = _area_samples(rec, tris, cdf, uniforms(N_SAMPLES, 2, 22))
    assert np.allclose(pdfs, 1.0 / (math.pi * radius ** 2))
    d = y - c
    assert np.allclose(d @ nrm, 0.0, atol=1e-12)
    e1 = rec[R.A_E1:R.A_E1 + 3]
    e2 = rec[R.A_E2:R.A_E2 + 3]
    r2 = np.sum(d * d, axis=1) / radius ** 2
    assert r2.max() <= 1 + 1e-12
    phi = np.mod(np.arctan2(d @ e2, d @ e1), 2 * math.pi)
    k = 16
    obs = np.bincount(np.minimum((r2 * k).astype(int), k - 1) * k
                      + np.minimum((phi / (2 * math.pi) * k).astype(int), k - 1), minlength=k * k)
    stat, dof, p = pearson(obs, np.full(k * k, N_SAMPLES / (k * k)))
    assert p > ALPHA, f"disk: χ² = {stat:.1f} (dof {dof}), p = {p:.2e}"


def test_uniform_triangle_chi2():
    P = np.array([[0.0, 0.0, 0.0], [2.0, 0.1, 0.0], [0.5, 0.3, 1.5]])
    rec, tris, cdf = _light(shape="polygon", vertices=tuple(map(tuple, P)))
    y, pdfs = _area_samples(rec, tris, cdf, uniforms(N_SAMPLES, 2, 23))
    area = 0.5 * np.linalg.norm(np.cross(P[1] - P[0], P[2] - P[0]))
    assert np.allclose(pdfs, 1.0 / area)
    # Barycentrics (b1, b2) of each point; uniform on the triangle ⇔ s = b1 + b2 has s² uniform
    # and b2/s uniform, independently.
    M = np.stack([P[1] - P[0], P[2] - P[0]], axis=1)
    b = np.linalg.lstsq(M, (y - P[0]).T, rcond=None)[0].T
    assert np.all(b > -1e-9) and np.all(b.sum(axis=1) < 1 + 1e-9)
    s = b.sum(axis=1)
    t = np.where(s > 0, b[:, 1] / np.maximum(s, 1e-300), 0.5)
    k = 16
    obs = np.bincount(np.minimum((s * s * k).astype(int), k - 1) * k + np.clip((t * k).astype(int), 0, k - 1),
                      minlength=k * k)
    stat, dof, p = pearson(obs, np.full(k * k, N_SAMPLES / (k * k)))
    assert p > ALPHA, f"triangle: χ² = {stat:.1f} (dof {dof}), p = {p:.2e}"


# ----------------------------------------------------------------------------------------------
# Stratified pairs (rng.stratified2): shuffled, Owen-scrambled Sobol points per pixel


def _sobol2_reference(i):
    """The first two Sobol dimensions by their definition: x is the van der Corput radical inverse
    of i, y the XOR of the direction numbers v_k = v_{k−1} ^ (v_{k−1} >> 1), v_0 = 1/2, of i's set bits."""
    x = sum(((i >> k) & 1) << (31 - k) for k in range(32))
    y, v = 0, 1 << 31
    for k in range(32):
        if (i >> k) & 1:
            y ^= v
        v ^= v >> 1
    return x, y


def test_sobol_pair_against_its_definition():
    for i in list(range(70)) + [2**20 + 5, 2**31 + 12345, 2**32 - 1]:
        x, y = sobol2(np.uint64(i))
        assert (int(x), int(y)) == _sobol2_reference(i), i
    assert [int(sobol2(np.uint64(i))[1]) / 2**32 for i in range(1, 6)] == [0.5, 0.75, 0.25, 0.625, 0.125]


@njit(cache=True)
def _stratified_block(seed, pixels, first, n, bounce, dim):
    """stratified2 of samples first … first + n − 1 of each pixel: (pixels × n) × 2."""
    out = np.empty((pixels.shape[0] * n, 2))
    for a in range(pixels.shape[0]):
        k = pixel_key(np.uint64(seed), pixels[a])
        for j in range(n):
            out[a * n + j, 0], out[a * n + j, 1] = stratified2(k, first + j, bounce, dim)
    return out


def _stratified_points(seed, pixel, first, n, bounce, dim):
    pixels = np.atleast_1d(np.asarray(pixel, dtype=np.int64))
    return _stratified_block(seed, pixels, first, n, bounce, dim)


@pytest.mark.parametrize("pixel,bounce,dim,first,m", [(0, 0, 0, 0, 6), (17, 1, 1, 0, 6), (99, 3, 2, 0, 8),
                                                      (5, 2, 4, 16, 4), (5, 2, 4, 64, 6)])
def test_stratified_pairs_are_nets(pixel, bounce, dim, first, m):
    """Any aligned block of 2^m samples of a pixel (so the first 2^m, and a pass 16..31) puts one
    point in each cell of every 2^a × 2^(m−a) grid: a (0, m, 2)-net."""
    P = _stratified_points(7, pixel, first, 2 ** m, bounce, dim)
    assert np.all((P >= 0) & (P < 1))
    for a in range(m + 1):
        cells = np.floor(P[:, 0] * 2 ** a) * 2 ** (m - a) + np.floor(P[:, 1] * 2 ** (m - a))
        assert len(np.unique(cells)) == 2 ** m, a


def test_stratified_pairs_are_uniform_and_independent_across_pixels_and_dimensions():
    """Sample j of many pixels: uniform on the unit square (χ² over 16×16 cells within 5 standard
    deviations of its mean), and uncorrelated with another dimension and another bounce."""
    n_pix = 20000
    q = np.arange(n_pix)
    A = _stratified_points(1, q, 3, 2, 1, 2)
    B = _stratified_points(1, q, 3, 2, 1, 1)
    C = _stratified_points(1, q, 3, 2, 2, 2)
    H, _, _ = np.histogram2d(A[:, 0], A[:, 1], bins=16, range=[[0, 1], [0, 1]])
    e = A.shape[0] / 256
    chi2 = float(((H - e) ** 2 / e).sum())
    assert abs(chi2 - 255) < 5 * math.sqrt(2 * 255), chi2
    sd = 1.0 / math.sqrt(A.shape[0])
    for other in (B, C):
        for c in range(2):
            assert abs(np.corrcoef(A[:, c], other[:, c])[0, 1]) < 5 * sd
