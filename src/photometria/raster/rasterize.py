"""Visibility for the raster renderer: a z-buffer in row bands, with perspective-correct barycentrics.

Pipeline (serial numba kernels, run on chunks by ``parallel.run_chunks``):
1. ``project_vertices``: camera-space depth z and screen position of every vertex.
2. ``setup_triangles``: each triangle's pixel rectangle (the pixels whose samples its bounding
   box may contain); triangles that cross the near plane are clipped (Sutherland–Hodgman) into
   *pieces* that remember their corners' barycentric coordinates in the original triangle.
   Back faces of closed parts seen from outside are dropped here (``topology.py``: they are
   exactly hidden behind the part's front faces).
3. ``raster_bands``: the image is cut into bands of BAND rows, dealt out to the chunks in turn;
   every chunk walks all primitives in increasing order and draws the rows of its own bands
   (edge functions at each sample, depth test on 1/z (perspective) or −z (orthographic)). A
   pixel belongs to one chunk and sees primitives in one order, so the result does not depend
   on the number of threads; no binning pass is needed.
The G-buffer holds, per pixel sample, the original triangle id; its perspective-correct
barycentrics (b1, b2) are worked out from the triangle's screen corners when they are read
(``barycentrics.py``: the numbers the depth test used), except for triangles clipped by the near
plane, whose pieces write them as they are drawn. Everything else — position, normals, colours —
is interpolated from those later.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .barycentrics import (depth_key, edge_weights, fill_barycentrics, perspective_barycentrics,
                           store_row_coefficients, stored_barycentrics_at, triangle_area)
from .bundles import ClippedPieces, ScreenTriangles, ZBuffer
from .parallel import run_chunks
from .topology import back_face_cull

BAND = 8  # rows per band


@njit(cache=True, nogil=True, inline="always")
def _span(chunk, n_chunks, n):
    return chunk * n // n_chunks, (chunk + 1) * n // n_chunks


@njit(cache=True, nogil=True)
def project_vertices(chunk, n_chunks, P, eye, fwd, right, up, ortho, sx_den, sy_den, W, H, sx, sy, zc, vw):
    """Screen coordinates (pixels, y down), camera depth z and w = 1/z (1 orthographic; 0 behind
    the eye) of every vertex.

    Perspective: x_ndc = x_c/(z·t·W/H), y_ndc = y_c/(z·t); orthographic: x_c/(h·W/H), y_c/h with h
    the half height. ``sx_den`` and ``sy_den`` hold t·W/H and t (or h·W/H and h).
    """
    lo, hi = _span(chunk, n_chunks, P.shape[0])
    for k in range(lo, hi):
        d0 = P[k, 0] - eye[0]
        d1 = P[k, 1] - eye[1]
        d2 = P[k, 2] - eye[2]
        xc = d0 * right[0] + d1 * right[1] + d2 * right[2]
        yc = d0 * up[0] + d1 * up[1] + d2 * up[2]
        z = d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2]
        zc[k] = z
        vw[k] = 1.0 if ortho else (1.0 / z if z > 0.0 else 0.0)
        if ortho:
            px = xc / sx_den
            py = yc / sy_den
        elif z > 0.0:
            px = xc / (z * sx_den)
            py = yc / (z * sy_den)
        else:
            px = 0.0
            py = 0.0
        sx[k] = (px + 1.0) * 0.5 * W
        sy[k] = (1.0 - py) * 0.5 * H


@njit(cache=True, nogil=True, inline="always")
def _pixel_range(lo, hi, off_min, off_max, n):
    """Pixels whose sample positions (i + offset) may fall in [lo, hi]."""
    a = int(math.ceil(lo - off_max))
    b = int(math.floor(hi - off_min))
    if a < 0:
        a = 0
    if b > n - 1:
        b = n - 1
    return a, b


@njit(cache=True, nogil=True, inline="always")
def _screen_box(x0, y0, x1, y1, x2, y2, W, H, off_min_x, off_max_x, off_min_y, off_max_y, box, k):
    """box[k] = (i0, i1, j0, j1), the pixel rectangle of a screen triangle; i0 = −1 if it has none."""
    box[k, 0] = -1
    xmin = min(x0, min(x1, x2))
    xmax = max(x0, max(x1, x2))
    ymin = min(y0, min(y1, y2))
    ymax = max(y0, max(y1, y2))
    if not (math.isfinite(xmin) and math.isfinite(xmax) and math.isfinite(ymin) and math.isfinite(ymax)):
        return
    i0, i1 = _pixel_range(xmin, xmax, off_min_x, off_max_x, W)
    j0, j1 = _pixel_range(ymin, ymax, off_min_y, off_max_y, H)
    if i0 > i1 or j0 > j1:
        return
    box[k, 0] = i0
    box[k, 1] = i1
    box[k, 2] = j0
    box[k, 3] = j1


@njit(cache=True, nogil=True)
def setup_triangles(chunk, n_chunks, F, sx, sy, zc, near, W, H, off_min_x, off_max_x, off_min_y, off_max_y,
                    cull, box, needs_clip, inv_area):
    """Pixel rectangle of each triangle lying wholly in front of the near plane, and 1/(twice its
    signed area) (``barycentrics.triangle_area``); flags the ones to clip.

    Dropped triangles (off screen, behind the camera, covering no sample, or a back face where
    ``cull[t]``) get box[t, 0] = −1. Front faces are counter-clockwise seen from the eye, which
    on the screen (y down) is a negative signed area.
    """
    lo, hi = _span(chunk, n_chunks, F.shape[0])
    for t in range(lo, hi):
        a = F[t, 0]
        b = F[t, 1]
        c = F[t, 2]
        box[t, 0] = -1
        needs_clip[t] = 0
        za = zc[a]
        zb = zc[b]
        zcc = zc[c]
        if za <= near and zb <= near and zcc <= near:
            continue
        if za <= near or zb <= near or zcc <= near:
            needs_clip[t] = 1
            continue
        area = triangle_area(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c])
        if area == 0.0 or not math.isfinite(area):
            continue
        if area > 0.0 and cull[t]:
            continue
        inv_area[t] = 1.0 / area
        _screen_box(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c], W, H, off_min_x, off_max_x, off_min_y, off_max_y,
                    box, t)


@njit(cache=True)
def clip_near(F, P, clip_ids, eye, fwd, right, up, ortho, sx_den, sy_den, W, H, near):
    """Clip triangles against z = near; returns pieces as (tri, screen xyw·3, z·3, bary 3×3)."""
    n = clip_ids.shape[0]
    # A triangle clipped by one plane is a polygon of at most 4 vertices: at most 2 pieces.
    piece_tri = np.empty(2 * n, dtype=np.int32)
    piece_x = np.empty((2 * n, 3))
    piece_y = np.empty((2 * n, 3))
    piece_w = np.empty((2 * n, 3))
    piece_z = np.empty((2 * n, 3))
    piece_b = np.empty((2 * n, 3, 3))
    cnt = 0
    cam = np.empty((3, 3))
    poly_c = np.empty((4, 3))
    poly_b = np.empty((4, 3))
    for q in range(n):
        t = clip_ids[q]
        for k in range(3):
            v = F[t, k]
            d0 = P[v, 0] - eye[0]
            d1 = P[v, 1] - eye[1]
            d2 = P[v, 2] - eye[2]
            cam[k, 0] = d0 * right[0] + d1 * right[1] + d2 * right[2]
            cam[k, 1] = d0 * up[0] + d1 * up[1] + d2 * up[2]
            cam[k, 2] = d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2]
        m = 0
        for k in range(3):
            k2 = (k + 1) % 3
            za = cam[k, 2]
            zb = cam[k2, 2]
            if za > near:
                for c in range(3):
                    poly_c[m, c] = cam[k, c]
                    poly_b[m, c] = 1.0 if c == k else 0.0
                m += 1
            if (za > near) != (zb > near):
                s = (near - za) / (zb - za)
                for c in range(3):
                    poly_c[m, c] = cam[k, c] + s * (cam[k2, c] - cam[k, c])
                    ba = 1.0 if c == k else 0.0
                    bb = 1.0 if c == k2 else 0.0
                    poly_b[m, c] = ba + s * (bb - ba)
                m += 1
        for f in range(1, m - 1):
            idx = (0, f, f + 1)
            for k in range(3):
                src = idx[k]
                z = poly_c[src, 2]
                if ortho:
                    px = poly_c[src, 0] / sx_den
                    py = poly_c[src, 1] / sy_den
                    piece_w[cnt, k] = 1.0
                else:
                    px = poly_c[src, 0] / (z * sx_den)
                    py = poly_c[src, 1] / (z * sy_den)
                    piece_w[cnt, k] = 1.0 / z
                piece_x[cnt, k] = (px + 1.0) * 0.5 * W
                piece_y[cnt, k] = (1.0 - py) * 0.5 * H
                piece_z[cnt, k] = z
                for c in range(3):
                    piece_b[cnt, k, c] = poly_b[src, c]
            piece_tri[cnt] = t
            cnt += 1
    return piece_tri[:cnt], piece_x[:cnt], piece_y[:cnt], piece_w[:cnt], piece_z[:cnt], piece_b[:cnt]


@njit(cache=True, nogil=True)
def piece_boxes(piece_x, piece_y, W, H, off_min_x, off_max_x, off_min_y, off_max_y, box):
    for q in range(piece_x.shape[0]):
        _screen_box(piece_x[q, 0], piece_y[q, 0], piece_x[q, 1], piece_y[q, 1], piece_x[q, 2], piece_y[q, 2],
                    W, H, off_min_x, off_max_x, off_min_y, off_max_y, box, q)


# Triangles at least this many pixels wide walk each row only over a span found from the edge
# functions (with a pixel to spare on each side); narrower ones test their whole box.
SPAN_WIDTH = 8
RUN = 64  # pixels of a wide triangle's row tested at a time


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _edge_line(xa, ya, xb, yb, inv_area, err):
    """The edge a→b of a wide triangle, worked out once for all its rows: (kind, dx/dy). The
    edge crosses row py at x = xa + (py − ya)·dx/dy; its edge function l ≥ 0 right of that
    where kind is 1, left of it where −1; kind 0 where the crossing is not certain to a quarter
    pixel (``err``: the bound on the rounding of l, ``_edge_lines``), and the edge narrows no row."""
    slope = (ya - yb) * inv_area
    if not (abs(slope) * 0.25 > err):
        return 0, 0.0
    return (1 if slope > 0.0 else -1), (xb - xa) / (yb - ya)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _edge_lines(x0, y0, x1, y1, x2, y2, inv_area, py_lo, py_hi):
    """The ``_edge_line`` of each of l0 (edge 1→2), l1 (2→0) and l2 (0→1), for the rows at
    sample heights py_lo … py_hi: three divisions a triangle, not three a row."""
    # The rounding of l = ((xa − px)·cb − (xb − px)·ca)·inv_area, c = y − py, is far below 1e-15
    # of the products' sizes (a few float64 ulps); |c| is largest at the first or last row.
    ax = abs(x0) + abs(x1) + abs(x2) + 1.0
    cy = (max(abs(y0 - py_lo), abs(y0 - py_hi)) + max(abs(y1 - py_lo), abs(y1 - py_hi))
          + max(abs(y2 - py_lo), abs(y2 - py_hi)) + 1.0)
    err = 1e-15 * ax * cy * abs(inv_area)
    k0, d0 = _edge_line(x1, y1, x2, y2, inv_area, err)
    k1, d1 = _edge_line(x2, y2, x0, y0, inv_area, err)
    k2, d2 = _edge_line(x0, y0, x1, y1, inv_area, err)
    return k0, d0, k1, d1, k2, d2


@njit(cache=True, nogil=True, inline="always")
def _narrow(kind, dxdy, xa, ya, py, lo, hi):
    """[lo, hi] narrowed by the ``_edge_line`` from (xa, ya) at row py, with a pixel to spare."""
    if kind > 0:
        return max(lo, xa + (py - ya) * dxdy - 1.0), hi
    if kind < 0:
        return lo, min(hi, xa + (py - ya) * dxdy + 1.0)
    return lo, hi


@njit(cache=True, nogil=True, inline="always")
def _row_span(i_lo, i_hi, ox, py, lines, x0, y0, x1, y1, x2, y2):
    """(covered, ia, ib): the pixels ia … ib of the row at sample height py (of pixels i_lo … i_hi,
    sample offset ox) that a wide triangle's edges, ``lines`` (``_edge_lines``), may cover;
    covered False where they certainly cover none."""
    k0, d0, k1, d1, k2, d2 = lines
    lo = i_lo + ox
    hi = i_hi + ox
    lo, hi = _narrow(k0, d0, x1, y1, py, lo, hi)
    lo, hi = _narrow(k1, d1, x2, y2, py, lo, hi)
    lo, hi = _narrow(k2, d2, x0, y0, py, lo, hi)
    if not (lo <= hi):
        return False, i_lo, i_hi
    ia = max(i_lo, int(math.floor(lo - ox)))
    ib = min(i_hi, int(math.ceil(hi - ox)))
    return ia <= ib, ia, ib


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _scan_row(t, piece, j, s, ia, ib, ox, x0, x1, x2, c0, c1, c2, inv_area, w0, w1, w2, z0, z1, z2, ortho, piece_b,
              g_tri, g_b1, g_b2, g_key, write_b, coef):
    """Pixels ia … ib of row j, sample s, tested against triangle t (or clipped piece ``piece``)
    one by one: the edge functions and the depth test (``barycentrics.py``), and where a clipped
    piece wins, the barycentrics of its original triangle (a whole triangle's are worked out
    when read, or where ``write_b`` from the row's coefficients in coef[0])."""
    for i in range(ia, ib + 1):
        l0, l1, l2 = edge_weights(i + ox, x0, x1, x2, c0, c1, c2, inv_area)
        if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
            continue
        key = depth_key(l0, l1, l2, w0, w1, w2, z0, z1, z2, ortho)
        if key <= g_key[j, i, s]:
            continue
        g_key[j, i, s] = key
        g_tri[j, i, s] = t
        if piece >= 0:
            # The piece's barycentrics, then back to the original triangle's.
            b1, b2 = perspective_barycentrics(l1, l2, w1, w2, key, ortho)
            b0 = l0 if ortho else l0 * w0 / key
            g_b1[j, i, s] = b0 * piece_b[piece, 0, 1] + b1 * piece_b[piece, 1, 1] + b2 * piece_b[piece, 2, 1]
            g_b2[j, i, s] = b0 * piece_b[piece, 0, 2] + b1 * piece_b[piece, 1, 2] + b2 * piece_b[piece, 2, 2]
        elif write_b:
            # A whole triangle's, as ``barycentrics.fill_barycentrics`` would work them out.
            b1, b2 = stored_barycentrics_at(i + ox, coef, 0)
            g_b1[j, i, s] = b1
            g_b2[j, i, s] = b2


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _row_start(j, ox, oy, i_lo, i_hi, wide, lines, x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, ortho, fill_coef,
               coef):
    """A triangle's row j at sample offset (ox, oy), as ``_draw`` begins it: (covered, ia, ib,
    c0, c1, c2), c_k = y_k − py, the pixels ia … ib to test (a wide clipped piece's narrowed by
    ``_row_span``; covered False where none can be), and
    where ``fill_coef`` the row's barycentric coefficients into coef[0]
    (``barycentrics.row_coefficients``)."""
    py = j + oy
    c0 = y0 - py
    c1 = y1 - py
    c2 = y2 - py
    if fill_coef:
        store_row_coefficients(coef, 0, x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, py, ortho)
    if not wide:
        return True, i_lo, i_hi, c0, c1, c2
    covered, ia, ib = _row_span(i_lo, i_hi, ox, py, lines, x0, y0, x1, y1, x2, y2)
    return covered, ia, ib, c0, c1, c2


@njit(cache=True, nogil=True, error_model="numpy")
def _draw(t, piece, x0, y0, x1, y1, x2, y2, w0, w1, w2, z0, z1, z2, inv_area, i_lo, i_hi, j_lo, j_hi, ortho,
          piece_b, sample_off, g_tri, g_b1, g_b2, g_key, write_b, coef):
    """Z-buffer one screen triangle into the G-buffer over pixels [i_lo, i_hi] × [j_lo, j_hi];
    ``inv_area``: 1/(twice its signed area), not 0 (``barycentrics.triangle_area``).

    Each sample is tested with the edge functions, whatever the order: a sample position's
    terms that do not change along a row are computed once per row (the same numbers), and a
    wide clipped piece's row skips the pixels its edges certainly leave out (``_edge_lines``)."""
    S = sample_off.shape[0]
    wide = i_hi - i_lo + 1 >= SPAN_WIDTH
    for s in range(S):
        ox = sample_off[s, 0]
        oy = sample_off[s, 1]
        lines = (_edge_lines(x0, y0, x1, y1, x2, y2, inv_area, j_lo + oy, j_hi + oy) if wide
                 else (0, 0.0, 0, 0.0, 0, 0.0))
        for j in range(j_lo, j_hi + 1):
            covered, ia, ib, c0, c1, c2 = _row_start(j, ox, oy, i_lo, i_hi, wide, lines, x0, y0, x1, y1, x2, y2,
                                                     w0, w1, w2, inv_area, ortho, write_b and piece < 0, coef)
            if not covered:
                continue
            _scan_row(t, piece, j, s, ia, ib, ox, x0, x1, x2, c0, c1, c2, inv_area, w0, w1, w2, z0, z1, z2, ortho,
                      piece_b, g_tri, g_b1, g_b2, g_key, write_b, coef)


@njit(cache=True, nogil=True, error_model="numpy")
def _draw_wide(t, x0, y0, x1, y1, x2, y2, w0, w1, w2, z0, z1, z2, inv_area, i_lo, i_hi, j_lo, j_hi, ortho,
               sample_off, g_tri, g_b1, g_b2, g_key, span, run, write_b, coef):
    """``_draw`` for a whole triangle at least SPAN_WIDTH pixels wide: the same tests and numbers,
    a run of a row's pixels at a time on SIMD lanes; ``span[j]`` grows to hold the pixels of row
    j it tests; ``run`` (RUN,): scratch. (A function of its own, so that ``_draw``, called for
    each of a million small triangles, stays as lean as it was.)"""
    S = sample_off.shape[0]
    for s in range(S):
        ox = sample_off[s, 0]
        oy = sample_off[s, 1]
        lines = _edge_lines(x0, y0, x1, y1, x2, y2, inv_area, j_lo + oy, j_hi + oy)
        # The indices are unsigned: numba wraps a negative signed index around, and that select
        # at every access kept the depth test off SIMD lanes (docs/renderers/raster.md, "Speed").
        us = np.uint64(s)
        for j in range(j_lo, j_hi + 1):
            py = j + oy
            covered, ia, ib = _row_span(i_lo, i_hi, ox, py, lines, x0, y0, x1, y1, x2, y2)
            if not covered:
                continue
            c0 = y0 - py
            c1 = y1 - py
            c2 = y2 - py
            if write_b:
                store_row_coefficients(coef, 0, x0, y0, x1, y1, x2, y2, w0, w1, w2, inv_area, py, ortho)
            if ia < span[j, 0]:
                span[j, 0] = ia
            if ib > span[j, 1]:
                span[j, 1] = ib
            # A run of pixels at a time: first the edge functions and the depth key of every pixel
            # (one loop on SIMD lanes, into ``run``), then the depth test and the writes: the
            # numbers of ``_scan_row``.
            uj = np.uint64(j)
            for r0 in range(ia, ib + 1, RUN):
                m = min(RUN, ib + 1 - r0)
                for q in range(np.uint64(m)):
                    l0, l1, l2 = edge_weights((r0 + q) + ox, x0, x1, x2, c0, c1, c2, inv_area)
                    outside = (l0 < 0.0) | (l1 < 0.0) | (l2 < 0.0)
                    key = depth_key(l0, l1, l2, w0, w1, w2, z0, z1, z2, ortho)
                    run[q] = -np.inf if outside else key
                ur0 = np.uint64(r0)
                for q in range(np.uint64(m)):
                    key = run[q]
                    i = ur0 + q
                    if key <= g_key[uj, i, us]:
                        continue
                    g_key[uj, i, us] = key
                    g_tri[uj, i, us] = t
                    if write_b:
                        b1, b2 = stored_barycentrics_at(i + ox, coef, 0)
                        g_b1[uj, i, us] = b1
                        g_b2[uj, i, us] = b2


@njit(cache=True, nogil=True, inline="always")
def _span_box(span, i_lo, i_hi, j_lo, j_hi):
    """Rows j_lo … j_hi's spans grow to hold pixels i_lo … i_hi (a box ``_draw`` tests)."""
    for j in range(j_lo, j_hi + 1):
        if i_lo < span[j, 0]:
            span[j, 0] = i_lo
        if i_hi > span[j, 1]:
            span[j, 1] = i_hi


@njit(cache=True, nogil=True, inline="always")
def _clear_band(band, H, W, S, flat_tri, flat_key, span):
    """Band ``band``'s rows emptied: the pixels of the span the last frame drew in (``span``: the
    rest of each row still holds nothing), and the spans reset. ``flat_tri``, ``flat_key``: the
    z-buffer's arrays as one row each (sample s of pixel i of row j at (j·W + i)·S + s), so
    that a row's span is one range, cleared on SIMD lanes."""
    for j in range(band * BAND, min(H, band * BAND + BAND)):
        lo = max(span[j, 0], 0)
        hi = min(span[j, 1], W - 1)
        if lo <= hi:
            for f in range(np.uint64((j * W + lo) * S), np.uint64((j * W + hi + 1) * S)):
                flat_tri[f] = -1
                flat_key[f] = -np.inf
        span[j, 0] = W
        span[j, 1] = -1


@njit(cache=True, nogil=True)
def raster_bands(chunk, n_chunks, tris, pieces, sample_off, ortho, zb, write_b):
    """Z-buffer the rows of bands chunk, chunk + n_chunks, … (see the module docstring): the
    triangles ``tris`` and clipped pieces ``pieces`` (:mod:`.bundles`) into ``zb``, each band
    cleared first (``_clear_band``), and each row's span then that of this frame's triangles.

    A band is cleared when the first triangle reaches it (those left untouched, at the end), so
    that its rows are still in the caches when the triangles next to it in the mesh draw there."""
    F, sx, sy, zc, vw, box = tris.faces, tris.sx, tris.sy, tris.zc, tris.w, tris.box
    inv_area = tris.inv_area
    piece_tri, piece_x, piece_y, piece_w, piece_z = pieces.tri, pieces.x, pieces.y, pieces.w, pieces.z
    piece_b, piece_box = pieces.bary, pieces.box
    g_tri, g_b1, g_b2, g_key, span = zb.tri, zb.b1, zb.b2, zb.key, zb.span
    H, W, S = g_tri.shape
    flat_tri = g_tri.reshape(-1)
    flat_key = g_key.reshape(-1)
    n_bands = (H + BAND - 1) // BAND
    n_tris = F.shape[0]
    run = np.empty(RUN)
    coef = np.empty((1, 6))  # a row's ``barycentrics.row_coefficients``, where ``write_b``
    no_piece = np.int64(-1)  # a plain int, so that _draw is compiled once (not for the literal −1)
    # Whose band is it (a table, not an integer division per triangle: a million of them), and
    # whether it is cleared yet: 0 another chunk's, 1 this chunk's, 2 this chunk's and cleared.
    mine = np.zeros(n_bands, dtype=np.int8)
    for band in range(chunk, n_bands, n_chunks):
        mine[band] = 1
    for t in range(n_tris):
        i0 = box[t, 0]
        if i0 < 0:
            continue
        j0 = box[t, 2]
        j1 = box[t, 3]
        for band in range(j0 // BAND, j1 // BAND + 1):
            if mine[band] == 0:
                continue
            if mine[band] == 1:
                _clear_band(band, H, W, S, flat_tri, flat_key, span)
                mine[band] = 2
            a = F[t, 0]
            b = F[t, 1]
            c = F[t, 2]
            w0 = vw[a]; w1 = vw[b]; w2 = vw[c]
            ja = max(j0, band * BAND)
            jb = min(j1, band * BAND + BAND - 1)
            if box[t, 1] - i0 + 1 >= SPAN_WIDTH:
                _draw_wide(t, sx[a], sy[a], sx[b], sy[b], sx[c], sy[c], w0, w1, w2, zc[a], zc[b], zc[c], inv_area[t],
                           i0, box[t, 1], ja, jb, ortho, sample_off, g_tri, g_b1, g_b2, g_key, span, run, write_b,
                           coef)
            else:
                _span_box(span, i0, box[t, 1], ja, jb)
                _draw(t, no_piece, sx[a], sy[a], sx[b], sy[b], sx[c], sy[c], w0, w1, w2, zc[a], zc[b], zc[c],
                      inv_area[t], i0, box[t, 1], ja, jb, ortho, piece_b, sample_off, g_tri, g_b1, g_b2, g_key,
                      write_b, coef)
    for q in range(piece_tri.shape[0]):
        i0 = piece_box[q, 0]
        if i0 < 0:
            continue
        area = triangle_area(piece_x[q, 0], piece_y[q, 0], piece_x[q, 1], piece_y[q, 1], piece_x[q, 2], piece_y[q, 2])
        if area == 0.0:
            continue
        j0 = piece_box[q, 2]
        j1 = piece_box[q, 3]
        for band in range(j0 // BAND, j1 // BAND + 1):
            if mine[band] == 0:
                continue
            if mine[band] == 1:
                _clear_band(band, H, W, S, flat_tri, flat_key, span)
                mine[band] = 2
            ja = max(j0, band * BAND)
            jb = min(j1, band * BAND + BAND - 1)
            _span_box(span, i0, piece_box[q, 1], ja, jb)
            _draw(piece_tri[q], q, piece_x[q, 0], piece_y[q, 0], piece_x[q, 1], piece_y[q, 1],
                  piece_x[q, 2], piece_y[q, 2], piece_w[q, 0], piece_w[q, 1], piece_w[q, 2],
                  piece_z[q, 0], piece_z[q, 1], piece_z[q, 2], 1.0 / area, i0, piece_box[q, 1], ja, jb, ortho,
                  piece_b, sample_off, g_tri, g_b1, g_b2, g_key, write_b, coef)
    for band in range(chunk, n_bands, n_chunks):
        if mine[band] == 1:
            _clear_band(band, H, W, S, flat_tri, flat_key, span)


def _scratch(state, name, shape, dtype):
    """An array kept in the caller's ``state`` (a session's) and reused while its shape holds."""
    held = getattr(state, name, None) if state is not None else None
    if held is None or held.shape != shape or held.dtype != dtype:
        held = np.empty(shape, dtype=dtype)
        if state is not None:
            setattr(state, name, held)
    return held


def _zbuffer(state, H, W, S):
    """The z-buffer (:class:`~.bundles.ZBuffer`), kept in ``state`` and reused while its shape
    holds: fresh arrays cost a page fault every 4 KiB. New ones are cleared whole by the next
    ``raster_bands`` (their span is every pixel); reused ones, where the last frame drew."""
    held = getattr(state, "zbuffer", None) if state is not None else None
    if held is not None and held.tri.shape == (H, W, S):
        return held
    zb = ZBuffer(np.empty((H, W, S), dtype=np.int32), np.empty((H, W, S)), np.empty((H, W, S)),
                 np.empty((H, W, S)), np.empty((H, 2), dtype=np.int32))
    zb.span[:, 0] = 0
    zb.span[:, 1] = W - 1
    if state is not None:
        state.zbuffer = zb
    return zb


class GBuffer:
    """Per pixel sample: ``tri`` (H, W, S) int32 (−1 where nothing is hit) and barycentrics b1, b2;
    ``span`` (H, 2) int32: in row j, no sample outside pixels span[j, 0] … span[j, 1] is hit.

    ``b1`` and ``b2`` are worked out on first read (``barycentrics.fill_barycentrics``, on
    ``threads`` threads): the Phong rows compute them as they shade, and a frame they light
    alone never fills them. ``screen``: the frame's screen triangles, ``clipped``, which of them
    were drawn as near-plane pieces (their samples' b1, b2 are written already), ``sample_off``
    and ``ortho``: what the formulas need (``phong.shade_phong_rows`` takes them too)."""

    def __init__(self, zb, screen, clipped, sample_off, ortho, threads=1, filled=False):
        self.tri = zb.tri
        self.span = zb.span
        self.screen = screen
        self.clipped = clipped
        self.sample_off = sample_off
        self.ortho = ortho
        self._zb = zb
        self._threads = threads
        self._filled = filled  # b1, b2 hold every sample's already (the rasterizer wrote them)

    def _fill(self):
        if not self._filled:
            H = self.tri.shape[0]
            run_chunks(fill_barycentrics, max(1, min(4 * self._threads, H)), self._threads, self._zb, self.screen,
                       self.clipped, self.sample_off, self.ortho)
            self._filled = True

    @property
    def raw_b1(self):
        """b1 as the rasterizer left it: written for clipped triangles' samples only."""
        return self._zb.b1

    @property
    def raw_b2(self):
        return self._zb.b2

    @property
    def b1(self):
        self._fill()
        return self._zb.b1

    @property
    def b2(self):
        self._fill()
        return self._zb.b2


def rasterize(cs, width: int, height: int, sample_off: np.ndarray, state=None, threads: int = 1,
              cull=None, barycentrics: bool = True) -> GBuffer:
    """Resolve visibility of the compiled scene's triangles for every pixel sample.

    ``state``: the caller's namespace for buffers kept between frames (see ``render_raster``);
    ``cull``: (M,) bool, triangles whose back faces may be dropped (None: those of closed
    surfaces seen from outside, ``topology.back_face_cull``); ``barycentrics``: write every
    sample's b1, b2 as the triangles are drawn (else they are worked out on first read, or by
    the Phong rows as they shade: ``barycentrics.py``), the same numbers either way.
    """
    cam = cs.camera
    W, H, S = width, height, sample_off.shape[0]
    aspect = W / H
    if cam.orthographic:
        sy_den = cam.half_height
    else:
        sy_den = cam.tan_half_fov
    sx_den = sy_den * aspect
    P, F = cs.positions, cs.faces
    nv, nt = P.shape[0], F.shape[0]
    # The z-buffer is refilled, never reallocated, from one frame to the next. It never leaves
    # the renderer; b1, b2 are read only where tri ≥ 0.
    zb = _zbuffer(state, H, W, S)
    sx = _scratch(state, "v_sx", (nv,), np.float64)
    sy = _scratch(state, "v_sy", (nv,), np.float64)
    zc = _scratch(state, "v_zc", (nv,), np.float64)
    vw = _scratch(state, "v_w", (nv,), np.float64)
    n_chunks = max(1, min(4 * threads, (nv + 8191) // 8192))
    run_chunks(project_vertices, n_chunks, threads, P, cam.eye, cam.forward, cam.right, cam.up, cam.orthographic,
               sx_den, sy_den, W, H, sx, sy, zc, vw)
    # The near plane sits a tiny fraction of the scene's size in front of the eye: close enough to
    # never cut visible geometry in practice, far enough to keep 1/z finite.
    near = 1e-7 * cs.extent if not cam.orthographic else 0.0
    offx, offy = sample_off[:, 0], sample_off[:, 1]
    bounds = (float(offx.min()), float(offx.max()), float(offy.min()), float(offy.max()))
    box = _scratch(state, "t_box", (nt, 4), np.int32)
    needs_clip = _scratch(state, "t_clip", (nt,), np.uint8)
    inv_area = _scratch(state, "t_inv_area", (nt,), np.float64)
    if cull is None:
        cull = back_face_cull(cs, state, zc, near)
    if cull is None:
        cull = np.zeros(1, dtype=np.bool_) if nt == 0 else _no_cull(state, nt)
    n_chunks = max(1, min(4 * threads, (nt + 8191) // 8192))
    run_chunks(setup_triangles, n_chunks, threads, F, sx, sy, zc, near, W, H, *bounds, cull, box, needs_clip,
               inv_area)
    clip_ids = np.flatnonzero(needs_clip).astype(np.int32) if nt else np.zeros(0, dtype=np.int32)
    if clip_ids.shape[0]:
        piece_tri, piece_x, piece_y, piece_w, piece_z, piece_b = clip_near(
            F, P, clip_ids, cam.eye, cam.forward, cam.right, cam.up, cam.orthographic, sx_den, sy_den, W, H, near)
    else:
        # Nothing crosses the near plane (the usual case): no pieces, and no kernels to compile.
        piece_tri = np.zeros(0, dtype=np.int32)
        piece_x, piece_y, piece_w, piece_z = (np.zeros((0, 3)) for _ in range(4))
        piece_b = np.zeros((0, 3, 3))
    piece_box = np.empty((piece_tri.shape[0], 4), dtype=np.int32)
    if piece_tri.shape[0]:
        piece_boxes(piece_x, piece_y, W, H, *bounds, piece_box)
    # More chunks than threads, so that a thread the machine holds back leaves its bands to the
    # others; but every chunk walks all triangles, so fewer for large meshes.
    per_thread = max(1, min(4, 250_000 // max(nt, 1)))
    n_chunks = max(1, min(threads * per_thread, (H + BAND - 1) // BAND))
    screen = ScreenTriangles(F, sx, sy, zc, vw, inv_area, box)
    sample_off = np.ascontiguousarray(sample_off)
    run_chunks(raster_bands, n_chunks, threads, screen,
               ClippedPieces(piece_tri, piece_x, piece_y, piece_w, piece_z, piece_b, piece_box),
               sample_off, cam.orthographic, zb, barycentrics)
    return GBuffer(zb, screen, needs_clip, sample_off, cam.orthographic, threads, filled=barycentrics)


def _no_cull(state, nt):
    held = getattr(state, "no_cull", None) if state is not None else None
    if held is None or held.shape[0] != nt:
        held = np.zeros(nt, dtype=np.bool_)
        if state is not None:
            state.no_cull = held
    return held
