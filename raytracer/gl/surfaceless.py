"""`surfaceless`: EGL on Mesa's own surfaceless platform (EGL_MESA_platform_surfaceless).

Mesa picks the driver itself: a GPU's when it has one for /dev/dri, else llvmpipe.  Other EGL
vendors (NVIDIA's) do not know this platform; `eglGetDisplay(EGL_DEFAULT_DISPLAY)` is the fallback.
"""

from __future__ import annotations

from .egl import EglContext

EGL_PLATFORM_SURFACELESS_MESA = 0x31DD


class SurfacelessContext(EglContext):
    """A context on Mesa's surfaceless EGL platform (today's path)."""

    backend = "surfaceless"

    def make_display(self):
        """The surfaceless display, or EGL's default display where the platform is unknown."""
        EGL = self._egl
        self.device = "EGL_PLATFORM_SURFACELESS_MESA"
        try:
            display = EGL.eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL.EGL_DEFAULT_DISPLAY, None)
        except Exception:
            display = None
        if not display:
            self.device = "EGL_DEFAULT_DISPLAY"
            display = EGL.eglGetDisplay(EGL.EGL_DEFAULT_DISPLAY)
        return display


def open_context(gpu: int | None = None) -> SurfacelessContext:
    """A current surfaceless context (`gpu` is for egl-device only)."""
    return SurfacelessContext()
