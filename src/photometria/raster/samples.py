"""Moved to :mod:`photometria.sampling.pixel`; this name stays for code written against it."""

from ..sampling.pixel import pixel_sample_offsets, radical_inverse_base2  # noqa: F401
