"""The Python API: equal to the command line bit for bit, typed errors, no prints, one context per Renderer."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import raytracer
from raytracer import cli
from raytracer.errors import GLEnvironmentError, RaytracerError, SceneError, UserError

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT / "scenes" / "default.toml"
GLASS = ROOT / "tests" / "scenes" / "glass_shadows.toml"


def cli_npy(tmp_path: Path, *flags: str) -> np.ndarray:
    out = tmp_path / f"cli{len(list(tmp_path.iterdir()))}.npy"
    assert cli.main([*flags, "--output", str(out)]) == 0
    return np.load(out)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return (
        a.dtype == b.dtype == np.float32 and a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))
    )


# (API keyword arguments, the CLI flags that mean the same)
CASES = [
    (DEFAULT, {"width": 48, "height": 32}, ["--width", "48", "--height", "32"]),
    (
        DEFAULT,
        {"width": 40, "height": 30, "max_bounces": 1, "view": "normals"},
        ["--width", "40", "--height", "30", "--max-bounces", "1", "--view", "normals"],
    ),
    (
        GLASS,
        {"width": 32, "height": 24, "spp": 4, "seed": 7, "time": 1.25},
        ["--width", "32", "--height", "24", "--spp", "4", "--seed", "7", "--time", "1.25"],
    ),
    (
        DEFAULT,
        {"width": 36, "height": 20, "camera": raytracer.Camera(position=(-1.0, 2.0, 4.0), yaw=-80.0, pitch=-12.5)},
        ["--width", "36", "--height", "20", "--camera-position=-1,2,4", "--yaw", "-80", "--pitch", "-12.5"],
    ),
    (
        GLASS,
        {"width": 12, "height": 9, "renderer": "reference", "spp": 2, "seed": 3},
        ["--width", "12", "--height", "9", "--renderer", "reference", "--spp", "2", "--seed", "3"],
    ),
]


@pytest.mark.gl
@pytest.mark.parametrize("path,kwargs,flags", CASES, ids=["default", "view-bounces", "spp-seed-time", "camera", "ref"])
def test_render_equals_the_cli_npy_bit_for_bit(tmp_path, capfd, path, kwargs, flags):
    scene = raytracer.load_scene(path)
    kw = dict(kwargs)
    if "camera" in kw:  # the CLI's flags replace the scene camera's position, yaw and pitch, keeping its fov
        kw["camera"] = raytracer.Camera(**{**kw["camera"].__dict__, "fov": scene.camera.fov})
    img = raytracer.render(scene, **kw)
    assert capfd.readouterr() == ("", "")  # the API prints nothing
    assert same_bits(img, cli_npy(tmp_path, "--scene", str(path), *flags))


@pytest.mark.gl
def test_a_renderer_keeps_one_context_and_matches_render(tmp_path):
    scene = raytracer.load_scene(DEFAULT)
    cams = [
        raytracer.Camera(
            position=(4 * math.sin(a), 1.6, 4 * math.cos(a)),
            yaw=math.degrees(math.atan2(-math.cos(a), -math.sin(a))),
            pitch=-8.0,
        )
        for a in (0.0, 2.0)
    ]
    with raytracer.Renderer(scene, width=40, height=24) as r, raytracer.Renderer(scene, width=20, height=12) as small:
        info = r.info
        frames = [r.render(camera=c) for c in cams]
        tiny = small.render()  # a second renderer in between: each makes its own context current
        again = r.render(camera=cams[0])
        r.set_scene(raytracer.load_scene(GLASS))
        glass = r.render()
    assert info["backend"] and info["gl_renderer"] and isinstance(info["software_rasterizer"], bool)
    assert same_bits(frames[0], again) and not np.array_equal(frames[0], frames[1])
    assert same_bits(frames[1], raytracer.render(scene, width=40, height=24, camera=cams[1]))
    assert same_bits(tiny, raytracer.render(scene, width=20, height=12))
    assert same_bits(glass, raytracer.render(raytracer.load_scene(GLASS), width=40, height=24))
    with pytest.raises(UserError, match="closed"):
        r.render()


@pytest.mark.gl
def test_a_renderer_leaves_the_callers_context_current(gl):
    from OpenGL import GL

    with raytracer.Renderer(raytracer.Scene(), width=4, height=4) as r:
        r.render()
    assert GL.glGetString(GL.GL_VERSION)  # the session's context is current again
    buffer = GL.glGenBuffers(1)
    GL.glDeleteBuffers(1, [buffer])


def _scene() -> raytracer.Scene:
    return raytracer.Scene(spheres=(raytracer.Sphere((0, 0, 0), 1),), render=raytracer.Render(width=8, height=8))


BAD_CALLS = [
    (lambda: raytracer.render(_scene(), width=0), UserError, "render: width: must be an integer in [1, 16384], got 0"),
    (lambda: raytracer.render(_scene(), height=2.5), UserError, "height: must be an integer"),
    (lambda: raytracer.render(_scene(), max_bounces=33), UserError, "max_bounces: must be an integer in [0, 32]"),
    (lambda: raytracer.render(_scene(), spp=0), UserError, "spp: must be an integer in [1, 65536]"),
    (lambda: raytracer.render(_scene(), seed=-1), UserError, "seed: must be an integer in [0, 4294967295]"),
    (lambda: raytracer.render(_scene(), time=math.nan), UserError, "time: must be finite"),
    (lambda: raytracer.render(_scene(), view="xray"), UserError, "view: must be one of shaded, normals"),
    (lambda: raytracer.render(_scene(), renderer="cpu"), UserError, "renderer: must be one of gpu, reference"),
    (lambda: raytracer.render(_scene(), renderer="reference", view="id"), UserError, "debug views are GPU-only"),
    (lambda: raytracer.render(_scene(), camera=(0, 1, 5)), UserError, "camera: must be a raytracer.Camera"),
    (lambda: raytracer.render("scenes/default.toml"), UserError, "scene: must be a raytracer.Scene"),
    (lambda: raytracer.Sphere((0, 0, 0), -1), SceneError, "Sphere.radius: must be > 0, got -1.0"),
    (lambda: raytracer.Camera(fov=0), SceneError, "Camera.fov: must be in (0, 180)"),
    (lambda: raytracer.load_scene("/nonexistent/x.toml"), SceneError, "no such file"),
    (lambda: raytracer.load_scene(None), SceneError, "load_scene: path: must be a file path"),
    (lambda: raytracer.save_scene(_scene(), 3), UserError, "save_scene: path: must be a file path"),
    (lambda: raytracer.save_image(np.zeros((2, 2, 3)), None), UserError, "save_image: path: must be a file path"),
    (lambda: raytracer.save_image(np.zeros((2, 2, 3)), "x.jpg"), UserError, "save_image: unknown image type"),
    (lambda: raytracer.save_image(np.zeros((2, 2)), "x.png"), UserError, "img: must be an (H, W, 3) array"),
    (lambda: raytracer.to_srgb8(np.zeros((2, 2, 3), np.uint8)), UserError, "must hold linear radiance as floats"),
    (lambda: raytracer.Renderer(_scene(), gl_backend="vulkan"), UserError, "--gl-backend 'vulkan': must be one of"),
    (lambda: raytracer.Renderer(_scene(), gl_backend="osmesa", gpu=0), UserError, "needs --gl-backend egl-device"),
]


@pytest.mark.parametrize("call,kind,text", BAD_CALLS, ids=[t.split(":")[0][:30] for _, _, t in BAD_CALLS])
def test_errors_are_typed_one_line_and_never_exit_or_print(capfd, call, kind, text):
    with pytest.raises(kind) as e:
        call()
    assert isinstance(e.value, RaytracerError) and text in str(e.value) and "\n" not in str(e.value)
    assert capfd.readouterr() == ("", "")


@pytest.mark.gl
def test_no_context_is_a_gl_environment_error(monkeypatch, capfd):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(GLEnvironmentError, match="glfw: GLFW found no display"):
        raytracer.Renderer(_scene(), gl_backend="glfw")
    assert capfd.readouterr() == ("", "")  # GLFW's own warning is caught, not printed


def test_save_image_writes_the_clis_formats_atomically(tmp_path):
    rng = np.random.default_rng(1)
    img = (rng.random((5, 7, 3)) * 1.5).astype(np.float32)
    for suffix in (".png", ".npy", ".pfm"):
        raytracer.save_image(img, tmp_path / f"a{suffix}")
    assert same_bits(np.load(tmp_path / "a.npy"), img)
    png = np.asarray(Image.open(tmp_path / "a.png"))
    assert png.dtype == np.uint8 and np.array_equal(png, raytracer.to_srgb8(img))
    from raytracer.core.image_io import read_pfm

    assert same_bits(read_pfm(tmp_path / "a.pfm"), img)
    # to_srgb8 against the sRGB curve written out (IEC 61966-2-1), 0 and >1 clamped
    x = np.array([[[0.0, 0.0031308, 0.5], [1.0, 7.0, -1.0]]], np.float32)
    expected = [[[0, round(255 * 12.92 * 0.0031308), round(255 * (1.055 * 0.5 ** (1 / 2.4) - 0.055))], [255, 255, 0]]]
    assert raytracer.to_srgb8(x).tolist() == expected
    (tmp_path / "keep.png").write_bytes(b"good")
    with pytest.raises(UserError):
        raytracer.save_image(img, tmp_path / "missing" / "x.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npy", "a.pfm", "a.png", "keep.png"]


def test_the_api_lists_the_shaders_views_and_every_name_has_a_docstring():
    import re

    from raytracer.resources import SHADER_DIR

    defines = re.findall(r"^#define VIEW_(\w+) (\d+)$", (SHADER_DIR / "lib" / "views.glsl").read_text(), re.M)
    assert raytracer.api.VIEWS == tuple(name.lower() for name, index in sorted(defines, key=lambda d: int(d[1])))
    for name in raytracer.__all__:
        obj = getattr(raytracer, name)
        assert obj.__doc__ and obj.__doc__.strip(), name
    for name in ("render", "close", "set_scene", "info", "__init__"):
        assert getattr(raytracer.Renderer, name).__doc__, name


def test_importing_raytracer_imports_no_opengl():
    code = (
        "import sys, raytracer; raytracer.load_scene(raytracer.resources.DEFAULT_SCENE); print('OpenGL' in sys.modules)"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "False", r.stderr


@pytest.mark.gl
def test_the_readmes_from_python_example_runs(tmp_path):
    """The README's notebook example, run as it stands in a folder of its own."""
    import re

    text = (ROOT / "README.md").read_text()
    section = text[text.index("## From Python") :]
    code = re.search(r"```python\n(.*?)```", section, re.S)[1]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = r.stdout.splitlines()
    assert lines[0] == "(200, 320, 3) float32" and lines[-1] == "Sphere.radius: must be > 0, got -1.0", r.stdout
    assert Image.open(tmp_path / "turntable.png").size == (4 * 320, 200)
    glass = raytracer.load_scene(tmp_path / "glass.toml")
    assert glass.spheres[0].transparency == 0.9 and glass.spheres[1:] == raytracer.load_scene(DEFAULT).spheres[1:]


@pytest.mark.gl
def test_a_framebuffer_the_driver_refuses_is_a_gl_environment_error(monkeypatch, capfd):
    from OpenGL import GL

    with raytracer.Renderer(_scene()) as r:
        monkeypatch.setattr(GL, "glCheckFramebufferStatus", lambda target: 0)  # as a driver without RGBA32F
        with pytest.raises(GLEnvironmentError, match=r"cannot render into a 8x8 RGBA32F framebuffer \(status 0x0\)"):
            r.render()
    assert capfd.readouterr() == ("", "")


@pytest.mark.gl
def test_a_shader_the_driver_rejects_on_set_scene_is_a_gl_environment_error(monkeypatch):
    from raytracer.errors import ShaderCompileError
    from raytracer.gpu import tracer_program

    def rejected(*_):
        raise ShaderCompileError("raytrace.frag failed to compile:\nlib/surface.glsl:3:1: error: driver says no")

    glass = raytracer.Scene(spheres=(raytracer.Sphere((0, 0, 0), 1, transparency=1.0),), render=_scene().render)
    with raytracer.Renderer(_scene()) as r:
        before = r.render()
        monkeypatch.setattr(tracer_program, "link_program", rejected)  # the glass scene needs a program of its own
        with pytest.raises(GLEnvironmentError, match="driver says no"):
            r.set_scene(glass)
        monkeypatch.undo()
        assert same_bits(r.render(), before)  # the renderer keeps its last scene
