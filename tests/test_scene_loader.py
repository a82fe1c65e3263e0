"""Scene validation: defaults, and one clear message naming file, key and problem for each bad input."""

from pathlib import Path

import pytest

from raytracer.core.loader import load_scene, parse_scene
from raytracer.errors import UserError

ROOT = Path(__file__).resolve().parent.parent


def test_default_scene_has_what_the_paper_describes():
    s = load_scene(ROOT / "scenes" / "default.toml")
    assert (s.render.width, s.render.height) == (1200, 800)
    assert any(o.reflectivity >= 0.9 for o in s.spheres), "a mirror-like sphere"
    assert any(o.transparency > 0 and max(o.absorption) > 0 for o in s.spheres), "glass with absorption"
    assert any(o.transparency == 0 and o.reflectivity < 0.5 for o in s.spheres), "an opaque sphere"
    assert s.planes and len(s.lights) >= 1 and any(light.orbit_speed != 0 for light in s.lights)
    assert s.lights_at(0.0)[0] == s.lights[0].position
    assert s.lights_at(3.0)[0] != s.lights[0].position


def test_defaults_and_scalar_colours():
    s = parse_scene({"sphere": [{"position": [1, 2, 3], "radius": 2}], "render": {"ambient": 0.3}})
    assert s.camera.yaw == -90.0 and s.camera.fov == 60.0 and s.render.max_bounces == 5
    assert s.render.ambient == (0.3, 0.3, 0.3)
    assert s.spheres[0].ior == 1.5 and s.spheres[0].absorption == (0.0, 0.0, 0.0)


def test_plane_normal_is_normalised_and_frame_orthonormal():
    p = parse_scene({"plane": [{"position": [0, 0, 0], "normal": [0, 3, 4]}]}).planes[0]
    assert p.unit_normal == pytest.approx((0, 0.6, 0.8))
    t, b = p.tangent_frame()
    for a, c in ((t, b), (t, p.unit_normal), (b, p.unit_normal)):
        assert sum(x * y for x, y in zip(a, c, strict=False)) == pytest.approx(0, abs=1e-12)


def test_sampling_keys_default_to_the_deterministic_model():
    s = parse_scene({"light": [{"position": [0, 1, 0]}]})
    assert s.render.indirect is False and s.lights[0].radius == 0.0
    s = parse_scene({"render": {"indirect": True}, "light": [{"position": [0, 1, 0], "radius": 0.25}]})
    assert s.render.indirect is True and s.lights[0].radius == 0.25


def test_overrides_replace_render_settings():
    s = parse_scene({}).with_overrides(width=7, max_bounces=0)
    assert (s.render.width, s.render.height, s.render.max_bounces) == (7, 800, 0)


BAD = [
    ({"sphere": [{"position": [0, 0, 0], "radius": 1, "colr": [1, 1, 1]}]}, "sphere[0].colr", "did you mean 'color'"),
    ({"camra": {}}, "camra", "did you mean 'camera'"),
    ({"sphere": [{"position": [0, 0, 0], "radius": -1}]}, "sphere[0].radius", "> 0"),
    ({"sphere": [{"position": [0, 0, 0]}]}, "sphere[0].radius", "required"),
    ({"sphere": [{"radius": 1}]}, "sphere[0].position", "required"),
    ({"sphere": [{"position": [0, 0], "radius": 1}]}, "sphere[0].position", "3 numbers"),
    ({"sphere": [{"position": [0, 0, "x"], "radius": 1}]}, "sphere[0].position[2]", "number"),
    ({"sphere": [{"position": [0, 0, 0], "radius": float("nan")}]}, "sphere[0].radius", "finite"),
    ({"sphere": [{"position": [0, float("inf"), 0], "radius": 1}]}, "sphere[0].position[1]", "finite"),
    ({"sphere": [{"position": [0, 0, 0], "radius": True}]}, "sphere[0].radius", "number"),
    ({"sphere": [{"position": [0, 0, 0], "radius": 1, "ior": 0}]}, "sphere[0].ior", "> 0"),
    ({"sphere": [{"position": [0, 0, 0], "radius": 1, "transparency": 1.5}]}, "sphere[0].transparency", "[0, 1]"),
    ({"sphere": [{"position": [0, 0, 0], "radius": 1, "absorption": -1}]}, "sphere[0].absorption", ">= 0"),
    ({"sphere": [{"position": [0, 0, 0], "radius": 1, "color": [1, -1, 1]}]}, "sphere[0].color", ">= 0"),
    ({"plane": [{"position": [0, 0, 0], "normal": [0, 0, 0]}]}, "plane[0].normal", "non-zero"),
    ({"camera": {"fov": 180}}, "camera.fov", "(0, 180)"),
    ({"camera": {"fov": 0}}, "camera.fov", "(0, 180)"),
    ({"render": {"width": 0}}, "render.width", "[1,"),
    ({"render": {"height": 2.5}}, "render.height", "integer"),
    ({"render": {"max_bounces": -1}}, "render.max_bounces", "[0,"),
    ({"camera": 3}, "camera", "must be a table"),
    ({"sphere": {"position": [0, 0, 0]}}, "sphere", "array of tables"),
    ({"light": [{"position": [0, 0, 0], "color": "white"}]}, "light[0].color", "3 numbers"),
    ({"light": [{"position": [0, 0, 0], "radius": -0.5}]}, "light[0].radius", "[0,"),
    ({"render": {"indirect": 1}}, "render.indirect", "true or false"),
]


@pytest.mark.parametrize("data,key,problem", BAD, ids=[k for _, k, _ in BAD])
def test_bad_values_name_the_key_and_problem(data, key, problem):
    with pytest.raises(UserError) as e:
        parse_scene(data, "bad.toml")
    msg = str(e.value)
    assert msg.startswith(f"bad.toml: {key}:"), msg
    assert problem in msg and "\n" not in msg


@pytest.mark.parametrize(
    "content,problem",
    [
        (b"[camera\n", "malformed TOML"),
        (b"\xff\xfe[camera]", "not UTF-8"),
        (b"radius = nan\n", "unknown key"),
    ],
)
def test_bad_files(tmp_path, content, problem):
    f = tmp_path / "s.toml"
    f.write_bytes(content)
    with pytest.raises(UserError, match=problem) as e:
        load_scene(f)
    assert str(e.value).startswith(str(f))


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        load_scene(tmp_path / "nope.toml")
    with pytest.raises(UserError, match="is a directory"):
        load_scene(tmp_path)


def test_empty_file_is_a_valid_empty_scene(tmp_path):
    f = tmp_path / "empty.toml"
    f.write_text("")
    s = load_scene(f)
    assert s.spheres == () and s.planes == () and s.lights == ()
