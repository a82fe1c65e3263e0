"""Read a TOML scene file into a validated, frozen `Scene` (format: docs/scene-format.md).

Every problem becomes one `SceneError` line naming the file, the key and what is wrong; nothing a
file holds can raise anything else (docs/robustness.md): the file is opened without blocking and
must be a regular file of at most MAX_SCENE_BYTES, numbers must be finite and within
MAX_MAGNITUDE, and keys are escaped and shortened before they are quoted in a message.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import re
import tomllib
from pathlib import Path
from typing import Any, NoReturn, TypeVar

from ..errors import SceneError, one_line, path_argument
from . import rules
from .files import read_capped
from .mesh_materials import MATERIAL_KEYS
from .rules import MAX_LIGHTS, MAX_MESHES, MAX_PLANES, MAX_SPHERES
from .scene import Camera, Light, Mesh, Plane, Render, Scene, Sky, Sphere

# A 256-sphere scene is ~20 KiB (10,000 spheres ~0.75 MiB).  tomllib parses 1-3 MB/s, so the
# slowest 16 MiB document (one long array of "1,") takes ~20 s: slow, but never a hang.
MAX_SCENE_BYTES = 16 * 2**20


class _Table:
    """One TOML table being read: builds its dataclass, naming the file and key in every message."""

    def __init__(self, file: str, path: str, data: Any) -> None:
        self.file, self.path = file, path
        if not isinstance(data, dict):
            self.fail(path or "(top level)", f"must be a table, got {rules.kind(data)}")
        self.data: dict[str, Any] = data

    def fail(self, key: str, problem: str) -> NoReturn:
        raise SceneError(f"{self.file}: {key}: {problem}", key=key, problem=problem)

    def key(self, name: str) -> str:
        return f"{self.path}.{_key_text(name)}" if self.path else _key_text(name)

    def get(self, name: str, default: Any) -> Any:
        return self.data.get(name, default)

    def build(self, cls: type[T], **extra: Any) -> T:
        """`cls` from this table's keys: a missing required key, a value breaking its rule
        (scene_rules, run by the dataclass) or an unknown key is a SceneError naming the key."""
        names = _keys(cls)
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            if f.name in names and f.name not in self.data and _required(f):
                self.fail(self.key(f.name), "is required but missing")
        try:
            obj = cls(**{name: self.data[name] for name in names if name in self.data}, **extra)
        except SceneError as e:
            assert e.key is not None
            self.fail(f"{self.path}.{e.key}" if self.path else e.key, e.problem or "")
        self.finish(names)
        return obj

    def finish(self, allowed: tuple[str, ...]) -> None:
        for name in self.data:
            if name not in allowed:
                close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (allowed: {', '.join(allowed)})"
                self.fail(self.key(name), f"unknown key{hint}")


T = TypeVar("T")


def _required(f: dataclasses.Field) -> bool:
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


def _keys(cls: type) -> tuple[str, ...]:
    """A table's TOML keys: its dataclass's fields (the Scene's own `source` and a Mesh's loaded
    `geometry`, marked metadata={"key": False}, are no keys)."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.name != "source" and f.metadata.get("key", True))


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]{1,64}")


def _key_text(name: str) -> str:
    """A TOML key as a message shows it: bare keys as they are, others quoted, escaped and shortened."""
    if _BARE_KEY.fullmatch(name):
        return name
    short = name if len(name) <= 40 else name[:40] + "..."
    return '"' + one_line(short).replace('"', '\\"') + '"'


_TOP_KEYS = ("camera", "render", "sky", "sphere", "plane", "light", "mesh")
_CAMERA_KEYS = _keys(Camera)
_RENDER_KEYS = _keys(Render)
_SKY_KEYS = _keys(Sky)
_SPHERE_KEYS = _keys(Sphere)
_PLANE_KEYS = _keys(Plane)
_LIGHT_KEYS = _keys(Light)
_MESH_KEYS = _keys(Mesh)


def parse_scene(data: dict[str, Any], file: str = "<scene>", base_dir: str | None = None) -> Scene:
    """Validate a parsed TOML document into a Scene.  A mesh's relative `file` is read from `base_dir`
    (default: the folder of `file`; for "<scene>" the working folder)."""
    top = _Table(file, "", data)
    if base_dir is None:
        base_dir = "" if file == "<scene>" else os.path.dirname(file)

    def table(name: str, cls: type[T]) -> T:
        return _Table(file, name, top.get(name, {})).build(cls)

    def array(name: str, cls: type[T], limit: int) -> tuple[T, ...]:
        items = top.get(name, [])
        if not isinstance(items, list):
            top.fail(name, f"must be an array of tables ([[{name}]]), got {rules.kind(items)}")
        try:
            rules.count(name, len(items), limit)  # before reading a single item
        except rules.Invalid as e:
            top.fail(e.key, e.problem)
        build = _mesh if cls is Mesh else lambda t: t.build(cls)
        return tuple(build(_Table(file, f"{name}[{i}]", item)) for i, item in enumerate(items))

    def _mesh(t: _Table) -> Mesh:
        """A [[mesh]] table: keys checked before the model file is read (which may take seconds);
        `file` is required here (a Mesh from Python may hold arrays instead) and relative to base_dir."""
        t.finish(_MESH_KEYS)
        if "file" not in t.data:
            t.fail(t.key("file"), "is required but missing")
        name = t.data["file"]
        if isinstance(name, str) and name and not os.path.isabs(name):
            t.data = {**t.data, "file": os.path.join(base_dir, name)}
        if "materials" in t.data:  # its message names the model file too, as every file-material problem does
            try:
                rules.choice("file", "scene")(t.key("materials"), t.data["materials"])
            except rules.Invalid as e:
                t.fail(e.key, f"{e.problem} (model file {rules.show(name)})")
        keys = tuple(k for k in MATERIAL_KEYS if k in t.data)
        return t.build(Mesh, overrides=keys)  # the keys set here win over the file's values

    sky_data = top.get("sky", {})
    if isinstance(sky_data, dict) and isinstance(sky_data.get("image"), str) and sky_data["image"]:
        if not os.path.isabs(sky_data["image"]):  # [sky] image is relative to the scene file, as a mesh's file
            top.data = {**top.data, "sky": {**sky_data, "image": os.path.join(base_dir, sky_data["image"])}}
    camera, render, sky = table("camera", Camera), table("render", Render), table("sky", Sky)
    spheres = array("sphere", Sphere, MAX_SPHERES)
    planes = array("plane", Plane, MAX_PLANES)
    lights = array("light", Light, MAX_LIGHTS)
    top.finish(_TOP_KEYS)  # before the meshes: their files may take seconds to read
    meshes = array("mesh", Mesh, MAX_MESHES)
    from .mesh_materials import texture_budget_problem

    if (problem := texture_budget_problem(meshes)) is not None:  # one texture array for the whole scene
        top.fail("mesh", problem)
    return Scene(camera, render, sky, spheres, planes, lights, meshes, source=file)


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file; any problem is a one-line SceneError."""
    name = one_line(os.fsdecode(path_argument("load_scene", path, SceneError)))
    raw = read_capped(path, name, "scene", MAX_SCENE_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        raise SceneError(f"{name}: not UTF-8 text (line {line}, byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{name}: malformed TOML: {one_line(str(e))}") from None
    except RecursionError:
        raise SceneError(f"{name}: malformed TOML: arrays or tables nested too deeply") from None
    except ValueError as e:  # e.g. an integer literal over Python's 4300-digit conversion limit
        raise SceneError(f"{name}: malformed TOML: {one_line(str(e), 200)}") from None
    return parse_scene(data, Path(name).as_posix(), base_dir=os.path.dirname(os.fsdecode(path)))
