"""`osmesa`: Mesa's off-screen library (libOSMesa) through PyOpenGL's OSMesa platform.

For machines with Mesa but no usable EGL.  PyOpenGL fixes its platform at first import, so
raytracer/gl/platform.py sets PYOPENGL_PLATFORM=osmesa before OpenGL is imported.  OSMesa wants a
colour buffer to make a context current; a 1x1 one suffices, since rendering goes into FBOs.
Mesa 25.1 removed OSMesa (its release notes point to EGL's surfaceless and device platforms).
"""

from __future__ import annotations

import ctypes

from ..errors import GLEnvironmentError
from .base import Context
from .egl import describe
from .hints import install_hint


class OSMesaContext(Context):
    """A current OSMesa core context with a 1x1 colour buffer (rendering goes into FBOs)."""

    backend = "osmesa"

    def __init__(self, major: int = 3, minor: int = 3) -> None:
        super().__init__()
        self.context = None
        try:
            from OpenGL import GL, arrays, osmesa
        except Exception as e:  # libOSMesa missing: PyOpenGL raises ImportError or AttributeError
            raise GLEnvironmentError(
                f"osmesa: cannot load libOSMesa ({describe(e)}); {install_hint('osmesa')}"
            ) from None
        self._osmesa = osmesa
        try:
            attribs = (ctypes.c_int * 11)(
                osmesa.OSMESA_FORMAT,
                osmesa.OSMESA_RGBA,
                osmesa.OSMESA_DEPTH_BITS,
                0,
                osmesa.OSMESA_PROFILE,
                osmesa.OSMESA_CORE_PROFILE,
                osmesa.OSMESA_CONTEXT_MAJOR_VERSION,
                major,
                osmesa.OSMESA_CONTEXT_MINOR_VERSION,
                minor,
                0,
            )
            self.context = osmesa.OSMesaCreateContextAttribs(attribs, None)
            if not self.context:
                raise GLEnvironmentError(f"osmesa: no OpenGL {major}.{minor} core context; {install_hint('osmesa')}")
            self._buffer = arrays.GLubyteArray.zeros((1, 1, 4))  # kept alive while the context is current
            self._unsigned_byte = GL.GL_UNSIGNED_BYTE
            self.make_current()
        except GLEnvironmentError:
            self.close()
            raise
        except Exception as e:
            self.close()
            raise GLEnvironmentError(f"osmesa: {describe(e)}; {install_hint('osmesa')}") from None
        self.device = "libOSMesa"

    def make_current(self) -> None:
        """Make the context current on its 1x1 buffer."""
        if not self._osmesa.OSMesaMakeCurrent(self.context, self._buffer, self._unsigned_byte, 1, 1):
            raise GLEnvironmentError(f"osmesa: OSMesaMakeCurrent failed; {install_hint('osmesa')}")

    def close(self) -> None:
        """Destroy the context; never raises."""
        try:
            if self.context:
                self._osmesa.OSMesaDestroyContext(self.context)
        except Exception:
            pass
        self.context = None


def open_context(gpu: int | None = None) -> OSMesaContext:
    """A current OSMesa context (`gpu` is for egl-device only)."""
    return OSMesaContext()
