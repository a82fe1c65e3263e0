"""The control panel's model, without a window or GL: which object is selected, edits of Scene
copies, save-as / revert / changed-on-disk, and the panel's events as a recording holds them.

An edit names its value as the loader names a key (`sphere[0].radius`, `plane[1].checker_color`,
`light[0].orbit_speed`, `sky.zenith`, `render.max_bounces`) and goes through
`dataclasses.replace`, so the scene dataclasses' own rules (raytracer/core/rules.py) validate it:
a rejected edit leaves the scene as it was and says why in one line.

Panel events are input events like key presses (raytracer/app/record_file.py records and replays them):

    ["edit", "sphere[0].radius", 1.25]     a scene value (JSON: tuples as lists, no colour as null)
    ["set", "max_samples", 64]             an application setting (SETTINGS)
    ["revert"]                             the scene as the file on disk holds it

The application applies each event the same way live and in a replay, so a replay of recorded
panel edits reproduces the same scenes, states and images bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.rules import MAX_SPP, VIEWS
from ..core.scene import Scene
from ..errors import SceneError, UserError, one_line
from .inspection import INSPECT_KINDS, check_inspect_event

# What the panel shows and edits of each kind of object (issue 14), in the order it shows them.
FIELDS: dict[str, tuple[str, ...]] = {
    "sphere": ("position", "radius", "color", "reflectivity", "transparency", "ior", "absorption"),
    "plane": ("color", "checker_color", "checker_size", "reflectivity"),
    "light": ("position", "color", "orbit_speed", "radius"),
    "mesh": ("position", "scale", "rotation", "color", "reflectivity", "transparency", "ior", "absorption", "smooth"),
}
_ARRAYS = {"sphere": "spheres", "plane": "planes", "light": "lights", "mesh": "meshes"}  # kind -> Scene field
_TABLES = ("sky", "render")  # Scene fields holding one dataclass, edited field by field
_KEY = re.compile(r"(?:(sphere|plane|light|mesh)\[(\d+)\]|(sky|render))\.([a-z_]+)")
_MATERIAL_KEY = re.compile(r"mesh\[(\d+)\]\.material\[(\d+)\]\.([a-z_]+)")  # a file material's value


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _int_in(lo: int, hi: int):
    return lambda v: _is_int(v) and lo <= v <= hi, f"an integer in [{lo}, {hi}]"


# Application settings the panel changes; each with its check and how a message names it.
# fmt: off
SETTINGS: dict[str, tuple[Any, str]] = {
    "view": (lambda v: v in VIEWS, f"one of {', '.join(VIEWS)}"),
    "paused": (lambda v: isinstance(v, bool), "true or false"),
    "speed_level": _int_in(-5, 5),
    "max_samples": _int_in(1, MAX_SPP),
    "motion_frame_ms": (lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                        and 0 <= v <= 1000, "milliseconds in [0, 1000] (0: always full resolution)"),
    "double": (lambda v: isinstance(v, bool), "true or false"),
    "general_shader": (lambda v: isinstance(v, bool), "true or false"),
}
# fmt: on


def parse_key(key: str) -> tuple[str, int | None, str]:
    """'sphere[2].radius' -> ('sphere', 2, 'radius'); 'sky.zenith' -> ('sky', None, 'zenith')."""
    m = _KEY.fullmatch(key) if isinstance(key, str) else None
    if m is None and isinstance(key, str) and (mm := _MATERIAL_KEY.fullmatch(key)):  # mesh[i].material[k].name
        return ("mesh", int(mm[1]), f"material[{mm[2]}].{mm[3]}")
    if m is None:
        raise UserError(f"not a scene key: {one_line(str(key), 80)}")
    kind, index, table, name = m.groups()
    return (kind, int(index), name) if kind else (table, None, name)


def key_of(kind: str, index: int | None, name: str) -> str:
    return f"{kind}[{index}].{name}" if index is not None else f"{kind}.{name}"


def value_of(scene: Scene, key: str) -> Any:
    kind, index, name = parse_key(key)
    if name.startswith("material["):
        from ..core.mesh_materials import material_value

        return material_value(scene.meshes[index], name)
    obj = getattr(scene, _ARRAYS[kind])[index] if index is not None else getattr(scene, kind)
    return getattr(obj, name)


def apply_edit(scene: Scene, key: str, value: Any) -> Scene:
    """A copy of `scene` with one value changed, validated by the dataclasses; SceneError names `key`."""
    kind, index, name = parse_key(key)
    try:
        if index is None:
            table = getattr(scene, kind)
            if name not in {f.name for f in dataclasses.fields(table)}:
                raise UserError(f"{key}: not a field of [{kind}]")
            return dataclasses.replace(scene, **{kind: dataclasses.replace(table, **{name: value})})
        items = getattr(scene, _ARRAYS[kind])
        if index >= len(items):
            raise UserError(f"{key}: the scene has {len(items)} {_ARRAYS[kind]}")
        if kind == "mesh" and name.startswith("material["):  # one file material (core/mesh_materials.py)
            from ..core.mesh_materials import with_material_value

            changed = with_material_value(items[index], name, value)
            return dataclasses.replace(scene, **{_ARRAYS[kind]: (*items[:index], changed, *items[index + 1 :])})
        if name not in FIELDS[kind]:
            raise UserError(f"{key}: the panel does not edit {kind} {name}")
        changed = dataclasses.replace(items[index], **{name: value})
        return dataclasses.replace(scene, **{_ARRAYS[kind]: (*items[:index], changed, *items[index + 1 :])})
    except SceneError as e:
        problem = e.problem or str(e)
        raise SceneError(f"{key}: {problem}", key=key, problem=problem) from None


def apply_edits(scene: Scene, edits: Iterable[tuple[str, Any]]) -> Scene:
    """`scene` with each (key, value) of `edits` applied in order by apply_edit; the first refused one raises."""
    for key, value in edits:
        scene = apply_edit(scene, key, value)
    return scene


def check_event(ev: list) -> str | None:
    """What is wrong with a panel event read from a recording, or None (its value's scene rules are
    checked when it is applied: a rejected edit is rejected in the replay as it was live)."""
    kind, args = ev[0], ev[1:]
    if kind == "edit":
        if len(args) != 2:
            return "'edit' needs a scene key and a value"
        try:
            parse_key(args[0])
        except UserError as e:
            return f"'edit': {e}"
    elif kind == "set":
        if len(args) != 2 or args[0] not in SETTINGS:
            return f"'set' needs one of {', '.join(SETTINGS)} and a value"
        ok, wanted = SETTINGS[args[0]]
        if not ok(args[1]):
            return f"'set' {args[0]}: must be {wanted}"
    elif kind == "revert":
        if args:
            return "'revert' takes no arguments"
    elif kind in INSPECT_KINDS:
        return check_inspect_event(ev)
    else:
        return f"unknown event '{one_line(str(kind), 40)}'"
    return None


EVENT_KINDS = ("edit", "set", "revert", *INSPECT_KINDS)  # the ray inspector's: app/inspection.py


@dataclass(frozen=True)
class Selection:
    """The object the panel shows: ('sphere', 0), ('plane', 1), ('light', 0), ('mesh', 0), or nothing."""

    kind: str | None = None
    index: int = 0

    def valid_in(self, scene: Scene) -> bool:
        return self.kind in _ARRAYS and self.index < len(getattr(scene, _ARRAYS[self.kind]))


@dataclass(frozen=True)
class SaveResult:
    saved: bool
    message: str  # one line for the panel
    exists: bool = False  # not saved because the file exists: ask, then save_as(..., overwrite=True)


class SceneEditor:
    """The scene the panel edits, next to the scene the file on disk holds.

    `scene` is what the window draws; `disk` the last scene loaded from `path`.  Unsaved edits are
    `scene != disk`.  A change on disk while edits are unsaved keeps the edits and says so in
    `notice`; Revert takes the file's scene.
    """

    def __init__(self, scene: Scene, path: str | Path | None = None) -> None:
        self.scene = self.disk = scene
        self.path = Path(path) if path is not None else None
        self.error = ""  # the last rejected edit, one line; cleared by the next good one
        self.notice = ""  # the changed-on-disk line, cleared by revert or save
        self.selection = Selection("sphere", 0) if scene.spheres else Selection()

    @property
    def dirty(self) -> bool:
        return self.scene != self.disk

    def edit(self, key: str, value: Any) -> bool:
        """Apply one edit; False (and `error` set) if the scene's rules reject it."""
        try:
            self.scene = apply_edit(self.scene, key, from_json(value))
        except UserError as e:
            self.error = one_line(str(e), 200)
            return False
        self.error = ""
        return True

    def revert(self) -> None:
        self.scene, self.error, self.notice = self.disk, "", ""
        if not self.selection.valid_in(self.scene):
            self.selection = Selection()

    def disk_changed(self, scene: Scene) -> bool:
        """The file on disk now holds `scene`.  Without unsaved edits it becomes the edited scene
        (True); with them the edits stay (False) and `notice` says so in one line."""
        if not self.dirty:
            self.scene = self.disk = scene
            self.notice = ""
            if not self.selection.valid_in(scene):
                self.selection = Selection()
            return True
        self.disk = scene
        name = self.path.name if self.path is not None else "the scene file"
        self.notice = f"{name} changed on disk; keeping your unsaved edits (Revert loads the file)"
        return False

    def save_as(self, path: str | Path, overwrite: bool = False) -> SaveResult:
        """Write the edited scene as TOML (atomically, through save_scene); an existing file only
        with `overwrite`.  Saving to the scene's own file makes the edits the disk's scene."""
        from ..core.writer import save_scene

        p = Path(path)
        shown = one_line(str(p), 200)
        if p.suffix.lower() != ".toml":
            return SaveResult(False, f"{shown}: a scene file ends in .toml")
        if p.is_dir():
            return SaveResult(False, f"{shown}: is a folder")
        if p.exists() and not overwrite:
            return SaveResult(False, f"{shown} exists: choose Overwrite to replace it", exists=True)
        try:
            save_scene(self.scene, p)
        except UserError as e:
            return SaveResult(False, one_line(str(e), 200))
        if self.path is not None and _same_file(p, self.path):
            self.disk, self.notice = self.scene, ""
        return SaveResult(True, f"saved {shown}")


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def from_json(value: Any) -> Any:
    """A value as a recording holds it (lists) as the dataclasses take it (tuples normalise anyway)."""
    return tuple(value) if isinstance(value, list) else value


def to_json(value: Any) -> Any:
    """A scene value as an event holds it: tuples as lists, floats as Python floats."""
    if isinstance(value, tuple):
        return [to_json(v) for v in value]
    if isinstance(value, float):
        return float(value)
    return value
