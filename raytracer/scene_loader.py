"""Read a TOML scene file into a validated, frozen `Scene` (format: docs/scene-format.md).

Every problem becomes one `UserError` line naming the file, the key and what is wrong.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import UserError
from .scene import Camera, Light, Plane, Render, Scene, Sky, Sphere, Vec3

MAX_SPHERES = 256  # uniform-array capacity of the shader (docs/scene-format.md)
MAX_PLANES = 16
MAX_LIGHTS = 16
MAX_BOUNCES = 32
MAX_PIXELS = 16384  # per side; GL_MAX_TEXTURE_SIZE on llvmpipe

_MISSING = object()


class _Table:
    """One TOML table being read: hands out checked values and rejects what is left over."""

    def __init__(self, file: str, path: str, data: Any) -> None:
        self.file, self.path = file, path
        if not isinstance(data, dict):
            self.fail(path, f"must be a table, got {_kind(data)}")
        self.data: dict[str, Any] = data
        self.used: set[str] = set()

    def fail(self, key: str, problem: str) -> None:
        raise UserError(f"{self.file}: {key}: {problem}")

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def get(self, name: str, convert: Callable[[str, Any], Any], default: Any = _MISSING) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is _MISSING:
                self.fail(self.key(name), "is required but missing")
            return default
        return convert(self.key(name), self.data[name])

    def finish(self, allowed: tuple[str, ...]) -> None:
        for name in self.data:
            if name not in self.used:
                close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (allowed: {', '.join(allowed)})"
                self.fail(self.key(name), f"unknown key{hint}")


def _kind(value: Any) -> str:
    return {bool: "a boolean", str: "a string", list: "an array", dict: "a table"}.get(
        type(value), type(value).__name__
    )


class _Reader:
    """Value converters bound to one file, so each message can name it."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, problem: str) -> None:
        raise UserError(f"{self.file}: {key}: {problem}")

    def number(self, key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, got {_kind(value)}")
        if not math.isfinite(value):
            self.fail(key, f"must be finite, got {value}")
        return float(value)

    def integer(self, key: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be an integer, got {_kind(value)}")
        return int(value)

    def vec3(self, key: str, value: Any) -> Vec3:
        if not isinstance(value, list) or len(value) != 3:
            self.fail(key, f"must be an array of 3 numbers, got {_describe(value)}")
        x, y, z = (self.number(f"{key}[{i}]", v) for i, v in enumerate(value))
        return (x, y, z)

    def colour(self, key: str, value: Any) -> Vec3:
        c = self.vec3(key, value)
        if min(c) < 0.0:
            self.fail(key, f"colour components must be >= 0, got {list(c)}")
        return c

    def scalar_or_colour(self, key: str, value: Any) -> Vec3:
        if isinstance(value, list):
            return self.colour(key, value)
        v = self.number(key, value)
        if v < 0.0:
            self.fail(key, f"must be >= 0, got {v}")
        return (v, v, v)

    def in_range(self, lo: float, hi: float, lo_open: bool = False, hi_open: bool = False):
        def convert(key: str, value: Any) -> float:
            v = self.number(key, value)
            if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
                lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"
                self.fail(key, f"must be in {lb}{_fmt(lo)}, {_fmt(hi)}{rb}, got {v}")
            return v

        return convert

    def int_range(self, lo: int, hi: int):
        def convert(key: str, value: Any) -> int:
            v = self.integer(key, value)
            if not lo <= v <= hi:
                self.fail(key, f"must be an integer in [{lo}, {hi}], got {v}")
            return v

        return convert

    def positive(self, key: str, value: Any) -> float:
        v = self.number(key, value)
        if v <= 0.0:
            self.fail(key, f"must be > 0, got {v}")
        return v

    def nonzero_vec3(self, key: str, value: Any) -> Vec3:
        v = self.vec3(key, value)
        length2 = sum(c * c for c in v)
        if not (length2 > 0.0 and math.isfinite(length2)):
            self.fail(key, f"must be a non-zero vector of finite length, got {list(v)}")
        return v


def _fmt(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:g}"


def _describe(value: Any) -> str:
    return f"{len(value)} elements" if isinstance(value, list) else _kind(value)


_TOP_KEYS = ("camera", "render", "sky", "sphere", "plane", "light")
_CAMERA_KEYS = ("position", "yaw", "pitch", "fov")
_RENDER_KEYS = ("width", "height", "max_bounces", "ambient")
_SKY_KEYS = ("zenith", "horizon")
_SPHERE_KEYS = ("position", "radius", "color", "reflectivity", "transparency", "absorption", "ior")
_PLANE_KEYS = ("position", "normal", "color", "reflectivity", "checker_color", "checker_size")
_LIGHT_KEYS = ("position", "color", "orbit_speed", "orbit_center")


def parse_scene(data: dict[str, Any], file: str = "<scene>") -> Scene:
    """Validate a parsed TOML document into a Scene."""
    r = _Reader(file)
    top = _Table(file, "", data)
    unit = r.in_range(0.0, 1.0)

    def table(name: str) -> _Table:
        return _Table(file, name, top.get(name, lambda k, v: v, {}))

    def array(name: str, limit: int) -> list[_Table]:
        items = top.get(name, lambda k, v: v, [])
        if not isinstance(items, list):
            top.fail(name, f"must be an array of tables ([[{name}]]), got {_kind(items)}")
        if len(items) > limit:
            top.fail(name, f"at most {limit} are supported, got {len(items)}")
        return [_Table(file, f"{name}[{i}]", item) for i, item in enumerate(items)]

    cam_t = table("camera")
    d = Camera()
    camera = Camera(
        position=cam_t.get("position", r.vec3, d.position),
        yaw=cam_t.get("yaw", r.number, d.yaw),
        pitch=cam_t.get("pitch", r.number, d.pitch),
        fov=cam_t.get("fov", r.in_range(0.0, 180.0, lo_open=True, hi_open=True), d.fov),
    )
    cam_t.finish(_CAMERA_KEYS)

    ren_t = table("render")
    dr = Render()
    render = Render(
        width=ren_t.get("width", r.int_range(1, MAX_PIXELS), dr.width),
        height=ren_t.get("height", r.int_range(1, MAX_PIXELS), dr.height),
        max_bounces=ren_t.get("max_bounces", r.int_range(0, MAX_BOUNCES), dr.max_bounces),
        ambient=ren_t.get("ambient", r.scalar_or_colour, dr.ambient),
    )
    ren_t.finish(_RENDER_KEYS)

    sky_t = table("sky")
    ds = Sky()
    sky = Sky(zenith=sky_t.get("zenith", r.colour, ds.zenith), horizon=sky_t.get("horizon", r.colour, ds.horizon))
    sky_t.finish(_SKY_KEYS)

    spheres = []
    for t in array("sphere", MAX_SPHERES):
        dsp = Sphere(position=(0.0, 0.0, 0.0), radius=1.0)
        spheres.append(
            Sphere(
                position=t.get("position", r.vec3),
                radius=t.get("radius", r.positive),
                color=t.get("color", r.colour, dsp.color),
                reflectivity=t.get("reflectivity", unit, dsp.reflectivity),
                transparency=t.get("transparency", unit, dsp.transparency),
                absorption=t.get("absorption", r.scalar_or_colour, dsp.absorption),
                ior=t.get("ior", r.positive, dsp.ior),
            )
        )
        t.finish(_SPHERE_KEYS)

    planes = []
    for t in array("plane", MAX_PLANES):
        dp = Plane(position=(0.0, 0.0, 0.0))
        planes.append(
            Plane(
                position=t.get("position", r.vec3),
                normal=t.get("normal", r.nonzero_vec3, dp.normal),
                color=t.get("color", r.colour, dp.color),
                reflectivity=t.get("reflectivity", unit, dp.reflectivity),
                checker_color=t.get("checker_color", r.colour, None),
                checker_size=t.get("checker_size", r.positive, dp.checker_size),
            )
        )
        t.finish(_PLANE_KEYS)

    lights = []
    for t in array("light", MAX_LIGHTS):
        dl = Light(position=(0.0, 0.0, 0.0))
        lights.append(
            Light(
                position=t.get("position", r.vec3),
                color=t.get("color", r.colour, dl.color),
                orbit_speed=t.get("orbit_speed", r.number, dl.orbit_speed),
                orbit_center=t.get("orbit_center", r.vec3, dl.orbit_center),
            )
        )
        t.finish(_LIGHT_KEYS)

    top.finish(_TOP_KEYS)
    return Scene(camera, render, sky, tuple(spheres), tuple(planes), tuple(lights), source=file)


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file; any problem is a one-line UserError."""
    name = str(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except IsADirectoryError:
        raise UserError(f"{name}: is a directory, not a scene file") from None
    except FileNotFoundError:
        raise UserError(f"{name}: no such file") from None
    except OSError as e:
        raise UserError(f"{name}: cannot read: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise UserError(f"{name}: not UTF-8 text (byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise UserError(f"{name}: malformed TOML: {e}") from None
    return parse_scene(data, Path(name).as_posix())
