"""Scene objects built in Python obey the loader's rules, and save_scene writes what load_scene reads back."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from raytracer.core.loader import load_scene, parse_scene
from raytracer.core.scene import Camera, Light, Plane, Render, Scene, Sky, Sphere
from raytracer.core.writer import save_scene, scene_to_dict, scene_to_toml
from raytracer.errors import GLEnvironmentError, RaytracerError, SceneError, UserError
from tests.fuzz_support import examples, scene_dicts

ROOT = Path(__file__).resolve().parent.parent


def test_exception_family():
    assert issubclass(SceneError, UserError) and issubclass(UserError, RaytracerError)
    assert issubclass(GLEnvironmentError, RaytracerError) and not issubclass(GLEnvironmentError, UserError)
    assert (UserError.exit_code, SceneError.exit_code, GLEnvironmentError.exit_code) == (2, 2, 1)


# (object to build, field named in the message, the loader's document with the same bad value)
BAD = [
    (lambda: Sphere((0, 0, 0), -1), "radius", {"sphere": [{"position": [0, 0, 0], "radius": -1}]}),
    (lambda: Sphere((0, 0), 1), "position", {"sphere": [{"position": [0, 0], "radius": 1}]}),
    (lambda: Sphere((0, math.inf, 0), 1), "position[1]", {"sphere": [{"position": [0, math.inf, 0], "radius": 1}]}),
    (
        lambda: Sphere((0, 0, 0), 1, transparency=1.5),
        "transparency",
        {"sphere": [{"position": [0, 0, 0], "radius": 1, "transparency": 1.5}]},
    ),
    (lambda: Sphere((0, 0, 0), True), "radius", {"sphere": [{"position": [0, 0, 0], "radius": True}]}),
    (lambda: Plane((0, 0, 0), (0, 0, 0)), "normal", {"plane": [{"position": [0, 0, 0], "normal": [0, 0, 0]}]}),
    (
        lambda: Plane((0, 0, 0), checker_color=(1, -1, 0)),
        "checker_color",
        {"plane": [{"position": [0, 0, 0], "checker_color": [1, -1, 0]}]},
    ),
    (lambda: Camera(fov=180), "fov", {"camera": {"fov": 180}}),
    (lambda: Render(width=0), "width", {"render": {"width": 0}}),
    (lambda: Render(height=2.5), "height", {"render": {"height": 2.5}}),
    (lambda: Render(indirect=1), "indirect", {"render": {"indirect": 1}}),
    (lambda: Sky(zenith="blue"), "zenith", {"sky": {"zenith": "blue"}}),
    (lambda: Light((0, 0, 0), radius=-0.5), "radius", {"light": [{"position": [0, 0, 0], "radius": -0.5}]}),
    (
        lambda: Light((0, 0, 0), orbit_speed=2e9),
        "orbit_speed",
        {"light": [{"position": [0, 0, 0], "orbit_speed": 2e9}]},
    ),
]


@pytest.mark.parametrize("build,key,doc", BAD, ids=[k for _, k, _ in BAD])
def test_python_objects_fail_like_the_loader(build, key, doc):
    with pytest.raises(SceneError) as built:
        build()
    with pytest.raises(SceneError) as loaded:
        parse_scene(doc, "bad.toml")
    table = next(iter(doc))
    where = f"{table}[0]" if isinstance(doc[table], list) else table
    assert built.value.key == key
    assert str(loaded.value) == f"bad.toml: {where}.{key}: {built.value.problem}"  # the same problem text
    assert str(built.value).endswith(f".{key}: {built.value.problem}") and "\n" not in str(built.value)


def test_replace_validates_and_names_the_class_and_field():
    s = Sphere((0.0, 0.0, 0.0), 1.0)
    with pytest.raises(SceneError, match=r"^Sphere\.radius: must be > 0, got -1\.0$"):
        dataclasses.replace(s, radius=-1)
    scene = Scene(spheres=(s,))
    with pytest.raises(SceneError, match=r"^Scene\.spheres\[0\]: must be a Sphere"):
        dataclasses.replace(scene, spheres=(Plane((0, 0, 0)),))
    with pytest.raises(SceneError, match=r"^Scene\.lights: at most 16"):
        Scene(lights=tuple(Light((0, 0, i)) for i in range(17)))


def test_values_are_normalised_so_equal_scenes_compare_equal():
    a = Sphere([0, 1, 2], 1, color=np.array([0.5, 0.5, 0.5]), absorption=0.25)
    b = Sphere((0.0, 1.0, 2.0), 1.0, color=(0.5, 0.5, 0.5), absorption=(0.25, 0.25, 0.25))
    assert a == b and hash(a) == hash(b)
    assert type(a.position) is tuple and all(type(c) is float for c in a.position)
    assert type(Render(width=np.int64(7)).width) is int
    assert Scene(spheres=[a]) == Scene(spheres=(b,), source="elsewhere.toml")  # the source is not content


def test_default_scene_round_trips(tmp_path):
    scene = load_scene(ROOT / "scenes" / "default.toml")
    out = tmp_path / "saved.toml"
    save_scene(scene, out)
    again = load_scene(out)
    assert again == scene and again.source == out.as_posix()
    assert "[[sphere]]" in out.read_text() and "position = [" in out.read_text()


def test_save_is_atomic_and_errors_are_one_line(tmp_path):
    out = tmp_path / "keep.toml"
    out.write_text("# the good file\n")
    with pytest.raises(UserError, match="save_scene: cannot write") as e:
        save_scene(Scene(), tmp_path / "no-folder" / "x.toml")
    assert "\n" not in str(e.value)
    save_scene(Scene(), out)
    assert load_scene(out) == Scene()
    assert sorted(os.listdir(tmp_path)) == ["keep.toml"]  # no temporary file left behind
    with pytest.raises(UserError, match="expected a Scene"):
        scene_to_dict({"camera": {}})


@examples(60)
@given(doc=scene_dicts())
def test_fuzzed_scenes_round_trip(doc, tmp_path_factory):
    scene = parse_scene(doc, "fuzz.toml")
    assert parse_scene(scene_to_dict(scene)) == scene
    out = tmp_path_factory.mktemp("rt") / "s.toml"
    save_scene(scene, out)
    again = load_scene(out)
    assert again == scene
    # bit for bit, not only ==: -0.0 and 0.0 are equal, but the GPU sees the written bits
    assert repr(dataclasses.replace(again, source="")) == repr(dataclasses.replace(scene, source=""))
    assert scene_to_toml(again) == scene_to_toml(scene)
