"""The viewer's input: jupyter_rfb's browser events turned into the window's input (app/input_map's key
table and InputState) and its camera moves (core/fly_camera).  No GL and no jupyter here, so the
handlers are tested with synthetic events alone (tests/test_notebook.py).

The browser does not auto-repeat keys for us (jupyter_rfb drops `repeat` events), so a held key is
kept in InputState.held from key_down to key_up, and each frame moves the camera by speed x the
elapsed time, as the window does per frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..app.input_map import MOUSE_SENSITIVITY, SPEED_LEVELS, InputState, action_for_key, movement
from ..core.fly_camera import FlyCamera

# KeyboardEvent.key (what jupyter_rfb sends) -> the key table's GLFW names
# fmt: off
_BROWSER_KEYS = {
    " ": "SPACE", "Shift": "LEFT_SHIFT", "Escape": "ESCAPE", "=": "EQUAL", "+": "KP_ADD", "-": "MINUS",
    "_": "MINUS", "Tab": "TAB", "F12": "F12",
}
# fmt: on
MOVES = frozenset({"forward", "back", "left", "right", "up", "down"})
NOTEBOOK_KEYS = frozenset({"pause", "reset", "faster", "slower"})  # and 1-7, the views; the rest act on a window
WHEEL_STEP = 100.0  # pixels of wheel motion per speed level (one notch of a mouse wheel)
MAX_STEP_S = 0.25  # a frame moves the camera by at most this much time (a stall is not a jump)
ORBIT_MIN_DISTANCE = 0.5  # scene units: the orbit pivot is at least this far ahead


def key_action(key: str) -> str | None:
    """The key table's action for a browser key name ('w', 'W', ' ', 'Shift', '1', ...), or None."""
    if not isinstance(key, str):
        return None
    name = _BROWSER_KEYS.get(key, key.upper())
    return action_for_key(name)


def _number(event: dict, name: str) -> float | None:
    """event[name] as a finite float, or None (missing, not a number, NaN or infinite)."""
    value = event.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def orbit(camera: FlyCamera, pivot: np.ndarray, d_yaw: float, d_pitch: float) -> None:
    """Turn the camera by (d_yaw, d_pitch) degrees about `pivot`, still looking at it."""
    distance = float(np.linalg.norm(pivot - camera.position))
    camera.rotate(d_yaw, d_pitch)
    camera.position = pivot - distance * camera.forward()


def orbit_pivot(camera: FlyCamera, centre: np.ndarray) -> np.ndarray:
    """The point ahead of the camera nearest to `centre` (the scene's middle), at least ORBIT_MIN_DISTANCE."""
    f = camera.forward()
    ahead = max(ORBIT_MIN_DISTANCE, float((centre - camera.position) @ f))
    return camera.position + ahead * f


@dataclass
class Pointer:
    """A drag in progress: the last pointer position (logical px) and the orbit pivot if orbiting."""

    x: float
    y: float
    pivot: np.ndarray | None = None


@dataclass
class Controls:
    """Held keys, drags, wheel and clicks, from jupyter_rfb event dicts (`type` keys, version 2)."""

    input: InputState = field(default_factory=InputState)
    orbit: bool = False  # drag orbits about the scene instead of looking around
    speed_level: int = 0
    pointer: Pointer | None = None
    inspect_at: tuple[float, float] | None = None  # a right or shift click since the last take (logical px)
    reset: bool = False  # a double click since the last take
    size: tuple[int, int] | None = None  # the canvas in physical pixels, from the last resize event
    ratio: float = 1.0  # physical pixels per logical pixel
    _wheel: float = 0.0

    @property
    def moving(self) -> bool:
        """A key held or a drag under way: the view will change in the next frame."""
        return bool(self.input.held & MOVES) or self.pointer is not None

    def handle(self, event: dict) -> bool:
        """Take one event; True if it asks for a frame."""
        kind = event.get("type")
        if kind == "resize":
            ratio = _number(event, "ratio")
            if ratio is None or ratio <= 0.0:
                if event.get("ratio") is not None:
                    return False  # a ratio that is no positive number: the size cannot be trusted
                ratio = 1.0
            w, h = _number(event, "pwidth"), _number(event, "pheight")
            if w is None or h is None:
                w, h = _number(event, "width"), _number(event, "height")
                if w is None or h is None:
                    return False  # a resize without a usable size changes nothing
                w, h = w * ratio, h * ratio
            self.ratio = ratio
            self.size = (max(1, int(w)), max(1, int(h)))
            return True
        if kind == "key_down":
            action = key_action(event.get("key"))
            if action is None or not (action in MOVES or action in NOTEBOOK_KEYS or action.startswith("view:")):
                return False
            if action not in self.input.held:  # a held key sends one key_down; any repeat is no new press
                self.input.press(action)
            return True
        if kind == "key_up":
            action = key_action(event.get("key"))
            if action == "down":  # either Shift
                self.input.release("down")
            elif action is not None:
                self.input.release(action)
            return action in MOVES
        if kind in ("pointer_down", "pointer_move"):
            x, y = _number(event, "x"), _number(event, "y")
            if x is None or y is None:
                return False  # no usable position: not a click, not a move
        if kind == "pointer_down":
            shift = "Shift" in (event.get("modifiers") or ())
            if event.get("button") == 2 or (event.get("button") == 1 and shift):
                self.inspect_at = (x, y)
                self.input.release("down")  # the Shift of a shift-click is not a move down
                return True
            if event.get("button") == 1:
                self.pointer = Pointer(x, y)
            return False
        if kind == "pointer_move":
            if self.pointer is None:
                return False
            self.input.mouse_dx += x - self.pointer.x
            self.input.mouse_dy += y - self.pointer.y
            self.pointer.x, self.pointer.y = x, y
            return True
        if kind == "pointer_up":
            if event.get("button") == 1:
                self.pointer = None
            return True
        if kind == "wheel":
            self._wheel += _number(event, "dy") or 0.0
            steps = int(self._wheel / WHEEL_STEP)  # toward zero: a part of a notch waits for the rest
            if steps:
                self._wheel -= steps * WHEEL_STEP
                self.speed_level = max(-SPEED_LEVELS, min(SPEED_LEVELS, self.speed_level - steps))  # up: faster
            return False
        if kind == "double_click":
            self.reset = True
            return True
        if kind in ("focus_out", "pointer_leave", "hide"):
            if kind != "pointer_leave":  # a key released outside the widget never sends key_up
                self.input.held.clear()
            return False
        return False

    def apply_motion(self, camera: FlyCamera, dt: float, move_speed: float, centre: np.ndarray) -> bool:
        """This frame's drag and held keys applied to `camera` (movement = speed x elapsed time, as
        the window's process_input); True if the camera changed."""
        dx, dy = self.input.mouse_dx, self.input.mouse_dy
        self.input.mouse_dx = self.input.mouse_dy = 0.0
        changed = False
        if dx or dy:
            d_yaw, d_pitch = dx * MOUSE_SENSITIVITY, -dy * MOUSE_SENSITIVITY  # screen y grows downwards
            if self.orbit:
                if self.pointer is not None and self.pointer.pivot is None:
                    self.pointer.pivot = orbit_pivot(camera, centre)
                pivot = self.pointer.pivot if self.pointer is not None else orbit_pivot(camera, centre)
                orbit(camera, pivot, -d_yaw, -d_pitch)  # drag the scene: it turns the way the mouse goes
            else:
                camera.rotate(d_yaw, d_pitch)
            changed = True
        fwd, right, up = movement(self.input.held)
        step = move_speed * min(max(dt, 0.0), MAX_STEP_S)
        if (fwd or right or up) and step > 0.0 and math.isfinite(step):
            camera.move(fwd * step, right * step, up * step)
            changed = True
        return changed

    def take_pressed(self) -> list[str]:
        """The one-shot key actions (pause, reset, faster, slower, view:NAME) since the last call."""
        pressed, self.input.pressed = [a for a in self.input.pressed if a not in MOVES], []
        return pressed
