"""The window's stand-in for a headless replay (--replay F --output-dir / --video): a WindowLike with no display."""

from __future__ import annotations

from ..app.input_map import InputState


class NullWindow:
    """The window's stand-in for a headless replay: no display; the input comes from the record."""

    grab_cursor = False

    def __init__(self, input_state: InputState | None = None) -> None:
        self.input = input_state or InputState()
        self.mouse_captured = False
        self._close = False

    def capture_mouse(self, captured: bool) -> None:
        self.mouse_captured = captured

    def request_close(self) -> None:
        self._close = True

    def should_close(self) -> bool:
        return self._close

    def poll(self) -> None:
        pass

    def wait(self, seconds: float) -> None:
        pass

    def swap(self) -> None:
        pass

    def set_title(self, title: str) -> None:
        pass

    def toggle_fullscreen(self) -> None:
        pass

    @staticmethod
    def time() -> float:
        return 0.0

    def framebuffer_size(self) -> tuple[int, int]:
        return (0, 0)

    def close(self) -> None:
        pass
