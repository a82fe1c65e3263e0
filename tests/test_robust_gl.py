"""GL faults: no EGL, no libEGL, no display, GL errors and shader compile errors.

Each runs main.py (or raytracer.cli.main behind a small monkeypatching harness) in a subprocess
with an environment that breaks one thing, and expects exit code 1 with one line on stderr that
says what is missing, never a traceback; a shader compile error prints the driver log mapped
to file:line instead (test_shader_source.py covers the mapping itself).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from raytracer import cli
from raytracer.gl.hints import LINUX_EGL as INSTALL_HINT
from tests.cli_runs import run_process
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
SMALL = ["--width", "16", "--height", "12"]


def run(*args: str, env: dict | None = None, code: str | None = None, timeout: float = 60):
    return run_process(*args, env=env, code=code, timeout=timeout)  # a GL platform is chosen at import


NO_VENDOR = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"}  # libglvnd finds no driver


@pytest.fixture(scope="module")
def broken_libegl(tmp_path_factory):
    """A folder whose libEGL is not a shared library: dlopen fails as for a missing or broken install."""
    d = tmp_path_factory.mktemp("fakelib")
    for name in ("libEGL.so.1", "libEGL.so"):
        (d / name).write_bytes(b"not an ELF file\n")
    return {"LD_LIBRARY_PATH": str(d)}


def test_no_egl_driver_headless_exits_1(tmp_path):
    r = run("--output", str(tmp_path / "x.png"), *SMALL, "--gl-backend", "surfaceless", env=NO_VENDOR)
    if r.returncode == 0:
        pytest.skip("libEGL here is not libglvnd: __EGL_VENDOR_LIBRARY_FILENAMES changes nothing")
    assert_one_line_error(r, 1, "EGL", "apt-get install")
    assert not (tmp_path / "x.png").exists()
    r = run("--output", str(tmp_path / "x.png"), *SMALL, "--gl-backend", "egl-device", env=NO_VENDOR)
    assert_one_line_error(r, 1, "egl-device", "apt-get install")


def test_auto_falls_back_to_osmesa_when_egl_gives_no_display(tmp_path):
    """auto's probe sees EGL fail before PyOpenGL is imported, so it can still put PyOpenGL on OSMesa."""
    r = run("--info", env=NO_VENDOR)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["backend"] == "osmesa" and any("egl-device, surfaceless" in n for n in info["notes"]), info
    r = run("--output", str(tmp_path / "x.npy"), *SMALL, env=NO_VENDOR)
    assert r.returncode == 0 and r.stderr == "", r.stderr


def test_unloadable_libegl_exits_1_headless_and_in_the_window(tmp_path, broken_libegl):
    r = run("--output", str(tmp_path / "x.png"), *SMALL, "--gl-backend", "surfaceless", env=broken_libegl)
    if r.returncode == 0:
        pytest.skip("this PyOpenGL did not pick up LD_LIBRARY_PATH's libEGL")
    assert_one_line_error(r, 1, "cannot load the EGL or OpenGL library", INSTALL_HINT)
    # The window loads the same libraries before it looks for a display.
    assert_one_line_error(run("--frames", "1", env={**broken_libegl, "DISPLAY": ":9999"}), 1, "EGL")
    # auto: libEGL does not load, so PyOpenGL goes on OSMesa
    r = run("--info", env=broken_libegl)
    assert r.returncode == 0 and json.loads(r.stdout)["backend"] == "osmesa", r.stderr


def test_without_libegl_help_flags_and_scene_errors_still_work(tmp_path, broken_libegl):
    r = run("--help", env=broken_libegl)
    assert r.returncode == 0 and "--output" in r.stdout, r.stderr
    assert_one_line_error(run("--width", "0", "--output", "x.png", env=broken_libegl), 2, "--width")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[sphere]]\nposition = [0, 0, 0]\n")
    r = run("--scene", str(bad), "--output", "x.png", env=broken_libegl)
    assert_one_line_error(r, 2, "sphere[0].radius", "required")


def test_window_without_a_display_exits_1():
    assert_one_line_error(run("--frames", "1"), 1, "display", "DISPLAY", "--output")


def test_window_on_a_display_that_is_not_there_exits_1():
    assert_one_line_error(run("--frames", "1", env={"DISPLAY": ":9999"}), 1, "display")


_HARNESS = """
import os, sys
sys.path.insert(0, os.getcwd())
import raytracer
from raytracer import cli
{patch}
sys.exit(cli.main(sys.argv[1:]))
"""

_OUT_OF_MEMORY = """
from OpenGL import GL, error
from raytracer.gpu import renderer
def fail(self, width, height):
    raise error.GLError(err=GL.GL_OUT_OF_MEMORY, baseOperation=GL.glTexImage2D)
renderer.RenderTarget.__init__ = fail
"""


@pytest.mark.gl
def test_gl_out_of_memory_is_one_line_exit_1(tmp_path):
    # llvmpipe really fails glTexImage2D for a 16384x16384 RGBA32F target; simulated here so the
    # test does not depend on the driver's limits.
    r = run("--output", str(tmp_path / "x.npy"), *SMALL, code=_HARNESS.format(patch=_OUT_OF_MEMORY))
    assert_one_line_error(r, 1, "glTexImage2D", "GL_OUT_OF_MEMORY", "--width/--height")
    assert list(tmp_path.iterdir()) == []


_BROKEN_SHADER = """
from pathlib import Path
from raytracer.gpu import tracer_program
from raytracer.gpu import shader_source
folder = Path(os.environ["BROKEN_SHADERS"])
tracer_program.ray_tracer_source = lambda config: shader_source.assemble("f.frag", shader_dir=folder)
"""


@pytest.mark.gl
def test_shader_compile_error_prints_the_mapped_log_exit_1(tmp_path):
    (tmp_path / "lib").mkdir()
    main = '#version 330 core\n#include "lib/b.glsl"\nout vec4 c;\nvoid main() { c = g(); }\n'
    (tmp_path / "f.frag").write_text(main)
    (tmp_path / "lib" / "b.glsl").write_text("\n\nvec4 g() { return nope; }\n")
    r = run(
        "--output",
        str(tmp_path / "x.png"),
        *SMALL,
        code=_HARNESS.format(patch=_BROKEN_SHADER),
        env={"BROKEN_SHADERS": str(tmp_path)},
    )
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    first, *log = r.stderr.splitlines()
    assert first.startswith("error: ") and "failed to compile" in first, r.stderr
    assert any("lib/b.glsl:3:" in line for line in log), r.stderr
    assert not (tmp_path / "x.png").exists()


def test_unexpected_errors_are_one_line_unless_debugging(monkeypatch, capsys, tmp_path):
    def broken(path):
        raise ZeroDivisionError("a bug, not bad input")

    monkeypatch.setattr("raytracer.core.loader.load_scene", broken)
    assert cli.main(["--output", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError: a bug, not bad input" in err
    monkeypatch.setenv("RAYTRACER_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main(["--output", str(tmp_path / "x.png")])


def test_memory_error_is_one_line(monkeypatch, capsys, tmp_path):
    def huge(path):
        raise MemoryError

    monkeypatch.setattr("raytracer.core.loader.load_scene", huge)
    assert cli.main(["--output", str(tmp_path / "x.png")]) == 1
    assert capsys.readouterr().err == "error: out of memory (try a smaller --width/--height)\n"
