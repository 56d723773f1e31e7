"""An independent, plain-numpy reference for the light arriving at x (docs/lights/point.md, spot.md,
directional.md), the local models (docs/models/lambert.md, phong.md, blinn-phong.md, normalized.md),
flat / Gouraud / Phong shading with two-sided normals and exact shadows (docs/shading.md) and the
camera (docs/conventions.md).

Everything here is written from the formulas of those pages, in float64, one vectorized expression per formula;
nothing is imported from photometria's kernels (``photometria.shading``, ``photometria.raster``).
The only things read from photometria are the user-facing dataclasses' attributes (a light's
position, a material's kd, ...), so the reference sees exactly the scene the renderer sees, and,
for built-in shapes, the world-space triangle *positions* that ``build_object`` places (geometry,
not the formulas under test; normals are always recomputed or supplied here).

A ray tracer stands in for the z-buffer: per pixel sample, the nearest ray/triangle hit
(Möller–Trumbore), whose barycentrics are exactly the perspective-correct barycentrics the
rasterizer has to produce (the barycentrics of the 3D hit point).
"""

from __future__ import annotations

import math

import numpy as np

# ----------------------------------------------------------------------------------------------
# small vector helpers


def unit(a):
    a = np.asarray(a, dtype=np.float64)
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def dot(a, b):
    return np.sum(a * b, axis=-1)


# ----------------------------------------------------------------------------------------------
# docs/renderers/raster.md: the camera


def camera_basis(cam):
    """(f, r, u): forward f = normalize(look_at − position), right r = normalize(f × up), u = r × f."""
    f = unit(np.subtract(cam.look_at, cam.position))
    r = unit(np.cross(f, unit(cam.up)))
    u = np.cross(r, f)
    return f, r, u


def camera_rays(cam, W, H, offsets=((0.5, 0.5),)):
    """Ray origins and unit directions, shape (H, W, S, 3), for samples at ``offsets`` (from the
    pixel's top-left corner, in pixels; (0.5, 0.5) is the centre).

    Perspective: image-plane point ((2(i+s)/W − 1)·t·W/H, (1 − 2(j+s)/H)·t), t = tan(fov/2), the ray
    from the eye through eye + f + x·r + y·u. Orthographic (``height`` the full vertical extent of
    the view): origin eye + x·r + y·u with x = ndc_x·(height/2)·W/H, y = ndc_y·height/2; direction f.
    """
    f, r, u = camera_basis(cam)
    offs = np.asarray(offsets, dtype=np.float64)
    i = np.arange(W, dtype=np.float64)[None, :, None] + offs[None, None, :, 0]
    j = np.arange(H, dtype=np.float64)[:, None, None] + offs[None, None, :, 1]
    ndc_x = 2.0 * i / W - 1.0
    ndc_y = 1.0 - 2.0 * j / H
    ndc_x, ndc_y = np.broadcast_arrays(ndc_x, ndc_y)
    eye = np.asarray(cam.position, dtype=np.float64)
    if cam.projection == "orthographic":
        h = cam.height / 2.0
        x = ndc_x * h * W / H
        y = ndc_y * h
        orig = eye + x[..., None] * r + y[..., None] * u
        dirs = np.broadcast_to(f, orig.shape).copy()
    else:
        t = math.tan(math.radians(cam.fov) / 2.0)
        x = ndc_x * t * W / H
        y = ndc_y * t
        dirs = unit(f + x[..., None] * r + y[..., None] * u)
        orig = np.broadcast_to(eye, dirs.shape).copy()
    return orig, dirs


def view_vectors(cam, X):
    """v: unit vector from x to the eye; for an orthographic camera the constant −forward (docs/conventions.md)."""
    f, _, _ = camera_basis(cam)
    if cam.projection == "orthographic":
        return np.broadcast_to(-f, X.shape).copy()
    return unit(np.asarray(cam.position, dtype=np.float64) - X)


# ----------------------------------------------------------------------------------------------
# Ray / triangle intersection (Möller & Trumbore 1997), vectorized over rays, looped over triangles


def intersect(orig, dirs, P, F, tmin=0.0, tmax=None, skip_tri=None):
    """Nearest hit of each ray in (tmin, tmax) with the triangles P[F].

    Returns ``t`` (inf on a miss), ``tri`` (−1 on a miss), ``bary`` (..., 3) barycentrics of the
    hit (weights of F[tri, 0], F[tri, 1], F[tri, 2]) and ``edge`` (min over all triangles the
    ray crosses the plane of inside (tmin, tmax) of |min barycentric|: how close the ray passes
    to any triangle's edge, to skip pixels whose answer a rounding error could flip).
    ``skip_tri`` (same shape as the rays, or None): a triangle id per ray to ignore (its own).
    """
    shape = orig.shape[:-1]
    o = orig.reshape(-1, 3)
    d = dirs.reshape(-1, 3)
    n = o.shape[0]
    tmax_a = np.full(n, np.inf) if tmax is None else np.broadcast_to(np.asarray(tmax, dtype=np.float64), shape).reshape(-1)
    tmin_a = np.broadcast_to(np.asarray(tmin, dtype=np.float64), shape).reshape(-1)
    skip = None if skip_tri is None else np.broadcast_to(skip_tri, shape).reshape(-1)
    best_t = np.full(n, np.inf)
    best_tri = np.full(n, -1, dtype=np.int64)
    best_b = np.zeros((n, 3))
    edge = np.full(n, np.inf)
    for k, (ia, ib, ic) in enumerate(np.asarray(F)):
        a, b, c = P[ia], P[ib], P[ic]
        e1 = b - a
        e2 = c - a
        pv = np.cross(d, e2)
        det = pv @ e1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - a
        u = (tv * pv).sum(axis=1) * inv
        qv = np.cross(tv, e1)
        v = (d * qv).sum(axis=1) * inv
        t = (qv @ e2) * inv
        w = 1.0 - u - v
        bmin = np.minimum(w, np.minimum(u, v))
        in_range = ok & (t > tmin_a) & (t < tmax_a)
        if skip is not None:
            in_range &= skip != k
        # A ray passing this triangle's plane within the range, inside or just outside it.
        near = in_range & (np.abs(bmin) < edge)
        edge = np.where(near, np.abs(bmin), edge)
        hit = in_range & (bmin >= 0.0) & (t < best_t)
        best_t = np.where(hit, t, best_t)
        best_tri = np.where(hit, k, best_tri)
        best_b = np.where(hit[:, None], np.stack([w, u, v], axis=1), best_b)
    return (best_t.reshape(shape), best_tri.reshape(shape), best_b.reshape(shape + (3,)), edge.reshape(shape))


def face_normals(P, F):
    """Unit geometric normals, counter-clockwise winding: (b − a) × (c − a)."""
    F = np.asarray(F)
    return unit(np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]]))


# ----------------------------------------------------------------------------------------------
# docs/lights/point.md: light arriving at x


def light_arrival(light, X):
    """(l, dist, E) for every point of X (N, 3): l the unit vector toward the light, dist the
    distance (inf for a directional light), E (N, 3) the illuminance on a surface facing it."""
    X = np.asarray(X, dtype=np.float64)
    rgb = np.asarray(light.color, dtype=np.float64) * light.intensity
    kind = type(light).__name__
    if kind == "DirectionalLight":
        l = np.broadcast_to(-unit(light.direction), X.shape).copy()
        return l, np.full(X.shape[0], np.inf), np.broadcast_to(rgb, X.shape).copy()
    delta = np.asarray(light.position, dtype=np.float64) - X
    dist = np.linalg.norm(delta, axis=1)
    l = delta / dist[:, None]
    if light.falloff == "inverse-square":
        att = 1.0 / dist ** 2
    elif light.falloff == "none":
        att = np.ones_like(dist)
    else:
        kc, kl, kq = light.falloff
        att = 1.0 / (kc + kl * dist + kq * dist ** 2)
    if light.range is not None:
        att = att * np.clip(1.0 - (dist / light.range) ** 4, 0.0, 1.0)
    if kind == "SpotLight":
        att = att * spot_factor(light, l)
    return l, dist, att[:, None] * rgb


def spot_cos_theta(light, l):
    """cos θ, θ the angle between the spot's direction and −l."""
    return dot(unit(light.direction), -l)


def spot_factor(light, l):
    """glTF cone (t² between outer and inner, a hard edge when inner = outer) × OpenGL max(0, cos θ)^e."""
    c = spot_cos_theta(light, l)
    co = math.cos(math.radians(light.outer_angle))
    ci = math.cos(math.radians(light.inner_angle))
    if light.inner_angle == light.outer_angle:
        s = np.where(c >= co, 1.0, 0.0)
    else:
        t = np.clip((c - co) / (ci - co), 0.0, 1.0)
        s = t * t
    if light.exponent:
        s = s * np.maximum(0.0, c) ** light.exponent
    return s


def spot_edge_distance(light, X):
    """|θ − outer| in radians at the points X: how near a hard cone edge they lie."""
    l = unit(np.asarray(light.position, dtype=np.float64) - np.asarray(X, dtype=np.float64))
    theta = np.arccos(np.clip(spot_cos_theta(light, l), -1.0, 1.0))
    return np.abs(theta - math.radians(light.outer_angle))


# ----------------------------------------------------------------------------------------------
# docs/models/lambert.md: the local reflection models


def positive_power(x, p):
    """max(0, x)^p, 0 wherever x ≤ 0 (p = 0 included)."""
    x = np.asarray(x, dtype=np.float64)
    return np.where(x > 0.0, np.maximum(x, 1e-300) ** p, 0.0)


def oren_nayar_factor(n, l, v, roughness_deg):
    """Oren & Nayar (1994), docs/models/oren-nayar.md: f/(kd/π) = A + B·max(0, cos(φ_v − φ_l))·sin α·tan β,
    written from the angles themselves (θ = arccos(n·ω), φ from the tangent-plane projections)."""
    s2 = math.radians(roughness_deg) ** 2
    A = 1.0 - 0.5 * s2 / (s2 + 0.33)
    B = 0.45 * s2 / (s2 + 0.09)
    th_l = np.arccos(np.clip(dot(n, l), -1.0, 1.0))
    th_v = np.arccos(np.clip(dot(n, v), 0.0, 1.0))
    alpha = np.maximum(th_l, th_v)
    beta = np.minimum(th_l, th_v)
    pl = l - dot(n, l)[..., None] * n
    pv = v - dot(n, v)[..., None] * n
    nl = np.linalg.norm(pl, axis=-1)
    nv = np.linalg.norm(pv, axis=-1)
    ok = (nl > 1e-9) & (nv > 1e-9)
    cos_phi = np.where(ok, dot(pl, pv) / np.where(ok, nl * nv, 1.0), 0.0)
    return A + B * np.maximum(0.0, cos_phi) * np.sin(alpha) * np.tan(np.minimum(beta, 1.5707963))


def shade(X, n, v, material, lights, ca, reflection="classic", vis=None):
    """Radiance leaving X toward v, split into the terms of the local model (each (N, 3)).

    ``vis`` (N, n_lights) visibility, 1 lit / 0 shadowed (None: all lit). Returns a dict with
    'ambient' ka·ca, 'diffuse', 'specular', 'illuminance' Σ E_i·max(0, n·l_i) and 'rgb' (the sum).
    Classic, c_i = E_i/π: c_i·kd·max(0, n·l_i) and c_i·ks·lobe. Normalized: f(l_i, v)·E_i·max(0, n·l_i)
    with f = kd/π + ks·N(p)·lobe, N(p) = (p+2)/(2π) for Phong and (p+2)(p+4)/(8π(2^(−p/2)+p)) for
    Blinn-Phong. A light with n·l_i ≤ 0 contributes nothing, specular included.
    """
    X = np.asarray(X, dtype=np.float64)
    N = X.shape[0]
    ka = np.asarray(material.ka, dtype=np.float64)
    kd = np.asarray(material.kd, dtype=np.float64)
    ks = np.asarray(material.ks, dtype=np.float64)
    p = float(material.p)
    model = material.model
    out = {"ambient": np.broadcast_to(ka * np.asarray(ca, dtype=np.float64), (N, 3)).copy(),
           "diffuse": np.zeros((N, 3)), "specular": np.zeros((N, 3)), "illuminance": np.zeros((N, 3))}
    for i, light in enumerate(lights):
        l, _, E = light_arrival(light, X)
        if vis is not None:
            E = E * vis[:, i:i + 1]
        cos_l = dot(n, l)
        front = cos_l > 0.0
        cos_p = np.where(front, cos_l, 0.0)
        if model == "phong":
            r = 2.0 * cos_l[:, None] * n - l
            lobe = positive_power(dot(v, r), p)
            norm = (p + 2.0) / (2.0 * math.pi)
        elif model == "blinn-phong":
            hs = v + l
            hl = np.linalg.norm(hs, axis=1)
            h = hs / np.where(hl > 0, hl, 1.0)[:, None]
            lobe = np.where(hl > 0, positive_power(dot(n, h), p), 0.0)
            norm = (p + 2.0) * (p + 4.0) / (8.0 * math.pi * (2.0 ** (-p / 2.0) + p))
        else:
            lobe = np.zeros(N)
            norm = 0.0
        lobe = np.where(front, lobe, 0.0)
        # Oren-Nayar: the diffuse term times its factor, the same BRDF classic and normalized.
        g = oren_nayar_factor(n, l, v, material.roughness) if model == "oren-nayar" else np.ones(N)
        cos_p = cos_p * g
        out["illuminance"] += E * np.where(front, cos_l, 0.0)[:, None]
        if reflection == "classic":
            c = E / math.pi
            out["diffuse"] += c * kd * cos_p[:, None]
            out["specular"] += c * ks * lobe[:, None]
        else:
            out["diffuse"] += (kd / math.pi) * E * cos_p[:, None]
            out["specular"] += ks * (norm * lobe * cos_p)[:, None] * E
    out["rgb"] = out["ambient"] + out["diffuse"] + out["specular"]
    return out


# ----------------------------------------------------------------------------------------------
# Exact shadows (docs/shading.md): is the segment from x to the light blocked?


def shadow_visibility(X, lights, P, F, own_tri=None, scale=1.0):
    """(vis (N, L), edge (N, L)): 1 where the segment from X to light i (or the ray, for a
    directional light) meets no triangle, 0 where it does; ``edge`` how close each shadow ray passes
    to an occluder triangle's edge (|min barycentric|), to skip the points on a shadow's boundary.

    ``own_tri`` (N,) the triangle each point lies on (ignored as occluder); the segment's first
    and last 1e-6·scale are ignored too (the point's own neighbours and the light's position).
    """
    X = np.asarray(X, dtype=np.float64)
    vis = np.ones((X.shape[0], len(lights)))
    edge = np.full((X.shape[0], len(lights)), np.inf)
    for i, light in enumerate(lights):
        l, dist, _ = light_arrival(light, X)
        eps = 1e-6 * scale
        tmax = np.where(np.isfinite(dist), dist - eps, np.inf)
        t, tri, _, e = intersect(X, l, P, F, tmin=eps, tmax=tmax, skip_tri=own_tri)
        vis[:, i] = np.where(tri >= 0, 0.0, 1.0)
        edge[:, i] = e
    return vis, edge


# ----------------------------------------------------------------------------------------------
# A whole reference image


class Mesh:
    """World-space triangles: positions P (V, 3), faces F (M, 3), unit vertex shading normals N
    (V, 3) and one material."""

    def __init__(self, P, F, N, material):
        self.P = np.asarray(P, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        self.N = unit(np.asarray(N, dtype=np.float64))
        self.material = material


def merge(meshes):
    P, F, N, mat = [], [], [], []
    off = 0
    for k, m in enumerate(meshes):
        P.append(m.P)
        N.append(m.N)
        F.append(m.F + off)
        mat.append(np.full(m.F.shape[0], k))
        off += m.P.shape[0]
    return np.concatenate(P), np.concatenate(F), np.concatenate(N), np.concatenate(mat)


def render_reference(scene, meshes, shading="phong", reflection="classic", shadows=True, offsets=((0.5, 0.5),)):
    """The image the local model (docs/renderers/raster.md) defines for ``scene`` (its camera, lights, ambient, render width and
    height) drawn as ``meshes`` (a list of :class:`Mesh`), one sample per offset.

    Returns a dict of (H, W, S, ...) arrays: 'hit' (bool), 'tri', 'bary', 'depth' (inf on a
    miss), 'X', 'normal' (the shading normal used, flipped toward v), the shade() terms, and
    'edge' (how near the pixel's ray passes to a triangle edge) and 'shadow_edge' (N, L).
    """
    cam = scene.camera
    W, H = scene.render.width, scene.render.height
    lights = list(scene.lights)
    ca = np.asarray(scene.ambient.radiance if scene.ambient else (0.0, 0.0, 0.0), dtype=np.float64)
    P, F, N, tri_mesh = merge(meshes)
    NG = face_normals(P, F)
    orig, dirs = camera_rays(cam, W, H, offsets)
    shape = orig.shape[:-1]
    t, tri, bary, edge = intersect(orig, dirs, P, F)
    hit = tri >= 0
    o = orig[hit]
    tr = tri[hit]
    b = bary[hit]
    corners = F[tr]                                     # (n, 3)
    X = np.einsum("nk,nkd->nd", b, P[corners])
    scale = float(np.linalg.norm(np.ptp(np.concatenate([P, orig.reshape(-1, 3)]), axis=0)))

    res = {"hit": hit, "tri": tri, "bary": bary, "edge": edge, "depth": np.where(hit, t, np.inf)}
    for name in ("X", "normal", "ambient", "diffuse", "specular", "illuminance", "rgb", "albedo"):
        res[name] = np.zeros(shape + (3,))
    res["X"][hit] = X
    res["shadow_edge"] = np.full(shape + (len(lights),), np.inf)

    def lit(points, normals, vviews, own, mat_ids):
        terms = {k: np.zeros((points.shape[0], 3)) for k in ("ambient", "diffuse", "specular", "illuminance", "rgb")}
        if shadows and lights:
            vis, sedge = shadow_visibility(points, lights, P, F, own_tri=own, scale=scale)
        else:
            vis, sedge = None, np.full((points.shape[0], len(lights)), np.inf)
        for k, m in enumerate(meshes):
            sel = mat_ids == k
            if not sel.any():
                continue
            part = shade(points[sel], normals[sel], vviews[sel], m.material, lights, ca, reflection,
                         None if vis is None else vis[sel])
            for name in terms:
                terms[name][sel] = part[name]
        return terms, sedge

    if shading == "phong":
        n = unit(np.einsum("nk,nkd->nd", b, N[corners]))
        v = view_vectors(cam, X)
        sgn = np.where(dot(NG[tr], v) >= 0.0, 1.0, -1.0)
        n = n * sgn[:, None]
        terms, sedge = lit(X, n, v, tr, tri_mesh[tr])
        res["normal"][hit] = n
    elif shading == "flat":
        C = P[F].mean(axis=1)                           # centroids
        vC = view_vectors(cam, C)
        sgnC = np.where(dot(NG, vC) >= 0.0, 1.0, -1.0)
        nC = NG * sgnC[:, None]
        tterms, tsedge = lit(C, nC, vC, np.arange(F.shape[0]), tri_mesh)
        terms = {k: a[tr] for k, a in tterms.items()}
        sedge = tsedge[tr]
        res["normal"][hit] = nC[tr]
    elif shading == "gouraud":
        # Per corner: the vertex lit with its own v, its normal flipped where the triangle's
        # geometric normal faces away from that vertex's v.
        Pc = P[corners].reshape(-1, 3)
        vc = view_vectors(cam, Pc)
        ngc = np.repeat(NG[tr], 3, axis=0)
        sgn = np.where(dot(ngc, vc) >= 0.0, 1.0, -1.0)
        nc = N[corners].reshape(-1, 3) * sgn[:, None]
        cterms, csedge = lit(Pc, nc, vc, np.repeat(tr, 3), np.repeat(tri_mesh[tr], 3))
        terms = {k: np.einsum("nk,nkd->nd", b, a.reshape(-1, 3, 3)) for k, a in cterms.items()}
        sedge = csedge.reshape(-1, 3, len(lights)).min(axis=1) if lights else np.zeros((tr.shape[0], 0))
        res["normal"][hit] = unit(np.einsum("nk,nkd->nd", b, nc.reshape(-1, 3, 3)))
    else:
        raise ValueError(shading)
    for name, a in terms.items():
        res[name][hit] = a
    res["shadow_edge"][hit] = sedge
    res["albedo"][hit] = np.stack([np.asarray(meshes[k].material.kd, dtype=np.float64) for k in tri_mesh[tr]])
    return res


def centre(res):
    """The single sample of a samples = 1 reference: drop the S axis."""
    return {k: (a[:, :, 0] if isinstance(a, np.ndarray) and a.ndim >= 3 else a) for k, a in res.items()}


# ----------------------------------------------------------------------------------------------
# Glue: the world-space triangles of a photometria Object, with normals chosen here


def object_mesh(obj, scene, normals="given"):
    """A :class:`Mesh` of ``obj`` as placed in the world by photometria's geometry builder.

    Only positions and faces are taken from the builder. ``normals``: "given" (the object's
    ``vertex_normals``, or for a plane +Y, rotated with the object), "face" (recomputed here
    from the winding), or an (V, 3) array / a function of the positions.
    """
    from photometria.geometry.build import build_object  # geometry only, no shading kernel

    (m,) = build_object(obj, scene)
    P, F = m.positions, m.faces
    if isinstance(normals, str) and normals == "face":
        P = P[F].reshape(-1, 3)
        F = np.arange(P.shape[0]).reshape(-1, 3)
        N = np.repeat(face_normals(P, F), 3, axis=0)
    elif isinstance(normals, str) and normals == "given":
        if obj.vertex_normals is not None:
            N = obj.vertex_normals
        elif obj.shape == "plane":
            N = np.broadcast_to(face_normals(P, F)[0], P.shape)
        else:
            raise ValueError("no normals given")
    elif callable(normals):
        N = normals(P)
    else:
        N = normals
    return Mesh(P, F, N, obj.material)


# ----------------------------------------------------------------------------------------------
# Comparing a rendered image with the reference

# Tolerances (see the tests' comments): the renderer interpolates the hit point from float64
# screen-space barycentrics (error ~1e-12 relative) and stores float32 (6e-8 relative), so 1e-4
# relative is ~1000× the numerical noise and far below any formula error; the absolute floor,
# 1e-6 of the largest value of the same output, only matters where a value is ~0 (a specular
# lobe far from the highlight), where float32 keeps no relative precision of a float64 sum.
RTOL = 1e-4
FLOOR = 1e-6
# Pixels whose centre ray passes within this barycentric distance of a triangle edge may be
# covered differently by the rasterizer's edge functions (float64) and the reference's ray test.
EDGE_EPS = 1e-6

TERMS = ("rgb", "ambient", "diffuse", "specular", "illuminance")


def output(image, name):
    return image.rgb if name == "rgb" else image.aovs[name]


def assert_close(got, ref, mask, what, rtol=RTOL, floor=FLOOR):
    """|got − ref| ≤ rtol·|ref| + floor·max|ref| on the pixels of ``mask``; names the worst pixel."""
    got = np.asarray(got, dtype=np.float64)
    ref = np.asarray(ref, dtype=np.float64)
    g = got[mask]
    r = ref[mask]
    assert g.size, f"{what}: no pixel to compare"
    atol = floor * max(float(np.abs(r).max()), 1e-30)
    err = np.abs(g - r) - (rtol * np.abs(r) + atol)
    if (err > 0).any():
        idx = np.argwhere(mask)
        bad = np.argwhere(err > 0)
        k = int(np.argmax(err.reshape(err.shape[0], -1).max(axis=-1))) if err.ndim > 1 else int(np.argmax(err))
        pix = tuple(int(x) for x in idx[k])
        raise AssertionError(f"{what}: {bad.shape[0]} values off; worst at pixel (row, col) = {pix}: "
                             f"got {g[k]}, reference {r[k]}")


def assert_matches(image, ref, names=TERMS, skip=None, background=(0.0, 0.0, 0.0), rtol=RTOL, floor=FLOOR):
    """The rendered image and AOVs equal the (samples = 1) reference: the same pixels hit (except
    those within EDGE_EPS of an edge), every term within tolerance on the pixels both hit and not
    in ``skip``, the background and +inf depth where nothing is hit."""
    hit_ref = ref["hit"]
    depth = np.asarray(image.aovs["depth"])
    hit_got = np.isfinite(depth)
    ambiguous = ref["edge"] < EDGE_EPS
    wrong = (hit_ref != hit_got) & ~ambiguous
    assert not wrong.any(), f"{int(wrong.sum())} pixels hit differently, e.g. {tuple(np.argwhere(wrong)[0])}"
    mask = hit_ref & hit_got
    if skip is not None:
        mask &= ~skip
    for name in names:
        assert_close(output(image, name), ref[name], mask, name, rtol, floor)
    miss = ~hit_ref & ~hit_got
    assert np.all(image.rgb[miss] == np.asarray(background, dtype=np.float32)), "background"
    assert np.all(np.isinf(depth[miss]) & (depth[miss] > 0)), "depth on a miss"
    return mask
