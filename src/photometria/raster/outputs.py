"""A raster frame's output arrays (rgb, AOVs, depth): fresh for every frame, cheap to fill.

The caller keeps what a frame returns, so no later frame may write into it while the caller
holds it. Two things keep a fresh array cheap:

- **Recycling.** A session lends each large output from memory it owns (an anonymous mapping,
  :class:`_Lease`). When the caller drops the frame's image, and with it every array and view of
  that memory, the mapping goes back to the session's pool, its pages still in place, and a later
  frame of the same size writes into it without a single page fault: what a loop that draws
  frame after frame and keeps only the newest (a viewer, an animation, a benchmark) pays. A frame
  whose image is still held gets new memory, as any numpy array would. The pool keeps at most
  POOL_DEPTH mappings of each size; more are unmapped.
- **Filling ahead.** New memory costs its first touch, which each chunk of rows asks the kernel
  to do at once for its own rows (``madvise(MADV_POPULATE_WRITE)``, Linux 5.14; the GIL is
  released meanwhile, so chunks do it side by side) before it writes them.

Which pages: transparent huge pages are the cheapest to fill (a 1080p frame's 33 MB in about
3 ms), but where the machine's memory is fragmented their first touch waits for the kernel to
compact memory: 0.1–0.5 s a frame on a shared 2-core VM, several times the frame's own work. So a
session starts by asking for huge pages and times their filling; after a frame whose filling was
that slow, it maps ordinary pages for its next RETRY_AFTER frames' new outputs (about 10 ms a
1080p frame, every time), then tries huge ones again. Without a session (a one-off render),
ordinary pages and no pool. Elsewhere than Linux, and for small arrays, numpy's own arrays,
written as they come.
"""

from __future__ import annotations

import ctypes
import mmap
import sys
import threading
import time

import numpy as np
from numba import njit

from .streaming import STREAM_BYTES, stream_fill

MAP_BYTES = 1 << 22          # outputs of at least this many bytes are lent, filled ahead, or mapped
MADV_HUGEPAGE = 14           # linux/mman.h
MADV_POPULATE_WRITE = 23
PAGE = mmap.PAGESIZE
# Filling huge pages slower than this (seconds per byte: 2 ms per MB) means the kernel compacts
# memory for them: they take 0.15 ms per MB otherwise, 8–9 while it compacts, ordinary pages
# 0.27 (the project's VM).
STALLED = 2e-9
# After a frame whose huge pages stalled, this many frames map ordinary pages before huge ones
# are tried again (the fragmentation comes and goes with the machine's other jobs).
RETRY_AFTER = 16
# Free mappings a session keeps per size: a frame's rgb, depth and AOVs of the frame before.
POOL_DEPTH = 4

FLOAT32_MAX = float(np.finfo(np.float32).max)


@njit(cache=True, nogil=True, inline="always")
def saturate(v):
    """v, or the largest float32 where v would overflow it: a radiance beyond float32's range
    (inputs near the 1e15 limits multiplied together) is written as that instead of +inf
    (docs/errors.md: no infinity in an output). NaN stays NaN. The raster kernels write every
    rgb value through this, so the image needs no full-frame scan afterwards."""
    return FLOAT32_MAX if v > FLOAT32_MAX else v



@njit(cache=True, nogil=True)
def fill_background(rgb, depth, j, a, b, bg0, bg1, bg2, want_depth):
    """Pixels a … b−1 of row j of the frame buffers: the background colour (bg0, bg1, bg2, as
    written), and depth +inf where ``want_depth``. A grey background (black among them) is one
    value over the row's floats; in a frame larger than the caches it and the depth go out as
    streaming stores (``streaming.py``)."""
    if b <= a:
        return
    stream = rgb.size * rgb.itemsize >= STREAM_BYTES
    row = rgb[j]
    if bg0 == bg1 and bg1 == bg2:
        flat = row.reshape(-1)
        if stream:
            stream_fill(flat, 3 * a, 3 * b, bg0)
        else:
            for f in range(np.uint64(3 * a), np.uint64(3 * b)):
                flat[f] = bg0
    else:
        for i in range(np.uint64(a), np.uint64(b)):
            row[i, 0] = bg0; row[i, 1] = bg1; row[i, 2] = bg2
    if want_depth:
        drow = depth[j]
        if stream:
            stream_fill(drow, a, b, np.inf)
        else:
            for i in range(np.uint64(a), np.uint64(b)):
                drow[i] = np.inf


_madvise = None
if sys.platform.startswith("linux"):
    try:
        _madvise = ctypes.CDLL(None, use_errno=True).madvise
        _madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
        _madvise.restype = ctypes.c_int
    except (OSError, AttributeError):
        _madvise = None


class _Pool:
    """A session's free output mappings, by size in bytes; safe to use from any thread (an
    image may be dropped in any of them)."""

    def __init__(self):
        self.free = {}
        self.lock = threading.Lock()

    def take(self, n):
        with self.lock:
            held = self.free.get(n)
            return held.pop() if held else None

    def give(self, n, mapping):
        with self.lock:
            held = self.free.setdefault(n, [])
            if len(held) < POOL_DEPTH:
                held.append(mapping)


class _Lease:
    """The owner of one lent mapping: the ``base`` of the array made from it and of every view
    of that array (numpy ends a view's chain of bases at the first object that is not an
    ndarray). When the last of them is gone, the mapping goes back to the pool."""

    def __init__(self, pool, n, mapping, shape):
        self._pool = pool
        self._n = n
        self._mapping = mapping  # (mmap, uint8 view of it): the view holds its address still
        self.__array_interface__ = {"shape": tuple(shape), "typestr": "<f4", "version": 3,
                                    "data": (mapping[1].ctypes.data, False)}

    def __del__(self):
        try:
            self._pool.give(self._n, self._mapping)
        except Exception:  # at interpreter exit the module's globals may be gone: unmapped then
            pass


def _pool(state):
    held = getattr(state, "output_pool", None)
    if held is None:
        held = state.output_pool = _Pool()
    return held


class Outputs:
    """A frame's output arrays, made by :meth:`array`, and the filling of new memory, timed;
    ``state``: the session's namespace, which holds the pool of recycled mappings and remembers
    whether huge pages stalled (None: a one-off render)."""

    def __init__(self, state=None):
        self.state = state
        left = getattr(state, "ordinary_page_frames", 0) if state is not None else 1
        self.huge = left == 0
        if state is not None and left > 0:
            state.ordinary_page_frames = left - 1
        self.arrays = []   # the new ones, whose pages are filled ahead
        self.seconds = 0.0
        self.bytes = 0

    def array(self, shape) -> np.ndarray:
        """A float32 array of ``shape``, uninitialized (the kernels write every element)."""
        n = int(np.prod(shape)) * 4
        if n < MAP_BYTES or _madvise is None:
            return np.empty(shape, dtype=np.float32)
        if self.state is None:
            buf = mmap.mmap(-1, n, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
            a = np.frombuffer(buf, dtype=np.float32).reshape(shape)
            self.arrays.append(a)
            return a
        pool = _pool(self.state)
        mapping = pool.take(n)
        if mapping is None:
            buf = mmap.mmap(-1, n, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
            mapping = (buf, np.frombuffer(buf, dtype=np.uint8))
            if self.huge:
                _madvise(mapping[1].ctypes.data, n, MADV_HUGEPAGE)
            a = np.asarray(_Lease(pool, n, mapping, shape))
            self.arrays.append(a)
            return a
        return np.asarray(_Lease(pool, n, mapping, shape))

    def fill_rows(self, j0: int, j1: int):
        """Have the kernel fill the pages of rows j0 … j1−1 of every new large output at once
        (where it cannot, the rows' first writes fault page by page, as any array's)."""
        if j1 <= j0 or not self.arrays:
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
