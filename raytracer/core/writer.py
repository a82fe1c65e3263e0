"""Write a Scene back as a TOML scene file that `load_scene` reads to an equal Scene.

The document has the loader's shape (docs/scene-format.md): tables [camera], [render], [sky] and
arrays of tables [[sphere]], [[plane]], [[light]], every key written out (defaults too), so a saved
file shows all that the render uses.  Keys are the dataclass field names, so a new scene field is
written without a change here.  Floats are written by `repr`, which reads back to the same double.
"""

from __future__ import annotations

import dataclasses
import os
import re
from typing import Any

import tomli_w

from ..errors import UserError, path_argument
from .scene import Scene

# Scene field -> the TOML array-of-tables name the loader reads.
_ARRAYS = {"spheres": "sphere", "planes": "plane", "lights": "light"}


def _table(obj: Any) -> dict[str, Any]:
    """A dataclass as a TOML table: tuples become arrays, None (a key left out) is not written."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if value is not None:
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """`scene` as the TOML document the loader reads (`parse_scene(scene_to_dict(s)) == s`)."""
    if not isinstance(scene, Scene):
        raise UserError(f"scene_to_dict: expected a Scene, got {type(scene).__name__}")
    doc: dict[str, Any] = {}
    for f in dataclasses.fields(scene):
        value = getattr(scene, f.name)
        if f.name in _ARRAYS:
            if value:
                doc[_ARRAYS[f.name]] = [_table(item) for item in value]
        elif dataclasses.is_dataclass(value):
            doc[f.name] = _table(value)
    return doc


# tomli-w puts each array element on its own line; a scene's arrays hold only numbers, so
# `[\n    1.0,\n    2.0,\n]` can be folded to `[1.0, 2.0]` without touching any string.
_NUMBER_ARRAY = re.compile(r"\[\n((?:[ \t]+[-+0-9.eEinfa_x]+,\n)+)[ \t]*\]")


def scene_to_toml(scene: Scene) -> str:
    """The text `save_scene` writes."""
    text = tomli_w.dumps(scene_to_dict(scene))
    text = _NUMBER_ARRAY.sub(lambda m: "[" + ", ".join(v.strip().rstrip(",") for v in m[1].splitlines()) + "]", text)
    return "# Written by raytracer.save_scene; format: docs/scene-format.md\n\n" + text


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write `scene` to `path` as TOML, atomically: a reader sees the old file or the whole new one.
    A path that cannot be written is a one-line UserError."""
    from .image_io import write_atomic

    write_atomic(path_argument("save_scene", path), scene_to_toml(scene).encode("utf-8"), "save_scene")
