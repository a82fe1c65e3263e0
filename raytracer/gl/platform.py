"""Choose PyOpenGL's platform before anything imports ``OpenGL``.

PyOpenGL picks its platform once, at first import (OpenGL/platform/__init__.py reads
``PYOPENGL_PLATFORM``).  On Linux every backend but osmesa runs on EGL, the window's GLFW context
included (it is created through EGL), so importing raytracer sets ``egl`` -- or ``osmesa`` when
RAYTRACER_GL_BACKEND=osmesa asks for it.  `choose` changes that later, as long as OpenGL has not
been imported yet; `auto` (raytracer/gl/__init__.py) uses it to fall back from a broken EGL to OSMesa
or GLX.  Windows and macOS have no EGL: PyOpenGL's native platform there is left untouched.
"""

from __future__ import annotations

import os
import sys

from ..errors import GLEnvironmentError


def current() -> str | None:
    """The platform PyOpenGL runs on ('egl', 'osmesa', 'glx', 'win32', 'darwin'), or None before its import."""
    module = sys.modules.get("OpenGL.platform")
    plat = getattr(module, "PLATFORM", None)
    if plat is None:
        return None
    name = type(plat).__name__.lower()
    return next((key for key in ("osmesa", "egl", "glx", "win32", "darwin") if key in name), name)


def effective() -> str | None:
    """The platform PyOpenGL runs on, or will run on when imported (None: its own choice)."""
    return current() or os.environ.get("PYOPENGL_PLATFORM") or None


def uses_egl() -> bool:
    """Whether PyOpenGL is (or will be) on EGL: then the window creates its GLFW context through EGL too."""
    return effective() == "egl"


def choose(name: str) -> str:
    """Make PyOpenGL use platform `name`; once OpenGL is imported only the platform it has will do."""
    have = current()
    if have is not None and have != name:
        raise GLEnvironmentError(
            f"PyOpenGL already runs on its '{have}' platform, but this backend needs '{name}': OpenGL was "
            "imported before raytracer chose it; choose the backend (--gl-backend, RAYTRACER_GL_BACKEND) "
            "before anything imports OpenGL, or use a new process"
        )
    if have is None:
        os.environ["PYOPENGL_PLATFORM"] = name
    return name


if sys.platform.startswith("linux") and current() is None:
    os.environ["PYOPENGL_PLATFORM"] = "osmesa" if os.environ.get("RAYTRACER_GL_BACKEND") == "osmesa" else "egl"
