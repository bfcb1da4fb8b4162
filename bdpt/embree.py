"""Embree's ray queries, called from the kernels themselves.

embreex builds and ships Embree (Wald et al. 2014) for Python; its ``run()`` is a loop of
``rtcIntersect1`` or ``rtcOccluded1`` over a batch of rays, called from Python. The
renderer makes the same calls to the same library from inside its nogil kernels
(:func:`intersect`, :func:`occluded`), so that a whole chunk of paths is traced, depth by
depth, in one kernel call (:func:`bdpt.wavefront.trace_chunk`): between depths no
thread takes the GIL, and none waits for another to give it back (on two threads, those
waits took about 5 % of an office render's thread time), and no query allocates.

:class:`TriangleScene` builds the Embree scene through the library's C API (ctypes), as
embreex does: one triangle geometry, the robust flag (no missed hits at shared edges),
Embree's default build quality. Its rays and answers are embreex's, bit for bit (a test
checks it against embreex's ``run()``).

A ray here is an ``RTCRayHit`` record, filled in a 16-byte aligned buffer
(:func:`ray_buffer`), with no ``tnear`` (0) and Embree's defaults for the rest (mask
all ones, no ray id or flags): the layout of Embree 4's ``rtcore_ray.h``.

References
----------
I. Wald, S. Woop, C. Benthin, G. S. Johnson and M. Ernst, "Embree: a kernel framework for
efficient CPU ray tracing", ACM Trans. Graph. 33(4), 2014.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import glob
import os
import weakref

import llvmlite.binding as llvm
import numpy as np
from numba.core import types

from ._jit import jit

__all__ = ["RAY_BUFFER_BYTES", "TriangleScene", "intersect", "library_path", "occluded",
           "ray_buffer"]

# Embree 4's enums (rtcore_buffer.h, rtcore_common.h, rtcore_geometry.h, rtcore_scene.h)
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX = 0
_BUFFER_TYPE_VERTEX = 1
_FORMAT_UINT3 = 0x5003
_FORMAT_FLOAT3 = 0x9003
_SCENE_FLAG_ROBUST = 1 << 2

# RTCRayHit as 32-bit words: the ray (origin, tnear, direction, time, tfar, mask, id,
# flags), then the hit (geometric normal, u, v, primID, geomID, instID[levels], and
# instPrimID[levels] in builds with instance arrays); an occlusion query reads the ray
# part alone and sets tfar to -inf when something blocks it
_TFAR, _MASK, _U, _V, _PRIM, _GEOM, _INST = 8, 9, 15, 16, 17, 18, 19
# room for the hit's instance ids of up to 6 instance levels whatever the build: Embree
# writes them on every hit, and a buffer sized for fewer would be written past
_RAY_HIT_WORDS = 32
#: Bytes of a :func:`ray_buffer`.
RAY_BUFFER_BYTES = 4 * _RAY_HIT_WORDS
_INVALID_ID = -1  # RTC_INVALID_GEOMETRY_ID, 0xFFFFFFFF, as an int32


def library_path() -> str:
    """The Embree 4 shared library embreex was built with (the one its wheel ships, or
    else the system's)."""
    import embreex

    root = os.path.dirname(os.path.abspath(embreex.__file__))
    # wheels keep it next to the package: embreex.libs (Linux, Windows), .dylibs (macOS)
    places = (os.path.join(root, os.pardir, "embreex.libs"), os.path.join(root, ".dylibs"),
              root)
    for place in places:
        for pattern in ("libembree4*.so*", "libembree4*.dylib", "embree4*.dll"):
            found = sorted(glob.glob(os.path.join(place, pattern)))
            if found:
                return os.path.abspath(found[0])
    found = ctypes.util.find_library("embree4")
    if found is None:
        raise ImportError(f"no Embree 4 library found next to embreex ({root}) or on the "
                          f"system; reinstall embreex")
    return found


def _load():
    path = library_path()
    lib = ctypes.CDLL(path)
    p, u32, i32, size = ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_size_t
    for name, restype, argtypes in (
        ("rtcNewDevice", p, [ctypes.c_char_p]),
        ("rtcReleaseDevice", None, [p]),
        ("rtcGetDeviceError", i32, [p]),
        ("rtcGetDeviceLastErrorMessage", ctypes.c_char_p, [p]),
        ("rtcNewScene", p, [p]),
        ("rtcSetSceneFlags", None, [p, i32]),
        ("rtcCommitScene", None, [p]),
        ("rtcReleaseScene", None, [p]),
        ("rtcNewGeometry", p, [p, i32]),
        ("rtcSetNewGeometryBuffer", p, [p, i32, u32, i32, size, size]),
        ("rtcCommitGeometry", None, [p]),
        ("rtcAttachGeometry", u32, [p, p]),
        ("rtcReleaseGeometry", None, [p]),
    ):
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
    # the kernels call rtcIntersect1 and rtcOccluded1 by name: the library's symbols must
    # be known to Numba's linker before any kernel calling them is compiled or loaded from
    # Numba's cache
    llvm.load_library_permanently(path)
    return lib


_LIB = _load()

# (scene, RTCRayHit*, RTCIntersectArguments* or 0): the pointers are passed as integers,
# which every supported ABI passes as it passes pointers
_rtc_intersect1 = types.ExternalFunction(
    "rtcIntersect1", types.void(types.intp, types.intp, types.intp))
_rtc_occluded1 = types.ExternalFunction(
    "rtcOccluded1", types.void(types.intp, types.intp, types.intp))


def _check(device, what: str) -> None:
    code = _LIB.rtcGetDeviceError(device)
    if code:
        message = _LIB.rtcGetDeviceLastErrorMessage(device) or b""
        raise RuntimeError(f"Embree failed to {what}: error {code}, "
                           f"{message.decode(errors='replace')}")


def _release(scene, device):
    _LIB.rtcReleaseScene(scene)
    _LIB.rtcReleaseDevice(device)


class TriangleScene:
    """An Embree scene of one triangle mesh, committed and ready for queries.

    Parameters
    ----------
    vertices : array_like
        (V, 3) vertex positions (stored as float32, as Embree takes them).
    faces : array_like
        (F, 3) vertex indices, F >= 1.

    Attributes
    ----------
    handle : int
        The ``RTCScene``, for the kernels' queries; valid while this object lives.
    """

    def __init__(self, vertices, faces) -> None:
        v = np.ascontiguousarray(vertices, np.float32)
        f = np.ascontiguousarray(faces, np.uint32)
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or not f.size:
            raise ValueError(f"vertices must be (V, 3) and faces (F, 3) with F >= 1; got "
                             f"{v.shape} and {f.shape}")
        if int(f.max()) >= v.shape[0]:
            raise ValueError(f"faces index vertex {int(f.max())} of {v.shape[0]}")
        device = _LIB.rtcNewDevice(None)
        if not device:
            raise RuntimeError("Embree failed to create a device")
        scene = _LIB.rtcNewScene(device)
        self._finalize = weakref.finalize(self, _release, scene, device)
        _check(device, "create a scene")
        _LIB.rtcSetSceneFlags(scene, _SCENE_FLAG_ROBUST)
        geom = _LIB.rtcNewGeometry(device, _GEOMETRY_TYPE_TRIANGLE)
        _check(device, "create a triangle geometry")
        # buffers Embree allocates itself, with the padding its vector loads read
        for kind, fmt, a in ((_BUFFER_TYPE_VERTEX, _FORMAT_FLOAT3, v),
                             (_BUFFER_TYPE_INDEX, _FORMAT_UINT3, f)):
            dst = _LIB.rtcSetNewGeometryBuffer(geom, kind, 0, fmt, 12, a.shape[0])
            _check(device, f"allocate a buffer of {a.shape[0]} items")
            ctypes.memmove(dst, a.ctypes.data, a.nbytes)
        _LIB.rtcCommitGeometry(geom)
        _LIB.rtcAttachGeometry(scene, geom)
        _LIB.rtcReleaseGeometry(geom)  # the scene holds it
        _LIB.rtcCommitScene(scene)
        _check(device, f"build the scene of {f.shape[0]} triangles")
        self.handle = int(scene)
        self.n_triangles = int(f.shape[0])


def ray_buffer() -> np.ndarray:
    """A float32 buffer for one ``RTCRayHit``, 16-byte aligned as Embree requires (one per
    thread: the queries write it)."""
    raw = np.zeros(_RAY_HIT_WORDS + 4, np.float32)
    skip = (-raw.ctypes.data % 16) // 4
    return raw[skip:skip + _RAY_HIT_WORDS]


@jit(python=False)
def _fill_ray(rh, w, o32, d32, tfar32, i):
    rh[0] = o32[i, 0]
    rh[1] = o32[i, 1]
    rh[2] = o32[i, 2]
    rh[3] = 0.0  # tnear
    rh[4] = d32[i, 0]
    rh[5] = d32[i, 1]
    rh[6] = d32[i, 2]
    rh[7] = 0.0  # time
    rh[_TFAR] = tfar32[i]
    w[_MASK] = -1
    w[_MASK + 1] = 0  # id
    w[_MASK + 2] = 0  # flags


@jit
def intersect(scene, o32, d32, tfar32, prim, bu, bv, n, rh):
    """Closest triangle hits of rays ``0 .. n - 1``, as embreex's ``run(..., output=1)``
    gives them: ``tfar32`` (read as the rays' length, written with the hit distance in
    place), ``prim`` (-1 for a miss) and the barycentrics ``bu``, ``bv``. ``scene`` is a
    ``handle`` of a :class:`TriangleScene` (0: no triangles, every ray misses); ``rh`` a
    :func:`ray_buffer`."""
    if scene == 0:
        for i in range(n):
            prim[i] = -1
            bu[i] = 0.0
            bv[i] = 0.0
        return
    w = rh.view(np.int32)
    address = rh.ctypes.data
    for i in range(n):
        _fill_ray(rh, w, o32, d32, tfar32, i)
        rh[_U] = 0.0  # a miss leaves the hit as it was: 0, as embreex gives it
        rh[_V] = 0.0
        w[_PRIM] = _INVALID_ID
        w[_GEOM] = _INVALID_ID
        w[_INST] = _INVALID_ID
        _rtc_intersect1(scene, address, 0)
        tfar32[i] = rh[_TFAR]
        prim[i] = w[_PRIM]
        bu[i] = rh[_U]
        bv[i] = rh[_V]


@jit
def occluded(scene, o32, d32, tfar32, blocked, n, rh):
    """Occlusion of rays ``0 .. n - 1`` before ``tfar32``, as embreex's ``run(...,
    query="OCCLUDED")`` gives it: ``blocked`` 0 where a triangle blocks the ray, -1
    where none does (``scene`` 0: none)."""
    if scene == 0:
        blocked[:n] = -1
        return
    w = rh.view(np.int32)
    address = rh.ctypes.data
    for i in range(n):
        _fill_ray(rh, w, o32, d32, tfar32, i)
        _rtc_occluded1(scene, address, 0)
        blocked[i] = 0 if rh[_TFAR] == -np.inf else -1
