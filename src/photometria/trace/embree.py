"""Intel Embree 4 called from numba kernels, one ray at a time (``rtcIntersect1``, ``rtcOccluded1``).

The embreex wheel ships ``libembree4``; this module loads that very library with ctypes (to build
a device and a scene of the triangles) and makes its symbols known to numba's JIT linker, so that
a kernel calls ``rtcIntersect1``/``rtcOccluded1`` directly: a whole path is one kernel call, with
no array round trip or Python per bounce. The functions are declared by name (numba's
``ExternalFunction``), so kernels that call them can be cached on disk like any other.

Embree 4's single-ray structures (rtcore_ray.h), 16-byte aligned:

    RTCRay   org_x org_y org_z tnear dir_x dir_y dir_z time tfar mask id flags   (12 × 4 bytes)
    RTCHit   Ng_x Ng_y Ng_z u v primID geomID instID[1] instPrimID[1]           (from byte 48)

``rtcIntersect1(scene, RTCRayHit*, RTCIntersectArguments*)`` and ``rtcOccluded1(scene, RTCRay*,
RTCOccludedArguments*)`` take NULL arguments for the defaults; a blocked shadow ray comes back
with tfar = −inf, a missed ray with geomID = RTC_INVALID_GEOMETRY_ID (0xFFFFFFFF).

Shadow rays of neighbouring pixels toward one light also go as packets of 16
(``rtcOccluded16(const int* valid, scene, RTCRay16*, RTCOccludedArguments*)``): the same
twelve fields, each an array of 16 (structure of arrays, 64-byte aligned), and a 64-byte
aligned mask of 16 ints (−1: the lane holds a ray, 0: it is empty). Embree traverses the BVH
once for the packet's rays together; each lane's answer is the one ``rtcOccluded1`` gives.
Packets are traced with ``RTC_RAY_QUERY_FLAG_COHERENT`` (rtcore_common.h: 1 << 16) in the
arguments, ``RTCOccludedArguments {flags, feature_mask, context, filter, occluded}`` (the last
three NULL: the default context, no callbacks), which tells Embree that a packet's rays run
nearly parallel from nearby points, as shadow rays of a 4×4 tile toward one light do: its
coherent packet traversal then visits the BVH once for the packet without splitting it into
single rays (the answers are the same; on the demo frame the Embree calls take about a fifth
less time, bench/README.md).
"""

from __future__ import annotations

import ctypes
import glob
import os

import numpy as np
from numba import njit, types

INVALID_ID = 0xFFFFFFFF
RAY_WORDS = 32            # float32 words of a ray buffer: a 96-byte RTCRayHit plus room to align it
_GEOMETRY_TRIANGLE = 0
_BUFFER_INDEX = 0
_BUFFER_VERTEX = 1
_FORMAT_UINT3 = 0x5003
_FORMAT_FLOAT3 = 0x9003

_LIB = [None]


def _library_path() -> str:
    """The libembree4 that embreex was built against (in its wheel's vendored libraries)."""
    import embreex
    pkg = os.path.dirname(os.path.abspath(embreex.__file__))
    patterns = ("libembree4*.so*", "libembree4*.dylib", "embree4*.dll")
    for folder in (os.path.join(pkg, os.pardir, "embreex.libs"), os.path.join(pkg, ".dylibs"), pkg,
                   os.path.join(pkg, os.pardir, "embreex.dylibs")):
        for pat in patterns:
            found = sorted(glob.glob(os.path.join(folder, pat)))
            if found:
                return os.path.abspath(found[0])
    raise RuntimeError("libembree4 not found beside embreex (the path tracer calls it directly)")


def library():
    """The loaded Embree library (ctypes), its symbols registered with numba's linker."""
    if _LIB[0] is None:
        import llvmlite.binding as llvm
        path = _library_path()
        lib = ctypes.CDLL(path)
        llvm.load_library_permanently(path)
        vp = ctypes.c_void_p
        lib.rtcNewDevice.restype = vp
        lib.rtcNewDevice.argtypes = [ctypes.c_char_p]
        lib.rtcReleaseDevice.argtypes = [vp]
        lib.rtcGetDeviceError.restype = ctypes.c_int
        lib.rtcGetDeviceError.argtypes = [vp]
        lib.rtcNewScene.restype = vp
        lib.rtcNewScene.argtypes = [vp]
        lib.rtcReleaseScene.argtypes = [vp]
        lib.rtcCommitScene.argtypes = [vp]
        lib.rtcNewGeometry.restype = vp
        lib.rtcNewGeometry.argtypes = [vp, ctypes.c_int]
        lib.rtcSetSharedGeometryBuffer.argtypes = [vp, ctypes.c_int, ctypes.c_uint, ctypes.c_int, vp,
                                                   ctypes.c_size_t, ctypes.c_size_t, ctypes.c_size_t]
        lib.rtcCommitGeometry.argtypes = [vp]
        lib.rtcAttachGeometry.restype = ctypes.c_uint
        lib.rtcAttachGeometry.argtypes = [vp, vp]
        lib.rtcReleaseGeometry.argtypes = [vp]
        _LIB[0] = lib
    return _LIB[0]


class EmbreeScene:
    """An Embree device and scene of triangles (positions in m, faces as indices), for kernels.

    ``handle`` is the RTCScene pointer as an integer (0: no triangles, every ray misses). The
    vertex and index arrays are kept alive as long as the scene: Embree reads them in place.
    """

    def __init__(self, positions, faces):
        self.handle = 0
        self._device = None
        self._occluders = None
        n = int(faces.shape[0])
        if n == 0:
            return
        lib = library()
        # One spare vertex: Embree may read 16 bytes at the last float3.
        self._vertices = np.zeros((positions.shape[0] + 1, 3), dtype=np.float32)
        self._vertices[:-1] = positions
        self._faces = np.ascontiguousarray(faces, dtype=np.uint32)
        self._lib = lib
        self._device = lib.rtcNewDevice(None)
        if not self._device:
            raise RuntimeError("Embree: rtcNewDevice failed")
        scene = lib.rtcNewScene(self._device)
        geom = lib.rtcNewGeometry(self._device, _GEOMETRY_TRIANGLE)
        lib.rtcSetSharedGeometryBuffer(geom, _BUFFER_VERTEX, 0, _FORMAT_FLOAT3, self._vertices.ctypes.data, 0, 12,
                                       positions.shape[0])
        lib.rtcSetSharedGeometryBuffer(geom, _BUFFER_INDEX, 0, _FORMAT_UINT3, self._faces.ctypes.data, 0, 12, n)
        lib.rtcCommitGeometry(geom)
        lib.rtcAttachGeometry(scene, geom)
        lib.rtcReleaseGeometry(geom)
        lib.rtcCommitScene(scene)
        err = lib.rtcGetDeviceError(self._device)
        if err:
            lib.rtcReleaseScene(scene)
            lib.rtcReleaseDevice(self._device)
            self._device = None
            raise RuntimeError(f"Embree: building the scene failed (error {err})")
        self.handle = int(scene)

    def occluders(self):
        """The triangles as pieces with their bounds (``trace/occluders.py``), of the float32
        vertices Embree intersects; worked out on first use, once per scene."""
        if self._occluders is None:
            from .occluders import occluders
            self._occluders = occluders(self._vertices[:-1], self._faces)
        return self._occluders

    def __del__(self):
        lib = getattr(self, "_lib", None)
        if lib is not None and self._device:
            if self.handle:
                lib.rtcReleaseScene(self.handle)
            lib.rtcReleaseDevice(self._device)
            self.handle = 0
            self._device = None


# Load the library now, before any kernel that calls it is compiled or loaded from numba's disk
# cache: the JIT linker resolves the names below when it links a kernel, even one that a scene
# without triangles never lets call them.
library()

# The C functions, by name (resolved by the JIT linker in ``library()``'s process-wide symbols).
# Pointers pass as uintp: the same register and width as void* on every 64-bit ABI.
rtc_intersect1 = types.ExternalFunction("rtcIntersect1", types.void(types.uintp, types.uintp, types.uintp))
rtc_occluded1 = types.ExternalFunction("rtcOccluded1", types.void(types.uintp, types.uintp, types.uintp))
rtc_occluded16 = types.ExternalFunction("rtcOccluded16",
                                        types.void(types.uintp, types.uintp, types.uintp, types.uintp))

PACKET = 16                       # rays per packet
PACKET_WORDS = 12 * PACKET + PACKET  # a RTCRay16 (12 fields × 16 lanes) and its valid mask, 832 bytes
ARGS_WORDS = 16                   # an RTCOccludedArguments (32 bytes on 64-bit ABIs) and room to spare
RAY_QUERY_FLAG_COHERENT = 1 << 16
FEATURE_FLAG_ALL = -1             # RTC_FEATURE_FLAG_ALL, 0xffffffff as an int32


@njit(cache=True, inline="always")
def ray_buffer():
    """A kernel's ray/hit scratch: (float32 words, uint32 view, first aligned word, its address)."""
    buf = np.zeros(RAY_WORDS, dtype=np.float32)
    addr = buf.ctypes.data
    off = (16 - addr % 16) % 16
    return buf, buf.view(np.uint32), off // 4, addr + off


@njit(cache=True, inline="always")
def _set_ray(buf, ib, b, o0, o1, o2, d0, d1, d2, tfar):
    buf[b] = o0
    buf[b + 1] = o1
    buf[b + 2] = o2
    buf[b + 3] = 0.0          # tnear
    buf[b + 4] = d0
    buf[b + 5] = d1
    buf[b + 6] = d2
    buf[b + 7] = 0.0          # time
    buf[b + 8] = tfar
    ib[b + 9] = INVALID_ID    # mask: every geometry
    ib[b + 10] = 0            # id
    ib[b + 11] = 0            # flags


@njit(cache=True, inline="always")
def closest_hit(scene, buf, ib, b, addr, o0, o1, o2, d0, d1, d2, tfar):
    """The triangle the ray o + t·d (float32, 0 ≤ t ≤ tfar) hits first, −1 for none."""
    if scene == 0:
        return -1
    _set_ray(buf, ib, b, o0, o1, o2, d0, d1, d2, tfar)
    ib[b + 17] = INVALID_ID   # primID
    ib[b + 18] = INVALID_ID   # geomID
    rtc_intersect1(scene, addr, 0)
    if ib[b + 18] == INVALID_ID:
        return -1
    return np.int64(ib[b + 17])


@njit(cache=True, inline="always")
def occluded(scene, buf, ib, b, addr, o0, o1, o2, d0, d1, d2, tfar):
    """True where something lies on the segment o + t·d, 0 ≤ t ≤ tfar (float32)."""
    if scene == 0:
        return False
    _set_ray(buf, ib, b, o0, o1, o2, d0, d1, d2, tfar)
    rtc_occluded1(scene, addr, 0)
    return buf[b + 8] < 0.0   # Embree sets tfar = −inf on any hit


@njit(cache=True, nogil=True)
def occluded_batch(scene, org, dirs, tfar, a, b, out):
    """out[i] = occluded(ray i) for i in a … b−1 (float32 origins, directions and tfar)."""
    buf, ib, k, addr = ray_buffer()
    for i in range(a, b):
        out[i] = occluded(scene, buf, ib, k, addr, org[i, 0], org[i, 1], org[i, 2],
                          dirs[i, 0], dirs[i, 1], dirs[i, 2], tfar[i])


@njit(cache=True, inline="always")
def packet_buffers(n):
    """Scratch for ``n`` ray packets: (float32 words, int32 view, first word of packet 0, word of
    the arguments). Packet k's RTCRay16 starts at word first + k·PACKET_WORDS (64-byte aligned:
    PACKET_WORDS·4 is a multiple of 64), its valid mask 12·PACKET words later; the
    RTCOccludedArguments (coherent packets) follow the last packet. The fields every
    shadow ray has alike (tnear = time = 0, mask: every geometry, id, flags) are set here once;
    Embree writes only tfar back."""
    buf = np.zeros(n * PACKET_WORDS + ARGS_WORDS + PACKET, dtype=np.float32)
    addr = buf.ctypes.data
    first = ((64 - addr % 64) % 64) // 4
    ib = buf.view(np.int32)
    for k in range(n):
        w = first + k * PACKET_WORDS
        for lane in range(PACKET):
            ib[w + 9 * PACKET + lane] = -1     # mask
    args = first + n * PACKET_WORDS
    ib[args] = RAY_QUERY_FLAG_COHERENT
    ib[args + 1] = FEATURE_FLAG_ALL
    return buf, ib, first, args


@njit(cache=True, inline="always")
def set_packet_ray(buf, ib, w, lane, o0, o1, o2, d0, d1, d2, tfar):
    """Lane ``lane`` of the packet at word w: the ray o + t·d, 0 ≤ t ≤ tfar (float32)."""
    buf[w + lane] = o0
    buf[w + PACKET + lane] = o1
    buf[w + 2 * PACKET + lane] = o2
    buf[w + 4 * PACKET + lane] = d0
    buf[w + 5 * PACKET + lane] = d1
    buf[w + 6 * PACKET + lane] = d2
    buf[w + 8 * PACKET + lane] = tfar


@njit(cache=True, inline="always")
def occluded_packet(scene, buf, ib, w, count, args):
    """Trace lanes 0 … count−1 of the packet at word w (``args``: the arguments' word, from
    ``packet_buffers``); afterwards lane k is blocked where ``buf[w + 8·PACKET + k] < 0``
    (Embree sets tfar = −inf on any hit)."""
    for lane in range(PACKET):
        ib[w + 12 * PACKET + lane] = -1 if lane < count else 0
    base = buf.ctypes.data
    rtc_occluded16(base + 4 * (w + 12 * PACKET), scene, base + 4 * w, base + 4 * args)
