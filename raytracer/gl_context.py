"""A headless OpenGL 3.3+ core context through EGL on Mesa's surfaceless platform.

Whatever goes wrong while the context is made (no libEGL, no EGL vendor, no config, an
EGLError from PyOpenGL's error checking) becomes one GLEnvironmentError line: exit code 1.
"""

from __future__ import annotations

import ctypes

from . import platform  # noqa: F401  (PYOPENGL_PLATFORM before OpenGL)
from .errors import GLEnvironmentError

EGL_PLATFORM_SURFACELESS_MESA = 0x31DD
INSTALL_HINT = "install Mesa's EGL and OpenGL drivers (Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)"


def _describe(e: BaseException) -> str:
    """One short line for an exception from PyOpenGL: EGLError/GLError name the call and the error."""
    err, op = getattr(e, "err", None), getattr(e, "baseOperation", None)
    if err is not None:
        name = getattr(op, "__name__", None) or "an EGL call"
        return f"{name} failed with {err!r}"
    return f"{type(e).__name__}: {e}".splitlines()[0]


def load_gl() -> None:
    """Import PyOpenGL's GL and EGL modules; a missing or broken libEGL/libGL is a GLEnvironmentError.

    Without a loadable libEGL, PyOpenGL fails inside `import OpenGL.GL` with an AttributeError
    or ImportError; everything that draws imports OpenGL.GL, so callers run this first.
    """
    try:
        from OpenGL import EGL, GL  # noqa: F401
    except Exception as e:
        raise GLEnvironmentError(f"cannot load the EGL or OpenGL library ({_describe(e)}); {INSTALL_HINT}") from None


class HeadlessContext:
    """Owns an EGL display and context with no surface; rendering goes into framebuffer objects."""

    def __init__(self, major: int = 3, minor: int = 3) -> None:
        self.display = self.context = None
        load_gl()
        from OpenGL import EGL

        self._egl = EGL
        try:
            self._create(major, minor)
        except GLEnvironmentError:
            self.close()
            raise
        except Exception as e:  # PyOpenGL raises EGLError when no EGL vendor/driver answers
            self.close()
            problem = _describe(e)
            raise GLEnvironmentError(f"no EGL driver gave a display and context ({problem}); {INSTALL_HINT}") from None

    def _create(self, major: int, minor: int) -> None:
        EGL = self._egl
        self.display = self._display()
        major_v, minor_v = EGL.EGLint(), EGL.EGLint()
        if not EGL.eglInitialize(self.display, ctypes.pointer(major_v), ctypes.pointer(minor_v)):
            raise GLEnvironmentError(f"eglInitialize failed; {INSTALL_HINT}")
        config = self._config()
        if not EGL.eglBindAPI(EGL.EGL_OPENGL_API):
            raise GLEnvironmentError(f"EGL has no desktop OpenGL; {INSTALL_HINT}")
        attribs = (EGL.EGLint * 7)(
            EGL.EGL_CONTEXT_MAJOR_VERSION, major,
            EGL.EGL_CONTEXT_MINOR_VERSION, minor,
            EGL.EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL.EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
            EGL.EGL_NONE,
        )  # fmt: skip
        self.context = EGL.eglCreateContext(self.display, config, EGL.EGL_NO_CONTEXT, attribs)
        if not self.context:
            raise GLEnvironmentError(f"no OpenGL {major}.{minor} core context could be created; {INSTALL_HINT}")
        if not EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, self.context):
            raise GLEnvironmentError(f"eglMakeCurrent failed; {INSTALL_HINT}")

    def _display(self):
        EGL = self._egl
        try:
            display = EGL.eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL.EGL_DEFAULT_DISPLAY, None)
        except Exception:
            display = None
        if not display:
            display = EGL.eglGetDisplay(EGL.EGL_DEFAULT_DISPLAY)
        if not display:
            raise GLEnvironmentError(f"no EGL display; {INSTALL_HINT}")
        return display

    def _config(self):
        EGL = self._egl
        # Surfaceless Mesa matches no config unless a pbuffer-capable one is asked for.
        attribs = (EGL.EGLint * 5)(EGL.EGL_SURFACE_TYPE, EGL.EGL_PBUFFER_BIT, EGL.EGL_RENDERABLE_TYPE,
                                   EGL.EGL_OPENGL_BIT, EGL.EGL_NONE)  # fmt: skip
        config = EGL.EGLConfig()
        count = EGL.EGLint()
        if not EGL.eglChooseConfig(self.display, attribs, ctypes.pointer(config), 1, ctypes.pointer(count)) or (
            count.value < 1
        ):
            raise GLEnvironmentError(f"no EGL config with desktop OpenGL; {INSTALL_HINT}")
        return config

    def close(self) -> None:
        """Release the context and display; never raises (it runs while another error may be on its way)."""
        EGL = self._egl
        try:
            if self.context:
                EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT)
                EGL.eglDestroyContext(self.display, self.context)
            if self.display:
                EGL.eglTerminate(self.display)
        except Exception:
            pass
        self.context = self.display = None

    def __enter__(self) -> HeadlessContext:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
