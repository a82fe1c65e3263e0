"""Choose PyOpenGL's platform before anything imports ``OpenGL``.

PyOpenGL picks its platform once, at first import (OpenGL/platform/__init__.py reads
``PYOPENGL_PLATFORM``).  The window's GLFW context is created through EGL as well, so one
platform serves both the window and headless renders.  macOS has no EGL: left untouched.
"""

import os
import sys

if sys.platform.startswith("linux"):
    if "OpenGL" in sys.modules and os.environ.get("PYOPENGL_PLATFORM") != "egl":
        raise RuntimeError("raytracer.platform must be imported before OpenGL")
    os.environ["PYOPENGL_PLATFORM"] = "egl"

USE_EGL = os.environ.get("PYOPENGL_PLATFORM") == "egl"
