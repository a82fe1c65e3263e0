"""The environment map as the sky ([sky] image; docs/model.md, "The environment map"): the direction-to-uv
convention at the six axes (rotation 0 and 90) on the GPU and in the reference, the map in reflections,
refractions and the indirect bounce, the GPU against the float64 reference, the scene keys and every bad
input as one line."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raytracer.core.environment import EnvironmentMap
from raytracer.core.hdr_io import exr_bytes, write_hdr_bytes
from raytracer.core.loader import load_scene, parse_scene
from raytracer.core.scene import Camera, Render, Scene, Sky, Sphere
from raytracer.errors import SceneError
from raytracer.reference import render_reference, trace_rays
from raytracer.tools.compare import image_metrics
from tests.test_cli import run
from tests.util import assert_one_line_error

# Six colours, one per axis, written from the convention alone: u = 0.5 at +X, 0.75 at +Z, 0.25 at -Z, 0 (= 1)
# at -X; v = 0 (row 0) straight up, v = 1 (the last row) straight down.
AXES = {
    "+X": ((1.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    "-X": ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "+Z": ((0.0, 0.0, 1.0), (0.0, 0.0, 1.0)),
    "-Z": ((0.0, 0.0, -1.0), (1.0, 1.0, 0.0)),
    "up": ((0.0, 1.0, 0.0), (1.0, 0.0, 1.0)),
    "down": ((0.0, -1.0, 0.0), (0.0, 1.0, 1.0)),
}


def axis_map() -> np.ndarray:
    """16 x 5 texels: row 0 'up', row 4 'down', the middle row (v = 0.5 exactly at its centre) in four blocks of
    four columns around u = 0.5, 0.75, 0.25 and 0/1, so the bilinear lookup at each axis reads one colour."""
    w, h = 16, 5
    t = np.full((h, w, 3), 0.05, np.float32)
    t[0], t[4] = AXES["up"][1], AXES["down"][1]
    for name, cols in (("+X", range(6, 10)), ("+Z", range(10, 14)), ("-Z", range(2, 6)), ("-X", (14, 15, 0, 1))):
        t[2, list(cols)] = AXES[name][1]
    return t


def env_scene(texels, rotation=0.0, **render) -> Scene:
    sky = Sky(environment=EnvironmentMap(texels), rotation=rotation)
    return Scene(render=Render(**{"width": 1, "height": 1, "ambient": (0.0, 0.0, 0.0), **render}), sky=sky)


def _turn(d, degrees):
    """Ry(degrees) d: the right-handed turn about +Y (counter-clockwise seen from above)."""
    a = np.radians(degrees)
    x, y, z = d
    return (np.cos(a) * x + np.sin(a) * z, y, -np.sin(a) * x + np.cos(a) * z)


@pytest.mark.parametrize("rotation", [0.0, 90.0])
def test_reference_sees_each_axis_colour_exactly_there(rotation):
    sc = env_scene(axis_map(), rotation)
    for name, (d, colour) in AXES.items():
        # turning the map by `rotation` carries what it showed at d to Ry(rotation) d
        seen = trace_rays(sc, np.zeros(3), np.array([_turn(d, rotation)]))[0]
        np.testing.assert_allclose(seen, colour, atol=1e-12, err_msg=f"{name}, rotation {rotation}")


@pytest.mark.gl
@pytest.mark.parametrize("rotation", [0.0, 90.0])
def test_gpu_sees_each_axis_colour_exactly_there(render_gpu, rotation):
    base = env_scene(axis_map(), rotation)
    for name, (d, colour) in AXES.items():
        x, y, z = _turn(d, rotation)
        # a 1 x 1 image's ray is the camera's forward vector; the pitch stops at 89 degrees, which is still row
        # 0 (or the last row) alone under CLAMP
        pitch = 89.0 if y > 0.5 else -89.0 if y < -0.5 else 0.0
        yaw = float(np.degrees(np.arctan2(z, x))) if abs(y) < 0.5 else -90.0
        sc = replace(base, camera=Camera(position=(0.0, 0.0, 0.0), yaw=yaw, pitch=pitch, fov=1.0))
        np.testing.assert_allclose(render_gpu(sc)[0, 0], colour, atol=1e-6, err_msg=f"{name}, rotation {rotation}")


def _rich_map(w=64, h=32) -> np.ndarray:
    """A smooth, high-dynamic-range map without symmetry (so a flip or a turn shows)."""
    v, u = np.meshgrid((np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    t = np.stack([1.0 + np.cos(2 * np.pi * u) * (1 - v), 0.2 + 3.0 * v * v, 0.5 + 0.4 * np.sin(2 * np.pi * u)], -1)
    t[2:4, 10:13] = (40.0, 30.0, 20.0)  # a small bright patch
    return t.astype(np.float32)


def _lit_scene(texels, **sky):
    return Scene(
        camera=Camera(position=(0.0, 1.0, 5.0), yaw=-90.0, pitch=-5.0, fov=60.0),
        render=Render(width=96, height=64, ambient=(0.05, 0.05, 0.05), max_bounces=4),
        sky=Sky(environment=EnvironmentMap(texels), **{"intensity": 0.8, "rotation": 37.0, **sky}),
        spheres=(
            Sphere((-1.2, 1.0, 0.0), 1.0, (0.9, 0.9, 0.9), reflectivity=1.0),  # a mirror: reflections of the map
            Sphere((1.2, 1.0, 0.0), 1.0, (1.0, 1.0, 1.0), transparency=1.0, ior=1.5),  # glass: refractions
        ),
    )


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True])
def test_gpu_matches_the_reference_with_mirror_and_glass(render_gpu, general):
    sc = _lit_scene(_rich_map())
    gpu = render_gpu(sc, general=general)
    ref = render_reference(sc)
    m = image_metrics(gpu, ref)
    assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, m  # docs/accuracy.md's bounds
    # the map is really seen: the top-left (sky through the mirror's side) is not the plain gradient
    assert abs(float(ref.mean()) - float(render_reference(replace(sc, sky=Sky())).mean())) > 0.05


@pytest.mark.gl
def test_indirect_bounce_sees_the_map(render_gpu):
    """A white diffuse sphere alone under a constant map L with indirect light: every cosine-sampled ray
    leaves the convex sphere, so its pixels are rho L exactly, whatever the random numbers (GPU and reference)."""
    L = 0.75  # exact in float32
    sc = Scene(
        camera=Camera(position=(0.0, 0.0, 4.0), yaw=-90.0, pitch=0.0, fov=40.0),
        render=Render(width=48, height=32, ambient=(0.0, 0.0, 0.0), indirect=True),
        sky=Sky(environment=EnvironmentMap(np.full((8, 16, 3), L, np.float32))),
        spheres=(Sphere((0.0, 0.0, 0.0), 1.0, (0.6, 0.5, 0.4)),),
    )
    ref = render_reference(sc)
    gpu = render_gpu(sc)
    centre = ref[16, 24]
    np.testing.assert_allclose(centre, np.array([0.6, 0.5, 0.4]) * L, rtol=1e-12)
    np.testing.assert_allclose(gpu[16, 24], centre, rtol=1e-6)
    np.testing.assert_allclose(gpu[0, 0], [L, L, L], rtol=1e-6)  # the background is the map


def test_scene_file_keys_relative_path_and_round_trip(tmp_path):
    from raytracer.core.writer import save_scene

    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "m.hdr").write_bytes(write_hdr_bytes(np.full((4, 8, 3), 0.5, np.float32)))
    (tmp_path / "s.toml").write_text('[sky]\nimage = "maps/m.hdr"\nintensity = 2.0\nrotation = -45\nlight = true\n')
    sc = load_scene(tmp_path / "s.toml")
    assert sc.sky.environment is not None and sc.sky.environment.texels.shape == (4, 8, 3)
    assert (sc.sky.intensity, sc.sky.rotation, sc.sky.light) == (2.0, -45.0, True)
    (tmp_path / "out").mkdir()
    save_scene(sc, tmp_path / "out" / "copy.toml")
    assert 'image = "../maps/m.hdr"' in (tmp_path / "out" / "copy.toml").read_text()
    assert load_scene(tmp_path / "out" / "copy.toml") == sc
    again = replace(sc.sky, intensity=3.0)
    assert again.environment is sc.sky.environment, "a replace() keeping the file does not read it again"


def test_without_an_image_the_shader_is_compiled_without_the_map():
    from raytracer.gpu.shader_source import ShaderConfig

    plain = load_scene(__import__("raytracer.resources", fromlist=["x"]).DEFAULT_SCENE)
    d = ShaderConfig.for_scene(plain).defines()
    assert d["HAS_ENV_MAP"] == 0 and d["HAS_ENV_LIGHT"] == 0
    assert ShaderConfig.for_scene(plain) == ShaderConfig.for_scene(replace(plain, sky=replace(plain.sky)))


def _bad_cases(tmp_path):
    (tmp_path / "ok.hdr").write_bytes(write_hdr_bytes(np.full((4, 8, 3), 1.0, np.float32)))
    (tmp_path / "black.exr").write_bytes(exr_bytes(np.zeros((4, 8, 3), np.float32)))
    nan = np.ones((4, 8, 3), np.float32)
    nan[1, 2, 0] = np.nan
    nan[2, 2, 1] = -3.0
    (tmp_path / "nan.exr").write_bytes(exr_bytes(nan))
    full = write_hdr_bytes(np.full((6, 8, 3), 1.0, np.float32))
    (tmp_path / "cut.hdr").write_bytes(full[: len(full) - 40])
    (tmp_path / "photo.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 32)
    (tmp_path / "huge.hdr").write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 40000\n")
    return [
        ('image = "none.hdr"', "sky.image", "no such file"),
        ('image = "cut.hdr"', "sky.image", "truncated"),
        ('image = "photo.png"', "sky.image", "is a PNG, not an HDR image"),
        ('image = "nan.exr"', "sky.image", "2 texels are NaN, infinite or negative"),
        ('image = "huge.hdr"', "sky.image", "map limit of 16384 texels a side"),
        ('image = "black.exr"\nlight = true', "sky.light", "black everywhere"),
        ('image = "ok.hdr"\nintensity = -1', "sky.intensity", "got -1.0"),
        ('image = "ok.hdr"\nintensity = 1e7', "sky.intensity", "[0, 1e+06]"),
        ('image = "ok.hdr"\nrotation = 400', "sky.rotation", "[-360, 360]"),
        ('image = "ok.hdr"\nfollow_lights = true', "sky.follow_lights", "cannot follow the lights"),
        ("light = true", "sky.light", "needs an environment map"),
        ('image = ""', "sky.image", "empty"),
    ]


def test_every_bad_input_is_one_line_exit_2_naming_file_and_key(tmp_path):
    for i, (body, key, needle) in enumerate(_bad_cases(tmp_path)):
        scene = tmp_path / f"bad{i}.toml"
        scene.write_text(f"[sky]\n{body}\n")
        out = tmp_path / f"out{i}.png"
        assert_one_line_error(run("--scene", str(scene), "--output", str(out)), 2, f"bad{i}.toml", key, needle)
        assert not out.exists()
        with pytest.raises(SceneError, match=key.split(".")[1]):
            load_scene(scene)


def test_api_objects_obey_the_same_rules():
    with pytest.raises(SceneError, match="Sky.follow_lights"):
        Sky(environment=EnvironmentMap(np.ones((2, 4, 3))), follow_lights=True)
    with pytest.raises(SceneError, match="Sky.light: the environment map is black"):
        Sky(environment=EnvironmentMap(np.zeros((2, 4, 3))), light=True)
    with pytest.raises(SceneError, match="sky.rotation: must be finite"):
        parse_scene({"sky": {"rotation": float("nan")}})


def test_a_map_made_from_arrays_is_not_silently_dropped_by_save_scene(tmp_path):
    from raytracer.core.writer import save_scene
    from raytracer.errors import UserError

    sc = env_scene(axis_map())
    with pytest.raises(UserError, match="environment map was made from arrays"):
        save_scene(sc, tmp_path / "s.toml")
    assert not (tmp_path / "s.toml").exists()


@pytest.mark.gl
def test_one_renderer_uploads_its_map_once_for_all_its_programs(gl, monkeypatch):
    """The screen tiles' class programs draw from the renderer's one copy of the map (gpu/env_upload.py's
    EnvTextureCache), as they do from its one copy of the meshes; a rotation edit uploads nothing."""
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu import env_upload
    from raytracer.gpu.renderer import GpuRenderer

    uploads = []
    real = env_upload.EnvTextures.__init__
    monkeypatch.setattr(env_upload.EnvTextures, "__init__", lambda self, *a: uploads.append(1) or real(self, *a))
    sc = _lit_scene(_rich_map())
    camera = FlyCamera.from_scene(sc.camera)
    r = GpuRenderer(sc)
    try:
        r.prepare(camera, 96, 64)  # the class programs besides the full tracer
        first = r.render(camera, sc.lights_at(0.0), 96, 64)
        assert len(r._programs) > 1 and len(uploads) == 1, "every program draws from the one upload"
        turned = replace(sc, sky=replace(sc.sky, rotation=80.0))
        r.set_scene(turned)
        image = r.render(camera, turned.lights_at(0.0), 96, 64)
        assert len(uploads) == 1 and not np.array_equal(image, first)
    finally:
        r.delete()
