"""Visibility for the raster renderer: a tile-binned z-buffer with perspective-correct barycentrics.

Pipeline (all numba):
1. ``project_vertices``: camera-space depth z and screen position of every vertex.
2. ``setup_triangles``: screen bounding boxes and the tiles each triangle touches; triangles that
   cross the near plane are clipped (Sutherland–Hodgman) into *pieces* that remember their corners'
   barycentric coordinates in the original triangle.
3. ``bin_primitives``: per tile, the list of primitives in increasing order (so ties resolve the same
   way on any thread count).
4. ``rasterize_tiles``: in parallel over tiles, edge functions at each sample, depth test on 1/z
   (perspective) or −z (orthographic), and the winning triangle's perspective-correct barycentrics
   b_k = (λ_k/z_k)/Σ(λ_j/z_j) (Heckbert & Moreton 1991).
The G-buffer holds, per pixel sample, the original triangle id and (b1, b2); everything else —
position, normals, colours — is interpolated from those later.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

TILE = 32


@njit(cache=True, parallel=True)
def project_vertices(P, eye, fwd, right, up, ortho, sx_den, sy_den, W, H, sx, sy, zc):
    """Screen coordinates (pixels, y down) and camera depth z of every vertex.

    Perspective: x_ndc = x_c/(z·t·W/H), y_ndc = y_c/(z·t); orthographic: x_c/(h·W/H), y_c/h with h
    the half height. ``sx_den`` and ``sy_den`` hold t·W/H and t (or h·W/H and h).
    """
    for k in prange(P.shape[0]):
        d0 = P[k, 0] - eye[0]
        d1 = P[k, 1] - eye[1]
        d2 = P[k, 2] - eye[2]
        xc = d0 * right[0] + d1 * right[1] + d2 * right[2]
        yc = d0 * up[0] + d1 * up[1] + d2 * up[2]
        z = d0 * fwd[0] + d1 * fwd[1] + d2 * fwd[2]
        zc[k] = z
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


@njit(cache=True, inline="always")
def _pixel_range(lo, hi, off_min, off_max, n):
    """Pixels whose sample positions (i + offset) may fall in [lo, hi]."""
    a = int(math.ceil(lo - off_max))
    b = int(math.floor(hi - off_min))
    if a < 0:
        a = 0
    if b > n - 1:
        b = n - 1
    return a, b


@njit(cache=True, parallel=True)
def setup_triangles(F, sx, sy, zc, near, W, H, off_min_x, off_max_x, off_min_y, off_max_y,
                    tx0, tx1, ty0, ty1, needs_clip):
    """Tile range of each triangle lying wholly in front of the near plane; flags the ones to clip.

    Culled triangles (off screen, behind the camera, covering no sample) get tx0 = −1.
    """
    for t in prange(F.shape[0]):
        a = F[t, 0]
        b = F[t, 1]
        c = F[t, 2]
        tx0[t] = -1
        needs_clip[t] = 0
        za = zc[a]
        zb = zc[b]
        zcc = zc[c]
        if za <= near and zb <= near and zcc <= near:
            continue
        if za <= near or zb <= near or zcc <= near:
            needs_clip[t] = 1
            continue
        xmin = min(sx[a], min(sx[b], sx[c]))
        xmax = max(sx[a], max(sx[b], sx[c]))
        ymin = min(sy[a], min(sy[b], sy[c]))
        ymax = max(sy[a], max(sy[b], sy[c]))
        i0, i1 = _pixel_range(xmin, xmax, off_min_x, off_max_x, W)
        j0, j1 = _pixel_range(ymin, ymax, off_min_y, off_max_y, H)
        if i0 > i1 or j0 > j1:
            continue
        area = (sx[b] - sx[a]) * (sy[c] - sy[a]) - (sx[c] - sx[a]) * (sy[b] - sy[a])
        if area == 0.0 or not math.isfinite(area):
            continue
        tx0[t] = i0 // TILE
        tx1[t] = i1 // TILE
        ty0[t] = j0 // TILE
        ty1[t] = j1 // TILE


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


@njit(cache=True)
def piece_tiles(piece_x, piece_y, W, H, off_min_x, off_max_x, off_min_y, off_max_y, tx0, tx1, ty0, ty1):
    for q in range(piece_x.shape[0]):
        tx0[q] = -1
        xmin = min(piece_x[q, 0], min(piece_x[q, 1], piece_x[q, 2]))
        xmax = max(piece_x[q, 0], max(piece_x[q, 1], piece_x[q, 2]))
        ymin = min(piece_y[q, 0], min(piece_y[q, 1], piece_y[q, 2]))
        ymax = max(piece_y[q, 0], max(piece_y[q, 1], piece_y[q, 2]))
        if not (math.isfinite(xmin) and math.isfinite(xmax) and math.isfinite(ymin) and math.isfinite(ymax)):
            continue
        i0, i1 = _pixel_range(xmin, xmax, off_min_x, off_max_x, W)
        j0, j1 = _pixel_range(ymin, ymax, off_min_y, off_max_y, H)
        if i0 > i1 or j0 > j1:
            continue
        tx0[q] = i0 // TILE
        tx1[q] = i1 // TILE
        ty0[q] = j0 // TILE
        ty1[q] = j1 // TILE


@njit(cache=True)
def bin_primitives(tx0, tx1, ty0, ty1, ntx, nty):
    """CSR lists of primitive ids per tile, each list in increasing id order."""
    count = np.zeros(ntx * nty + 1, dtype=np.int64)
    for p in range(tx0.shape[0]):
        if tx0[p] < 0:
            continue
        for ty in range(ty0[p], ty1[p] + 1):
            for tx in range(tx0[p], tx1[p] + 1):
                count[ty * ntx + tx + 1] += 1
    for k in range(1, count.shape[0]):
        count[k] += count[k - 1]
    items = np.empty(count[-1], dtype=np.int32)
    fill = count[:-1].copy()
    for p in range(tx0.shape[0]):
        if tx0[p] < 0:
            continue
        for ty in range(ty0[p], ty1[p] + 1):
            for tx in range(tx0[p], tx1[p] + 1):
                tile = ty * ntx + tx
                items[fill[tile]] = p
                fill[tile] += 1
    return count, items


@njit(cache=True, parallel=True)
def rasterize_tiles(F, sx, sy, zc, ortho, n_tris, piece_tri, piece_x, piece_y, piece_w, piece_z, piece_b,
                    offsets, items, ntx, W, H, sample_off, g_tri, g_b1, g_b2, g_key):
    """Z-buffer every tile's primitives into the G-buffer (triangle id and barycentrics per sample)."""
    S = sample_off.shape[0]
    n_tiles = offsets.shape[0] - 1
    for tile in prange(n_tiles):
        tyy = tile // ntx
        txx = tile - tyy * ntx
        ti0 = txx * TILE
        tj0 = tyy * TILE
        ti1 = min(ti0 + TILE, W) - 1
        tj1 = min(tj0 + TILE, H) - 1
        for it in range(offsets[tile], offsets[tile + 1]):
            p = items[it]
            if p < n_tris:
                t = p
                a = F[p, 0]
                b = F[p, 1]
                c = F[p, 2]
                x0 = sx[a]; y0 = sy[a]; x1 = sx[b]; y1 = sy[b]; x2 = sx[c]; y2 = sy[c]
                if ortho:
                    w0 = 1.0; w1 = 1.0; w2 = 1.0
                else:
                    w0 = 1.0 / zc[a]; w1 = 1.0 / zc[b]; w2 = 1.0 / zc[c]
                z0 = zc[a]; z1 = zc[b]; z2 = zc[c]
                piece = -1
            else:
                piece = p - n_tris
                t = piece_tri[piece]
                x0 = piece_x[piece, 0]; y0 = piece_y[piece, 0]
                x1 = piece_x[piece, 1]; y1 = piece_y[piece, 1]
                x2 = piece_x[piece, 2]; y2 = piece_y[piece, 2]
                w0 = piece_w[piece, 0]; w1 = piece_w[piece, 1]; w2 = piece_w[piece, 2]
                z0 = piece_z[piece, 0]; z1 = piece_z[piece, 1]; z2 = piece_z[piece, 2]
            area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            if area == 0.0:
                continue
            inv_area = 1.0 / area
            xmin = min(x0, min(x1, x2))
            xmax = max(x0, max(x1, x2))
            ymin = min(y0, min(y1, y2))
            ymax = max(y0, max(y1, y2))
            i_lo = max(ti0, int(math.floor(xmin)))
            i_hi = min(ti1, int(math.floor(xmax)))
            j_lo = max(tj0, int(math.floor(ymin)))
            j_hi = min(tj1, int(math.floor(ymax)))
            for j in range(j_lo, j_hi + 1):
                for i in range(i_lo, i_hi + 1):
                    for s in range(S):
                        px = i + sample_off[s, 0]
                        py = j + sample_off[s, 1]
                        # Edge functions, normalized so that l0 + l1 + l2 = 1 for either winding.
                        l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) * inv_area
                        l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) * inv_area
                        l2 = 1.0 - l0 - l1
                        if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                            continue
                        if ortho:
                            key = -(l0 * z0 + l1 * z1 + l2 * z2)
                        else:
                            key = l0 * w0 + l1 * w1 + l2 * w2
                        if key <= g_key[j, i, s]:
                            continue
                        g_key[j, i, s] = key
                        g_tri[j, i, s] = t
                        if ortho:
                            b0 = l0; b1 = l1; b2 = l2
                        else:
                            b0 = l0 * w0 / key
                            b1 = l1 * w1 / key
                            b2 = l2 * w2 / key
                        if piece >= 0:
                            # Back to the original triangle's barycentrics.
                            c1 = b0 * piece_b[piece, 0, 1] + b1 * piece_b[piece, 1, 1] + b2 * piece_b[piece, 2, 1]
                            c2 = b0 * piece_b[piece, 0, 2] + b1 * piece_b[piece, 1, 2] + b2 * piece_b[piece, 2, 2]
                            b1 = c1
                            b2 = c2
                        g_b1[j, i, s] = b1
                        g_b2[j, i, s] = b2


def _gbuffer_arrays(state, H, W, S):
    """The z-buffer's arrays, kept in the caller's ``state`` between renders of the same size:
    refilling them costs a memset, fresh ones cost page faults on every 4 KiB. The G-buffer never
    leaves the renderer, so reuse is safe; b1, b2 are only read where tri ≥ 0."""
    held = getattr(state, "gbuffer", None) if state is not None else None
    if held is None or held[0].shape != (H, W, S):
        held = (np.empty((H, W, S), dtype=np.int32), np.zeros((H, W, S)), np.zeros((H, W, S)),
                np.empty((H, W, S)))
        if state is not None:
            state.gbuffer = held
    return held


class GBuffer:
    """Per pixel sample: ``tri`` (H, W, S) int32 (−1 where nothing is hit) and barycentrics b1, b2."""

    def __init__(self, tri, b1, b2):
        self.tri = tri
        self.b1 = b1
        self.b2 = b2


def rasterize(cs, width: int, height: int, sample_off: np.ndarray, state=None) -> GBuffer:
    """Resolve visibility of the compiled scene's triangles for every pixel sample (``state``: see
    ``render_raster``)."""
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
    g_tri, g_b1, g_b2, g_key = _gbuffer_arrays(state, H, W, S)
    g_tri.fill(-1)
    if nt == 0:
        return GBuffer(g_tri, g_b1, g_b2)
    g_key.fill(-np.inf)
    sx = np.empty(nv)
    sy = np.empty(nv)
    zc = np.empty(nv)
    project_vertices(P, cam.eye, cam.forward, cam.right, cam.up, cam.orthographic, sx_den, sy_den, W, H, sx, sy, zc)
    # The near plane sits a tiny fraction of the scene's size in front of the eye: close enough to
    # never cut visible geometry in practice, far enough to keep 1/z finite.
    near = 1e-7 * cs.extent if not cam.orthographic else 0.0
    offx, offy = sample_off[:, 0], sample_off[:, 1]
    bounds = (float(offx.min()), float(offx.max()), float(offy.min()), float(offy.max()))
    tx0 = np.empty(nt, dtype=np.int32)
    tx1 = np.empty(nt, dtype=np.int32)
    ty0 = np.empty(nt, dtype=np.int32)
    ty1 = np.empty(nt, dtype=np.int32)
    needs_clip = np.empty(nt, dtype=np.uint8)
    setup_triangles(F, sx, sy, zc, near, W, H, *bounds, tx0, tx1, ty0, ty1, needs_clip)
    clip_ids = np.nonzero(needs_clip)[0].astype(np.int32)
    if clip_ids.shape[0]:
        piece_tri, piece_x, piece_y, piece_w, piece_z, piece_b = clip_near(
            F, P, clip_ids, cam.eye, cam.forward, cam.right, cam.up, cam.orthographic, sx_den, sy_den, W, H, near)
    else:
        # Nothing crosses the near plane (the usual case): no pieces, and no kernels to compile.
        piece_tri = np.zeros(0, dtype=np.int32)
        piece_x, piece_y, piece_w, piece_z = (np.zeros((0, 3)) for _ in range(4))
        piece_b = np.zeros((0, 3, 3))
    npc = piece_tri.shape[0]
    ptx0 = np.empty(npc, dtype=np.int32)
    ptx1 = np.empty(npc, dtype=np.int32)
    pty0 = np.empty(npc, dtype=np.int32)
    pty1 = np.empty(npc, dtype=np.int32)
    if npc:
        piece_tiles(piece_x, piece_y, W, H, *bounds, ptx0, ptx1, pty0, pty1)
    ntx = (W + TILE - 1) // TILE
    nty = (H + TILE - 1) // TILE
    offsets, items = bin_primitives(np.concatenate((tx0, ptx0)), np.concatenate((tx1, ptx1)),
                                    np.concatenate((ty0, pty0)), np.concatenate((ty1, pty1)), ntx, nty)
    rasterize_tiles(F, sx, sy, zc, cam.orthographic, nt, piece_tri, piece_x, piece_y, piece_w, piece_z, piece_b,
                    offsets, items, ntx, W, H, np.ascontiguousarray(sample_off), g_tri, g_b1, g_b2, g_key)
    return GBuffer(g_tri, g_b1, g_b2)
