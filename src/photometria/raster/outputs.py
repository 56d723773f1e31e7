"""A raster frame's output arrays (rgb, AOVs, depth): fresh for every frame, cheap to fill.

The caller keeps what a frame returns, so no later frame may reuse it; what a fresh array costs
is its memory's first touch, which each chunk of rows asks the kernel to do at once for its own
rows (``madvise(MADV_POPULATE_WRITE)``, Linux 5.14; the GIL is released meanwhile, so chunks do
it side by side) before it writes them.

Which pages: numpy asks for transparent huge pages for arrays of 4 MiB and more, the cheapest
to fill (a 1080p frame's 33 MB in about 3 ms), but where the machine's memory is fragmented
their first touch waits for the kernel to compact memory: 0.1–0.5 s a frame on a shared 2-core
VM, several times the frame's own work. So a session starts with numpy's arrays and times their
filling; after a frame whose filling was that slow, it maps ordinary pages for its next
RETRY_AFTER frames' outputs (about 10 ms a frame, every time), then tries huge ones again.
Without a session (a one-off render), ordinary pages.
Elsewhere than Linux, and for small arrays, numpy's own, written as they come.
"""

from __future__ import annotations

import ctypes
import mmap
import sys
import time

import numpy as np

MAP_BYTES = 1 << 22          # outputs of at least this many bytes are filled ahead, or mapped
MADV_POPULATE_WRITE = 23     # linux/mman.h
PAGE = mmap.PAGESIZE
# Filling huge pages slower than this (seconds per byte: 2 ms per MB) means the kernel compacts
# memory for them: they take 0.15 ms per MB otherwise, 8–9 while it compacts, ordinary pages
# 0.27 (the project's VM).
STALLED = 2e-9
# After a frame whose huge pages stalled, this many frames map ordinary pages before huge ones
# are tried again (the fragmentation comes and goes with the machine's other jobs).
RETRY_AFTER = 16

_madvise = None
if sys.platform.startswith("linux"):
    try:
        _madvise = ctypes.CDLL(None, use_errno=True).madvise
        _madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
        _madvise.restype = ctypes.c_int
    except (OSError, AttributeError):
        _madvise = None


class Outputs:
    """A frame's output arrays, made by :meth:`array`, and their filling, timed; ``state``: the
    session's namespace, which remembers whether huge pages stalled (None: a one-off render)."""

    def __init__(self, state=None):
        self.state = state
        left = getattr(state, "ordinary_page_frames", 0) if state is not None else 1
        self.huge = left == 0
        if state is not None and left > 0:
            state.ordinary_page_frames = left - 1
        self.arrays = []
        self.seconds = 0.0
        self.bytes = 0

    def array(self, shape) -> np.ndarray:
        """A new float32 array of ``shape``, uninitialized (the kernels write every element)."""
        n = int(np.prod(shape)) * 4
        if n < MAP_BYTES or _madvise is None:
            return np.empty(shape, dtype=np.float32)
        if self.huge:
            a = np.empty(shape, dtype=np.float32)
        else:
            buf = mmap.mmap(-1, n, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
            a = np.frombuffer(buf, dtype=np.float32).reshape(shape)
        self.arrays.append(a)
        return a

    def fill_rows(self, j0: int, j1: int):
        """Have the kernel fill the pages of rows j0 … j1−1 of every large output at once (where
        it cannot, the rows' first writes fault page by page, as any array's)."""
        if j1 <= j0:
            return
        t0 = time.perf_counter()
        n = 0
        for a in self.arrays:
            row = a.strides[0]
            lo = a.ctypes.data + j0 * row
            hi = a.ctypes.data + j1 * row
            lo -= lo % PAGE
            _madvise(lo, hi - lo, MADV_POPULATE_WRITE)
            n += hi - lo
        # (Chunks add from several threads: a lost update only blurs a timing.)
        self.seconds += time.perf_counter() - t0
        self.bytes += n

    def done(self):
        """After the frame: if filling huge pages stalled, ordinary pages for the next frames."""
        if self.huge and self.state is not None and self.bytes and self.seconds > STALLED * self.bytes:
            self.state.ordinary_page_frames = RETRY_AFTER
