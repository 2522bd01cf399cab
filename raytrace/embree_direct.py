"""Embree 4 called directly: a scene from numpy buffers in one copy, first hits in a compiled loop.

``embreex`` (what :class:`~raytrace.embree.EmbreeCaster` uses) copies vertex and index buffers
into Embree element by element through Python indexing and writes every per-ray output through
Python objects: for a depth frame of 4 000 triangles and 16 384 rays that costs several times
the cast itself. This module loads the very ``libembree4`` that embreex ships (ctypes), fills
Embree's buffers with one ``memmove`` each, sets the same scene flag (robust) and the same
ray fields (``tnear`` 0, ``mask`` all ones, ``time`` 0, ``flags`` 0) and calls the same
``rtcIntersect1`` from a numba-compiled loop through the function's C address. The BVH is
built from the same buffers with the same settings, so distances and triangle ids are embreex's
bit for bit (tested on depth frames and random rays).

One Embree device per process, created on first use and kept: every scene a worker builds,
task after task, reuses it (creating one costs about 0.2 ms and starts Embree's thread pool).
"""

from __future__ import annotations

import ctypes
import glob
import os

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .mesh import TriangleMesh

# Values of Embree 4's enums (rtcore_common.h, rtcore_buffer.h, rtcore_geometry.h, rtcore_scene.h).
_RTC_SCENE_FLAG_ROBUST = 1 << 2
_RTC_GEOMETRY_TYPE_TRIANGLE = 0
_RTC_BUFFER_TYPE_INDEX = 0
_RTC_BUFFER_TYPE_VERTEX = 1
_RTC_FORMAT_UINT3 = 0x5003
_RTC_FORMAT_FLOAT3 = 0x9003
_INVALID_ID = 0xFFFFFFFF

#: "No upper bound" for a ray's tfar, as :mod:`raytrace.embree` passes it (a finite float32).
TFAR_MAX = np.float32(1e37)

#: One ``RTCRayHit`` in 32-bit words: ray (12 words: org, tnear, dir, time, tfar, mask, id,
#: flags), hit (Ng, u, v, primID, geomID, instID[1], instPrimID[1]) padded to 16-byte alignment.
_RAYHIT_WORDS = 24
_TFAR, _MASK, _ID, _FLAGS = 8, 9, 10, 11
_PRIM, _GEOM, _INST, _INST_PRIM = 17, 18, 19, 20

_lib = None
_device = None
_device_pid = None


def _library():
    """The ctypes handle of embreex's libembree4 (``None`` if it cannot be found)."""
    global _lib
    if _lib is None:
        try:
            import embreex
        except ImportError:
            return None
        here = os.path.dirname(embreex.__file__)
        found = [
            path
            for folder in (
                os.path.join(here, "..", "embreex.libs"),
                here,
                os.path.join(here, ".dylibs"),
            )
            for pattern in ("libembree4*.so*", "libembree4*.dylib", "embree4*.dll")
            for path in sorted(glob.glob(os.path.join(folder, pattern)))
        ]
        if not found:
            return None
        lib = ctypes.CDLL(found[0])
        P, S, U, N = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int
        for name, res, args in (
            ("rtcNewDevice", P, [ctypes.c_char_p]),
            ("rtcNewScene", P, [P]),
            ("rtcSetSceneFlags", None, [P, N]),
            ("rtcNewGeometry", P, [P, N]),
            ("rtcSetNewGeometryBuffer", P, [P, N, U, N, S, S]),
            ("rtcCommitGeometry", None, [P]),
            ("rtcAttachGeometry", U, [P, P]),
            ("rtcReleaseGeometry", None, [P]),
            ("rtcCommitScene", None, [P]),
            ("rtcReleaseScene", None, [P]),
        ):
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        _lib = lib
    return _lib


def available() -> bool:
    """Whether Embree can be called directly here (embreex's libembree4 found and loaded)."""
    try:
        return _library() is not None
    except OSError:
        return False


def _shared_device():
    """This process's Embree device (a forked child makes its own: Embree's thread pool does
    not survive a fork)."""
    global _device, _device_pid
    if _device is None or _device_pid != os.getpid():
        _device = _library().rtcNewDevice(None)
        if not _device:
            raise RuntimeError("rtcNewDevice failed")
        _device_pid = os.getpid()
    return _device


@intrinsic
def _call3(typingctx, fn, a, b):
    """Call the C function at address ``fn`` as ``void f(void *a, void *b, void *NULL)``."""
    sig = types.void(types.uintp, types.uintp, types.uintp)

    def codegen(context, builder, signature, args):
        ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr, ptr])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], ptr), builder.inttoptr(args[2], ptr),
                         ir.Constant(ptr, None)])  # fmt: skip
        return context.get_dummy_value()

    return sig, codegen


@numba.njit(cache=True, nogil=True)
def _intersect_loop(fn, scene, origins, directions, tfar, out_t, out_tri):  # pragma: no cover
    store = np.zeros(_RAYHIT_WORDS + 4, dtype=np.float32)
    start = ((16 - store.ctypes.data % 16) % 16) // 4
    rh = store[start : start + _RAYHIT_WORDS]
    words = rh.view(np.uint32)
    step = 0 if directions.shape[0] == 1 else 1
    for i in range(origins.shape[0]):
        j = i * step
        rh[0], rh[1], rh[2], rh[3] = origins[i, 0], origins[i, 1], origins[i, 2], 0.0
        rh[4], rh[5], rh[6], rh[7] = directions[j, 0], directions[j, 1], directions[j, 2], 0.0
        rh[_TFAR] = tfar[i]
        words[_MASK], words[_ID], words[_FLAGS] = _INVALID_ID, 0, 0
        words[_PRIM], words[_GEOM] = _INVALID_ID, _INVALID_ID
        words[_INST], words[_INST_PRIM] = _INVALID_ID, _INVALID_ID
        _call3(fn, scene, rh.ctypes.data)
        out_t[i] = rh[_TFAR]
        prim = words[_PRIM]
        out_tri[i] = -1 if prim == _INVALID_ID else np.int32(prim)


class DirectEmbreeScene:
    """One committed Embree scene of triangles given in Embree's local float32 frame.

    Parameters
    ----------
    vertices32 : (nv, 3) float32, metres in the caller's local frame
    faces : (nt, 3) int, vertex indices
    """

    def __init__(self, vertices32: np.ndarray, faces: np.ndarray):
        lib = _library()
        self._lib = lib
        dev = _shared_device()
        self._scene = lib.rtcNewScene(dev)
        lib.rtcSetSceneFlags(self._scene, _RTC_SCENE_FLAG_ROBUST)
        self.n_triangles = len(faces)
        if self.n_triangles:
            geom = lib.rtcNewGeometry(dev, _RTC_GEOMETRY_TYPE_TRIANGLE)
            v4 = np.zeros((len(vertices32), 4), dtype=np.float32)
            v4[:, :3] = vertices32
            f = np.ascontiguousarray(faces, dtype=np.uint32)
            for kind, fmt, stride, arr in (
                (_RTC_BUFFER_TYPE_VERTEX, _RTC_FORMAT_FLOAT3, 16, v4),
                (_RTC_BUFFER_TYPE_INDEX, _RTC_FORMAT_UINT3, 12, f),
            ):
                buf = lib.rtcSetNewGeometryBuffer(geom, kind, 0, fmt, stride, len(arr))
                ctypes.memmove(buf, arr.ctypes.data, arr.nbytes)
            lib.rtcCommitGeometry(geom)
            lib.rtcAttachGeometry(self._scene, geom)
            lib.rtcReleaseGeometry(geom)
        lib.rtcCommitScene(self._scene)
        self._fn = ctypes.cast(lib.rtcIntersect1, ctypes.c_void_p).value

    def intersect(self, origins32, directions32, tfar32):
        """First hits of rays in the local frame.

        Parameters
        ----------
        origins32 : (n, 3) float32, metres (local frame)
        directions32 : (n, 3) or (1, 3) float32, unit vectors
        tfar32 : (n,) float32, metres: farthest accepted hit

        Returns
        -------
        distance_m : (n,) float32
            Embree's ``tfar`` after the query (the input value where nothing was hit).
        triangle : (n,) int32
            Hit triangle, -1 for a miss.
        """
        o = np.ascontiguousarray(origins32, dtype=np.float32)
        d = np.ascontiguousarray(directions32, dtype=np.float32)
        t = np.ascontiguousarray(tfar32, dtype=np.float32)
        out_t = np.empty(len(o), dtype=np.float32)
        out_tri = np.empty(len(o), dtype=np.int32)
        if len(o):
            _intersect_loop(self._fn, self._scene, o, d, t, out_t, out_tri)
        return out_t, out_tri

    def __del__(self):
        scene, self._scene = getattr(self, "_scene", None), None
        if scene:
            self._lib.rtcReleaseScene(scene)


def mesh_local_frame(mesh: TriangleMesh):
    """The shift :class:`~raytrace.embree.EmbreeCaster` applies (the mesh's lower corner,
    float64) and the vertices in that frame as float32."""
    offset = mesh.vertices.min(axis=0).astype(np.float64) if len(mesh.vertices) else np.zeros(3)
    return offset, (mesh.vertices - offset).astype(np.float32)
