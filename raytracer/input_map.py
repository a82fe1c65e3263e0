"""Key bindings: one table, used by the window, `--help` and the README. No GLFW here."""

from __future__ import annotations

from dataclasses import dataclass

MOVE_SPEED = 3.0  # scene units per second
MOUSE_SENSITIVITY = 0.1  # degrees of yaw/pitch per screen pixel of mouse motion


@dataclass(frozen=True)
class Binding:
    keys: tuple[str, ...]  # GLFW key names without the KEY_ prefix
    action: str
    help: str


BINDINGS: tuple[Binding, ...] = (
    Binding(("W",), "forward", "move forward (horizontally, along the view)"),
    Binding(("S",), "back", "move back"),
    Binding(("A",), "left", "move left"),
    Binding(("D",), "right", "move right"),
    Binding(("SPACE",), "up", "move up (+Y)"),
    Binding(("LEFT_SHIFT", "RIGHT_SHIFT"), "down", "move down (-Y)"),
    Binding(("ESCAPE",), "escape", "release the mouse; again to quit"),
)
MOUSE_HELP: tuple[tuple[str, str], ...] = (
    ("mouse", "look around (yaw, pitch clamped to +-89 degrees)"),
    ("left click", "capture the mouse again"),
)

# (forward, right, up) direction of each movement action
_AXES = {
    "forward": (1, 0, 0), "back": (-1, 0, 0), "right": (0, 1, 0), "left": (0, -1, 0),
    "up": (0, 0, 1), "down": (0, 0, -1),
}  # fmt: skip


def action_for_key(key_name: str) -> str | None:
    for binding in BINDINGS:
        if key_name in binding.keys:
            return binding.action
    return None


def movement(held_actions: set[str]) -> tuple[int, int, int]:
    """Net (forward, right, up) of the held movement actions, each -1, 0 or 1."""
    total = [0, 0, 0]
    for action in held_actions:
        for i, v in enumerate(_AXES.get(action, (0, 0, 0))):
            total[i] += v
    return (total[0], total[1], total[2])


def _key_label(name: str) -> str:
    return {"LEFT_SHIFT": "Shift", "RIGHT_SHIFT": "Shift", "SPACE": "Space", "ESCAPE": "Esc"}.get(name, name)


def help_rows() -> list[tuple[str, str]]:
    rows = [(" / ".join(dict.fromkeys(_key_label(k) for k in b.keys)), b.help) for b in BINDINGS]
    return rows + list(MOUSE_HELP)


def help_text() -> str:
    rows = help_rows()
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k.ljust(width)}  {h}" for k, h in rows)
