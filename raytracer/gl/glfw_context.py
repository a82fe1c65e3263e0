"""`glfw`: a hidden GLFW window whose context renders into FBOs; and the one place GLFW windows are made.

The headless path on Windows and macOS, which have no EGL, and on Linux with a display (or Xvfb).
The interactive window (raytracer/window/glfw_window.py) opens its window with `open_window` too, so
the context hints and the EGL/native choice live in one place and gl/ never imports window/.
"""

from __future__ import annotations

from ..errors import GLEnvironmentError
from . import platform
from .base import Context
from .egl import describe
from .hints import install_hint

_last_glfw_error = [""]  # GLFW's own description of its latest error, so a failure can say why

# glfw.terminate() destroys every window, so it runs only when the last of ours closes (a hidden
# window of the `glfw` backend, e.g. two raytracer.Renderer, or one beside the interactive window).
_open_windows = [0]


def _on_glfw_error(_code: int, description: bytes) -> None:
    _last_glfw_error[0] = description.decode(errors="replace")


def _why() -> str:
    return f" (GLFW: {_last_glfw_error[0]})" if _last_glfw_error[0] else ""


def open_window(width: int, height: int, title: str, visible: bool = True):
    """A GLFW window with a current OpenGL 3.3 core context (through EGL when PyOpenGL is on EGL); its handle."""
    import glfw

    glfw.set_error_callback(_on_glfw_error)
    _last_glfw_error[0] = ""  # only this window's errors explain its failure
    if not glfw.init():
        raise GLEnvironmentError(
            "cannot open a window: GLFW found no display (set DISPLAY, or render headless with --output FILE)" + _why()
        )
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.RESIZABLE, True)
    glfw.window_hint(glfw.SCALE_TO_MONITOR, True)
    glfw.window_hint(glfw.VISIBLE, visible)
    if platform.uses_egl():  # PyOpenGL is on EGL, so the window's context must be too
        glfw.window_hint(glfw.CONTEXT_CREATION_API, glfw.EGL_CONTEXT_API)
    handle = glfw.create_window(width, height, title, None, None)
    if not handle:
        if not _open_windows[0]:
            glfw.terminate()
        through = " through EGL" if platform.uses_egl() else ""
        raise GLEnvironmentError(
            f"cannot create an OpenGL 3.3 core window context{through}; {install_hint('glfw')}" + _why()
        )
    _open_windows[0] += 1
    glfw.make_context_current(handle)
    glfw.swap_interval(0)  # no vsync: the title shows what a frame really costs
    return handle


def close_window(handle) -> None:
    """Destroy a window of open_window; GLFW terminates with the last one."""
    import glfw

    glfw.destroy_window(handle)
    _open_windows[0] -= 1
    if not _open_windows[0]:
        glfw.terminate()


class GlfwContext(Context):
    """The current context of a hidden 16x16 GLFW window."""

    backend = "glfw"

    def __init__(self) -> None:
        super().__init__()
        self.handle = None
        try:
            import glfw
        except Exception as e:  # the wheel bundles libglfw; a broken install raises ImportError
            raise GLEnvironmentError(f"glfw: cannot load GLFW ({describe(e)}); {install_hint('glfw')}") from None
        said: list[str] = []  # GLFW's own words for why, instead of its default warning on stderr
        glfw.set_error_callback(lambda _code, text: said.append(text.decode(errors="replace")))
        if not glfw.init():
            why = f" ({said[-1]})" if said else ""
            raise GLEnvironmentError(f"glfw: GLFW found no display for its hidden window{why}; {install_hint('glfw')}")
        try:
            self.handle = open_window(16, 16, "raytracer (hidden)", visible=False)
        except GLEnvironmentError as e:
            raise GLEnvironmentError(f"glfw: {e}") from None
        self.device = f"hidden GLFW {glfw.get_version_string().decode(errors='replace').split()[0]} window"

    def make_current(self) -> None:
        """Make the hidden window's context current."""
        import glfw

        glfw.make_context_current(self.handle)

    def close(self) -> None:
        """Destroy the window (and with it the context); never raises."""
        try:
            if self.handle is not None:
                close_window(self.handle)
        except Exception:
            pass
        self.handle = None


def open_context(gpu: int | None = None) -> GlfwContext:
    """A current context of a hidden window (`gpu` is for egl-device only)."""
    return GlfwContext()
