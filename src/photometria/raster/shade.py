"""Where the raster renderer lights the surface: the shading points of flat, Gouraud and Phong shading.

* flat — one point per visible triangle, at its centroid, with its face normal;
* Gouraud — one point per vertex of a visible triangle (and per facing: a vertex of triangles
  that face the eye and of triangles that face away is lit with its normal and with the flipped one);
* Phong — one point per visible pixel sample, with the interpolated, renormalized normal.
A textured material's kd is multiplied by its texture at each point's (u, v) (``point_textures``).
All points go through the same shadow-ray batch and the same ``shade_points`` call; ``resolve``
then turns point terms into pixel values (direct for Phong, constant per triangle for flat,
perspective-correct interpolation of vertex colours for Gouraud).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..shading.records import M_KD_TEXTURE, SHADING_FLAT, SHADING_PHONG
from ..shading.texture import sample_texture
from .parallel import run_chunks


@njit(cache=True, nogil=True, inline="always")
def view_vector(x0, x1, x2, eye, fwd, ortho):
    """v: unit vector from x to the eye; the reverse view direction for an orthographic camera."""
    v0, v1, v2, _ = view_ray(x0, x1, x2, eye, fwd, ortho)
    return v0, v1, v2


@njit(cache=True, nogil=True, inline="always")
def view_ray(x0, x1, x2, eye, fwd, ortho):
    """(v0, v1, v2, depth): ``view_vector`` and x's distance along the camera ray, the depth AOV
    (docs/aovs.md): |x − eye|, or (x − eye)·forward for an orthographic camera."""
    d0 = eye[0] - x0
    d1 = eye[1] - x1
    d2 = eye[2] - x2
    if ortho:
        return -fwd[0], -fwd[1], -fwd[2], -(d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2])
    d = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if d == 0.0:
        return -fwd[0], -fwd[1], -fwd[2], d
    # One division and three products (the vector's components scaled by 1/d): within an ulp
    # of three divisions, at a third of their cost on SIMD lanes (docs/renderers/raster.md).
    r = 1.0 / d
    return d0 * r, d1 * r, d2 * r, d


@njit(cache=True, nogil=True, inline="always")
def gouraud_side(P, F, NG, t, c, eye, fwd, ortho):
    """1 where triangle t faces away from the eye as seen from its corner c (normals flip), else 0."""
    k = F[t, c]
    v0, v1, v2 = view_vector(P[k, 0], P[k, 1], P[k, 2], eye, fwd, ortho)
    return 1 if NG[t, 0] * v0 + NG[t, 1] * v1 + NG[t, 2] * v2 < 0.0 else 0


@njit(cache=True, nogil=True, inline="always")
def interpolate_corners(t, b1, b2, F, A):
    """b0·A[a] + b1·A[b] + b2·A[c] over triangle t's corners a, b, c (b0 = 1 − b1 − b2): a sample's
    position (A the vertex positions) or interpolated normal (A the vertex normals)."""
    b0 = 1.0 - b1 - b2
    a = F[t, 0]
    b = F[t, 1]
    c = F[t, 2]
    return (b0 * A[a, 0] + b1 * A[b, 0] + b2 * A[c, 0], b0 * A[a, 1] + b1 * A[b, 1] + b2 * A[c, 1],
            b0 * A[a, 2] + b1 * A[b, 2] + b2 * A[c, 2])


@njit(cache=True, nogil=True, inline="always")
def phong_interpolate(t, b1, b2, F, P, N):
    """A Phong sample's position x and interpolated (not yet unit) normal, from its triangle t and
    barycentrics (b1, b2): the gathering half of ``phong_point``."""
    x0, x1, x2 = interpolate_corners(t, b1, b2, F, P)
    n0, n1, n2 = interpolate_corners(t, b1, b2, F, N)
    return x0, x1, x2, n0, n1, n2


@njit(cache=True, nogil=True, inline="always")
def phong_orient(x0, x1, x2, n0, n1, n2, g0, g1, g2, eye, fwd, ortho):
    """The arithmetic half of ``phong_point`` (no memory reads but the camera's): the normal n
    renormalized (the face normal g where it vanishes) and turned toward the eye, the view
    vector v and the side sgn. Returns (n0, n1, n2, v0, v1, v2, sgn)."""
    n0, n1, n2, v0, v1, v2, sgn, _ = phong_orient_ray(x0, x1, x2, n0, n1, n2, g0, g1, g2, eye, fwd, ortho)
    return n0, n1, n2, v0, v1, v2, sgn


@njit(cache=True, nogil=True, inline="always")
def phong_orient_ray(x0, x1, x2, n0, n1, n2, g0, g1, g2, eye, fwd, ortho):
    """``phong_orient``, and x's depth (``view_ray``) last."""
    ln = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    if ln > 0.0:
        r = 1.0 / ln  # as in view_ray: one division
        n0 *= r; n1 *= r; n2 *= r
    else:
        n0 = g0; n1 = g1; n2 = g2
    v0, v1, v2, depth = view_ray(x0, x1, x2, eye, fwd, ortho)
    sgn = 1.0 if g0 * v0 + g1 * v1 + g2 * v2 >= 0.0 else -1.0
    return sgn * n0, sgn * n1, sgn * n2, v0, v1, v2, sgn, depth


@njit(cache=True, nogil=True, inline="always")
def phong_point(t, b1, b2, F, P, N, NG, eye, fwd, ortho):
    """A Phong sample's shading point: position x, the interpolated and renormalized normal n
    turned toward the eye (the face normal where the interpolation vanishes), the view vector v
    and the side sgn (−1 where the triangle faces away: n and the offset normal sgn·NG flip)."""
    x0, x1, x2, n0, n1, n2 = phong_interpolate(t, b1, b2, F, P, N)
    n0, n1, n2, v0, v1, v2, sgn = phong_orient(x0, x1, x2, n0, n1, n2, NG[t, 0], NG[t, 1], NG[t, 2], eye, fwd, ortho)
    return x0, x1, x2, n0, n1, n2, v0, v1, v2, sgn


@njit(cache=True, nogil=True, inline="always")
def vertex_side(NG, t, VV, k):
    """``gouraud_side`` with the view vector at vertex k given: VV[k] = view_vector(P[k])."""
    return 1 if NG[t, 0] * VV[k, 0] + NG[t, 1] * VV[k, 1] + NG[t, 2] * VV[k, 2] < 0.0 else 0


def assign_points(g_tri, mesh, view, phong_points, gouraud, threads=1):
    """Number the shading points of the G-buffer's triangles ``g_tri`` (H, W, S) of ``mesh`` (a
    RasterMesh, raster/bundles.py) seen from ``view`` (a RasterView): per flat triangle, per
    (vertex, side) for Gouraud, and per Phong sample if ``phong_points`` (else sample_point is a
    1×1×1 placeholder of −1: they are lit in resolve). Also returns VV (V, 3), the view vector at
    every vertex where ``gouraud`` (a 1×3 placeholder otherwise), which decides a Gouraud corner's
    side (``vertex_side``).

    Returns (sample_point, tri_point, vert_point, vert_material, n_points, VV). The numbering
    depends on the frame only, not on the threads: the Phong samples in row order first, then the
    flat triangles by index, then each vertex's sides by index. A vertex belongs to one mesh part,
    so to one material (``vert_material``)."""
    H, W, S = g_tri.shape
    n_tris, n_verts = mesh.faces.shape[0], mesh.positions.shape[0]
    sample_point = np.full((H, W, S) if phong_points else (1, 1, 1), -1, dtype=np.int64)
    tri_point = np.full(n_tris, -1, dtype=np.int64)
    vert_point = np.full((n_verts, 2), -1, dtype=np.int64)
    vert_material = np.zeros(n_verts, dtype=np.int32)
    VV = np.zeros((n_verts if gouraud else 1, 3))
    if gouraud and n_verts:
        run_chunks(view_vectors, max(1, min(4 * threads, n_verts // 4096)), threads, mesh.positions, view, VV)
    row_count = np.zeros(H, dtype=np.int64)
    seen = np.zeros(n_tris, dtype=np.uint8)
    vert_seen = np.zeros((n_verts, 2), dtype=np.uint8)
    n_chunks = max(1, min(H, 4 * threads))
    run_chunks(mark_samples, n_chunks, threads, g_tri, mesh.tri_shading, phong_points, row_count, seen)
    if gouraud and n_tris:
        run_chunks(mark_corners, max(1, min(4 * threads, n_tris // 4096)), threads, mesh, VV, seen, vert_seen,
                   vert_material)
    row_start = np.zeros(H, dtype=np.int64)
    n = number_points(phong_points, row_count, row_start, mesh.tri_shading, seen, tri_point, vert_seen, vert_point)
    if phong_points:
        run_chunks(number_samples, n_chunks, threads, g_tri, mesh.tri_shading, row_start, sample_point)
    return sample_point, tri_point, vert_point, vert_material, n, VV


@njit(cache=True, nogil=True)
def view_vectors(chunk, n_chunks, P, view, VV):
    """VV[k]: the view vector at vertex k, for the vertices of this chunk."""
    eye, fwd, ortho = view.eye, view.forward, view.orthographic
    for k in range(chunk * P.shape[0] // n_chunks, (chunk + 1) * P.shape[0] // n_chunks):
        v0, v1, v2 = view_vector(P[k, 0], P[k, 1], P[k, 2], eye, fwd, ortho)
        VV[k, 0] = v0; VV[k, 1] = v1; VV[k, 2] = v2


@njit(cache=True, nogil=True)
def mark_samples(chunk, n_chunks, g_tri, tri_shading, phong_points, row_count, seen):
    """For the rows of this chunk: row_count[j], the Phong samples of row j (if ``phong_points``),
    and seen[t] = 1 for each flat or Gouraud triangle a sample sees (threads only ever write 1)."""
    H, W, S = g_tri.shape
    for j in range(chunk * H // n_chunks, (chunk + 1) * H // n_chunks):
        c = 0
        for i in range(W):
            for s in range(S):
                t = g_tri[j, i, s]
                if t < 0:
                    continue
                if tri_shading[t] == SHADING_PHONG:
                    c += 1
                elif seen[t] == 0:
                    seen[t] = 1
        row_count[j] = c if phong_points else 0


@njit(cache=True, nogil=True)
def mark_corners(chunk, n_chunks, mesh, VV, seen, vert_seen, vert_material):
    """vert_seen[k, side] = 1 for each corner of a seen Gouraud triangle of this chunk, on the side
    it is seen from (``vertex_side``), and the vertex's material."""
    F, NG, tri_shading, tri_material = mesh.faces, mesh.face_normals, mesh.tri_shading, mesh.tri_material
    for t in range(chunk * F.shape[0] // n_chunks, (chunk + 1) * F.shape[0] // n_chunks):
        if seen[t] == 0 or tri_shading[t] == SHADING_PHONG or tri_shading[t] == SHADING_FLAT:
            continue
        for c in range(3):
            k = F[t, c]
            vert_seen[k, vertex_side(NG, t, VV, k)] = 1
            vert_material[k] = tri_material[t]


@njit(cache=True, nogil=True)
def number_points(phong_points, row_count, row_start, tri_shading, seen, tri_point, vert_seen, vert_point):
    """The points' numbers: row_start[j] the first of row j's Phong samples (if ``phong_points``),
    then tri_point for the seen flat triangles, then vert_point for the seen vertex sides.
    Returns the number of points."""
    n = 0
    if phong_points:
        for j in range(row_count.shape[0]):
            row_start[j] = n
            n += row_count[j]
    for t in range(seen.shape[0]):
        if seen[t] and tri_shading[t] == SHADING_FLAT:
            tri_point[t] = n
            n += 1
    for k in range(vert_seen.shape[0]):
        for side in range(2):
            if vert_seen[k, side]:
                vert_point[k, side] = n
                n += 1
    return n


@njit(cache=True, nogil=True)
def number_samples(chunk, n_chunks, g_tri, tri_shading, row_start, sample_point):
    """sample_point for the Phong samples of this chunk's rows, from row_start on in row order."""
    H, W, S = g_tri.shape
    for j in range(chunk * H // n_chunks, (chunk + 1) * H // n_chunks):
        n = row_start[j]
        for i in range(W):
            for s in range(S):
                t = g_tri[j, i, s]
                if t >= 0 and tri_shading[t] == SHADING_PHONG:
                    sample_point[j, i, s] = n
                    n += 1


@njit(cache=True, parallel=True)
def fill_points(gb, places, mesh, view, out):
    """Position X, shading normal NS, offset normal NO (for shadow rays), view V and material of
    each point numbered in ``places``, into ``out`` (the bundles of raster/bundles.py:
    GBufferArrays, PointPlaces, RasterMesh, RasterView, PlacedPoints)."""
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2
    sample_point, tri_point, vert_point, vert_material = (places.sample_point, places.tri_point, places.vert_point,
                                                          places.vert_material)
    F, P, N, NG, tri_material = mesh.faces, mesh.positions, mesh.normals, mesh.face_normals, mesh.tri_material
    eye, fwd, ortho = view.eye, view.forward, view.orthographic
    X, NS, NO, V, pmat = out.X, out.NS, out.NO, out.V, out.pmat
    H, W, S = sample_point.shape
    # Phong: per sample.
    for j in prange(H):
        for i in range(W):
            for s in range(S):
                q = sample_point[j, i, s]
                if q < 0:
                    continue
                t = g_tri[j, i, s]
                x0, x1, x2, n0, n1, n2, v0, v1, v2, sgn = phong_point(t, g_b1[j, i, s], g_b2[j, i, s], F, P, N, NG,
                                                                      eye, fwd, ortho)
                X[q, 0] = x0; X[q, 1] = x1; X[q, 2] = x2
                NS[q, 0] = n0; NS[q, 1] = n1; NS[q, 2] = n2
                NO[q, 0] = sgn * NG[t, 0]; NO[q, 1] = sgn * NG[t, 1]; NO[q, 2] = sgn * NG[t, 2]
                V[q, 0] = v0; V[q, 1] = v1; V[q, 2] = v2
                pmat[q] = tri_material[t]
    # Flat: per triangle, at the centroid, with the face normal.
    for t in prange(F.shape[0]):
        q = tri_point[t]
        if q < 0:
            continue
        for d in range(3):
            X[q, d] = (P[F[t, 0], d] + P[F[t, 1], d] + P[F[t, 2], d]) / 3.0
        v0, v1, v2 = view_vector(X[q, 0], X[q, 1], X[q, 2], eye, fwd, ortho)
        sgn = 1.0 if NG[t, 0] * v0 + NG[t, 1] * v1 + NG[t, 2] * v2 >= 0.0 else -1.0
        for d in range(3):
            NS[q, d] = sgn * NG[t, d]
            NO[q, d] = sgn * NG[t, d]
        V[q, 0] = v0; V[q, 1] = v1; V[q, 2] = v2
        pmat[q] = tri_material[t]
    # Gouraud: per vertex and side, the vertex normal flipped on the side facing away.
    for k in prange(vert_point.shape[0]):
        for side in range(2):
            q = vert_point[k, side]
            if q < 0:
                continue
            sgn = -1.0 if side == 1 else 1.0
            for d in range(3):
                X[q, d] = P[k, d]
                NS[q, d] = sgn * N[k, d]
                NO[q, d] = sgn * N[k, d]
            v0, v1, v2 = view_vector(P[k, 0], P[k, 1], P[k, 2], eye, fwd, ortho)
            V[q, 0] = v0; V[q, 1] = v1; V[q, 2] = v2
            pmat[q] = vert_material[k]


@njit(cache=True, parallel=True)
def point_textures(gb, places, F, UV, pmat, surfaces, ptex):
    """ptex (P, 3): the kd texture colour at each shading point, (1, 1, 1) where its material has
    no texture (``gb`` GBufferArrays and ``places`` PointPlaces of raster/bundles.py, ``surfaces``
    the Surfaces of shading/bundles.py; F the faces, UV the texture coordinates, pmat each
    point's material). The texture coordinates are those of the point's position: a Phong
    sample's perspective-correct interpolated (u, v), a flat triangle's centroid (u, v), a Gouraud
    vertex's."""
    g_tri, g_b1, g_b2 = gb.tri, gb.b1, gb.b2
    sample_point, tri_point, vert_point = places.sample_point, places.tri_point, places.vert_point
    materials, textures, tex_info = surfaces.materials, surfaces.textures, surfaces.tex_info
    ptex[:] = 1.0
    if tex_info.shape[0] == 0:
        return
    H, W, S = sample_point.shape
    for j in prange(H):
        for i in range(W):
            for s in range(S):
                q = sample_point[j, i, s]
                if q < 0:
                    continue
                tex = int(materials[pmat[q], M_KD_TEXTURE])
                if tex < 0:
                    continue
                t = g_tri[j, i, s]
                b1 = g_b1[j, i, s]
                b2 = g_b2[j, i, s]
                b0 = 1.0 - b1 - b2
                a = F[t, 0]
                b = F[t, 1]
                c = F[t, 2]
                u = b0 * UV[a, 0] + b1 * UV[b, 0] + b2 * UV[c, 0]
                v = b0 * UV[a, 1] + b1 * UV[b, 1] + b2 * UV[c, 1]
                r, g, bl = sample_texture(textures, tex_info, tex, u, v)
                ptex[q, 0] = r; ptex[q, 1] = g; ptex[q, 2] = bl
    for t in prange(F.shape[0]):
        q = tri_point[t]
        if q < 0:
            continue
        tex = int(materials[pmat[q], M_KD_TEXTURE])
        if tex < 0:
            continue
        u = (UV[F[t, 0], 0] + UV[F[t, 1], 0] + UV[F[t, 2], 0]) / 3.0
        v = (UV[F[t, 0], 1] + UV[F[t, 1], 1] + UV[F[t, 2], 1]) / 3.0
        r, g, bl = sample_texture(textures, tex_info, tex, u, v)
        ptex[q, 0] = r; ptex[q, 1] = g; ptex[q, 2] = bl
    for k in prange(vert_point.shape[0]):
        for side in range(2):
            q = vert_point[k, side]
            if q < 0:
                continue
            tex = int(materials[pmat[q], M_KD_TEXTURE])
            if tex < 0:
                continue
            r, g, bl = sample_texture(textures, tex_info, tex, UV[k, 0], UV[k, 1])
            ptex[q, 0] = r; ptex[q, 1] = g; ptex[q, 2] = bl
