"""The raster renderer's per-frame arrays in a few named bundles, as its kernels take them
(docs/renderers/raster.md).

Like :mod:`photometria.shading.bundles` for the path tracer: numba passes a named tuple of arrays
as a struct (no copy, and the kernel stays cacheable), so a kernel takes a handful of these
instead of dozens of positional arrays. Each is built once per frame in ``renderer.py`` (and for
one pixel in ``explain.py``).
"""

from __future__ import annotations

from collections import namedtuple

__all__ = ["GBufferArrays", "RasterMesh", "Lighting", "ShadowMask", "ShadingPoints", "RasterView", "FrameBuffers",
           "PointPlaces", "PlacedPoints", "AreaLightSet", "AreaIntegrals", "AreaRays", "ScreenTriangles",
           "ClippedPieces", "ZBuffer", "ScreenSamples"]

GBufferArrays = namedtuple("GBufferArrays", "tri b1 b2")
GBufferArrays.__doc__ = """Per pixel sample (H, W, S): the triangle hit (int32, −1 for none) and its barycentrics b1, b2."""

RasterMesh = namedtuple("RasterMesh", "faces positions normals face_normals tri_shading tri_material tri_light")
RasterMesh.__doc__ = """World-space triangles: faces (M, 3) int32, positions (V, 3) m, unit shading normals (V, 3),
unit geometric normals (M, 3); each triangle's SHADING_* code (int8), material row and area light
(int32, −1: none)."""

Lighting = namedtuple("Lighting", "materials punctual reflection ambient area has_emitters")
Lighting.__doc__ = """Material records (K, MATERIAL_COLS); punctual light records (L, LIGHT_COLS); the
REFLECTION_* code; the ambient radiance ca (3,) nits; area-light records (A, AREA_COLS, at least one
row) and whether any triangle emits."""

ShadowMask = namedtuple("ShadowMask", "vis known")
ShadowMask.__doc__ = """vis[l, j, i·S + s] == 0 where light l is hidden from sample s of pixel (i, j)
(``shadows.trace_phong_shadows``); ``known``: False where vis is a placeholder (every light seen)."""

ShadingPoints = namedtuple("ShadingPoints", "sample_point tri_point vert_point terms NS X albedo VV")
ShadingPoints.__doc__ = """The shading points (``points.shading_points``): each Phong sample's (H, W, S), flat
triangle's (M,) and vertex side's (V, 2) point index (−1: none); per point the 12 terms, unit
normal NS, position X (m) and albedo (P, 3); the view vector at each vertex VV (V, 3), or 1×1
placeholders where a frame has no points."""

RasterView = namedtuple("RasterView", "eye forward orthographic background")
RasterView.__doc__ = """The camera's eye (3,) m and unit forward (3,), whether it is orthographic, and the
background radiance (3,) nits."""

FrameBuffers = namedtuple("FrameBuffers", "rgb chans depth want")
FrameBuffers.__doc__ = """The outputs: rgb (H, W, 3) float32, the AOVs ``chans`` (a tuple of (H, W, 3) float32
in ``resolve.AOV_CHANNELS`` order, 1×1×3 where not wanted), depth (H, W, or 1×1) and ``want``, one
flag per channel and one more for depth."""

PointPlaces = namedtuple("PointPlaces", "sample_point tri_point vert_point vert_material")
PointPlaces.__doc__ = """Which shading points there are (``shade.assign_points``): each Phong sample's (H, W, S),
flat triangle's (M,) and vertex side's (V, 2) point index (int64, −1: none), and the material row
of each vertex's point (V,) int32."""

PlacedPoints = namedtuple("PlacedPoints", "X NS NO V pmat")
PlacedPoints.__doc__ = """The shading points themselves (``shade.fill_points``), (P, 3) each: position X (m), unit
shading normal NS, unit offset normal NO (the geometric normal on the eye's side, for ray
origins) and unit view vector V; and each point's material row pmat (P,) int32."""

AreaLightSet = namedtuple("AreaLightSet", "records vertices tris tri_cdf")
AreaLightSet.__doc__ = """The area lights as ``area.py`` reads them: records (A, AREA_COLS), their outline vertices,
their sampling triangles (T, 3, 3) and each light's cumulative triangle-area CDF (T,)."""

AreaIntegrals = namedtuple("AreaIntegrals", "I1 D S")
AreaIntegrals.__doc__ = """Per (point, area light), (P, A): the unshadowed projected solid angle I1 (sr), diffuse
integral D (sr) and specular integral S (``area_exact.area_light_terms``)."""

AreaRays = namedtuple("AreaRays", "org dirs tfar wd ws wf")
AreaRays.__doc__ = """The area lights' shadow rays, N per (point, light): origins (R, 3) m, unit directions (R, 3)
and lengths (R,) m (float32, as Embree takes them), and the ratio estimator's weights (R,): the
illuminance's wd, the specular lobe's ws, and the diffuse factor's own wf (a 1-element placeholder
where every model's diffuse factor is Lambert's 1)."""

# What the rasterizer's ``raster_bands`` takes (``rasterize.py``).

ScreenTriangles = namedtuple("ScreenTriangles", "faces sx sy zc w inv_area box")
ScreenTriangles.__doc__ = """The triangles on the screen: faces (M, 3) int32; each vertex's screen position sx, sy
(pixels, y down), camera depth zc and w = 1/zc (1 orthographic) (V,); each triangle's 1/(twice its
signed screen area) inv_area (M,) and pixel rectangle box (M, 4) int32 (i0, i1, j0, j1; i0 = −1:
not drawn, and inv_area not set)."""

ClippedPieces = namedtuple("ClippedPieces", "tri x y w z bary box")
ClippedPieces.__doc__ = """Triangles clipped by the near plane, as pieces (Q of them): the original triangle tri
(int32); its corners' screen x, y, 1/z (1 orthographic) w and depth z (Q, 3); their barycentric
coordinates in the original triangle bary (Q, 3, 3); the pixel rectangle box (Q, 4) int32."""

ZBuffer = namedtuple("ZBuffer", "tri b1 b2 key span")
ZBuffer.__doc__ = """The z-buffer a frame is drawn into, per pixel sample (H, W, S): the triangle hit tri
(int32, −1 for none), its barycentrics b1, b2 (written by the rasterizer for clipped triangles
only, the others' worked out when read: ``barycentrics.py``) and the depth key (1/z, or −z
orthographic; −inf for none); span (H, 2) int32: the first and last pixel of each row that any
triangle may cover."""

ScreenSamples = namedtuple("ScreenSamples", "tris clipped sample_off known")
ScreenSamples.__doc__ = """What a sample's barycentrics are worked out from (``barycentrics.py``): the
ScreenTriangles the rasterizer drew; clipped (M,) uint8, the
triangles drawn as near-plane pieces (their samples' b1, b2 are in the G-buffer); the pixel
sample offsets (S, 2); known: the G-buffer's b1, b2 hold every sample's already (read them)."""
