"""What to say when GLFW cannot open a window: which display it looked for, and what would give one.

pyGLFW's wheel carries two GLFW builds, glfw/x11 and glfw/wayland; it loads the Wayland one when
PYGLFW_LIBRARY_VARIANT=wayland, or XDG_SESSION_TYPE=wayland without that variable (glfw/library.py,
pyGLFW 2.x).  The X11 build needs DISPLAY, which a Wayland session has only through XWayland.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

HEADLESS = "render headless with --output FILE"


def glfw_library_variant() -> str | None:
    """'x11' or 'wayland': the GLFW build pyGLFW loaded (None: a custom PYGLFW_LIBRARY, or unknown)."""
    try:
        import glfw.library
    except Exception:
        return None
    path = getattr(glfw.library.glfw, "_name", "") or ""
    folder = os.path.basename(os.path.dirname(path))
    return folder if folder in ("x11", "wayland") else None


def no_display_message(environ: Mapping[str, str], variant: str | None) -> str:
    """The one line for a failed glfw.init(), from the environment and the GLFW build that was loaded."""
    wayland, x11 = environ.get("WAYLAND_DISPLAY"), environ.get("DISPLAY")
    if variant == "wayland":
        if not wayland:
            return (
                "cannot open a window: pyGLFW loaded its Wayland library, but WAYLAND_DISPLAY is not set "
                f"(on X11 unset PYGLFW_LIBRARY_VARIANT, or set it to x11; or {HEADLESS})"
            )
        return (
            f"cannot open a window: GLFW's Wayland library found no compositor at WAYLAND_DISPLAY={wayland} "
            f"(or {HEADLESS})"
        )
    if wayland and not x11:
        return (
            "cannot open a window: this Wayland session has no XWayland (WAYLAND_DISPLAY is set, DISPLAY is "
            "not) and pyGLFW loaded its X11 library; start XWayland, or use pyGLFW's Wayland library "
            f"(PYGLFW_LIBRARY_VARIANT=wayland), or {HEADLESS}"
        )
    if x11:
        return f"cannot open a window: GLFW could not open the X display DISPLAY={x11} (or {HEADLESS})"
    return f"cannot open a window: GLFW found no display (set DISPLAY, or {HEADLESS})"
