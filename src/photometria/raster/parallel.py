"""Running the raster renderer's kernels on every core: serial ``nogil`` numba kernels, called on
disjoint chunks of the work by a pool of Python threads.

numba's ``parallel=True`` compiles several times slower than a plain kernel (the parfor
passes), and a first render is mostly compilation (docs/renderers/raster.md). A kernel that
takes ``(chunk, n_chunks, ...)``, does its share and releases the GIL compiles fast and uses all
cores all the same. Every chunk writes its own outputs, so the result never depends on the
number of threads.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

_POOL = {"pool": None, "size": 0}
_LOCK = threading.Lock()


def _pool(threads: int) -> ThreadPoolExecutor:
    with _LOCK:
        if _POOL["pool"] is None or _POOL["size"] < threads:
            old = _POOL["pool"]
            _POOL["pool"] = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="photometria")
            _POOL["size"] = threads
            if old is not None:
                old.shutdown(wait=False)
        return _POOL["pool"]


def run_chunks(kernel, n_chunks: int, threads: int, *args):
    """``kernel(chunk, n_chunks, *args)`` for chunk = 0 … n_chunks−1, on up to ``threads`` threads.

    The calling thread does one share itself. Exceptions propagate.
    """
    n_chunks = max(int(n_chunks), 1)
    threads = max(1, min(int(threads), n_chunks))
    if threads == 1:
        for c in range(n_chunks):
            kernel(c, n_chunks, *args)
        return
    counter = iter(range(n_chunks))
    lock = threading.Lock()

    def work():
        while True:
            with lock:
                c = next(counter, None)
            if c is None:
                return
            kernel(c, n_chunks, *args)

    futures = [_pool(threads - 1).submit(work) for _ in range(threads - 1)]
    work()
    for f in futures:
        f.result()
