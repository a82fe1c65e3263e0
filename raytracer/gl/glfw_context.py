"""`glfw`: a hidden GLFW window whose context renders into FBOs.

The headless path on Windows and macOS, which have no EGL, and on Linux with a display (or Xvfb).
It is the window class the interactive program uses (raytracer/window.py), made invisible, so the
context hints and the EGL/native choice live in one place.
"""

from __future__ import annotations

from ..errors import GLEnvironmentError
from .base import Context
from .egl import describe
from .hints import install_hint


class GlfwContext(Context):
    """The current context of a hidden 16x16 GLFW window."""

    backend = "glfw"

    def __init__(self) -> None:
        super().__init__()
        self.window = None
        try:
            import glfw
        except Exception as e:  # the wheel bundles libglfw; a broken install raises ImportError
            raise GLEnvironmentError(f"glfw: cannot load GLFW ({describe(e)}); {install_hint('glfw')}") from None
        said: list[str] = []  # GLFW's own words for why, instead of its default warning on stderr
        glfw.set_error_callback(lambda _code, text: said.append(text.decode(errors="replace")))
        if not glfw.init():
            why = f" ({said[-1]})" if said else ""
            raise GLEnvironmentError(f"glfw: GLFW found no display for its hidden window{why}; {install_hint('glfw')}")
        from ..window import Window

        try:
            self.window = Window(16, 16, "raytracer (hidden)", visible=False)
        except GLEnvironmentError as e:
            raise GLEnvironmentError(f"glfw: {e}") from None
        self.device = f"hidden GLFW {glfw.get_version_string().decode(errors='replace').split()[0]} window"

    def make_current(self) -> None:
        """Make the hidden window's context current."""
        import glfw

        glfw.make_context_current(self.window.handle)

    def close(self) -> None:
        """Destroy the window (and with it the context); never raises."""
        try:
            if self.window is not None:
                self.window.close()
        except Exception:
            pass
        self.window = None


def open_context(gpu: int | None = None) -> GlfwContext:
    """A current context of a hidden window (`gpu` is for egl-device only)."""
    return GlfwContext()
