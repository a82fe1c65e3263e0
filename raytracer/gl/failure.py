"""Which unexpected exceptions came from OpenGL, and the one message the command lines and the API give for them."""

from __future__ import annotations

import sys

from ..errors import ShaderCompileError, one_line
from . import platform as gl_platform
from .hints import install_hint

# fmt: off
_GL_ERRORS = {0x500: "GL_INVALID_ENUM", 0x501: "GL_INVALID_VALUE", 0x502: "GL_INVALID_OPERATION",
              0x505: "GL_OUT_OF_MEMORY", 0x506: "GL_INVALID_FRAMEBUFFER_OPERATION"}
# fmt: on


def gl_failure(e: BaseException) -> str | None:
    """The message for an unexpected exception that came from OpenGL (a shader compile error, a
    library that did not load, a GL error), or None if it is not one; the command lines print it."""
    if isinstance(e, ShaderCompileError):
        return str(e)  # the mapped driver log: several lines on purpose
    platform = getattr(sys.modules.get("OpenGL.platform"), "PLATFORM", None)
    if platform is not None and (getattr(platform, "EGL", 0) is None or getattr(platform, "GL", 0) is None):
        # PyOpenGL could not load libEGL/libGL and failed later, wherever OpenGL was first imported.
        on = gl_platform.effective()
        hint = install_hint("egl" if on == "egl" else "osmesa" if on == "osmesa" else "glfw")  # per system
        return one_line(f"cannot load the EGL or OpenGL library ({type(e).__name__}: {e}); {hint}")
    gl_error = getattr(sys.modules.get("OpenGL.error"), "Error", None)
    if gl_error is not None and isinstance(e, gl_error):
        op = getattr(getattr(e, "baseOperation", None), "__name__", "a GL call")
        err = getattr(e, "err", None)
        what = _GL_ERRORS.get(err, repr(err)) if isinstance(err, int) else str(err or type(e).__name__)
        hint = " (the image is too large for this driver: use a smaller --width/--height)" if err == 0x505 else ""
        return one_line(f"OpenGL error in {op}: {what}{hint}")
    return None
