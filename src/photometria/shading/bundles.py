"""The packed scene's arrays in a few named bundles, as the kernels take them (docs/renderers/path.md).

A kernel takes a handful of these instead of dozens of positional arrays: numba passes a named
tuple of arrays as a struct (no copy, and the kernel stays cacheable). The fields are the arrays of
:class:`photometria.compile.CompiledScene`; their column layouts are in :mod:`.records`.
"""

from __future__ import annotations

from collections import namedtuple

__all__ = ["Geometry", "Surfaces", "LightArrays", "ShadingSites"]

Geometry = namedtuple("Geometry", "positions normals faces face_normals tri_material tri_light uvs")
Geometry.__doc__ = """World-space triangles: positions (V, 3) m, unit shading normals (V, 3), faces (M, 3) int32,
unit geometric normals (M, 3), each triangle's material row and area light (−1: none), and the
texture coordinates (V, 2)."""

Surfaces = namedtuple("Surfaces", "materials textures tex_info")
Surfaces.__doc__ = """Material records (K, MATERIAL_COLS) and the texels and texture table they index."""

LightArrays = namedtuple("LightArrays", "punctual area area_tris area_tri_cdf area_cdf area_selection ambient background")
LightArrays.__doc__ = """Punctual light records (L, LIGHT_COLS); area-light records (A, AREA_COLS), their sampling
triangles (T, 3, 3) and per-light area CDF (T,); the CDF (A,) and probability (A,) of choosing
each area light (∝ power); the ambient radiance ca and the background (3,) nits."""

ShadingSites = namedtuple("ShadingSites", "X N V material tex")
ShadingSites.__doc__ = """Points to shade one by one (``local.shade_points_chunk``): positions X (P, 3) m, unit
shading normals N and unit view vectors V (P, 3), each point's material row (P,) and the kd
texture colour at it (P, 3), ones where untextured."""
