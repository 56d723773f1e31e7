"""The local illumination models of the lecture at one shading point (SPEC §3).

``shade_point`` is the single place where ambient, diffuse and specular terms are summed over the
lights; flat, Gouraud and Phong shading differ only in *where* they call it (centroids, vertices
or pixels). It writes the three terms separately so the renderer can output them as AOVs.
"""

from __future__ import annotations


from numba import njit, prange

from .lights import light_arrival
from .models import INV_PI, normalized_weights, specular_lobe, specular_normalization
from .records import M_KA, M_KA_TEXTURED, M_KD, M_KS, M_MODEL, M_P, MODEL_LAMBERT, REFLECTION_CLASSIC


@njit(cache=True)
def shade_point(x0, x1, x2, n0, n1, n2, v0, v1, v2, mat, tex, lights, vis, reflection, ca, out):
    """Radiance (nits) leaving x toward v, split into terms.

    ``mat`` is a material record, ``tex`` (3 floats) the colour of its kd texture at x ((1, 1, 1)
    where it has none): kd·tex is the diffuse coefficient, and ka·tex the ambient one where the
    record's M_KA_TEXTURED is set. ``lights`` the light records, ``vis[i]`` the visibility of light i
    (1 lit, 0 shadowed), ``ca`` the ambient radiance. ``out`` (12 floats) receives
    ambient·3, diffuse·3, specular·3 and the illuminance Σ E_i·max(0, n·l_i) ·3.
    Classic: c_i = E_i/π times kd·max(0, n·l_i) + ks·lobe. Normalized: f(l_i, v)·E_i·max(0, n·l_i).
    """
    for k in range(12):
        out[k] = 0.0
    ka_tex = mat[M_KA_TEXTURED] > 0.0
    for c in range(3):
        out[c] = mat[M_KA + c] * ca[c] * (tex[c] if ka_tex else 1.0)
    kd0 = mat[M_KD] * tex[0]
    kd1 = mat[M_KD + 1] * tex[1]
    kd2 = mat[M_KD + 2] * tex[2]
    model = int(mat[M_MODEL])
    p = mat[M_P]
    has_specular = model != MODEL_LAMBERT
    spec_norm = specular_normalization(model, p)
    for i in range(lights.shape[0]):
        if vis[i] <= 0.0:
            continue
        lx, ly, lz, dist, e0, e1, e2 = light_arrival(lights[i], x0, x1, x2)
        cos_l = n0 * lx + n1 * ly + n2 * lz
        if cos_l <= 0.0:
            continue  # a light behind the surface contributes nothing, specular included
        w = vis[i]
        e0 *= w
        e1 *= w
        e2 *= w
        out[9] += e0 * cos_l
        out[10] += e1 * cos_l
        out[11] += e2 * cos_l
        if reflection == REFLECTION_CLASSIC:
            # c_i = E_i/π times kd·max(0, n·l_i) + ks·lobe (the lecture's form: no cos on the lobe).
            lobe = specular_lobe(model, n0, n1, n2, lx, ly, lz, v0, v1, v2, p) if has_specular else 0.0
            d = cos_l * INV_PI
            s = lobe * INV_PI
        else:
            # f(l_i, v)·E_i·max(0, n·l_i) with f = kd·a + ks·b.
            a, b = normalized_weights(model, n0, n1, n2, lx, ly, lz, v0, v1, v2, p, spec_norm)
            d = a * cos_l
            s = b * cos_l
        out[3] += kd0 * e0 * d
        out[4] += kd1 * e1 * d
        out[5] += kd2 * e2 * d
        out[6] += mat[M_KS] * e0 * s
        out[7] += mat[M_KS + 1] * e1 * s
        out[8] += mat[M_KS + 2] * e2 * s


@njit(cache=True, parallel=True)
def shade_points(X, N, V, point_mat, point_tex, materials, lights, vis, reflection, ca, terms):
    """shade_point for every row: X, N, V are (P, 3) positions, shading normals and view vectors,
    ``point_tex`` (P, 3) the kd texture colour at each point (ones where untextured),
    ``vis`` (P, n_lights), ``terms`` (P, 12) the output."""
    for q in prange(X.shape[0]):
        shade_point(X[q, 0], X[q, 1], X[q, 2], N[q, 0], N[q, 1], N[q, 2], V[q, 0], V[q, 1], V[q, 2],
                    materials[point_mat[q]], point_tex[q], lights, vis[q], reflection, ca, terms[q])
