"""Write a Scene back as a TOML scene file that `load_scene` reads to an equal Scene.

The document has the loader's shape (docs/scene-format.md): tables [camera], [render], [sky] and
arrays of tables [[sphere]], [[plane]], [[light]], [[mesh]], every key written out (defaults too), so a
saved file shows all that the render uses.  Keys are the dataclass field names, so a new scene field is
written without a change here.  Floats are written by `repr`, which reads back to the same double.

A mesh is written as its `file`: relative to the folder the scene is written to (absolute when there is
no such folder, as for `scene_to_dict(scene)`, or no relative path, as across Windows drives).  A mesh
made from arrays has no file and is refused: `mesh.with_file("x.ply")` writes its geometry first.
"""

from __future__ import annotations

import dataclasses
import os
import re
from typing import Any

import tomli_w

from ..errors import UserError, path_argument
from .mesh_materials import MATERIAL_KEYS, overridden, uses_file
from .scene import Mesh, Scene

# Scene field -> the TOML array-of-tables name the loader reads.
_ARRAYS = {"spheres": "sphere", "planes": "plane", "lights": "light", "meshes": "mesh"}


def _table(obj: Any) -> dict[str, Any]:
    """A dataclass as a TOML table: tuples become arrays, None (a key left out) and fields that are no
    key (metadata key=False: a Mesh's geometry) are not written."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if value is not None and f.metadata.get("key", True):
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def _mesh_file(mesh: Mesh, i: int, folder: str | None) -> str:
    """The `file` to write: relative to `folder` (the saved scene's), else absolute; POSIX separators."""
    if mesh.file is None:
        raise UserError(
            f"cannot write mesh[{i}]: it was made from arrays and has no file to refer to; "
            "write its geometry first with mesh.with_file('name.ply')"
        )
    return _relative_file(mesh.file, folder)


def scene_to_dict(scene: Scene, folder: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """`scene` as the TOML document the loader reads (`parse_scene(scene_to_dict(s)) == s`); mesh files
    relative to `folder` (where the document will be written), else absolute."""
    if not isinstance(scene, Scene):
        raise UserError(f"scene_to_dict: expected a Scene, got {type(scene).__name__}")
    folder = None if folder is None else os.fsdecode(folder)
    doc: dict[str, Any] = {}
    for f in dataclasses.fields(scene):
        value = getattr(scene, f.name)
        if f.name in _ARRAYS:
            if value:
                doc[_ARRAYS[f.name]] = [_table(item) for item in value]
        elif dataclasses.is_dataclass(value):
            doc[f.name] = _table(value)
    for i, (mesh, table) in enumerate(zip(scene.meshes, doc.get("mesh", []), strict=True)):
        table["file"] = _mesh_file(mesh, i, folder)
        table.pop("material", None)
        if mesh.material:  # [mesh.material.NAME] tables
            table["material"] = {
                n: {k: list(v) if isinstance(v, tuple) else v for k, v in kv} for n, kv in mesh.material
            }
        if uses_file(mesh):  # file materials: only the keys that override them, so the file's come back
            keep = overridden(mesh)
            for key in MATERIAL_KEYS:
                if key not in keep:
                    table.pop(key, None)
    if scene.sky.image is not None:  # the environment map's file, as a mesh's
        doc["sky"]["image"] = _relative_file(scene.sky.image, folder)
    elif scene.sky.environment is not None:
        raise UserError(
            "cannot write [sky]: its environment map was made from arrays and has no file to refer to; "
            "write it as .exr or .hdr first and set Sky.image"
        )
    return doc


def _relative_file(name: str, folder: str | None) -> str:
    """A file the scene refers to: relative to `folder` (the saved scene's), else absolute; POSIX separators."""
    target = os.path.abspath(name)
    if folder is not None:
        try:
            target = os.path.relpath(target, os.path.abspath(folder))
        except ValueError:  # another drive (Windows): no relative path
            pass
    return target.replace(os.sep, "/")


# tomli-w puts each array element on its own line; a scene's arrays hold only numbers, so
# `[\n    1.0,\n    2.0,\n]` can be folded to `[1.0, 2.0]` without touching any string.
_NUMBER_ARRAY = re.compile(r"\[\n((?:[ \t]+[-+0-9.eEinfa_x]+,\n)+)[ \t]*\]")


def scene_to_toml(scene: Scene, folder: str | os.PathLike[str] | None = None) -> str:
    """The text `save_scene` writes (mesh files relative to `folder`)."""
    text = tomli_w.dumps(scene_to_dict(scene, folder))
    text = _NUMBER_ARRAY.sub(lambda m: "[" + ", ".join(v.strip().rstrip(",") for v in m[1].splitlines()) + "]", text)
    return "# Written by raytracer.save_scene; format: docs/scene-format.md\n\n" + text


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write `scene` to `path` as TOML, atomically: a reader sees the old file or the whole new one.
    A path that cannot be written is a one-line UserError."""
    from .image_io import write_atomic

    path = path_argument("save_scene", path)
    folder = os.path.dirname(os.path.abspath(os.fsdecode(path)))
    write_atomic(path, scene_to_toml(scene, folder).encode("utf-8"), "save_scene")
