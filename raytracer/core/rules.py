"""What a valid scene value is: one rule per kind of field, shared by the dataclasses and the loader.

The scene dataclasses (raytracer/core/scene.py) run these rules on construction, so a Scene built in
Python, edited with `dataclasses.replace` or read from TOML obeys the same limits and gets the
same problem text.  A rule takes (key, value) and returns the value normalised (ints to float,
lists to tuples) or raises `Invalid(key, problem)`; the caller adds where the value came from:
`Sphere.radius: ...` for a Python object, `file.toml: sphere[0].radius: ...` for the loader.

Nothing here imports OpenGL or numpy.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable
from typing import Any

MAX_SPHERES = 10_000  # past shader_source.BVH_MIN_SPHERES the shader traverses a BVH (docs/performance.md)
MAX_PLANES = 16
MAX_LIGHTS = 16
MAX_MESHES = 64  # [[mesh]] tables; each up to raytracer.core.mesh.MAX_TRIANGLES triangles
MAX_BOUNCES = 32
MAX_PIXELS = 16384  # per side; GL_MAX_TEXTURE_SIZE on llvmpipe
# Every number's magnitude: squares of camera-relative positions (1e18) stay far inside float32
# (3.4e38) in the shader, and orbit_speed * --time (both <= 1e9) stays a finite angle.
MAX_MAGNITUDE = 1e9
MAX_SPP = 1 << 16  # samples per pixel: --spp, the window's --max-samples, the API's spp
MAX_SEED = 2**32 - 1  # the Monte Carlo seed: --seed, a record's seed, the API's seed
MAX_FIRST_SAMPLE = 2**32 - MAX_SPP  # --first-sample / first_sample: the shader's uint sample index never wraps
VIEWS = ("shaded", "normals", "id", "distance", "bounces", "fresnel", "albedo")  # index = VIEW define in views.glsl
MIN_POSITIVE = 1e-9  # radius, ior, checker_size: 1 / MIN_POSITIVE is within float32 as well

Rule = Callable[[str, Any], Any]


class Invalid(Exception):
    """One value broke its rule: `key` is the field (with an index, e.g. 'position[1]'), `problem` the text."""

    def __init__(self, key: str, problem: str) -> None:
        super().__init__(f"{key}: {problem}")
        self.key, self.problem = key, problem


def kind(value: Any) -> str:
    """How a message names the type of a wrong value."""
    return {bool: "a boolean", str: "a string", list: "an array", tuple: "an array", dict: "a table"}.get(
        type(value), type(value).__name__
    )


def show(value: Any) -> str:
    """A number for a message; an integer too long to print (or to read) is described, not printed."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        digits = int(abs(value).bit_length() * 0.30103) + 1
        return f"an integer of about {digits} digits"
    return f"{value}"


def _fmt(x: float) -> str:
    """A range bound for a message (inf stays inf)."""
    return "inf" if math.isinf(x) else f"{x:g}"


def _is_array(value: Any) -> bool:
    """A TOML array, a tuple, or anything array-like with a length (a numpy vector)."""
    return isinstance(value, (list, tuple)) or (
        hasattr(value, "__len__") and hasattr(value, "__getitem__") and not isinstance(value, (str, bytes, dict))
    )


def _describe(value: Any) -> str:
    """An array by its length, anything else by its type."""
    return f"{len(value)} elements" if _is_array(value) else kind(value)


def number(key: str, value: Any) -> float:
    """A finite real within +-MAX_MAGNITUDE, as float (a bool is no number)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise Invalid(key, f"must be a number, got {kind(value)}")
    if not isinstance(value, numbers.Integral) and not math.isfinite(value):
        raise Invalid(key, f"must be finite, got {value}")
    if not -MAX_MAGNITUDE <= value <= MAX_MAGNITUDE:  # exact for any int: no OverflowError
        raise Invalid(key, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {show(value)}")
    return float(value)


def boolean(key: str, value: Any) -> bool:
    """true or false, nothing else (no 0/1)."""
    if not isinstance(value, bool):
        raise Invalid(key, f"must be true or false, got {kind(value)}")
    return value


def integer(key: str, value: Any) -> int:
    """An integer, as int (a bool or a float is no integer)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise Invalid(key, f"must be an integer, got {kind(value)}")
    return int(value)


def vec3(key: str, value: Any) -> tuple[float, float, float]:
    """Three numbers, as a tuple of floats."""
    if not _is_array(value) or len(value) != 3:
        raise Invalid(key, f"must be an array of 3 numbers, got {_describe(value)}")
    x, y, z = (number(f"{key}[{i}]", v) for i, v in enumerate(value))
    return (x, y, z)


def colour(key: str, value: Any) -> tuple[float, float, float]:
    """Three numbers >= 0 (linear RGB)."""
    c = vec3(key, value)
    if min(c) < 0.0:
        raise Invalid(key, f"colour components must be >= 0, got {list(c)}")
    return c


def optional(rule: Rule) -> Rule:
    """The rule, or None (TOML: the key left out)."""
    return lambda key, value: None if value is None else rule(key, value)


def scalar_or_colour(key: str, value: Any) -> tuple[float, float, float]:
    """A colour, or one number >= 0 meaning it in every channel."""
    if _is_array(value):
        return colour(key, value)
    v = number(key, value)
    if v < 0.0:
        raise Invalid(key, f"must be >= 0, got {v}")
    return (v, v, v)


def in_range(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> Rule:
    """The rule: a number in [lo, hi] (either end open on request)."""

    def rule(key: str, value: Any) -> float:
        v = number(key, value)
        if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
            lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"
            raise Invalid(key, f"must be in {lb}{_fmt(lo)}, {_fmt(hi)}{rb}, got {v}")
        return v

    return rule


def int_range(lo: int, hi: int) -> Rule:
    """The rule: an integer in [lo, hi]."""

    def rule(key: str, value: Any) -> int:
        v = integer(key, value)
        if not lo <= v <= hi:
            raise Invalid(key, f"must be an integer in [{lo}, {hi}], got {show(v)}")
        return v

    return rule


def positive(key: str, value: Any) -> float:
    """A number > 0 and at least MIN_POSITIVE (radius, ior, checker_size)."""
    v = number(key, value)
    if v <= 0.0:
        raise Invalid(key, f"must be > 0, got {v}")
    if v < MIN_POSITIVE:
        raise Invalid(key, f"must be at least {MIN_POSITIVE:g}, got {v}")
    return v


def nonzero_vec3(key: str, value: Any) -> tuple[float, float, float]:
    """Three numbers whose length is > 0 and finite (a plane normal)."""
    v = vec3(key, value)
    length2 = sum(c * c for c in v)
    if not (length2 > 0.0 and math.isfinite(length2)):
        raise Invalid(key, f"must be a non-zero vector of finite length, got {list(v)}")
    return v


unit = in_range(0.0, 1.0)
fov = in_range(0.0, 180.0, lo_open=True, hi_open=True)
pixels = int_range(1, MAX_PIXELS)
bounces = int_range(0, MAX_BOUNCES)
nonnegative = in_range(0.0, MAX_MAGNITUDE)
glow_size = in_range(0.1, 180.0)  # degrees: below 0.1 the glow is smaller than a pixel
dusk_elevation = in_range(MIN_POSITIVE, 90.0)  # degrees; sin > 0 divides in smoothstep (5e-324 underflowed to 0)


intensity = in_range(0.0, 1e6)  # [sky] intensity: a scale of the map's radiance
rotation = in_range(-360.0, 360.0)  # [sky] rotation in degrees about +Y
MAX_EXPOSURE = 20.0  # EV: 2^20 ~ 1e6 either way is far past any useful display scale
exposure = in_range(-MAX_EXPOSURE, MAX_EXPOSURE)  # [render] exposure, --exposure, the panels' sliders
TONE_MAPS = ("clamp", "reinhard", "aces", "agx", "neutral")  # [render] tone_map; index = TONE_* in tonemap.glsl


def tone_map(key: str, value: Any) -> str:
    """One of TONE_MAPS."""
    if not isinstance(value, str):
        raise Invalid(key, f"must be a string, one of {', '.join(TONE_MAPS)}; got {kind(value)}")
    if value not in TONE_MAPS:
        shown = value if len(value) <= 40 else value[:40] + "..."
        raise Invalid(key, f"unknown tone map {shown!r} (use {', '.join(TONE_MAPS)})")
    return value


def scale(key: str, value: Any) -> tuple[float, float, float]:
    """A mesh's scale: one number or [sx, sy, sz], each non-zero with magnitude >= MIN_POSITIVE; a negative
    component mirrors (the mesh flips its faces then, so they still face outward)."""
    s = vec3(key, value) if _is_array(value) else (number(key, value),) * 3
    for i, c in enumerate(s):
        where = f"{key}[{i}]" if _is_array(value) else key
        if c == 0.0:
            raise Invalid(where, f"must be non-zero, got {c}")
        if abs(c) < MIN_POSITIVE:
            raise Invalid(where, f"must be at least {MIN_POSITIVE:g} in magnitude, got {c}")
    return s


def file_name(key: str, value: Any) -> str:
    """A non-empty file name (a mesh's model file); an os.PathLike becomes its string."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise Invalid(key, f"must be a file name (a string), got {kind(value)}")
    if not value:
        raise Invalid(key, "must be a file name, got an empty string")
    return value


def count(key: str, n: int, limit: int) -> None:
    """An array of at most `limit` objects (the loader checks this before reading the items)."""
    if n > limit:
        raise Invalid(key, f"at most {limit} are supported, got {n}")


def objects(cls: type, limit: int) -> Rule:
    """A tuple of at most `limit` instances of `cls` (the Scene's spheres, planes, lights)."""

    def rule(key: str, value: Any) -> tuple:
        if not _is_array(value):
            raise Invalid(key, f"must be a tuple of {cls.__name__} objects, got {kind(value)}")
        count(key, len(value), limit)
        for i, item in enumerate(value):
            if not isinstance(item, cls):
                raise Invalid(f"{key}[{i}]", f"must be a {cls.__name__}, got {kind(item)}")
        return tuple(value)

    return rule


def instance(cls: type) -> Rule:
    """The rule: an instance of `cls` (a Scene's camera, render and sky)."""

    def rule(key: str, value: Any) -> Any:
        if not isinstance(value, cls):
            raise Invalid(key, f"must be a {cls.__name__}, got {kind(value)}")
        return value

    return rule


def text(key: str, value: Any) -> str:
    """A string (the Scene's source)."""
    if not isinstance(value, str):
        raise Invalid(key, f"must be a string, got {kind(value)}")
    return value


def choice(*names: str) -> Rule:
    """The rule: one of `names` (a string)."""

    def rule(key: str, value: Any) -> str:
        if not isinstance(value, str) or value not in names:
            got = repr(value)[:40] if isinstance(value, str) else kind(value)
            raise Invalid(key, f"must be one of {', '.join(repr(n) for n in names)}, got {got}")
        return value

    return rule
