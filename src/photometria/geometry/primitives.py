"""The built-in shapes of docs/scene-format.md, as indexed triangle meshes with exact normals.

Every function returns ``(vertices, faces, normals)``: vertices (N, 3) float64 in metres, faces
(M, 3) int64, normals (N, 3) float64 unit. Shapes are centred at the origin, Y is up, and every
triangle is wound counter-clockwise seen from outside, so that its geometric normal
``(b - a) × (c - a)`` points outward. The vertex normals are the analytic normals of the smooth
surface (as three.js geometries have them), not averages of the facets.

Angles: ``phi`` runs around the Y axis, 0 at +Z and increasing toward +X, so a point at ``phi``
on the unit circle is ``(sin phi, 0, cos phi)``.
"""

from __future__ import annotations

import numpy as np


def _ring(segments: int) -> tuple[np.ndarray, np.ndarray]:
    """sin and cos of ``segments`` angles evenly spaced around the full circle (no repeat at 2π)."""
    phi = 2.0 * np.pi * np.arange(segments) / segments
    return np.sin(phi), np.cos(phi)


def _grid_faces(rows: int, cols: int, wrap_cols: bool, offset: int = 0) -> np.ndarray:
    """Two triangles per cell of a vertex grid whose vertex (i, j) is ``offset + i*cols + j``.

    Rows go "down" the surface (the second parameter direction d2), columns go around it (d1); the
    cell (i, j) has corners a = (i, j), b = (i+1, j), c = (i+1, j+1), d = (i, j+1), and the
    triangles (a, b, c), (a, c, d) face along d2 × d1. With ``wrap_cols`` column ``cols`` is column 0
    (a closed ring, welded at the seam).
    """
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(cols if wrap_cols else cols - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    j1 = (j + 1) % cols if wrap_cols else j + 1
    a = offset + i * cols + j
    b = offset + (i + 1) * cols + j
    c = offset + (i + 1) * cols + j1
    d = offset + i * cols + j1
    tris = np.stack([np.stack([a, b, c], axis=1), np.stack([a, c, d], axis=1)], axis=1)
    return tris.reshape(-1, 3).astype(np.int64)


def sphere(radius: float = 1.0, segments: int = 64):
    """A UV sphere of ``radius`` (m): ``segments`` around Y and ``max(2, segments // 2)`` bands
    from pole to pole.

    The vertices are one at each pole plus ``bands - 1`` rings of ``segments`` vertices, welded at
    the seam (no duplicated seam column), so normals are continuous everywhere. The polar caps are
    triangle fans, so no triangle is degenerate: ``2·segments·(bands - 1)`` triangles. Normals are
    ``position / radius``.
    """
    segments = int(segments)
    if segments < 3:
        raise ValueError("a sphere needs at least 3 segments")
    bands = max(2, segments // 2)
    s, c = _ring(segments)
    theta = np.pi * np.arange(1, bands) / bands  # polar angle of each interior ring, from +Y
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring_dirs = np.stack([st * s[None, :], np.broadcast_to(ct, (bands - 1, segments)), st * c[None, :]], axis=-1)
    dirs = np.concatenate([[[0.0, 1.0, 0.0]], ring_dirs.reshape(-1, 3), [[0.0, -1.0, 0.0]]])
    north, south = 0, dirs.shape[0] - 1

    j = np.arange(segments)
    j1 = (j + 1) % segments
    top = np.stack([np.full(segments, north), 1 + j, 1 + j1], axis=1)
    body = _grid_faces(bands - 1, segments, wrap_cols=True, offset=1)
    last = 1 + (bands - 2) * segments
    bottom = np.stack([last + j, np.full(segments, south), last + j1], axis=1)
    faces = np.concatenate([top, body, bottom]).astype(np.int64)
    return radius * dirs, faces, dirs.copy()


def cube(size: float = 1.0):
    """An axis-aligned cube of edge ``size`` (m): 24 vertices (4 per face, each with its face
    normal, so edges stay sharp) and 12 triangles."""
    h = 0.5 * size
    verts, norms, faces = [], [], []
    # Each face: its normal n and two in-plane axes u, v with u × v = n, so that the corners
    # -u-v, +u-v, +u+v, -u+v run counter-clockwise seen from outside.
    for n in np.vstack([np.eye(3), -np.eye(3)]):
        k = int(np.argmax(np.abs(n)))
        u = np.zeros(3)
        u[(k + 1) % 3] = 1.0
        v = np.cross(n, u)
        base = len(verts)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            verts.append(h * (n + su * u + sv * v))
            norms.append(n)
        faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(verts, dtype=np.float64), np.array(faces, dtype=np.int64), np.array(norms, dtype=np.float64)


def plane(size: float = 10.0, segments: int = 1):
    """A square of side ``size`` (m) in y = 0, normal +Y, cut into ``segments`` × ``segments``
    quads (two triangles each) on a (segments + 1)² vertex grid."""
    segments = int(segments)
    if segments < 1:
        raise ValueError("a plane needs at least 1 segment")
    t = np.linspace(-0.5 * size, 0.5 * size, segments + 1)
    # Grid rows run along +X (d2) and columns along +Z (d1): d2 × d1 = X × Z = -Y, so the grid's
    # triangles are turned around to face +Y.
    x, z = np.meshgrid(t, t, indexing="ij")
    verts = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    faces = _grid_faces(segments + 1, segments + 1, wrap_cols=False)
    faces = faces[:, [0, 2, 1]]
    normals = np.tile([0.0, 1.0, 0.0], (verts.shape[0], 1))
    return verts, np.ascontiguousarray(faces), normals


def cylinder(radius: float = 0.5, height: float = 1.0, segments: int = 64):
    """A capped cylinder about the Y axis, ``radius`` and ``height`` (m), from y = -height/2 to
    +height/2, with ``segments`` around.

    The side is one band of two welded rings (normals radial, ``(sin phi, 0, cos phi)``); each cap is
    a fan around its own centre vertex with its own ring of vertices (normal ±Y), so the rims stay
    sharp: ``2·segments + 2·(segments + 1)`` vertices and ``4·segments`` triangles.
    """
    segments = int(segments)
    if segments < 3:
        raise ValueError("a cylinder needs at least 3 segments")
    s, c = _ring(segments)
    h = 0.5 * height
    radial = np.stack([s, np.zeros(segments), c], axis=1)
    side_v = np.concatenate([radius * radial + [0.0, h, 0.0], radius * radial - [0.0, h, 0.0]])
    side_n = np.concatenate([radial, radial])
    side_f = _grid_faces(2, segments, wrap_cols=True)

    j = np.arange(segments)
    j1 = (j + 1) % segments
    n_side = 2 * segments
    top_c = n_side
    bot_c = n_side + segments + 1
    cap_v = np.concatenate([[[0.0, h, 0.0]], radius * radial + [0.0, h, 0.0],
                            [[0.0, -h, 0.0]], radius * radial - [0.0, h, 0.0]])
    cap_n = np.concatenate([np.tile([0.0, 1.0, 0.0], (segments + 1, 1)), np.tile([0.0, -1.0, 0.0], (segments + 1, 1))])
    top_f = np.stack([np.full(segments, top_c), top_c + 1 + j, top_c + 1 + j1], axis=1)
    bot_f = np.stack([np.full(segments, bot_c), bot_c + 1 + j1, bot_c + 1 + j], axis=1)
    verts = np.concatenate([side_v, cap_v])
    normals = np.concatenate([side_n, cap_n])
    faces = np.concatenate([side_f, top_f, bot_f]).astype(np.int64)
    return verts, faces, normals


def torus(major_radius: float = 1.0, minor_radius: float = 0.25, segments: int = 64):
    """A torus about the Y axis: the tube's centre circle of ``major_radius`` (m) lies in y = 0 and
    the tube has ``minor_radius`` (m).

    ``segments`` vertices run around the major circle and ``max(3, segments // 2)`` around the
    tube; the grid is welded at both seams (``segments·tube`` vertices, twice as many triangles).
    The normal at major angle phi and tube angle psi is ``cos psi·(sin phi, 0, cos phi) +
    sin psi·(0, 1, 0)``. A self-intersecting (spindle) torus, minor ≥ major, is allowed.
    """
    segments = int(segments)
    if segments < 3:
        raise ValueError("a torus needs at least 3 segments")
    tube = max(3, segments // 2)
    s, c = _ring(segments)
    ts, tc = _ring(tube)
    radial = np.stack([s, np.zeros(segments), c], axis=1)  # (segments, 3)
    # Rows follow the major angle (+phi, toward +X at phi = 0) and columns the tube angle (+psi,
    # toward +Y on the outer equator); the outward normal there is +Z = X × Y, hence (a, b, c).
    normals = tc[None, :, None] * radial[:, None, :] + ts[None, :, None] * np.array([0.0, 1.0, 0.0])
    verts = major_radius * radial[:, None, :] + minor_radius * normals
    # Both rings close: indices wrap in rows and columns.
    idx = np.arange(segments * tube).reshape(segments, tube)
    i, j = np.meshgrid(np.arange(segments), np.arange(tube), indexing="ij")
    i1, j1 = (i + 1) % segments, (j + 1) % tube
    a, b, cc, d = idx[i, j], idx[i1, j], idx[i1, j1], idx[i, j1]
    faces = np.stack([np.stack([a, b, cc], -1), np.stack([a, cc, d], -1)], axis=2).reshape(-1, 3)
    return verts.reshape(-1, 3), faces.astype(np.int64), normals.reshape(-1, 3)
