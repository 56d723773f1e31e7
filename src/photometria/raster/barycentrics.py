"""A screen triangle's barycentrics at a pixel sample, perspective-correct (docs/renderers/raster.md).

The z-buffer (``rasterize.raster_bands``) keeps, per pixel sample, only the triangle that wins
and its depth key, found with

- the edge functions l_k at the sample position (px, py), normalized so that l0 + l1 + l2 = 1
  (``edge_weights``);
- the depth key Σ l_k·w_k, w_k = 1/z_k (perspective), or −Σ l_k·z_k (orthographic).

The barycentrics of the winner at the sample, b_k = l_k·w_k / Σ l_j·w_j (Heckbert & Moreton
1991; b_k = l_k orthographic), are worked out when something reads them, from the triangle's
screen corners. Along a row (py fixed) each l_k is linear in px, so b1 and b2 are ratios of
linear functions of px (``row_coefficients``): per sample, three products and sums, one
division, two products (``barycentrics_at``). The same functions serve ``fill_barycentrics``
(every sample of a frame, for the kernels that read the G-buffer's b1, b2) and the Phong rows,
which work them out as they shade, so both give the same numbers; the rasterizer writes only
a clipped piece's (``perspective_barycentrics``) and keeps 12 bytes a sample, not 28.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True, inline="always")
def triangle_corners(t, tris):
    """Drawn triangle t's screen corners (x_k, y_k, pixels), w_k (1/z_k, or 1 orthographic) and
    1/(twice its signed screen area), as the rasterizer worked them out (``tris``: ScreenTriangles)."""
    F, sx, sy, vw = tris.faces, tris.sx, tris.sy, tris.w
    a = F[t, 0]
    b = F[t, 1]
    c = F[t, 2]
    return sx[a], sy[a], sx[b], sy[b], sx[c], sy[c], vw[a], vw[b], vw[c], tris.inv_area[t]


@njit(cache=True, nogil=True, inline="always")
def triangle_area(x0, y0, x1, y1, x2, y2):
    """Twice the signed area of a screen triangle (negative: counter-clockwise, y down)."""
    return (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)


@njit(cache=True, nogil=True, inline="always")
def edge_weights(px, x0, x1, x2, c0, c1, c2, inv_area):
    """(l0, l1, l2) at a sample x position px of a row whose c_k = y_k − py: the edge
    functions, normalized so that they sum to 1 for either winding; all ≥ 0 inside."""
    l0 = ((x1 - px) * c2 - (x2 - px) * c1) * inv_area
    l1 = ((x2 - px) * c0 - (x0 - px) * c2) * inv_area
    return l0, l1, 1.0 - l0 - l1


@njit(cache=True, nogil=True, inline="always")
def depth_key(l0, l1, l2, w0, w1, w2, z0, z1, z2, ortho):
    """The z-buffer's key, larger = nearer: Σ l_k·w_k = 1/z (perspective), −z (orthographic)."""
    if ortho:
        return -(l0 * z0 + l1 * z1 + l2 * z2)
    return l0 * w0 + l1 * w1 + l2 * w2


@njit(cache=True, nogil=True, inline="always")
def perspective_barycentrics(l1, l2, w1, w2, key, ortho):
    """(b1, b2) of the original triangle from the edge weights and the depth key."""
    if ortho:
        return l1, l2
    return l1 * w1 / key, l2 * w2 / key


@njit(cache=True, nogil=True, inline="always")
def row_coefficients(x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, py, ortho):
    """(u1, u1′, u2, u2′, k, k′): along the row at sample height py, b1 = (u1 + px·u1′)/(k + px·k′)
    and b2 = (u2 + px·u2′)/(k + px·k′) for the triangle of ``triangle_corners``. The edge
    functions are l_k = a_k + px·d_k; the numerators are l1·w1, l2·w2 and the denominator
    Σ l_k·w_k (orthographic: l1, l2 and 1)."""
    c0 = y0 - py
    c1 = y1 - py
    c2 = y2 - py
    a0 = (x1 * c2 - x2 * c1) * inv_area
    d0 = (c1 - c2) * inv_area
    a1 = (x2 * c0 - x0 * c2) * inv_area
    d1 = (c2 - c0) * inv_area
    a2 = 1.0 - a0 - a1
    d2 = -d0 - d1
    if ortho:
        return a1, d1, a2, d2, 1.0, 0.0
    return a1 * w1, d1 * w1, a2 * w2, d2 * w2, a0 * w0 + a1 * w1 + a2 * w2, d0 * w0 + d1 * w1 + d2 * w2


@njit(cache=True, nogil=True, inline="always")
def barycentrics_at(px, u1, du1, u2, du2, k, dk):
    """(b1, b2) at sample x position px of a row's ``row_coefficients``."""
    r = 1.0 / (k + px * dk)
    return (u1 + px * du1) * r, (u2 + px * du2) * r


@njit(cache=True, nogil=True, inline="always")
def store_row_coefficients(coef, k, x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, py, ortho):
    """``row_coefficients`` into coef[k, 0 … 5] (a row's, kept while its pixels are visited)."""
    u1, du1, u2, du2, kk, dk = row_coefficients(x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, py, ortho)
    coef[k, 0] = u1; coef[k, 1] = du1; coef[k, 2] = u2
    coef[k, 3] = du2; coef[k, 4] = kk; coef[k, 5] = dk


@njit(cache=True, nogil=True, inline="always")
def stored_barycentrics_at(px, coef, k):
    """``barycentrics_at`` px of the row coefficients stored in coef[k]."""
    return barycentrics_at(px, coef[k, 0], coef[k, 1], coef[k, 2], coef[k, 3], coef[k, 4], coef[k, 5])


@njit(cache=True, nogil=True, inline="always")
def sample_barycentrics(px, py, x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, ortho):
    """(b1, b2) of a triangle (``triangle_corners``) at sample position (px, py)."""
    u1, du1, u2, du2, k, dk = row_coefficients(x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, py, ortho)
    return barycentrics_at(px, u1, du1, u2, du2, k, dk)


@njit(cache=True, nogil=True)
def fill_barycentrics(chunk, n_chunks, zb, tris, clipped, sample_off, ortho):
    """b1, b2 of every sample of rows chunk, chunk + n_chunks, … of the z-buffer ``zb`` whose
    triangle was drawn whole (``tris``: the screen triangles; ``clipped[t]``: t was drawn as
    near-plane pieces, whose barycentrics the rasterizer wrote already)."""
    g_tri, g_b1, g_b2, span = zb.tri, zb.b1, zb.b2, zb.span
    H, W, S = g_tri.shape
    last = -1
    x0 = y0 = x1 = y1 = x2 = y2 = w0 = w1 = w2 = inv_area = 0.0
    for j in range(chunk, H, n_chunks):
        for i in range(max(span[j, 0], 0), min(span[j, 1], W - 1) + 1):
            for s in range(S):
                t = g_tri[j, i, s]
                if t < 0 or clipped[t]:
                    continue
                if t != last:
                    last = t
                    x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area = triangle_corners(t, tris)
                b1, b2 = sample_barycentrics(i + sample_off[s, 0], j + sample_off[s, 1], x0, y0, x1, y1, x2, y2,
                                             w0, w1, w2, inv_area, ortho)
                g_b1[j, i, s] = b1
                g_b2[j, i, s] = b2
