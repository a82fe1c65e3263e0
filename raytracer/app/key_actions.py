"""What each key does (input_map.BINDINGS names the keys): one table of actions on the application."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from .input_map import SPEED_LEVELS, help_text


def _escape(app: Any) -> None:
    if app.window.mouse_captured:
        app.window.capture_mouse(False)
    elif app.panel is not None and app.panel.shown:
        app.panel.hide()  # the mouse stays free: Esc again quits
    else:
        app.window.request_close()


def _pause(app: Any) -> None:
    app.paused = not app.paused


def _reset(app: Any) -> None:
    app.reset_camera()


def _faster(app: Any) -> None:
    app.speed_level = min(SPEED_LEVELS, app.speed_level + 1)


def _slower(app: Any) -> None:
    app.speed_level = max(-SPEED_LEVELS, app.speed_level - 1)


def _fullscreen(app: Any) -> None:
    app.window.toggle_fullscreen()


def _screenshot(app: Any) -> None:
    app.output.request_screenshot()  # taken once this frame is drawn


def _help(app: Any) -> None:
    print(f"keys in the window:\n{help_text()}", file=sys.stderr, flush=True)


def _toggle_panel(app: Any) -> None:
    if app.panel is not None and app.options.present:
        app.panel.toggle(app.window)


# fmt: off
ACTIONS: dict[str, Callable[[Any], None]] = {
    "escape": _escape, "pause": _pause, "reset": _reset, "faster": _faster, "slower": _slower,
    "fullscreen": _fullscreen, "screenshot": _screenshot, "help": _help, "panel": _toggle_panel,
}
# fmt: on


class KeyActions:
    """Runs the action a pressed key names on the application; `view:NAME` switches the debug view."""

    def __init__(self, actions: dict[str, Callable[[Any], None]] | None = None) -> None:
        self.actions = dict(ACTIONS if actions is None else actions)

    def act(self, app: Any, action: str) -> None:
        handler = self.actions.get(action)
        if handler is not None:
            handler(app)
        elif action.startswith("view:"):
            app.set_view(action[5:])
