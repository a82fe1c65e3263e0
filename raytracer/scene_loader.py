"""Read a TOML scene file into a validated, frozen `Scene` (format: docs/scene-format.md).

Every problem becomes one `UserError` line naming the file, the key and what is wrong; nothing a
file holds can raise anything else (docs/robustness.md): the file is opened without blocking and
must be a regular file of at most MAX_SCENE_BYTES, numbers must be finite and within
MAX_MAGNITUDE, and keys are escaped and shortened before they are quoted in a message.
"""

from __future__ import annotations

import difflib
import errno
import math
import os
import re
import stat
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import UserError, one_line
from .scene import Camera, Light, Plane, Render, Scene, Sky, Sphere, Vec3

MAX_SPHERES = 10_000  # past shader_source.BVH_MIN_SPHERES the shader traverses a BVH (docs/performance.md)
MAX_PLANES = 16
MAX_LIGHTS = 16
MAX_BOUNCES = 32
MAX_PIXELS = 16384  # per side; GL_MAX_TEXTURE_SIZE on llvmpipe
# A 256-sphere scene is ~20 KiB (10,000 spheres ~0.75 MiB).  tomllib parses 1-3 MB/s, so the
# slowest 16 MiB document (one long array of "1,") takes ~20 s: slow, but never a hang.
MAX_SCENE_BYTES = 16 * 2**20
# Every number's magnitude: squares of camera-relative positions (1e18) stay far inside float32
# (3.4e38) in the shader, and orbit_speed * --time (both <= 1e9) stays a finite angle.
MAX_MAGNITUDE = 1e9
MIN_POSITIVE = 1e-9  # radius, ior, checker_size: 1 / MIN_POSITIVE is within float32 as well

_MISSING = object()


class _Table:
    """One TOML table being read: hands out checked values and rejects what is left over."""

    def __init__(self, file: str, path: str, data: Any) -> None:
        self.file, self.path = file, path
        if not isinstance(data, dict):
            self.fail(path or "(top level)", f"must be a table, got {_kind(data)}")
        self.data: dict[str, Any] = data
        self.used: set[str] = set()

    def fail(self, key: str, problem: str) -> None:
        raise UserError(f"{self.file}: {key}: {problem}")

    def key(self, name: str) -> str:
        return f"{self.path}.{_key_text(name)}" if self.path else _key_text(name)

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


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]{1,64}")


def _key_text(name: str) -> str:
    """A TOML key as a message shows it: bare keys as they are, others quoted, escaped and shortened."""
    if _BARE_KEY.fullmatch(name):
        return name
    short = name if len(name) <= 40 else name[:40] + "..."
    return '"' + one_line(short).replace('"', '\\"') + '"'


def _show(value: Any) -> str:
    """A number for a message; an integer too long to print (or to read) is described, not printed."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        digits = int(abs(value).bit_length() * 0.30103) + 1
        return f"an integer of about {digits} digits"
    return f"{value}"


class _Reader:
    """Value converters bound to one file, so each message can name it."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, problem: str) -> None:
        raise UserError(f"{self.file}: {key}: {problem}")

    def number(self, key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, got {_kind(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            self.fail(key, f"must be finite, got {value}")
        if not -MAX_MAGNITUDE <= value <= MAX_MAGNITUDE:  # exact for any int: no OverflowError
            self.fail(key, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {_show(value)}")
        return float(value)

    def boolean(self, key: str, value: Any) -> bool:
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {_kind(value)}")
        return value

    def integer(self, key: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be an integer, got {_kind(value)}")
        return value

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
                self.fail(key, f"must be an integer in [{lo}, {hi}], got {_show(v)}")
            return v

        return convert

    def positive(self, key: str, value: Any) -> float:
        v = self.number(key, value)
        if v <= 0.0:
            self.fail(key, f"must be > 0, got {v}")
        if v < MIN_POSITIVE:
            self.fail(key, f"must be at least {MIN_POSITIVE:g}, got {v}")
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
_RENDER_KEYS = ("width", "height", "max_bounces", "ambient", "indirect")
_SKY_KEYS = ("zenith", "horizon")
_SPHERE_KEYS = ("position", "radius", "color", "reflectivity", "transparency", "absorption", "ior")
_PLANE_KEYS = ("position", "normal", "color", "reflectivity", "checker_color", "checker_size")
_LIGHT_KEYS = ("position", "color", "orbit_speed", "orbit_center", "radius")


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
        indirect=ren_t.get("indirect", r.boolean, dr.indirect),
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
                radius=t.get("radius", r.in_range(0.0, MAX_MAGNITUDE), dl.radius),
            )
        )
        t.finish(_LIGHT_KEYS)

    top.finish(_TOP_KEYS)
    return Scene(camera, render, sky, tuple(spheres), tuple(planes), tuple(lights), source=file)


def _read(path: str | os.PathLike[str], name: str) -> bytes:
    """The bytes of a regular file of at most MAX_SCENE_BYTES; anything else is a one-line UserError.

    O_NONBLOCK makes opening a FIFO return at once (a plain open() would wait for a writer);
    the fstat check then refuses FIFOs, devices (/dev/zero would never end) and sockets.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise UserError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise UserError(f"{name}: is a directory, not a scene file") from None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise UserError(f"{name}: cannot read: a loop of symbolic links") from None
        raise UserError(f"{name}: cannot read: {e.strerror or e}") from None
    except ValueError:  # a NUL byte in the name
        raise UserError(f"{name}: not a valid file name") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise UserError(f"{name}: is a directory, not a scene file")
        if not stat.S_ISREG(st.st_mode):
            raise UserError(f"{name}: not a regular file (a pipe, device or socket cannot be a scene)")
        if st.st_size > MAX_SCENE_BYTES:
            raise UserError(f"{name}: too large for a scene file ({st.st_size} bytes, at most {MAX_SCENE_BYTES})")
        chunks, total = [], 0
        while True:  # read to the end, but never more than the cap (a file may grow while read)
            chunk = os.read(fd, min(1 << 20, MAX_SCENE_BYTES + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > MAX_SCENE_BYTES:
                raise UserError(f"{name}: too large for a scene file (more than {MAX_SCENE_BYTES} bytes)")
        return b"".join(chunks)
    except OSError as e:
        raise UserError(f"{name}: cannot read: {e.strerror or e}") from None
    finally:
        os.close(fd)


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file; any problem is a one-line UserError."""
    name = one_line(os.fsdecode(path))
    raw = _read(path, name)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        raise UserError(f"{name}: not UTF-8 text (line {line}, byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise UserError(f"{name}: malformed TOML: {one_line(str(e))}") from None
    except RecursionError:
        raise UserError(f"{name}: malformed TOML: arrays or tables nested too deeply") from None
    except ValueError as e:  # e.g. an integer literal over Python's 4300-digit conversion limit
        raise UserError(f"{name}: malformed TOML: {one_line(str(e), 200)}") from None
    return parse_scene(data, Path(name).as_posix())
