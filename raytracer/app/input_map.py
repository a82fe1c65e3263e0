"""Key bindings: one table, used by the window, `--help` and docs/controls.md. No GLFW here."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..core.rules import VIEWS

MOVE_SPEED = 3.0  # scene units per second
MOUSE_SENSITIVITY = 0.1  # degrees of yaw/pitch per screen pixel of mouse motion
SPEED_STEP = 2.0  # + and - multiply / divide the movement speed by this
SPEED_LEVELS = 5  # ... at most this many times either way (3/32 to 96 units per second)


@dataclass(frozen=True)
class Binding:
    keys: tuple[str, ...]  # GLFW key names without the KEY_ prefix
    action: str
    help: str


# fmt: off
_VIEW_HELP = {
    "shaded": "the shaded image (default)", "normals": "surface normals", "id": "object id",
    "distance": "hit distance", "bounces": "bounce count", "fresnel": "Fresnel term",
    "albedo": "linear albedo rho, unlit",
}
# fmt: on

BINDINGS: tuple[Binding, ...] = (
    Binding(("W",), "forward", "move forward (horizontally, along the view)"),
    Binding(("S",), "back", "move back"),
    Binding(("A",), "left", "move left"),
    Binding(("D",), "right", "move right"),
    Binding(("SPACE",), "up", "move up (+Y)"),
    Binding(("LEFT_SHIFT", "RIGHT_SHIFT"), "down", "move down (-Y)"),
    Binding(("ESCAPE",), "escape", "release the mouse (or hide the panel); again to quit"),
    Binding(("EQUAL", "KP_ADD"), "faster", "move twice as fast (the =/+ key or keypad +)"),
    Binding(("MINUS", "KP_SUBTRACT"), "slower", "move half as fast"),
    Binding(("R",), "reset", "reset the camera to the scene's"),
    Binding(("P",), "pause", "pause / resume the light rotation"),
    Binding(("F",), "fullscreen", "toggle fullscreen"),
    Binding(("F12",), "screenshot", "save screenshot-NNNN.png and its camera state (.json)"),
    Binding(("H",), "help", "print this key help (to stderr)"),
    Binding(("TAB",), "panel", "show / hide the control panel (needs imgui-bundle: pip install imgui-bundle)"),
    *(Binding((str(i + 1),), f"view:{name}", f"debug view: {_VIEW_HELP[name]}") for i, name in enumerate(VIEWS)),
)
MOUSE_HELP: tuple[tuple[str, str], ...] = (
    ("mouse", "look around (yaw, pitch clamped to +-89 degrees)"),
    ("left click", "capture the mouse again; with the panel open: select the object under the cursor"),
    ("right click", "with the panel open: inspect the pixel's ray tree (the Inspector tab and an overlay)"),
)
ACTIONS: frozenset[str] = frozenset(b.action for b in BINDINGS)

# (forward, right, up) direction of each movement action
# fmt: off
_AXES = {
    "forward": (1, 0, 0), "back": (-1, 0, 0), "right": (0, 1, 0), "left": (0, -1, 0),
    "up": (0, 0, 1), "down": (0, 0, -1),
}
# fmt: on
_ACTION_OF_KEY = {key: b.action for b in BINDINGS for key in b.keys}


@dataclass
class InputState:
    """What happened since the last frame: held actions, presses, mouse motion, clicks.

    The window's callbacks fill it, a replay (raytracer/app/record_file.py) refills it from a record.
    """

    held: set[str] = field(default_factory=set)
    pressed: list[str] = field(default_factory=list)
    mouse_dx: float = 0.0
    mouse_dy: float = 0.0
    clicked: bool = False
    last_cursor: tuple[float, float] | None = None
    log: list[tuple] | None = None  # key and panel events in order, while a recording wants them
    panel: list[list] = field(default_factory=list)  # panel events (panel_model) for the next frame

    def press(self, action: str) -> None:
        self.held.add(action)
        self.pressed.append(action)
        if self.log is not None:
            self.log.append(("press", action))

    def release(self, action: str) -> None:
        self.held.discard(action)
        if self.log is not None:
            self.log.append(("release", action))

    def push_panel(self, event: list) -> None:
        """A panel edit or setting (raytracer/app/panel_model.py), applied at the start of the next frame."""
        self.panel.append(event)
        if self.log is not None:
            self.log.append(tuple(event))

    def take_panel(self) -> list[list]:
        events, self.panel = self.panel, []
        return events

    def take_events(self) -> tuple[list[str], float, float, bool]:
        events = (self.pressed, self.mouse_dx, self.mouse_dy, self.clicked)
        self.pressed, self.mouse_dx, self.mouse_dy, self.clicked = [], 0.0, 0.0, False
        return events


def action_for_key(key_name: str) -> str | None:
    return _ACTION_OF_KEY.get(key_name)


def movement(held_actions: set[str]) -> tuple[int, int, int]:
    """Net (forward, right, up) of the held movement actions, each -1, 0 or 1."""
    total = [0, 0, 0]
    for action in held_actions:
        for i, v in enumerate(_AXES.get(action, (0, 0, 0))):
            total[i] += v
    return (total[0], total[1], total[2])


# fmt: off
_LABELS = {
    "LEFT_SHIFT": "Shift", "RIGHT_SHIFT": "Shift", "SPACE": "Space", "ESCAPE": "Esc",
    "EQUAL": "+", "KP_ADD": "+", "MINUS": "-", "KP_SUBTRACT": "-", "TAB": "Tab",
}
# fmt: on


def _key_label(name: str) -> str:
    return _LABELS.get(name, name)


def help_rows() -> list[tuple[str, str]]:
    rows = [(" / ".join(dict.fromkeys(_key_label(k) for k in b.keys)), b.help) for b in BINDINGS]
    return rows + list(MOUSE_HELP)


def help_text() -> str:
    rows = help_rows()
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k.ljust(width)}  {h}" for k, h in rows)


def markdown_table() -> str:
    """The key table as docs/controls.md shows it (a test keeps the two equal)."""
    lines = ["| key | action |", "|---|---|"]
    lines += [f"| {k} | {h} |" for k, h in help_rows()]
    return "\n".join(lines)
