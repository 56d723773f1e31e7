"""A raster frame's output arrays (rgb, AOVs, depth): fresh for every frame, cheap to fill.

The caller keeps what a frame returns, so no later frame may reuse it; what a fresh array costs
is its memory's first touch. numpy asks the kernel for transparent huge pages for arrays of
4 MiB and more, and where the machine's memory is fragmented the first touch of such a page
waits for the kernel to compact memory: 0.1–0.5 s for a 1080p frame's 33 MB on a shared 2-core
VM, several times the frame's own work. So on Linux a large output is an anonymous private
mapping of ordinary pages instead, and each chunk of rows asks the kernel to fill its own pages
at once (``madvise(MADV_POPULATE_WRITE)``, Linux 5.14) before it writes them: a few
milliseconds, spread over the threads. Elsewhere, and for small arrays, numpy's own.
"""

from __future__ import annotations

import ctypes
import mmap
import sys

import numpy as np

MAP_BYTES = 1 << 22          # outputs of at least this many bytes are mapped
MADV_POPULATE_WRITE = 23     # linux/mman.h
PAGE = mmap.PAGESIZE

_LINUX = sys.platform.startswith("linux")
_madvise = None
if _LINUX:
    try:
        _madvise = ctypes.CDLL(None, use_errno=True).madvise
        _madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
        _madvise.restype = ctypes.c_int
    except (OSError, AttributeError):
        _madvise = None


def fresh_output(shape) -> np.ndarray:
    """A new float32 array of ``shape``, uninitialized (the kernels write every element)."""
    n = int(np.prod(shape)) * 4
    if n < MAP_BYTES or not _LINUX:
        return np.empty(shape, dtype=np.float32)
    buf = mmap.mmap(-1, n, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    return np.frombuffer(buf, dtype=np.float32).reshape(shape)


def fill_rows(a: np.ndarray, j0: int, j1: int):
    """Have the kernel fill the pages of rows j0 … j1−1 of a mapped output at once (the GIL is
    released meanwhile, so chunks do it side by side); a no-op for numpy's arrays, and where
    the kernel cannot (the rows' first writes then fault page by page, as any array's)."""
    base = a.base
    while isinstance(base, np.ndarray):
        base = base.base
    if _madvise is None or not isinstance(getattr(base, "obj", None), mmap.mmap) or j1 <= j0:
        return
    row = a.strides[0]
    lo = a.ctypes.data + j0 * row
    hi = a.ctypes.data + j1 * row
    lo -= lo % PAGE
    _madvise(lo, hi - lo, MADV_POPULATE_WRITE)
