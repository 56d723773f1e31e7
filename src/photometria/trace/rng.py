"""Moved to :mod:`photometria.sampling.rng` (both renderers share it); this name stays for code written against it."""

from ..sampling.rng import *  # noqa: F401,F403
from ..sampling.rng import (D_DIR, D_ENV, D_LIGHT, D_PICK_LOBE, D_PIXEL, D_ROULETTE, DIMS_PER_BOUNCE,  # noqa: F401
                            hash_uniform, mix64, owen_scramble, path_key, pixel_key, reverse_bits32, sample_key,
                            sobol2, stratified2, uniform, uniform2)
