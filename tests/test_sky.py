"""The sky that follows the lights (docs/model.md, "The sky"): closed forms first, in the float64 reference
and then in the shader, furnace properties in a uniform dynamic sky, the pruning bound, the scene keys.

`closed_form` restates the model from the document, independently of raytracer/reference/sky.py.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from raytracer.core.loader import load_scene, parse_scene
from raytracer.core.pruning import radiance_bound, sky_bound
from raytracer.core.scene import Sky
from raytracer.core.writer import scene_to_dict
from raytracer.errors import SceneError, UserError
from raytracer.gpu.shader_source import ShaderConfig
from raytracer.reference import render_reference, trace_rays
from tests.util import primary_rays, sphere_hits

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
SKY = {
    "zenith": [0.2, 0.4, 0.85],
    "horizon": [0.8, 0.85, 0.95],
    "follow_lights": True,
    "glow": 0.7,
    "glow_size": 9.0,
    "dusk": [1.0, 0.45, 0.2],
    "dusk_elevation": 15.0,
    "night": 0.05,
}


def scene(lights=(), sky=None, spheres=(), camera=None, width=64, height=48, bounces=5, ambient=0.0):
    return parse_scene(
        {
            "sky": {**SKY, **(sky or {})},
            "light": list(lights),
            "sphere": list(spheres),
            "camera": camera or {"position": [0.0, 0.0, 0.0], "yaw": -90.0, "pitch": 10.0, "fov": 70.0},
            "render": {"width": width, "height": height, "max_bounces": bounces, "ambient": ambient},
        }
    )


def smoothstep(a, b, x):
    u = np.clip((x - a) / (b - a), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def closed_form(d, sc, time=0.0):
    """docs/model.md's sky(d) for unit rows d, written from the document."""
    s = sc.sky
    zen, hor, dusk = (np.array(c, float) for c in (s.zenith, s.horizon, s.dusk))
    up = np.maximum(d[..., 1:2], 0.0)
    if not s.follow_lights:
        return hor + (zen - hor) * up
    sigma = math.sin(math.radians(s.dusk_elevation))
    a = (2 ** (2 / 3) - 1) / (4 * math.sin(math.radians(s.glow_size) / 2) ** 2)
    total = set_sum = warm_sum = 0.0
    glow = np.zeros(d.shape)
    for light, p in zip(sc.lights, sc.lights_at(time), strict=True):
        v = np.subtract(p, light.orbit_center)
        if not np.any(v):
            continue
        sl = v / np.linalg.norm(v)
        m = max(light.color)
        total += m
        set_sum += m * (1 - smoothstep(-sigma, sigma, sl[1]))
        warm_sum += m * (1 - smoothstep(0, sigma, abs(sl[1])))
        x = np.sum((d - sl) ** 2, axis=-1, keepdims=True)
        glow += s.glow * np.array(light.color) * (1 + a * x) ** -1.5
    n, w = (set_sum / total, warm_sum / total) if total > 0 else (0.0, 0.0)
    h = hor + (dusk - hor) * w
    return (1 - (1 - s.night) * n) * (h + (zen - h) * up) + glow


def directions(n=4000, seed=1):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def light_at(elevation_deg, azimuth_deg=-90.0, distance=10.0, **extra):
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    s = (math.cos(e) * math.cos(a), math.sin(e), math.cos(e) * math.sin(a))
    return {"position": [distance * c for c in s], **extra}


def sky_of(sc, d, time=0.0):
    return trace_rays(sc, np.zeros_like(d), d, time)


# --------------------------------------------------------------------------- the float64 reference


def test_no_lights_is_the_plain_gradient_exactly():
    d = directions()
    plain = scene(sky={"follow_lights": False})
    assert np.array_equal(sky_of(scene(), d), sky_of(plain, d))
    hor, zen = np.array(SKY["horizon"]), np.array(SKY["zenith"])
    np.testing.assert_allclose(sky_of(scene(), d), hor + (zen - hor) * np.maximum(d[:, 1:2], 0.0), rtol=1e-14)
    # lights of weight 0 (black) or without a direction (on their orbit_center) are no lights either
    ignored = [light_at(5.0, color=[0, 0, 0]), {"position": [1.0, 2.0, 3.0], "orbit_center": [1.0, 2.0, 3.0]}]
    assert np.array_equal(sky_of(scene(ignored), d), sky_of(plain, d))


def test_high_lights_leave_the_gradient_and_add_their_glow():
    d = directions()
    high = scene([light_at(40.0, color=[0.9, 0.6, 0.3])], sky={"glow": 0.0})
    assert np.array_equal(sky_of(high, d), sky_of(scene(sky={"follow_lights": False}), d))  # D = 1, W = 0
    lit = scene([light_at(40.0, color=[0.9, 0.6, 0.3])])
    np.testing.assert_allclose(sky_of(lit, d), closed_form(d, lit), rtol=1e-13, atol=0)


def test_along_the_light_direction_is_the_closed_form_value():
    light = light_at(7.0, azimuth_deg=-60.0, color=[1.0, 0.8, 0.5])
    sc = scene([light])
    s = np.array(light["position"]) / np.linalg.norm(light["position"])
    e = s[1]
    sigma = math.sin(math.radians(15.0))
    set_, warm = 1 - smoothstep(-sigma, sigma, e), 1 - smoothstep(0, sigma, e)
    h = np.array(SKY["horizon"]) + (np.array(SKY["dusk"]) - SKY["horizon"]) * warm
    expected = (1 - 0.95 * set_) * (h + (np.array(SKY["zenith"]) - h) * e) + 0.7 * np.array(light["color"])
    np.testing.assert_allclose(sky_of(sc, s[None])[0], expected, rtol=1e-14)


@pytest.mark.parametrize("size", [0.5, 9.0, 60.0])
def test_glow_falls_off_as_specified(size):
    """With a black gradient the sky is the glow alone: glow * color * (1 + a |d - s|^2)^(-3/2), 1/2 at glow_size."""
    black = {"zenith": [0, 0, 0], "horizon": [0, 0, 0], "dusk": [0, 0, 0], "glow_size": size}
    colour = np.array([1.0, 0.5, 0.25])
    sc = scene([light_at(30.0, azimuth_deg=20.0, color=list(colour))], sky=black)
    s = np.array(sc.lights[0].position) / np.linalg.norm(sc.lights[0].position)
    axis = np.cross(s, [0.0, 1.0, 0.0])
    axis /= np.linalg.norm(axis)
    gamma = np.radians(np.linspace(0.0, 179.0, 400) * min(1.0, 3 * size / 179.0))
    gamma = np.append(gamma, math.radians(size))
    d = np.cos(gamma)[:, None] * s + np.sin(gamma)[:, None] * np.cross(axis, s)  # rotate s by gamma
    profile = sky_of(sc, d) / (0.7 * colour)
    a = (2 ** (2 / 3) - 1) / (2 * (1 - math.cos(math.radians(size))))
    expected = (1 + a * 2 * (1 - np.cos(gamma))) ** -1.5
    np.testing.assert_allclose(profile, np.repeat(expected[:, None], 3, axis=1), rtol=1e-9)
    assert abs(profile[-1, 0] - 0.5) < 1e-9, "half the peak at glow_size from the light"
    assert profile[0, 0] == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(profile[:-1, 0]) < 0), "falls off monotonically with the angle"


def test_dusk_dims_and_warms_as_the_light_goes_down():
    d = directions()
    horizon_dir = np.array([[0.0, 0.0, 1.0]])  # opposite the light's azimuth: no glow worth speaking of
    elevations = np.linspace(30.0, -30.0, 61)
    brightness, redness = [], []
    for e in elevations:
        sc = scene([light_at(e, color=[1.0, 1.0, 1.0])], sky={"glow": 0.0})
        np.testing.assert_allclose(sky_of(sc, d), closed_form(d, sc), rtol=1e-13, atol=1e-16)
        h = sky_of(sc, horizon_dir)[0]
        brightness.append(sky_of(sc, np.array([[0.0, 1.0, 0.0]]))[0].sum())
        redness.append(h[0] / h[2])
    assert np.all(np.diff(brightness) <= 0), "the gradient dims as the light goes down"
    i0 = int(np.argmin(np.abs(elevations)))
    assert redness[i0] == pytest.approx(1.0 / 0.2), "the horizon is the dusk colour with the light on it"
    assert redness[0] == pytest.approx(0.8 / 0.95) and redness[-1] == pytest.approx(0.8 / 0.95), (
        "no warmth 15 degrees away"
    )
    zenith = np.array(SKY["zenith"])
    assert brightness[i0] == pytest.approx(zenith.sum() * (1 + 0.05) / 2)
    assert brightness[-1] == pytest.approx(zenith.sum() * 0.05), "night: 5 % of the gradient"


def test_lights_mix_into_dusk_by_their_brightest_channel():
    up = np.array([[0.0, 1.0, 0.0]])
    high, low = light_at(50.0, color=[0.5, 0.1, 0.1]), light_at(-40.0, azimuth_deg=90.0, color=[0.2, 1.0, 0.3])
    sc = scene([high, low], sky={"glow": 0.0})
    n = 1.0 / (0.5 + 1.0)  # the set light has weight 1.0, the high one 0.5
    np.testing.assert_allclose(sky_of(sc, up)[0], (1 - 0.95 * n) * np.array(SKY["zenith"]), rtol=1e-14)


def test_orbiting_light_moves_the_glow():
    sc = scene([light_at(10.0, azimuth_deg=0.0, color=[1, 1, 1], orbit_speed=45.0)], sky={"glow_size": 3.0})
    for time in (0.0, 1.0, 2.0, 5.5):
        s = np.array(sc.lights_at(time)[0])
        s /= np.linalg.norm(s)
        peak = sky_of(sc, s[None], time)[0]
        np.testing.assert_allclose(peak, closed_form(s[None], sc, time)[0], rtol=1e-14)
        no_glow = scene([light_at(10.0, azimuth_deg=0.0, orbit_speed=45.0)], sky={"glow": 0.0})
        np.testing.assert_allclose(peak - sky_of(no_glow, s[None], time)[0], 0.7, rtol=1e-12)  # glow * color * g(0)
        others = [t for t in (0.0, 1.0, 2.0, 5.5) if t != time]
        assert all((sky_of(sc, s[None], t)[0] < peak - 0.3).all() for t in others), "the glow has moved away"
    sc_file = load_scene(ROOT / "tests" / "scenes" / "sky_follow.toml")
    a, b = render_reference(sc_file, 0.0), render_reference(sc_file, 2.0)
    assert np.abs(a - b).max() > 0.5


FURNACE = [{"reflectivity": 1.0}, {"transparency": 1.0, "ior": 1.5}]


def furnace(material):
    """A mirror or clear glass ball under zenith = horizon = dusk, glow 0, lights low enough to dim the sky:
    the sky is the uniform D * horizon; returns the scene, that colour and the pixels well inside the ball."""
    colour = [0.6, 0.7, 0.8]
    uniform = {"zenith": colour, "horizon": colour, "dusk": colour, "glow": 0.0}
    cam = {"position": [0.0, 0.0, 4.0], "yaw": -90.0, "pitch": 0.0, "fov": 45.0}
    lights = [light_at(-5.0, color=[1, 1, 1]), light_at(30.0, azimuth_deg=0, color=[0.3, 0.3, 0.3])]
    sphere = {"position": [0.0, 0.0, 0.0], "radius": 1.2, "color": [0.3, 0.9, 0.1], **material}
    sc = scene(lights, sky=uniform, spheres=[sphere], camera=cam, width=80, height=60, bounces=12)
    uniform_sky = closed_form(directions(100), sc)
    assert np.ptp(uniform_sky, axis=0).max() < 1e-15 and np.all(uniform_sky[0] < 0.7 * np.array(colour))
    _, _, impact = sphere_hits(cam["position"], primary_rays(cam["position"], -90.0, 0.0, 45.0, 80, 60), [0, 0, 0], 1.2)
    interior = impact < 0.97 * 1.2
    assert interior.sum() > 1000
    return sc, uniform_sky[0], interior


@pytest.mark.parametrize("material", FURNACE, ids=["mirror", "glass"])
def test_furnace_in_a_uniform_dynamic_sky(material):
    sc, colour, interior = furnace(material)
    err = np.abs(render_reference(sc) - colour)
    if "reflectivity" in material:
        assert err.max() < 1e-15, "a perfect mirror shows the uniform sky exactly"
    assert err[interior].max() < 1e-4 and np.percentile(err, 99) < 1e-3  # glass: F^11 left after 12 bounces


def test_pruning_bound_covers_the_brightest_sky():
    sc = load_scene(ROOT / "tests" / "scenes" / "sky_follow.toml")
    d = np.concatenate(
        [directions(20000), np.array(sc.lights_at(0.0)) / np.linalg.norm(sc.lights_at(0.0), axis=1)[:, None]]
    )
    brightest = max(float(sky_of(sc, d, t).max()) for t in (0.0, 3.0, 9.0))
    s = sc.sky
    expected = max(
        max(s.zenith[c], s.horizon[c], s.dusk[c]) + s.glow * sum(o.color[c] for o in sc.lights) for c in range(3)
    )
    assert sky_bound(sc) == expected >= brightest > 0.7 * expected
    assert radiance_bound(sc) >= sky_bound(sc)
    assert sky_bound(replace(sc, sky=replace(sc.sky, follow_lights=False))) == max(*s.zenith, *s.horizon)


# --------------------------------------------------------------------------- keys and the compiled feature


@pytest.mark.parametrize(
    "key,value,needle",
    [
        ("follow_lights", 1, "sky.follow_lights: must be true or false"),
        ("glow", -0.5, "sky.glow: must be in [0, 1e+09], got -0.5"),
        ("glow_size", 0.05, "sky.glow_size: must be in [0.1, 180], got 0.05"),
        ("glow_size", 200, "sky.glow_size: must be in [0.1, 180], got 200.0"),
        ("dusk", [1, 0.5], "sky.dusk: must be an array of 3 numbers, got 2 elements"),
        ("dusk", [1, -0.5, 0], "sky.dusk: colour components must be >= 0"),
        ("dusk_elevation", 0, "sky.dusk_elevation: must be in [1e-09, 90], got 0.0"),
        ("dusk_elevation", 5e-324, "sky.dusk_elevation: must be in [1e-09, 90], got 5e-324"),  # sin() underflows to 0
        ("dusk_elevation", 91, "sky.dusk_elevation: must be in [1e-09, 90], got 91.0"),
        ("night", 1.5, "sky.night: must be in [0, 1], got 1.5"),
        ("night", float("nan"), "sky.night: must be finite, got nan"),
        ("follow_light", True, "sky.follow_light: unknown key (did you mean 'follow_lights'?)"),
    ],
)
def test_bad_sky_keys_are_one_line_errors(key, value, needle):
    with pytest.raises(UserError) as e:
        parse_scene({"sky": {key: value}}, "scenes/x.toml")
    assert str(e.value).startswith(f"scenes/x.toml: {needle}")
    assert "\n" not in str(e.value)


def test_sky_fields_validate_in_python_and_round_trip():
    with pytest.raises(SceneError, match=r"^Sky\.glow_size: must be in \[0\.1, 180\], got 0\.0$"):
        replace(Sky(), glow_size=0)
    sc = load_scene(ROOT / "tests" / "scenes" / "sky_follow.toml")
    doc = scene_to_dict(sc)
    assert {"follow_lights", "glow", "glow_size", "dusk", "dusk_elevation", "night"} <= set(doc["sky"])
    assert parse_scene(doc) == sc
    assert Sky().follow_lights is False, "off by default: existing scenes keep the plain gradient"


def test_sky_lights_compile_only_when_on_and_lit():
    lit = scene([light_at(10.0)])
    assert ShaderConfig.for_scene(lit).defines()["HAS_SKY_LIGHTS"] == 1
    assert (
        ShaderConfig.for_scene(scene([light_at(10.0)], sky={"follow_lights": False})).defines()["HAS_SKY_LIGHTS"] == 0
    )
    assert ShaderConfig.for_scene(scene()).defines()["HAS_SKY_LIGHTS"] == 0  # no lights: the plain gradient
    assert ShaderConfig.general().defines()["HAS_SKY_LIGHTS"] == 1  # switched by uSkyFollow


# --------------------------------------------------------------------------- the shader


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_gpu_no_lights_is_the_plain_gradient_exactly(render_gpu, general):
    ball = [{"position": [0.0, 0.0, -4.0], "radius": 1.0, "reflectivity": 0.5}]
    on, off = scene(spheres=ball, ambient=0.1), scene(spheres=ball, ambient=0.1, sky={"follow_lights": False})
    assert np.array_equal(render_gpu(on, general=general), render_gpu(off, general=general))


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_gpu_sky_is_the_closed_form(render_gpu, general):
    """A sky-only view through the centre pixel of an odd-sized image, which looks exactly along light 0."""
    lights = [
        light_at(6.0, azimuth_deg=-80.0, color=[1.0, 0.8, 0.5], orbit_speed=10.0),
        light_at(35.0, azimuth_deg=-120.0, color=[0.2, 0.3, 0.9]),
        light_at(-3.0, azimuth_deg=-40.0, color=[0.6, 0.6, 0.6]),
    ]
    time = 1.5
    probe = scene(lights)
    s = np.array(probe.lights_at(time)[0]) / np.linalg.norm(probe.lights_at(time)[0])
    yaw, pitch = math.degrees(math.atan2(s[2], s[0])), math.degrees(math.asin(s[1]))
    cam = {"position": [0.0, 0.0, 0.0], "yaw": yaw, "pitch": pitch, "fov": 50.0}
    sc = scene(lights, camera=cam, width=81, height=61)
    image = render_gpu(sc, time=time, general=general)
    d = primary_rays(cam["position"], yaw, pitch, 50.0, 81, 61)
    expected = closed_form(d, sc, time)
    np.testing.assert_allclose(image, expected, rtol=2e-6, atol=2e-6)
    centre = closed_form(s[None], sc, time)[0]
    np.testing.assert_allclose(image[30, 40], centre, rtol=2e-6)
    assert centre[0] > closed_form(s[None], scene(lights, sky={"glow": 0.0}), time)[0][0] + 0.69, "the glow's peak"


@pytest.mark.gl
def test_gpu_double_shader_follows_the_lights(render_gpu, gl):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer

    sc = load_scene(ROOT / "tests" / "scenes" / "sky_follow.toml").with_overrides(width=80, height=60)
    r = GpuRenderer(sc, double=True, prune=False)
    try:
        image = r.render(FlyCamera.from_scene(sc.camera), sc.lights_at(2.0), 80, 60)
    finally:
        r.delete()
    err = np.abs(image - render_reference(sc, 2.0))
    assert np.percentile(err, 99) < 1e-4, np.percentile(err, 99)


@pytest.mark.gl
@pytest.mark.parametrize("material", FURNACE, ids=["mirror", "glass"])
def test_gpu_furnace_in_a_uniform_dynamic_sky(render_gpu, material):
    sc, colour, interior = furnace(material)
    err = np.abs(render_gpu(sc, prune=False) - colour)
    assert err[interior].max() < 1e-4 and np.percentile(err, 99) < 1e-3, (err[interior].max(), np.percentile(err, 99))


@pytest.mark.gl
def test_gpu_pruning_stays_below_its_threshold_with_a_bright_glow(render_gpu):
    sc = load_scene(ROOT / "tests" / "scenes" / "sky_follow.toml").with_overrides(max_bounces=10)
    diff = np.abs(render_gpu(sc, time=2.0, prune=False) - render_gpu(sc, time=2.0))
    assert diff.max() <= 1e-3 and diff.mean() <= 1e-5, (diff.max(), diff.mean())


@pytest.mark.gl
def test_time_flag_moves_the_glow(tmp_path):
    """`--time` renders of an orbiting light differ in the sky: the glow has moved."""
    out = []
    for t in ("0", "2"):
        path = tmp_path / f"t{t}.npy"
        cmd = [
            sys.executable,
            "main.py",
            "--scene",
            "tests/scenes/sky_follow.toml",
            "--time",
            t,
            "--width",
            "80",
            "--height",
            "60",
            "--output",
            str(path),
        ]
        subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, timeout=120)
        out.append(np.load(path))
    assert np.abs(out[0] - out[1]).max() > 0.5


def indirect_furnace():
    """A plane under a uniform dynamic sky (zenith = horizon = dusk, glow 0) dimmed by a set light that
    cannot light the plane from above: every cosine-distributed ray sees D * horizon, so L = rho D horizon."""
    colour, rho = [0.9, 0.8, 0.6], np.array([0.7, 0.5, 0.3])
    sky = {"zenith": colour, "horizon": colour, "dusk": colour, "glow": 0.0}
    cam = {"position": [0.0, 1.0, 4.0], "yaw": -90.0, "pitch": -20.0, "fov": 60.0}
    sc = parse_scene(
        {
            "sky": {**SKY, **sky},
            "camera": cam,
            "light": [light_at(-5.0, color=[1, 1, 1])],
            "plane": [{"position": [0, 0, 0], "color": list(rho)}],
            "render": {"width": 20, "height": 14, "max_bounces": 0, "ambient": 0.0, "indirect": True},
        }
    )
    uniform = closed_form(np.array([[0.0, 1.0, 0.0]]), sc)[0]
    assert np.all(uniform < 0.5 * np.array(colour)), "the set light dims the sky"
    ground = primary_rays(cam["position"], -90.0, -20.0, 60.0, 20, 14)[..., 1] < 0.0
    assert ground.any() and (~ground).any()
    return sc, rho * uniform, uniform, ground


def test_indirect_light_sees_the_dynamic_sky():
    sc, lit, uniform, ground = indirect_furnace()
    image = render_reference(sc, seed=3)
    np.testing.assert_allclose(image[ground], np.broadcast_to(lit, image[ground].shape), rtol=1e-13)
    np.testing.assert_allclose(image[~ground], np.broadcast_to(uniform, image[~ground].shape), rtol=1e-13)


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_gpu_indirect_light_sees_the_dynamic_sky(render_gpu, general):
    sc, lit, uniform, ground = indirect_furnace()
    image = render_gpu(sc, seed=3, general=general)
    np.testing.assert_allclose(image[ground], np.broadcast_to(lit, image[ground].shape), rtol=2e-6)
    np.testing.assert_allclose(image[~ground], np.broadcast_to(uniform, image[~ground].shape), rtol=2e-6)


@pytest.mark.gl
def test_gpu_sky_uniforms_exist_only_where_the_sky_follows(gl):
    from OpenGL import GL

    from raytracer.gpu.renderer import GpuRenderer

    lit = [light_at(10.0)]
    for sc, general, present in (
        (scene(lit), False, True),
        (scene(lit, sky={"follow_lights": False}), False, False),
        (scene(), False, False),
        (scene(lit, sky={"follow_lights": False}), True, True),
    ):
        r = GpuRenderer(sc, general=general)
        try:
            found = GL.glGetUniformLocation(r.active.program, "uSkyLightDir") >= 0
        finally:
            r.delete()
        assert found == present, (sc.sky.follow_lights, len(sc.lights), general)


@pytest.mark.gl
@pytest.mark.parametrize("follow", [True, False], ids=["follow", "plain"])
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_lights_with_nothing_to_light_print_no_warning(render_gpu, capsys, follow, general):
    """A sky-only view with lights: their shading uniforms are unused, which is no reason to print."""
    render_gpu(scene([light_at(10.0)], sky={"follow_lights": follow}), general=general)
    assert capsys.readouterr().err == ""
