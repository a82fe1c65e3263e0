"""Hypothesis profiles and scene strategies shared by the fuzz tests.

Profiles (HYPOTHESIS_PROFILE=name, default "ci"):
  ci        derandomize=True: the same examples on every run and machine, no database, no deadline,
            a modest max_examples per test (the whole fuzz suite stays well under a minute);
  dev       random seeds and 10x the examples, failures kept in .hypothesis/ for replay;
  thorough  random, 100x the examples: for an occasional long local run.
Each test's own `max_examples` is scaled by the profile (see `examples`).
"""

from __future__ import annotations

import datetime
import math
import os
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

_COMMON = {
    "deadline": None,
    "print_blob": True,
    "suppress_health_check": [HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
}
settings.register_profile("ci", derandomize=True, database=None, max_examples=50, **_COMMON)
settings.register_profile("dev", max_examples=500, **_COMMON)
settings.register_profile("thorough", max_examples=5000, **_COMMON)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)
_SCALE = {"ci": 1, "dev": 10, "thorough": 100}.get(PROFILE, 1)


def examples(n: int) -> settings:
    """`@examples(n)`: n examples in the ci profile, scaled up in dev/thorough."""
    return settings(max_examples=n * _SCALE)


# --- values the loader accepts, extremes included -------------------------------------------------


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Positive floats spread evenly in log10 between lo and hi, with both ends as explicit examples."""
    exps = st.floats(math.log10(lo), math.log10(hi), allow_nan=False)
    return st.one_of(st.sampled_from([lo, hi]), exps.map(lambda e: min(hi, max(lo, 10.0**e))))


def signed(mag: st.SearchStrategy[float]) -> st.SearchStrategy[float]:
    return st.tuples(st.sampled_from([1.0, -1.0]), mag).map(lambda t: t[0] * t[1])


COORD = st.one_of(st.floats(-10, 10), signed(log_uniform(1e-6, 1e5)), st.just(0.0), st.integers(-100, 100))
RADIUS = st.one_of(st.floats(0.05, 5), log_uniform(1e-6, 1e6), st.integers(1, 10))
COLOUR_COMPONENT = st.one_of(st.floats(0, 1), log_uniform(1e-6, 1e3), st.just(0))
UNIT = st.one_of(st.floats(0, 1), st.sampled_from([0, 1, 0.0, 1.0]))
IOR = st.one_of(st.floats(1.0, 2.5), log_uniform(1e-3, 1e3))


def vec3(component: st.SearchStrategy) -> st.SearchStrategy[list]:
    return st.lists(component, min_size=3, max_size=3)


COLOUR = vec3(COLOUR_COMPONENT)
NORMAL = vec3(st.one_of(st.floats(-1, 1), signed(log_uniform(1e-3, 1e3)))).filter(
    lambda v: sum(c * c for c in v) > 1e-6
)


def scalar_or_colour() -> st.SearchStrategy:
    return st.one_of(COLOUR_COMPONENT, COLOUR)


def _table(required: dict, optional: dict) -> st.SearchStrategy[dict]:
    return st.fixed_dictionaries(required, optional=optional)


def sphere() -> st.SearchStrategy[dict]:
    return _table(
        {"position": vec3(COORD), "radius": RADIUS},
        {"color": COLOUR, "reflectivity": UNIT, "transparency": UNIT, "absorption": scalar_or_colour(), "ior": IOR},
    )


def plane() -> st.SearchStrategy[dict]:
    return _table(
        {"position": vec3(COORD)},
        {
            "normal": NORMAL,
            "color": COLOUR,
            "reflectivity": UNIT,
            "checker_color": COLOUR,
            "checker_size": log_uniform(1e-3, 1e3),
        },
    )


def light() -> st.SearchStrategy[dict]:
    return _table(
        {"position": vec3(COORD)},
        {
            "color": COLOUR,
            "orbit_speed": st.floats(-1e4, 1e4),
            "orbit_center": vec3(COORD),
            "radius": st.one_of(st.just(0.0), log_uniform(1e-3, 10)),
        },
    )


# Meshes name real files: the shipped closed models (any material is valid for them), by absolute path.
MODELS = Path(__file__).resolve().parent.parent / "scenes" / "models"
MESH_FILES = tuple(str(MODELS / n) for n in ("icosphere.ply", "torus.obj", "capsule.ply"))
ROTATION = st.one_of(st.floats(-720, 720), st.sampled_from([0, 90, -90.0, 180]))
SCALE_COMPONENT = signed(st.one_of(st.floats(0.01, 100), log_uniform(1e-6, 1e6), st.integers(1, 10)))


def mesh() -> st.SearchStrategy[dict]:
    return _table(
        {"file": st.sampled_from(MESH_FILES)},
        {
            "position": vec3(COORD),
            "scale": st.one_of(SCALE_COMPONENT, vec3(SCALE_COMPONENT)),
            "rotation": vec3(ROTATION),
            "color": COLOUR,
            "reflectivity": UNIT,
            "transparency": UNIT,
            "ior": IOR,
            "absorption": scalar_or_colour(),
            "smooth": st.booleans(),
            "materials": st.sampled_from(["file", "scene"]),
        },
    )


def scene_dicts(
    max_spheres: int = 6,
    max_planes: int = 3,
    max_lights: int = 4,
    max_pixels: int = 16384,
    max_bounces: int = 32,
    max_meshes: int = 0,
) -> st.SearchStrategy[dict]:
    """Scene documents (as tomllib would return them) that the loader must accept."""
    camera = _table(
        {},
        {
            "position": vec3(COORD),
            "yaw": st.floats(-1e4, 1e4),
            "pitch": st.floats(-200, 200),
            "fov": st.one_of(st.floats(1, 170), st.sampled_from([1e-6, 179.999])),
        },
    )
    render = _table(
        {},
        {
            "width": st.integers(1, max_pixels),
            "height": st.integers(1, max_pixels),
            "max_bounces": st.integers(0, max_bounces),
            "ambient": scalar_or_colour(),
            "indirect": st.booleans(),
            "exposure": st.floats(-20.0, 20.0),  # display only: never changes the linear image
            "tone_map": st.sampled_from(["clamp", "reinhard", "aces", "agx", "neutral"]),
        },
    )
    sky = _table(
        {},
        {
            "zenith": COLOUR,
            "horizon": COLOUR,
            "follow_lights": st.booleans(),
            "glow": st.one_of(st.just(0.0), log_uniform(1e-6, 1e3)),
            "glow_size": st.floats(0.1, 180),
            "dusk": COLOUR,
            "dusk_elevation": st.floats(1e-9, 90),  # core.rules.MIN_POSITIVE: sin() of a denormal is 0
            "night": UNIT,
        },
    )
    return _table(
        {},
        {
            "camera": camera,
            "render": render,
            "sky": sky,
            "sphere": st.lists(sphere(), max_size=max_spheres),
            "plane": st.lists(plane(), max_size=max_planes),
            "light": st.lists(light(), max_size=max_lights),
            **({"mesh": st.lists(mesh(), max_size=max_meshes)} if max_meshes else {}),
        },
    )


# What each key holds, for the tests that break one key at a time.  test_fuzz_scenes checks that
# this lists exactly the loader's keys, so a new key fails loudly until it is added here.
KINDS = {
    "camera": {"position": "vec", "yaw": "num", "pitch": "num", "fov": "fov"},
    "render": {
        "width": "pixels",
        "height": "pixels",
        "max_bounces": "bounces",
        "ambient": "soc",
        "indirect": "bool",
        "exposure": "exposure",
        "tone_map": "tone_map",
    },
    "sky": {
        "image": "file",  # a model file, a missing one or no file name: never a readable HDR map
        "intensity": "intensity",
        "rotation": "rotation",
        "light": "bool",
        "zenith": "colour",
        "horizon": "colour",
        "follow_lights": "bool",
        "glow": "nonneg",
        "glow_size": "glow_size",
        "dusk": "colour",
        "dusk_elevation": "dusk_elevation",
        "night": "unit",
    },
    "sphere": {
        "position": "vec",
        "radius": "pos",
        "color": "colour",
        "reflectivity": "unit",
        "transparency": "unit",
        "absorption": "soc",
        "ior": "pos",
    },
    "plane": {
        "position": "vec",
        "normal": "normal",
        "color": "colour",
        "reflectivity": "unit",
        "checker_color": "colour",
        "checker_size": "pos",
    },
    "light": {"position": "vec", "color": "colour", "orbit_speed": "num", "orbit_center": "vec", "radius": "nonneg"},
    "mesh": {
        "file": "file",
        "position": "vec",
        "scale": "scale",
        "rotation": "vec",
        "color": "colour",
        "reflectivity": "unit",
        "transparency": "unit",
        "ior": "pos",
        "absorption": "soc",
        "smooth": "bool",
        "materials": "materials",
        "material": "material",
    },
}
REQUIRED = {"sphere": ("position", "radius"), "plane": ("position",), "light": ("position",), "mesh": ("file",)}
ARRAYS = ("sphere", "plane", "light", "mesh")


# --- TOML text for a document (tomllib only reads) ---------------------------------------------------


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return hex(v) if v > 10**4000 else str(v)  # str() refuses more than 4300 digits; hex has no limit
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + "".join(_escape(c) for c in v) + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (datetime.datetime, datetime.date, datetime.time)):
        return v.isoformat()
    raise TypeError(type(v))


def _escape(c: str) -> str:
    if c in '"\\':
        return "\\" + c
    return f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c


def toml_key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) and k.isascii() else toml_value(k)


def to_toml(doc: dict) -> str:
    """Tables as [name], arrays of tables as [[name]]: the way scene files are written by hand."""
    lines: list[str] = []
    for name, value in doc.items():
        if isinstance(value, dict):
            lines.append(f"[{toml_key(name)}]")
            lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()]
        elif isinstance(value, list) and value and all(isinstance(t, dict) for t in value):
            for t in value:
                lines.append(f"[[{toml_key(name)}]]")
                lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in t.items()]
        else:
            lines.insert(0, f"{toml_key(name)} = {toml_value(value)}")  # top-level keys before any table
    return "\n".join(lines) + "\n"
