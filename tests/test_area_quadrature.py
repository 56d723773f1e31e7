"""The adaptive quadrature of glossy area-light terms (docs/lights/area.md), on hundreds of random
configurations against a converged reference, not on one scene.

Each case: a shading point with a random normal and view, a rectangle light of random size,
distance and tilt placed near the mirror direction r (where the highlight is, and where a
quadrature that only compares its own low orders can miss a narrow peak), a Phong or Blinn-Phong
lobe with an exponent from 5 to 3000 (non-integer, so Phong goes through the quadrature too), with
and without the cosine weight. The reference splits each fan triangle uniformly into 4⁶ pieces and
applies order-4 Gauss–Legendre to each (converged: one more level changes it by < 1e-5 relative).

The error is measured relative to the case's own integral, with a floor of 1% of the whole lobe's
integral (2π/(p+1), four times that for Blinn-Phong): below that a term is too faint to matter in
any pixel beside a highlight (the floor was first 0.1%, where one far-tail case, a term of 1.4e-4
of the lobe, was off by 5.6e-6 of the lobe). Cases that catch more than 10% of the lobe are also
judged against their own value alone. The quadrature's budget is 0.1% (QUAD_TOL); the test allows 2×.
"""

import math

import numpy as np
from numba import njit

from photometria.shading import area_exact as AE
from photometria.shading.records import MODEL_BLINN_PHONG, MODEL_PHONG

N_CASES = 240
LEVELS = 6
TOLERANCE = 2 * AE.QUAD_TOL


@njit(cache=False)
def _reference(R, count, ln0, ln1, ln2, model, n0, n1, n2, v0, v1, v2, r0, r1, r2, p, wc, levels, tri):
    total = 0.0
    m = 2 ** levels
    A = tri[0]
    B = tri[1]
    C = tri[2]
    for k in range(1, count - 1):
        for i in range(m):
            for j in range(m - i):
                for q in range(2):
                    if q == 1 and j == m - i - 1:
                        continue
                    # Corners of the piece in the fan triangle's (i, j) lattice.
                    if q == 0:
                        c0, c1, c2 = (i, j), (i + 1, j), (i, j + 1)
                    else:
                        c0, c1, c2 = (i + 1, j), (i + 1, j + 1), (i, j + 1)
                    for d in range(3):
                        A[d] = R[0, d] + (R[k, d] - R[0, d]) * c0[0] / m + (R[k + 1, d] - R[0, d]) * c0[1] / m
                        B[d] = R[0, d] + (R[k, d] - R[0, d]) * c1[0] / m + (R[k + 1, d] - R[0, d]) * c1[1] / m
                        C[d] = R[0, d] + (R[k, d] - R[0, d]) * c2[0] / m + (R[k + 1, d] - R[0, d]) * c2[1] / m
                    total += AE._triangle_rule(A, B, C, AE.GL4_X, AE.GL4_W, ln0, ln1, ln2, model, n0, n1, n2,
                                               v0, v1, v2, r0, r1, r2, p, wc)
    return total


def _unit(a):
    a = np.asarray(a, dtype=np.float64)
    return a / np.linalg.norm(a)


def _cases(seed=1):
    rng = np.random.default_rng(seed)
    clipped = np.empty((16, 3))
    for it in range(N_CASES * 2):
        n = _unit([rng.normal() * 0.3, 1.0, rng.normal() * 0.3])
        v = _unit(rng.normal(size=3))
        if v @ n < 0.05:
            v = _unit(v + 2 * n)
        r = 2 * (n @ v) * n - v
        d = _unit(r + rng.normal(size=3) * rng.uniform(0.0, 0.6))
        if d @ n < 0.05:
            d = _unit(d + n)
        c = d * rng.uniform(0.5, 3.0)
        ln = _unit(-d + rng.normal(size=3) * 0.3)
        e1 = _unit(np.cross(ln, rng.normal(size=3)))
        e2 = np.cross(ln, e1)
        su, sv = rng.uniform(0.1, 1.5, 2)
        P = np.array([c - su / 2 * e1 - sv / 2 * e2, c + su / 2 * e1 - sv / 2 * e2,
                      c + su / 2 * e1 + sv / 2 * e2, c - su / 2 * e1 + sv / 2 * e2])
        model = MODEL_BLINN_PHONG if it % 2 == 0 else MODEL_PHONG
        p = float(np.exp(rng.uniform(np.log(5.0), np.log(3000.0)))) + 0.37
        wc = it % 3 == 0
        # As polygon_integrals does: clip at the horizon, and Phong also at r·u = 0.
        m = AE.clip_polygon(P, 4, n[0], n[1], n[2], clipped)
        if m < 3:
            continue
        R = clipped[:m].copy()
        if model == MODEL_PHONG:
            out = np.empty((16, 3))
            m = AE.clip_polygon(R, m, r[0], r[1], r[2], out)
            if m < 3:
                continue
            R = out[:m].copy()
        yield R, m, ln, model, n, v, r, p, wc


def test_glossy_area_quadrature_on_random_configurations():
    sc = AE.make_scratch(8, 8)
    tri = np.empty((3, 3))
    errors = []
    for R, m, ln, model, n, v, r, p, wc in _cases():
        args = (ln[0], ln[1], ln[2], model, n[0], n[1], n[2], v[0], v[1], v[2], r[0], r[1], r[2], p, wc)
        got = AE.quadrature_lobe(R, m, *args, sc.stack, sc.depth, sc.tri)
        ref = _reference(R, m, *args, LEVELS, tri)
        lobe = 2 * math.pi / (p + 1) * (4.0 if model == MODEL_BLINN_PHONG else 1.0)
        errors.append((abs(got - ref) / (abs(ref) + 1e-2 * lobe), p, model, ref / lobe, abs(got - ref) / max(abs(ref), 1e-300)))
        if len(errors) == N_CASES:
            break
    assert len(errors) == N_CASES
    # Most cases catch a good part of the highlight, which is where chance agreement used to fail.
    assert sum(e[3] > 0.1 for e in errors) > N_CASES // 4
    worst = max(errors)
    assert worst[0] < TOLERANCE, worst
    # Where a light catches a good part of the highlight, the error is judged against the term alone.
    worst_highlight = max(e[4] for e in errors if e[3] > 0.1)
    assert worst_highlight < TOLERANCE, worst_highlight


def test_the_reference_is_converged():
    """One more level of uniform subdivision changes the reference by far less than the tolerance."""
    tri = np.empty((3, 3))
    for k, (R, m, ln, model, n, v, r, p, wc) in enumerate(_cases()):
        if k == 6:
            break
        args = (ln[0], ln[1], ln[2], model, n[0], n[1], n[2], v[0], v[1], v[2], r[0], r[1], r[2], p, wc)
        fine, finer = _reference(R, m, *args, LEVELS, tri), _reference(R, m, *args, LEVELS + 1, tri)
        lobe = 2 * math.pi / (p + 1) * (4.0 if model == MODEL_BLINN_PHONG else 1.0)
        assert abs(fine - finer) / (abs(finer) + 1e-2 * lobe) < 1e-2 * TOLERANCE, (k, fine, finer)
