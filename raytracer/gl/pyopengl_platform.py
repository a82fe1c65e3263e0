"""What PyOpenGL's Linux platforms are, in 3.1.x and in 4.x, found out without importing OpenGL.

PyOpenGL 3.1.x has one platform per context API: PYOPENGL_PLATFORM=egl gives EGLPlatform, glx
GLXPlatform, osmesa OSMesaPlatform, and GL functions resolve only through that one API.
PyOpenGL 4.x replaces egl and glx with one LinuxPlatform (OpenGL/platform/linux.py) that loads both
and asks at run time which of them holds the current context; the keys linux, glx, egl, x11,
wayland and xwayland all select it, and osmesa is still a platform of its own (the PlatformPlugin
table in OpenGL/__init__.py of 4.0.0).  raytracer names the 4.x one 'linux'.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

LINUX = "linux"  # 4.x's LinuxPlatform: EGL and GLX, chosen per current context
APIS = ("egl", "glx", "osmesa")  # the context APIs raytracer asks for on Linux
# 4.x's keys for LinuxPlatform (OpenGL/__init__.py, 4.0.0); 3.1.x has only egl and glx of them.
_LINUX_KEYS = ("linux", "linux2", "posix", "glx", "egl", "x11", "wayland", "xwayland")


def has_linux_platform() -> bool:
    """Whether the installed PyOpenGL is 4.x-style: OpenGL/platform/linux.py exists.

    Looked up on disk, since importing OpenGL.platform would fix the platform; find_spec of the
    top-level package imports nothing.
    """
    module = sys.modules.get("OpenGL.platform")
    if module is not None and hasattr(module, "PLATFORM"):
        return type(module.PLATFORM).__name__ == "LinuxPlatform"
    try:
        spec = importlib.util.find_spec("OpenGL")
    except (ImportError, ValueError):
        return False
    if spec is None or not spec.submodule_search_locations:
        return False
    return any((Path(p) / "platform" / "linux.py").is_file() for p in spec.submodule_search_locations)


def key_for(api: str, linux_platform: bool) -> str:
    """The PYOPENGL_PLATFORM value that serves context API `api` ('egl', 'glx', 'osmesa')."""
    if linux_platform and api in ("egl", "glx"):
        return LINUX  # the key 4.x names for its one platform; egl or glx would select it too
    return api


def name_of_key(key: str, linux_platform: bool) -> str:
    """The platform a PYOPENGL_PLATFORM value will give ('egl', 'glx', 'osmesa', 'linux', or the key)."""
    key = key.lower()
    if linux_platform and key in _LINUX_KEYS:
        return LINUX
    return key


def name_of(platform_object: object) -> str:
    """raytracer's name for an imported PyOpenGL platform object (OpenGL.platform.PLATFORM)."""
    name = type(platform_object).__name__.lower()
    return next((key for key in ("osmesa", "egl", "glx", "linux", "win32", "darwin") if key in name), name)


def serves(platform_name: str | None, api: str) -> bool:
    """Whether PyOpenGL on `platform_name` resolves GL functions for a context made with `api`."""
    return platform_name == api or (platform_name == LINUX and api in ("egl", "glx"))
