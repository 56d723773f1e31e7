"""The local illumination models of the lecture at one shading point (docs/models/lambert.md, phong.md, blinn-phong.md, normalized.md).

``shade_sample`` is the single place where ambient, diffuse and specular terms are summed over the
lights; flat, Gouraud and Phong shading differ only in *where* they call it (centroids, vertices
or pixels). It writes the three terms separately so the renderer can output them as AOVs.
"""

from __future__ import annotations


import numpy as np
from numba import njit

from .bundles import ShadingSites
from .lights import light_arrival_at
from .models.dispatch import reflection_weights, specular_normalization
from .records import M_KA, M_KA_TEXTURED, M_KD, M_KS, M_MODEL, M_P, M_PARAM, REFLECTION_CLASSIC


@njit(cache=True, nogil=True)
def shade_sample(materials, m, tex0, tex1, tex2, lights, vis, vis_base, reflection, ca, x0, x1, x2, n0, n1, n2,
                 v0, v1, v2):
    """Radiance (nits) leaving x toward v, split into terms: a tuple of ambient·3, diffuse·3,
    specular·3 and the illuminance Σ E_i·max(0, n·l_i) ·3.

    ``materials[m]`` is the material record, ``tex`` the colour of its kd texture at x ((1, 1, 1)
    where it has none): kd·tex is the diffuse coefficient, and ka·tex the ambient one where the
    record's M_KA_TEXTURED is set. ``lights`` the light records, ``vis[vis_base + i]`` the
    visibility of light i (1 lit, 0 shadowed), ``ca`` the ambient radiance.
    Classic: c_i = E_i/π times kd·max(0, n·l_i) + ks·lobe. Normalized: f(l_i, v)·E_i·max(0, n·l_i)
    (``models.dispatch.reflection_weights``; Oren-Nayar's f is the same in both).
    Records are read in place, never as row views (a view costs more than a light's formula).
    """
    ka_tex = materials[m, M_KA_TEXTURED] > 0.0
    a0 = materials[m, M_KA] * ca[0] * (tex0 if ka_tex else 1.0)
    a1 = materials[m, M_KA + 1] * ca[1] * (tex1 if ka_tex else 1.0)
    a2 = materials[m, M_KA + 2] * ca[2] * (tex2 if ka_tex else 1.0)
    kd0 = materials[m, M_KD] * tex0
    kd1 = materials[m, M_KD + 1] * tex1
    kd2 = materials[m, M_KD + 2] * tex2
    ks0 = materials[m, M_KS]
    ks1 = materials[m, M_KS + 1]
    ks2 = materials[m, M_KS + 2]
    model = int(materials[m, M_MODEL])
    p = materials[m, M_P]
    c0 = materials[m, M_PARAM]
    c1 = materials[m, M_PARAM + 1]
    classic = reflection == REFLECTION_CLASSIC
    spec_norm = 0.0 if classic else specular_normalization(model, p)
    d0 = d1 = d2 = 0.0
    s0 = s1 = s2 = 0.0
    i0 = i1 = i2 = 0.0
    for i in range(lights.shape[0]):
        w = vis[vis_base + i]
        if w <= 0.0:
            continue
        lx, ly, lz, dist, e0, e1, e2 = light_arrival_at(lights, i, x0, x1, x2)
        cos_l = n0 * lx + n1 * ly + n2 * lz
        if cos_l <= 0.0:
            continue  # a light behind the surface contributes nothing, specular included
        e0 *= w
        e1 *= w
        e2 *= w
        i0 += e0 * cos_l
        i1 += e1 * cos_l
        i2 += e2 * cos_l
        # The light adds E_i·(kd·d + ks·sp): classic or normalized, as the model writes it.
        d, sp = reflection_weights(model, classic, cos_l, n0, n1, n2, lx, ly, lz, v0, v1, v2, p, spec_norm, c0, c1)
        d0 += kd0 * e0 * d
        d1 += kd1 * e1 * d
        d2 += kd2 * e2 * d
        s0 += ks0 * e0 * sp
        s1 += ks1 * e1 * sp
        s2 += ks2 * e2 * sp
    return a0, a1, a2, d0, d1, d2, s0, s1, s2, i0, i1, i2


@njit(cache=True, nogil=True)
def shade_point(x0, x1, x2, n0, n1, n2, v0, v1, v2, mat, tex, lights, vis, reflection, ca, out):
    """``shade_sample`` for one material record ``mat``, the texture colour ``tex`` (3 floats) and
    the visibilities ``vis`` (one per light); writes the 12 terms into ``out``."""
    r = shade_sample(mat.reshape((1, mat.shape[0])), 0, tex[0], tex[1], tex[2], lights, vis, 0, reflection, ca,
                     x0, x1, x2, n0, n1, n2, v0, v1, v2)
    for k in range(12):
        out[k] = r[k]


@njit(cache=True, nogil=True)
def shade_points_chunk(chunk, n_chunks, sites, materials, lights, vis, reflection, ca, terms):
    """shade_sample for every row of a chunk of the points ``sites`` (a ShadingSites, bundles.py):
    ``vis`` (P, n_lights), ``terms`` (P, 12) the output."""
    X, N, V, point_mat, point_tex = sites.X, sites.N, sites.V, sites.material, sites.tex
    P = X.shape[0]
    L = lights.shape[0]
    flat_vis = vis.reshape(vis.size)
    for q in range(chunk * P // n_chunks, (chunk + 1) * P // n_chunks):
        r = shade_sample(materials, point_mat[q], point_tex[q, 0], point_tex[q, 1], point_tex[q, 2], lights,
                         flat_vis, q * L, reflection, ca, X[q, 0], X[q, 1], X[q, 2], N[q, 0], N[q, 1], N[q, 2],
                         V[q, 0], V[q, 1], V[q, 2])
        for k in range(12):
            terms[q, k] = r[k]


def shade_points(X, N, V, point_mat, point_tex, materials, lights, vis, reflection, ca, terms):
    """``shade_points_chunk`` over all rows at once (for a few points: no threads)."""
    shade_points_chunk(0, 1, ShadingSites(X, N, V, point_mat, point_tex), materials, lights, np.ascontiguousarray(vis),
                       reflection, ca, terms)
