"""Choose PyOpenGL's platform before anything imports ``OpenGL``.

PyOpenGL picks its platform once, at first import (OpenGL/platform/__init__.py reads
``PYOPENGL_PLATFORM``).  On Linux every backend but osmesa runs on EGL, the window's GLFW context
included (it is created through EGL), so importing raytracer sets the platform that serves EGL --
``egl`` on PyOpenGL 3.1.x, ``linux`` on 4.x, whose one Linux platform serves EGL and GLX alike
(gl/pyopengl_platform.py) -- or ``osmesa`` when RAYTRACER_GL_BACKEND=osmesa asks for it.
`choose` changes that later, as long as OpenGL has not been imported yet; `auto` (raytracer/gl/__init__.py)
uses it to fall back from a broken EGL to OSMesa or GLX.  Windows and macOS have no EGL: PyOpenGL's
native platform there is left untouched.
"""

from __future__ import annotations

import os
import sys

from ..errors import GLEnvironmentError
from . import pyopengl_platform as pp


def current() -> str | None:
    """The platform PyOpenGL runs on ('egl', 'glx', 'linux', 'osmesa', 'win32', 'darwin'), or None before its import."""
    module = sys.modules.get("OpenGL.platform")
    plat = getattr(module, "PLATFORM", None)
    return None if plat is None else pp.name_of(plat)


def effective() -> str | None:
    """The platform PyOpenGL runs on, or will run on when imported (None: its own choice)."""
    have = current()
    if have is not None:
        return have
    key = os.environ.get("PYOPENGL_PLATFORM")
    return pp.name_of_key(key, pp.has_linux_platform()) if key else None


def choose(api: str) -> str:
    """Make PyOpenGL serve context API `api` ('egl', 'glx', 'osmesa'); once OpenGL is imported, only if it can."""
    global _api
    have = current()
    if have is not None and not pp.serves(have, api):
        raise GLEnvironmentError(
            f"PyOpenGL already runs on its '{have}' platform, but this backend needs '{api}': OpenGL was "
            "imported before raytracer chose it; choose the backend (--gl-backend, RAYTRACER_GL_BACKEND) "
            "before anything imports OpenGL, or use a new process"
        )
    if have is None:
        os.environ["PYOPENGL_PLATFORM"] = pp.key_for(api, pp.has_linux_platform())
    _api = api
    return api


def api() -> str | None:
    """The context API chosen for this process ('egl', 'glx', 'osmesa'), or None: the native one (Windows, macOS)."""
    return _api


def uses_egl() -> bool:
    """Whether the window creates its GLFW context through EGL (PyOpenGL was put on EGL for it)."""
    return _api == "egl"


def _initial_api() -> str | None:
    """The API at import: what an already imported OpenGL serves, else EGL (osmesa when asked for)."""
    have = current()
    if have in pp.APIS:
        return have
    if have == pp.LINUX:
        return "egl"  # 4.x serves both; EGL keeps the window and the headless contexts on one API
    if have is not None:
        return None
    return "osmesa" if os.environ.get("RAYTRACER_GL_BACKEND") == "osmesa" else "egl"


_api: str | None = None
if sys.platform.startswith("linux"):
    _api = _initial_api()
    if current() is None and _api is not None:
        os.environ["PYOPENGL_PLATFORM"] = pp.key_for(_api, pp.has_linux_platform())
