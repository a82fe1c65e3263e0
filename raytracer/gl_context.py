"""The headless OpenGL context every offscreen render uses, from the backend the user chose.

The backends themselves are in raytracer/gl_backends/ (one module each); this module keeps the
names that the command lines, the benchmark and the tests use.  Whatever goes wrong while a
context is made becomes one GLEnvironmentError line: exit code 1.
"""

from __future__ import annotations

from . import platform  # noqa: F401  (PYOPENGL_PLATFORM before OpenGL)
from .gl_backends import Context, load_gl, open_context
from .gl_backends.hints import LINUX_EGL as INSTALL_HINT

__all__ = ["INSTALL_HINT", "HeadlessContext", "load_gl"]


def HeadlessContext(backend: str | None = None, gpu: int | None = None) -> Context:  # noqa: N802  (its old class name)
    """A current context from `backend` ('auto', 'egl-device', 'surfaceless', 'osmesa', 'glfw'; None:
    RAYTRACER_GL_BACKEND, else auto) on EGL device `gpu`; a context manager that closes it."""
    return open_context(backend, gpu)
