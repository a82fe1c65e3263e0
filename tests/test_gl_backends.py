"""The headless GL backends: choice, device order, per-system messages, and the same image from each.

GL-free logic first (flags and environment, the device order on fake device lists, the Windows and
macOS paths by forcing sys.platform), then one subprocess per backend, since PyOpenGL's platform is
fixed per process: each renders every test scene, and all must give the same .npy bit for bit.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from raytracer import gl as gl_backends
from raytracer.errors import GLEnvironmentError, UserError
from raytracer.gl import GL_FIELDS, auto_order, is_software, resolve
from raytracer.gl.base import software_warning
from raytracer.gl.egl_device import Device, order
from raytracer.gl.hints import install_hint

ROOT = Path(__file__).resolve().parent.parent
SOFTWARE = ("EGL_MESA_device_software", "EGL_EXT_device_drm_render_node")


def fake(index: int, *ext: str, path: str | None = None) -> Device:
    return Device(index, tuple(ext), path)


def test_hardware_devices_come_first_in_egls_order_and_software_last():
    devices = [
        fake(0, *SOFTWARE),
        fake(1, "EGL_EXT_device_drm", path="/dev/dri/card1"),
        fake(2, "EGL_NV_device_cuda", "EGL_EXT_device_drm"),
        fake(3, *SOFTWARE),
    ]
    assert [d.index for d in order(devices)] == [1, 2, 0, 3]
    assert order(devices)[1].describe() == "EGL device 2 (hardware, NVIDIA)"
    assert devices[0].describe() == "EGL device 0 (software)"
    assert [d.index for d in order(devices[:1])] == [0]  # only the software device: it is used


def test_gpu_n_is_egls_own_numbering_and_a_missing_one_is_a_usage_error():
    devices = [fake(0, *SOFTWARE), fake(1, "EGL_EXT_device_drm")]
    assert [d.index for d in order(devices, gpu=0)] == [0]  # chosen by hand: even the software device
    with pytest.raises(
        UserError,
        match=r"--gpu / RAYTRACER_EGL_DEVICE = 2: EGL lists 2 device\(s\): EGL device 0 \(software\); EGL device 1",
    ):
        order(devices, gpu=2)


def test_a_gpu_that_fails_to_initialise_falls_back_to_the_software_device_and_says_so(monkeypatch):
    from raytracer.gl import egl_device

    devices = [fake(0, *SOFTWARE), fake(1, "EGL_EXT_device_drm", path="/dev/dri/card1")]
    tried = []

    class FakeContext(egl_device.DeviceContext):
        def __init__(self, device):  # no EGL: the hardware device fails as a driver without permission would
            tried.append(device.index)
            if not device.software:
                raise GLEnvironmentError("egl-device: eglInitialize failed")
            base.Context.__init__(self)
            self.device = device.describe()

    from raytracer.gl import base

    monkeypatch.setattr(egl_device, "enumerate_devices", lambda: devices)
    monkeypatch.setattr(egl_device, "DeviceContext", FakeContext)
    ctx = egl_device.open_context()
    assert tried == [1, 0] and ctx.device == "EGL device 0 (software)"
    assert ctx.notes == ("EGL device 1 (hardware, /dev/dri/card1): egl-device: eglInitialize failed",)
    assert ctx.hardware_listed == ("EGL device 1 (hardware, /dev/dri/card1)",)  # so the warning line will fire
    tried.clear()
    with pytest.raises(GLEnvironmentError, match="no device gave a context: EGL device 1"):
        egl_device.open_context(gpu=1)  # chosen by hand: no fallback
    assert tried == [1]


def test_flags_win_over_the_environment_and_bad_values_name_their_source():
    env = {"RAYTRACER_GL_BACKEND": "osmesa"}
    assert resolve(None, None, env).backend == "osmesa"
    assert resolve("surfaceless", None, env).backend == "surfaceless"
    assert resolve(None, None, {}) == gl_backends.Choice("auto", None)
    assert resolve(None, None, {"RAYTRACER_EGL_DEVICE": "1"}) == gl_backends.Choice("egl-device", 1)
    assert resolve(None, 0, {"RAYTRACER_EGL_DEVICE": "1"}).gpu == 0
    with pytest.raises(UserError, match="RAYTRACER_GL_BACKEND='egl': must be one of auto, egl-device"):
        resolve(None, None, {"RAYTRACER_GL_BACKEND": "egl"})
    with pytest.raises(UserError, match="RAYTRACER_EGL_DEVICE='gpu0'"):
        resolve(None, None, {"RAYTRACER_EGL_DEVICE": "gpu0"})
    with pytest.raises(UserError, match="needs --gl-backend egl-device"):
        resolve("osmesa", 0, {})


def test_software_rasterisers_are_recognised():
    for name in (
        "llvmpipe (LLVM 15.0.6, 256 bits)",
        "softpipe",
        "Google SwiftShader",
        "Microsoft Basic Render Driver",
        "GDI Generic",
        "Apple Software Renderer",
    ):
        assert is_software(name), name
    for name in (
        "NVIDIA GeForce RTX 4090/PCIe/SSE2",
        "AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.6)",
        "Mesa Intel(R) UHD Graphics 630 (CFL GT2)",
        "Apple M2",
    ):
        assert not is_software(name), name


def test_the_software_fallback_line_only_when_a_gpu_was_listed():
    llvmpipe = {"gl_renderer": "llvmpipe (LLVM 15.0.6, 256 bits)", "software_rasterizer": True}
    assert software_warning(llvmpipe, ()) is None
    assert software_warning({"gl_renderer": "NVIDIA RTX", "software_rasterizer": False}, ("EGL device 0",)) is None
    line = software_warning(llvmpipe, ("EGL device 1 (hardware, /dev/dri/renderD128)",))
    assert line.startswith("warning: rendering on llvmpipe") and "renderD128" in line and "\n" not in line
    assert "libegl-nvidia0" in line and "apt-get install libegl-mesa0" in line


@pytest.mark.parametrize("platform,name", [("win32", "Windows"), ("darwin", "macOS")])
def test_windows_and_macos_use_glfw_and_never_hint_apt_get(monkeypatch, platform, name):
    monkeypatch.setattr(sys, "platform", platform)
    assert auto_order() == ("glfw",)
    for what in ("egl", "osmesa", "glfw", "gpu"):
        assert "apt-get" not in install_hint(what) and "Debian" not in install_hint(what), (what, install_hint(what))
    for backend in ("egl-device", "surfaceless", "osmesa"):
        with pytest.raises(GLEnvironmentError, match=f"not available on {name}: use --gl-backend glfw"):
            gl_backends.open_context(backend)
    line = software_warning({"gl_renderer": "GDI Generic", "software_rasterizer": True}, ("a GPU",))
    assert "apt-get" not in line


def test_linux_order_and_hints():
    assert auto_order() == ("egl-device", "surfaceless", "osmesa", "glfw")
    assert "apt-get install libosmesa6" in install_hint("osmesa")


# --- the backends themselves, one process each ---------------------------------------------------------

SCENES = sorted((ROOT / "tests" / "scenes").glob("*.toml"))
_RENDER_ALL = """
import sys
from raytracer import cli
backend, out = sys.argv[1], sys.argv[2]
for scene in sys.argv[3:]:
    name = scene.rsplit('/', 1)[-1][:-5]
    flags = ['--scene', scene, '--width', '64', '--height', '48', '--output', f'{out}/{name}.npy']
    flags += ['--gl-backend', backend]
    if cli.main(flags) != 0:
        sys.exit(1)
sys.exit(cli.main(['--info', '--gl-backend', backend]))
"""


def render_all(backend: str, out: Path, display: str | None = None) -> dict:
    out.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "RAYTRACER_GL_BACKEND")}
    if display:
        env["DISPLAY"] = display
    r = subprocess.run(
        [sys.executable, "-c", _RENDER_ALL, backend, str(out), *map(str, SCENES)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stderr == "", r.stderr  # no warning: no GPU is listed here
    return json.loads(r.stdout)


@pytest.mark.gl
@pytest.mark.window
@pytest.mark.slow
def test_every_backend_renders_the_same_image(tmp_path, display):
    """egl-device (Mesa's software device), surfaceless, osmesa and glfw (under Xvfb) give the same bits:
    the same llvmpipe runs the same shader into the same RGBA32F framebuffer, whatever made the context."""
    infos = {b: render_all(b, tmp_path / b, display if b == "glfw" else None) for b in gl_backends.BACKENDS}
    for backend, info in infos.items():
        assert set(GL_FIELDS) <= set(info) and info["backend"] == backend, info
        assert info["glsl_version"] and info["gl_version"] and isinstance(info["software_rasterizer"], bool)
    first = tmp_path / gl_backends.BACKENDS[0]
    for scene in SCENES:
        expected = np.load(first / f"{scene.stem}.npy")
        assert expected.shape == (48, 64, 3) and np.isfinite(expected).all()
        for backend in gl_backends.BACKENDS[1:]:
            got = np.load(tmp_path / backend / f"{scene.stem}.npy")
            assert np.array_equal(got.view(np.uint32), expected.view(np.uint32)), (backend, scene.name)


@pytest.mark.gl
def test_info_is_one_json_object_with_the_fields(tmp_path):
    r = subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "--info"], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.strip().splitlines()) == 1
    info = json.loads(r.stdout)
    assert list(info)[: len(GL_FIELDS)] == list(GL_FIELDS)
    assert info["backend"] == "egl-device" and info["device"] == "EGL device 0 (software)"  # auto's first choice here
    assert "llvmpipe" in info["gl_renderer"] and info["software_rasterizer"] is True
    assert info["gl_version"].startswith(("3.3", "4.")) and info["glsl_version"][0].isdigit()
    assert info["egl_devices"] == ["EGL device 0 (software)"] and info["hardware_listed"] == []


@pytest.mark.gl
def test_every_benchmark_row_records_the_context(tmp_path):
    out = tmp_path / "rows.json"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "raytracer.bench",
            "--scene",
            "scenes/default.toml",
            "--width",
            "16",
            "--height",
            "12",
            "--frames",
            "2",
            "--json",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    (row,) = json.loads(out.read_text())
    assert row["backend"] == "egl-device" and "llvmpipe" in row["gl_renderer"] and row["software_rasterizer"] is True
    assert set(GL_FIELDS) <= set(row) and row["median_ms"] > 0


def test_gl_backend_flags_are_usage_errors_where_they_mean_nothing():
    from raytracer import cli
    from raytracer.cli.options import check_combinations

    with pytest.raises(UserError, match="window's context comes from GLFW"):
        check_combinations(cli.parse_options(["--gl-backend", "osmesa"]))
    with pytest.raises(UserError, match="--gpu: chooses an EGL device for headless renders"):
        check_combinations(cli.parse_options(["--gpu", "0"]))


_TWO_GLFW = """
import numpy as np, raytracer
s = raytracer.Scene(spheres=(raytracer.Sphere((0, 1, 0), 1),), render=raytracer.Render(width=8, height=8))
a, b = (raytracer.Renderer(s, gl_backend="glfw") for _ in range(2))
before = b.render()
a.close()  # GLFW is terminated only with the last window: b's context lives on
assert np.array_equal(b.render(), before)
b.close()
c = raytracer.Renderer(s, gl_backend="glfw")  # and GLFW starts again after the last one closed
assert np.array_equal(c.render(), before)
c.close()
"""


@pytest.mark.gl
@pytest.mark.window
def test_closing_one_glfw_renderer_leaves_the_others_working(display):
    env = {
        **{k: v for k, v in os.environ.items() if k not in ("WAYLAND_DISPLAY", "RAYTRACER_GL_BACKEND")},
        "DISPLAY": display,
    }
    r = subprocess.run(
        [sys.executable, "-c", _TWO_GLFW], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0 and r.stderr == "", r.stderr[-3000:]
