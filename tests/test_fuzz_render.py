"""Fuzzed valid scenes render without NaN or Inf, and no scene text ever reaches the GLSL source.

Renders are 16x12 so that each costs milliseconds on llvmpipe; the `render_gpu` fixture itself
asserts that every image is finite.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from raytracer.core.loader import parse_scene
from raytracer.core.rules import MAX_MAGNITUDE, MIN_POSITIVE
from raytracer.gpu.shader_source import BVH_MIN_SPHERES, ShaderConfig, ray_tracer_source
from tests.fuzz_support import COLOUR, examples, log_uniform, scene_dicts, signed, sphere, vec3

SMALL = {"width": 16, "height": 12}


def small(doc: dict, max_bounces: int = 6) -> dict:
    render = {**doc.get("render", {}), **SMALL}
    render["max_bounces"] = min(render.get("max_bounces", 5), max_bounces)
    return {**doc, "render": render}


@pytest.mark.gl
@examples(25)
@given(doc=scene_dicts(max_spheres=6, max_planes=3, max_lights=3))
def test_fuzzed_scenes_render_finite_with_the_specialised_shader(render_gpu, doc):
    image = render_gpu(parse_scene(small(doc), "fuzz.toml"))
    assert image.shape == (12, 16, 3) and np.isfinite(image).all()


@pytest.mark.gl
@examples(6)
@given(
    doc=st.tuples(
        scene_dicts(max_spheres=0, max_planes=1, max_lights=2),
        st.lists(sphere(), min_size=BVH_MIN_SPHERES + 1, max_size=48),
    ).map(lambda t: {**t[0], "sphere": t[1]})  # the BVH path
)
def test_fuzzed_scenes_render_finite_through_the_bvh(render_gpu, doc):
    assert np.isfinite(render_gpu(parse_scene(small(doc, 3), "fuzz.toml"))).all()


@pytest.fixture
def general_renderer(gl):
    from raytracer.gpu.renderer import GpuRenderer

    r = GpuRenderer(parse_scene({}), general=True)
    yield r
    r.delete()


def _render(renderer, scene) -> np.ndarray:
    from raytracer.core.fly_camera import FlyCamera

    renderer.set_scene(scene)
    return renderer.render(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), 16, 12)


@pytest.mark.gl
@examples(60)
@given(doc=scene_dicts(max_spheres=8, max_planes=4, max_lights=4))
def test_fuzzed_scenes_render_finite_with_the_general_shader(general_renderer, doc):
    assert np.isfinite(_render(general_renderer, parse_scene(small(doc), "fuzz.toml"))).all()


# Everything the loader accepts, up to its limits: coordinates and colours up to MAX_MAGNITUDE,
# lengths down to MIN_POSITIVE.  If one of these renders NaN the limits in scene_loader are wrong.
_EDGE = log_uniform(MIN_POSITIVE, MAX_MAGNITUDE)
_EDGE_COORD = st.one_of(signed(_EDGE), st.just(0.0))


@st.composite
def _edge_scenes(draw):
    def ball():
        return {
            "position": draw(vec3(_EDGE_COORD)),
            "radius": draw(_EDGE),
            "color": draw(st.one_of(COLOUR, vec3(_EDGE))),
            "reflectivity": draw(st.floats(0, 1)),
            "transparency": draw(st.floats(0, 1)),
            "absorption": draw(st.one_of(st.just(0.0), _EDGE)),
            "ior": draw(_EDGE),
        }

    def plane():
        normal = draw(st.sampled_from([[0, 1, 0], [1, 1e-3, 0], [0, 0, -1]]))
        return {
            "position": draw(vec3(_EDGE_COORD)),
            "normal": normal,
            "checker_color": draw(COLOUR),
            "checker_size": draw(_EDGE),
        }

    def light():
        return {
            "position": draw(vec3(_EDGE_COORD)),
            "color": draw(st.one_of(COLOUR, vec3(_EDGE))),
            "radius": draw(st.one_of(st.just(0.0), _EDGE)),
        }

    return {
        "camera": {"position": draw(vec3(_EDGE_COORD)), "fov": draw(st.sampled_from([1e-6, 60.0, 179.999]))},
        "render": {**SMALL, "max_bounces": draw(st.integers(0, 4)), "ambient": draw(st.one_of(st.just(0.1), _EDGE))},
        "sky": {"zenith": draw(st.one_of(COLOUR, vec3(_EDGE)))},
        "sphere": [ball() for _ in range(draw(st.integers(0, 4)))],
        "plane": [plane() for _ in range(draw(st.integers(0, 2)))],
        "light": [light() for _ in range(draw(st.integers(0, 2)))],
    }


@pytest.mark.gl
@examples(60)
@given(doc=_edge_scenes())
def test_scenes_at_the_loaders_limits_render_finite(general_renderer, doc):
    assert np.isfinite(_render(general_renderer, parse_scene(doc, "edge.toml"))).all()


EXTREMES = {
    "tiny sphere": {"sphere": [{"position": [0, 1, 0], "radius": 1e-6}], "camera": {"position": [0, 1, 1e-5]}},
    "huge sphere around the camera": {"sphere": [{"position": [0, 0, 0], "radius": 1e6, "transparency": 1.0}]},
    "far camera": {
        "camera": {"position": [1e5, 1e5, 1e5]},
        "sphere": [{"position": [0, 0, 0], "radius": 1e3}],
        "plane": [{"position": [0, 0, 0], "checker_color": [1, 1, 1], "checker_size": 1e-3}],
    },
    "bright": {
        "sphere": [{"position": [0, 1, 0], "radius": 1, "color": [1e3, 1e3, 1e3]}],
        "light": [{"position": [0, 5, 0], "color": [1e3, 1e3, 1e3]}],
        "sky": {"zenith": [1e3, 0, 0]},
    },
    "light inside glass": {
        "sphere": [{"position": [0, 1, 0], "radius": 1, "transparency": 1, "absorption": 1e3}],
        "light": [{"position": [0, 1, 0]}],
    },
    "limits": {
        "camera": {"position": [MAX_MAGNITUDE, -MAX_MAGNITUDE, MAX_MAGNITUDE], "fov": 179.999},
        "sphere": [
            {"position": [-MAX_MAGNITUDE, 0, 0], "radius": MAX_MAGNITUDE, "ior": MIN_POSITIVE},
            {"position": [0, 0, 0], "radius": MIN_POSITIVE, "ior": MAX_MAGNITUDE, "transparency": 1},
        ],
        "plane": [{"position": [0, MAX_MAGNITUDE, 0], "checker_color": [1, 1, 1], "checker_size": MIN_POSITIVE}],
        "light": [{"position": [MAX_MAGNITUDE, 0, 0], "color": [MAX_MAGNITUDE] * 3, "radius": MAX_MAGNITUDE}],
        "render": {"ambient": MAX_MAGNITUDE},
    },
    "narrow fov": {"camera": {"fov": 1e-6}, "sphere": [{"position": [0, 1, 0], "radius": 1}]},
}


@pytest.mark.gl
@pytest.mark.parametrize("name", sorted(EXTREMES))
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_hand_picked_extremes_render_finite(render_gpu, name, general):
    doc = EXTREMES[name]
    image = render_gpu(parse_scene({**doc, "render": {**doc.get("render", {}), **SMALL}}, name), general=general)
    assert np.isfinite(image).all()


@pytest.mark.gl
def test_a_point_light_exactly_on_a_surface_renders_finite(render_gpu):
    # The camera and the light sit at the centre of a glass sphere, on a plane: every ray reflects
    # straight back from the sphere and hits the plane exactly at the light.
    scene = parse_scene(
        {
            "camera": {"position": [0, -1, 0], "fov": 60},
            "render": {**SMALL, "max_bounces": 1},
            "sphere": [{"position": [0, -1, 0], "radius": 1, "transparency": 1, "ior": 1.5}],
            "plane": [{"position": [0, -1, 0]}],
            "light": [{"position": [0, -1, 0]}],
        }
    )
    assert np.isfinite(render_gpu(scene)).all()


@pytest.mark.gl
def test_ten_thousand_spheres_render(render_gpu):
    spheres = [{"position": [i % 100 * 1.0, i // 100 * 1.0, -20.0], "radius": 0.4} for i in range(10_000)]
    scene = parse_scene(
        {
            "sphere": spheres,
            "light": [{"position": [50, 50, 10]}],
            "camera": {"position": [50, 50, 60]},
            "render": {**SMALL, "max_bounces": 2},
        }
    )
    image = render_gpu(scene)
    assert np.isfinite(image).all() and image.std() > 0, "the spheres are seen"


# --- no injection: scene data reaches GLSL only as validated integers -----------------------------

_DEFINE = re.compile(r"#define [A-Z][A-Z0-9_]* -?\d+")
_HOSTILE_NAMES = st.sampled_from(
    [
        "x.toml\n#error injected",
        "a.toml\n}\nvoid main(){}",
        "#define HOSTILE 1",
        "\x00\u2028 nul.toml",
        "ok.toml",
    ]
)


def _split(text: str) -> tuple[list[str], list[str]]:
    """(the generated #defines, everything else): assemble() puts them between #version and the first #line."""
    lines = text.splitlines()
    end = next(i for i, line in enumerate(lines) if line.startswith("#line "))
    return lines[1:end], lines[:1] + lines[end:]


BASELINE = _split(ray_tracer_source(ShaderConfig.for_scene(parse_scene({}))).text)[1]


@examples(100)
@given(doc=scene_dicts(max_spheres=40, max_planes=4, max_lights=4), name=_HOSTILE_NAMES)
def test_scene_values_reach_the_shader_only_as_integer_defines(doc, name):
    scene = parse_scene(doc, name)
    config = ShaderConfig.for_scene(scene)
    for f in dataclasses.fields(config):
        assert type(getattr(config, f.name)) in (int, bool), f"ShaderConfig.{f.name} must stay a number"
    defines = config.defines()
    assert all(type(v) is int for v in defines.values()), defines
    text = ray_tracer_source(config).text
    generated, rest = _split(text)
    assert generated and all(_DEFINE.fullmatch(line) for line in generated), generated
    assert rest == BASELINE, "apart from the generated integer #defines the source never changes"
    assert scene.source == name and name not in text and "HOSTILE" not in text and "injected" not in text
