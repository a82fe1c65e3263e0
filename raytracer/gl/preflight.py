"""Can EGL (or OSMesa) give a display here?  Asked through ctypes, before PyOpenGL is imported.

`auto` needs the answer to choose PyOpenGL's platform, which is fixed at its first import: once
OpenGL runs on EGL, falling back to OSMesa in the same process is impossible.  So the probe
initialises an EGL display itself (each device, then Mesa's surfaceless platform) and lets it go.
"""

from __future__ import annotations

import ctypes
import ctypes.util

from .egl_device import EGL_PLATFORM_DEVICE_EXT, MAX_DEVICES
from .surfaceless import EGL_PLATFORM_SURFACELESS_MESA


def _load(name: str, soname: str) -> ctypes.CDLL:
    return ctypes.CDLL(ctypes.util.find_library(name) or soname)


def egl_problem() -> str | None:
    """None if some EGL display initialises, else why not (one short phrase)."""
    try:
        egl = _load("EGL", "libEGL.so.1")
    except OSError as e:
        return f"libEGL does not load ({e})"
    proc = egl.eglGetProcAddress
    proc.restype, proc.argtypes = ctypes.c_void_p, [ctypes.c_char_p]

    def fn(name: str, restype, *argtypes):
        address = proc(name.encode())
        return ctypes.CFUNCTYPE(restype, *argtypes)(address) if address else None

    get_display = fn("eglGetPlatformDisplayEXT", ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
    query_devices = fn("eglQueryDevicesEXT", ctypes.c_uint, ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_int))
    initialize = fn("eglInitialize", ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
    terminate = fn("eglTerminate", ctypes.c_uint, ctypes.c_void_p)
    if get_display is None or initialize is None or terminate is None:
        return "EGL has no eglGetPlatformDisplayEXT (no EGL vendor library answers)"
    candidates = []
    if query_devices is not None:
        devices, count = (ctypes.c_void_p * MAX_DEVICES)(), ctypes.c_int(0)
        if query_devices(MAX_DEVICES, devices, ctypes.byref(count)):
            candidates += [(EGL_PLATFORM_DEVICE_EXT, devices[i]) for i in range(count.value)]
    candidates.append((EGL_PLATFORM_SURFACELESS_MESA, None))
    for platform, native in candidates:
        display = get_display(platform, native, None)
        if display and initialize(display, None, None):
            terminate(display)
            return None
    return "no EGL device or surfaceless display initialises"


def osmesa_problem() -> str | None:
    """None if libOSMesa loads, else why not."""
    try:
        _load("OSMesa", "libOSMesa.so.8")
    except OSError as e:
        return f"libOSMesa does not load ({e})"
    return None
