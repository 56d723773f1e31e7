"""Column layout of the packed light and material records that kernels read.

The compile step (``photometria.compile``) turns the user's frozen dataclasses into flat float64
rows, the way a GPU renderer uploads a scene; numba kernels index these rows with the constants
below and never see a Python object.
"""

# Light records: one row of LIGHT_COLS float64 per light.
LIGHT_POINT = 0
LIGHT_SPOT = 1
LIGHT_DIRECTIONAL = 2
LIGHT_AREA = 3

L_TYPE = 0
L_POS = 1          # 1..3  position (m)
L_DIR = 4          # 4..6  unit direction the light points / travels
L_RGB = 7          # 7..9  color·intensity (cd for point/spot, lx for directional)
L_FALLOFF = 10     # 0 inverse-square, 1 none, 2 OpenGL polynomial
L_KC = 11
L_KL = 12
L_KQ = 13
L_RANGE = 14       # glTF range in m, 0 = unlimited
L_COS_OUTER = 15
L_COS_INNER = 16
L_EXPONENT = 17
L_HARD_EDGE = 18   # 1 when inner == outer: s = 1 inside the cone, 0 outside
LIGHT_COLS = 19

FALLOFF_INVERSE_SQUARE = 0
FALLOFF_NONE = 1
FALLOFF_POLYNOMIAL = 2

# Material records: one row of MATERIAL_COLS float64 per material.
MODEL_LAMBERT = 0
MODEL_PHONG = 1
MODEL_BLINN_PHONG = 2
MODEL_OREN_NAYAR = 3
# The codes of the models of ``shading.models`` (each model's module names its own).
MODEL_CODES = {"lambert": MODEL_LAMBERT, "phong": MODEL_PHONG, "blinn-phong": MODEL_BLINN_PHONG,
               "oren-nayar": MODEL_OREN_NAYAR}

M_MODEL = 0
M_KA = 1           # 1..3
M_KD = 4           # 4..6
M_KS = 7           # 7..9
M_P = 10
M_EMISSION = 11    # 11..13 (nits)
M_TWO_SIDED = 14
M_KD_TEXTURE = 15  # index into tex_info of the texture that multiplies kd, −1 for none (shading/texture.py)
M_KA_TEXTURED = 16 # 1: ka equals kd and follows its texture too; 0: ka is a plain colour
M_PARAM = 17       # 17..18 the model's own constants, from its ``pack`` (Oren-Nayar: A, B)
MATERIAL_COLS = 19

# Shading modes, per triangle.
SHADING_FLAT = 0
SHADING_GOURAUD = 1
SHADING_PHONG = 2
SHADING_CODES = {"flat": SHADING_FLAT, "gouraud": SHADING_GOURAUD, "phong": SHADING_PHONG}

REFLECTION_CLASSIC = 0
REFLECTION_NORMALIZED = 1

# Area-light records: one row of AREA_COLS float64 per area light (docs/lights/area.md). A rectangle or a
# polygon is a planar polygon (its vertices in ``area_vertices``), a disk is analytic; an
# emitting mesh triangle is a polygon of 3 vertices. Every light is also a set of triangles
# (``area_tris``) for sampling points uniformly by area.
AREA_POLYGON = 0
AREA_DISK = 1
AREA_MESH = 2      # an emitting mesh part: its triangles (area_tris), each with its own normal

A_SHAPE = 0
A_RADIANCE = 1     # 1..3 emitted radiance L_e (nits)
A_TWO_SIDED = 4
A_NORMAL = 5       # 5..7 unit normal of the emitting side
A_CENTER = 8       # 8..10
A_RADIUS = 11      # disk radius (m)
A_E1 = 12          # 12..14 disk basis, e1 × e2 = normal
A_E2 = 15          # 15..17
A_VERT_START = 18  # polygon vertices in area_vertices
A_VERT_COUNT = 19
A_AREA = 20        # m²
A_TRI_START = 21   # sampling triangles in area_tris (a disk has none: it is sampled exactly)
A_TRI_COUNT = 22
A_POWER = 23       # selection weight: π·A·luminance(L_e)·(2 if two-sided else 1)
AREA_COLS = 24
