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
MODEL_CODES = {"lambert": MODEL_LAMBERT, "phong": MODEL_PHONG, "blinn-phong": MODEL_BLINN_PHONG}

M_MODEL = 0
M_KA = 1           # 1..3
M_KD = 4           # 4..6
M_KS = 7           # 7..9
M_P = 10
M_EMISSION = 11    # 11..13 (nits)
M_TWO_SIDED = 14
MATERIAL_COLS = 15

# Shading modes, per triangle.
SHADING_FLAT = 0
SHADING_GOURAUD = 1
SHADING_PHONG = 2
SHADING_CODES = {"flat": SHADING_FLAT, "gouraud": SHADING_GOURAUD, "phong": SHADING_PHONG}

REFLECTION_CLASSIC = 0
REFLECTION_NORMALIZED = 1
