"""A GLFW window whose OpenGL context is created through EGL, plus its raw input state."""

from __future__ import annotations

from dataclasses import dataclass, field

import glfw

from . import platform
from .errors import GLEnvironmentError
from .input_map import action_for_key

_KEY_NAMES = {getattr(glfw, name): name[4:] for name in dir(glfw) if name.startswith("KEY_")}


@dataclass
class InputState:
    """What happened since the last frame: held actions, presses, mouse motion, clicks."""

    held: set[str] = field(default_factory=set)
    pressed: list[str] = field(default_factory=list)
    mouse_dx: float = 0.0
    mouse_dy: float = 0.0
    clicked: bool = False
    last_cursor: tuple[float, float] | None = None

    def take_events(self) -> tuple[list[str], float, float, bool]:
        events = (self.pressed, self.mouse_dx, self.mouse_dy, self.clicked)
        self.pressed, self.mouse_dx, self.mouse_dy, self.clicked = [], 0.0, 0.0, False
        return events


class Window:
    def __init__(self, width: int, height: int, title: str, visible: bool = True) -> None:
        glfw.ERROR_REPORTING = "ignore"
        if not glfw.init():
            raise GLEnvironmentError(
                "cannot open a window: GLFW found no display (set DISPLAY, or render headless with --output FILE)"
            )
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.RESIZABLE, True)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, True)
        glfw.window_hint(glfw.VISIBLE, visible)
        if platform.USE_EGL:  # PyOpenGL is on EGL, so the window's context must be too
            glfw.window_hint(glfw.CONTEXT_CREATION_API, glfw.EGL_CONTEXT_API)
        self.handle = glfw.create_window(width, height, title, None, None)
        if not self.handle:
            glfw.terminate()
            raise GLEnvironmentError(
                "cannot create an OpenGL 3.3 core window context through EGL; install Mesa's EGL drivers "
                "(Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)"
            )
        glfw.make_context_current(self.handle)
        glfw.swap_interval(0)  # no vsync: the title shows what a frame really costs
        self.input = InputState()
        self.mouse_captured = False
        glfw.set_key_callback(self.handle, self._on_key)
        glfw.set_cursor_pos_callback(self.handle, self._on_cursor)
        glfw.set_mouse_button_callback(self.handle, self._on_button)

    def _on_key(self, _win, key: int, _scancode: int, action: int, _mods: int) -> None:
        name = action_for_key(_KEY_NAMES.get(key, ""))
        if name is None:
            return
        if action == glfw.PRESS:
            self.input.held.add(name)
            self.input.pressed.append(name)
        elif action == glfw.RELEASE:
            self.input.held.discard(name)

    def _on_cursor(self, _win, x: float, y: float) -> None:
        if self.input.last_cursor is not None and self.mouse_captured:
            self.input.mouse_dx += x - self.input.last_cursor[0]
            self.input.mouse_dy += y - self.input.last_cursor[1]
        self.input.last_cursor = (x, y)

    def _on_button(self, _win, button: int, action: int, _mods: int) -> None:
        if button == glfw.MOUSE_BUTTON_LEFT and action == glfw.PRESS:
            self.input.clicked = True

    def capture_mouse(self, captured: bool) -> None:
        """Hide and lock the cursor for mouse-look (raw motion where available), or release it."""
        glfw.set_input_mode(self.handle, glfw.CURSOR, glfw.CURSOR_DISABLED if captured else glfw.CURSOR_NORMAL)
        if captured and glfw.raw_mouse_motion_supported():
            glfw.set_input_mode(self.handle, glfw.RAW_MOUSE_MOTION, True)
        self.mouse_captured = captured
        self.input.last_cursor = None  # the next position starts a new delta, no jump

    def framebuffer_size(self) -> tuple[int, int]:
        """Size in pixels (not screen coordinates): what the viewport and the aspect must use."""
        return glfw.get_framebuffer_size(self.handle)

    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.handle))

    def request_close(self) -> None:
        glfw.set_window_should_close(self.handle, True)

    def poll(self) -> None:
        glfw.poll_events()

    def wait(self, seconds: float) -> None:
        glfw.wait_events_timeout(seconds)

    def swap(self) -> None:
        glfw.swap_buffers(self.handle)

    def set_title(self, title: str) -> None:
        glfw.set_window_title(self.handle, title)

    @staticmethod
    def time() -> float:
        return glfw.get_time()

    def close(self) -> None:
        glfw.destroy_window(self.handle)
        glfw.terminate()
