"""What the two EGL backends share: initialise a display, pick a config, make a core context current.

egl_device.py and surfaceless.py differ only in where their display comes from.  PyOpenGL must be on
its EGL platform (raytracer/gl/platform.py chose it before OpenGL was first imported).
"""

from __future__ import annotations

import ctypes

from ..errors import GLEnvironmentError
from .base import Context
from .hints import install_hint


def describe(e: BaseException) -> str:
    """One short line for an exception from PyOpenGL: EGLError/GLError name the call and the error."""
    err, op = getattr(e, "err", None), getattr(e, "baseOperation", None)
    if err is not None:
        name = getattr(op, "__name__", None) or "an EGL call"
        return f"{name} failed with {err!r}"
    return f"{type(e).__name__}: {e}".splitlines()[0]


def egl_module():
    """PyOpenGL's EGL module; a missing or broken libEGL is a GLEnvironmentError."""
    try:
        from OpenGL import EGL
    except Exception as e:
        raise GLEnvironmentError(f"cannot load the EGL library ({describe(e)}); {install_hint('egl')}") from None
    return EGL


# EGL displays are shared: the same device or platform gives the same EGLDisplay, and eglTerminate
# invalidates every context on it.  So a display is terminated only when the last of our contexts
# on it closes (a context inside another, such as a raytracer.Renderer in a test session, is safe).
_display_users: dict[int, int] = {}


def _key(display) -> int:
    return ctypes.cast(display, ctypes.c_void_p).value or 0


class EglContext(Context):
    """A context with no surface on an initialised EGL display (from `display()` of a subclass).
    Closing it makes current again whatever EGL context was current when it was made."""

    def __init__(self, major: int = 3, minor: int = 3) -> None:
        super().__init__()
        self.display = self.context = None
        self._initialised = False
        self._egl = egl_module()
        EGL = self._egl
        self._previous = (
            EGL.eglGetCurrentDisplay(),
            EGL.eglGetCurrentSurface(EGL.EGL_DRAW),
            EGL.eglGetCurrentSurface(EGL.EGL_READ),
            EGL.eglGetCurrentContext(),
        )
        try:
            self._create(major, minor)
        except GLEnvironmentError:
            self.close()
            raise
        except Exception as e:  # PyOpenGL raises EGLError when no EGL vendor/driver answers
            self.close()
            raise GLEnvironmentError(
                f"{self.backend}: no EGL driver gave a display and context ({describe(e)}); {install_hint('egl')}"
            ) from None

    def make_display(self):
        """The EGLDisplay to initialise (each backend's own)."""
        raise NotImplementedError

    def _fail(self, problem: str) -> GLEnvironmentError:
        return GLEnvironmentError(f"{self.backend}: {problem}; {install_hint('egl')}")

    def _create(self, major: int, minor: int) -> None:
        EGL = self._egl
        self.display = self.make_display()
        if not self.display:
            raise self._fail("no EGL display")
        major_v, minor_v = EGL.EGLint(), EGL.EGLint()
        if not EGL.eglInitialize(self.display, ctypes.pointer(major_v), ctypes.pointer(minor_v)):
            raise self._fail("eglInitialize failed")
        self._initialised = True
        _display_users[_key(self.display)] = _display_users.get(_key(self.display), 0) + 1
        config = self._config()
        if not EGL.eglBindAPI(EGL.EGL_OPENGL_API):
            raise self._fail("EGL has no desktop OpenGL")
        attribs = (EGL.EGLint * 7)(
            EGL.EGL_CONTEXT_MAJOR_VERSION,
            major,
            EGL.EGL_CONTEXT_MINOR_VERSION,
            minor,
            EGL.EGL_CONTEXT_OPENGL_PROFILE_MASK,
            EGL.EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
            EGL.EGL_NONE,
        )
        self.context = EGL.eglCreateContext(self.display, config, EGL.EGL_NO_CONTEXT, attribs)
        if not self.context:
            raise self._fail(f"no OpenGL {major}.{minor} core context could be created")
        if not EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, self.context):
            raise self._fail("eglMakeCurrent failed")

    def _config(self):
        EGL = self._egl
        # Surfaceless Mesa matches no config unless a pbuffer-capable one is asked for.
        attribs = (EGL.EGLint * 5)(
            EGL.EGL_SURFACE_TYPE, EGL.EGL_PBUFFER_BIT, EGL.EGL_RENDERABLE_TYPE, EGL.EGL_OPENGL_BIT, EGL.EGL_NONE
        )
        config = EGL.EGLConfig()
        count = EGL.EGLint()
        if EGL.eglChooseConfig(self.display, attribs, ctypes.pointer(config), 1, ctypes.pointer(count)) and (
            count.value >= 1
        ):
            return config
        extensions = (EGL.eglQueryString(self.display, EGL.EGL_EXTENSIONS) or b"").split()
        if b"EGL_KHR_no_config_context" in extensions:  # we render into FBOs: no config is needed
            return EGL.EGL_NO_CONFIG_KHR if hasattr(EGL, "EGL_NO_CONFIG_KHR") else EGL.EGLConfig()
        raise self._fail("no EGL config with desktop OpenGL")

    def make_current(self) -> None:
        """Make this context current, with no surface."""
        EGL = self._egl
        if not EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, self.context):
            raise GLEnvironmentError(f"{self.backend}: eglMakeCurrent failed")

    def close(self) -> None:
        """Destroy the context, terminate the display when no other of ours uses it, restore the previous context."""
        EGL = self._egl
        try:
            if self.context:
                EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT)
                EGL.eglDestroyContext(self.display, self.context)
            if self._initialised:
                self._initialised = False
                key = _key(self.display)
                _display_users[key] -= 1
                if _display_users[key] == 0:
                    del _display_users[key]
                    EGL.eglTerminate(self.display)
            display, draw, read, context = self._previous
            if context:
                EGL.eglMakeCurrent(display, draw, read, context)
        except Exception:
            pass
        self.context = self.display = None
