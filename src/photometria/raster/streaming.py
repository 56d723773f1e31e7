"""Streaming (non-temporal) stores: filling a large output without reading it first.

An ordinary store to memory that is not in the caches first reads the cache line it writes
(read-for-ownership): filling a 1080p frame's background moves every byte twice. A non-temporal
store writes whole lines straight to memory, and leaves the caches to the data that is read again.
On the project's machine ``stream_fill`` fills a 1080p frame's rgb and depth in half the time of
a plain loop (docs/renderers/raster.md, "Speed"). It pays only for outputs larger than the
caches: a smaller frame is read again soon (by the viewer's encoder, by ``Image``), and is filled
with plain stores (``STREAM_BYTES``).

On x86-64 the middle of a range goes out as 32-byte aligned vector stores marked
``!nontemporal``, followed by an ``sfence`` so that they are visible before anything written
after; elsewhere ``stream_fill`` is a plain loop with the same result.
"""

from __future__ import annotations

import platform

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

# Outputs of at least this many bytes (rgb of a frame above about 1280×720) are filled streaming.
STREAM_BYTES = 1 << 24

STREAMING = platform.machine().lower() in ("x86_64", "amd64")


@intrinsic
def _store8_streaming(typingctx, arr, idx, value):
    """arr[idx … idx+7] = value (float32) as one non-temporal 32-byte store; the address of
    arr[idx] must be a multiple of 32."""
    sig = types.void(arr, idx, value)

    def codegen(context, builder, signature, args):
        a, i, v = args
        ary = context.make_array(signature.args[0])(context, builder, a)
        vty = ir.VectorType(ir.FloatType(), 8)
        vptr = builder.bitcast(builder.gep(ary.data, [i]), vty.as_pointer())
        vec = ir.Constant(vty, ir.Undefined)
        for k in range(8):
            vec = builder.insert_element(vec, v, ir.Constant(ir.IntType(32), k))
        store = builder.store(vec, vptr, align=32)
        store.set_metadata("nontemporal", builder.module.add_metadata([ir.Constant(ir.IntType(32), 1)]))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _sfence(typingctx):
    """x86's store fence: the streaming stores before it are visible before any store after it."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        fence = builder.module.declare_intrinsic("llvm.x86.sse.sfence", fnty=ir.FunctionType(ir.VoidType(), []))
        builder.call(fence, [])
        return context.get_dummy_value()

    return sig, codegen


if STREAMING:
    @njit(cache=True, nogil=True)
    def stream_fill(flat, a, b, value):
        """flat[a:b] = value (a contiguous float32 array), streaming over its aligned middle."""
        v = np.float32(value)
        addr = flat.ctypes.data
        i = a
        while i < b and ((addr + 4 * i) & 31) != 0:
            flat[i] = v
            i += 1
        while i + 8 <= b:
            _store8_streaming(flat, i, v)
            i += 8
        while i < b:
            flat[i] = v
            i += 1
        _sfence()
else:
    @njit(cache=True, nogil=True)
    def stream_fill(flat, a, b, value):
        """flat[a:b] = value (a contiguous float32 array)."""
        v = np.float32(value)
        for i in range(np.uint64(a), np.uint64(b)):
            flat[i] = v
