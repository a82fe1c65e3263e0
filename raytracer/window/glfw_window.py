"""A GLFW window whose OpenGL context is created through EGL; its callbacks fill an InputState."""

from __future__ import annotations

import sys

import glfw

from ..app.input_map import InputState, action_for_key
from ..gl.glfw_context import close_window, open_window

__all__ = ["InputState", "Window"]

_KEY_NAMES = {getattr(glfw, name): name[4:] for name in dir(glfw) if name.startswith("KEY_")}


class Window:
    def __init__(self, width: int, height: int, title: str, visible: bool = True) -> None:
        self.handle = open_window(width, height, title, visible)
        self.input = InputState()
        self.mouse_captured = False
        self.grab_cursor = True  # False while replaying: capture_mouse then only keeps the flag
        self._windowed: tuple[int, int, int, int] | None = None  # position and size before fullscreen
        self.gui = None  # panel.Panel once attached: it sees the input events first
        glfw.set_key_callback(self.handle, self._on_key)
        glfw.set_cursor_pos_callback(self.handle, self._on_cursor)
        glfw.set_mouse_button_callback(self.handle, self._on_button)

    def attach_gui(self, gui) -> None:
        """Give the control panel the input it needs (it draws only while shown)."""
        self.gui = gui
        glfw.set_char_callback(self.handle, gui.on_char)
        glfw.set_scroll_callback(self.handle, gui.on_scroll)

    def _on_key(self, win, key: int, scancode: int, action: int, mods: int) -> None:
        name = action_for_key(_KEY_NAMES.get(key, ""))
        typing = self.gui is not None and self.gui.wants_keyboard and name != "panel"  # a text field has it
        if self.gui is not None:
            self.gui.on_key(win, key, scancode, action, mods)
        if name is None:
            return
        if action == glfw.PRESS and not typing:
            self.input.press(name)
        elif action == glfw.RELEASE:
            self.input.release(name)

    def _on_cursor(self, win, x: float, y: float) -> None:
        if self.gui is not None:
            self.gui.on_cursor(win, x, y)
        if self.input.last_cursor is not None and self.mouse_captured:
            self.input.mouse_dx += x - self.input.last_cursor[0]
            self.input.mouse_dy += y - self.input.last_cursor[1]
        self.input.last_cursor = (x, y)

    def _on_button(self, win, button: int, action: int, mods: int) -> None:
        if self.gui is not None and not self.mouse_captured and self.gui.on_button(win, button, action, mods):
            return  # the panel's: over the panel, or a pick on the image
        if button == glfw.MOUSE_BUTTON_LEFT and action == glfw.PRESS:
            self.input.clicked = True

    def cursor_pos(self) -> tuple[float, float]:
        """The cursor in screen coordinates of the window's content area."""
        return glfw.get_cursor_pos(self.handle)

    def cursor_in_pixels(self) -> tuple[float, float]:
        """The cursor in framebuffer pixels (row 0 = top): screen coordinates scaled by the framebuffer."""
        x, y = glfw.get_cursor_pos(self.handle)
        (w, h), (fw, fh) = glfw.get_window_size(self.handle), glfw.get_framebuffer_size(self.handle)
        return (x * fw / w if w else x, y * fh / h if h else y)

    def capture_mouse(self, captured: bool) -> None:
        """Hide and lock the cursor for mouse-look (raw motion where available), or release it."""
        self.mouse_captured = captured
        self.input.last_cursor = None  # the next position starts a new delta, no jump
        if not self.grab_cursor:
            return
        glfw.set_input_mode(self.handle, glfw.CURSOR, glfw.CURSOR_DISABLED if captured else glfw.CURSOR_NORMAL)
        if captured and glfw.raw_mouse_motion_supported():
            glfw.set_input_mode(self.handle, glfw.RAW_MOUSE_MOTION, True)
        if captured:
            # GLFW starts the disabled cursor's virtual position where the cursor was (glfwSetInputMode),
            # so the first motion is a delta from there: without this origin it was lost (issue 14).
            self.input.last_cursor = glfw.get_cursor_pos(self.handle)

    def toggle_fullscreen(self) -> None:
        """Fullscreen on the primary monitor at its current mode, or back to the window it was.

        The framebuffer size changes with it; the application follows framebuffer_size() each frame.
        The captured cursor's position jumps with the window: the next position starts a new delta.
        """
        self.input.last_cursor = None
        if glfw.get_window_monitor(self.handle):
            x, y, w, h = self._windowed or (0, 0, 1200, 800)
            glfw.set_window_monitor(self.handle, None, x, y, w, h, 0)
            return
        monitor = glfw.get_primary_monitor()
        mode = glfw.get_video_mode(monitor) if monitor else None
        if not mode:
            print("warning: fullscreen: no monitor found", file=sys.stderr)
            return
        self._windowed = (*glfw.get_window_pos(self.handle), *glfw.get_window_size(self.handle))
        glfw.set_window_monitor(
            self.handle, monitor, 0, 0, mode.size.width, mode.size.height, mode.refresh_rate or glfw.DONT_CARE
        )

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
        if self.handle is None:
            return
        close_window(self.handle)
        self.handle = None
