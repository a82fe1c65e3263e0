"""Shader assembly: includes, generated defines, line mapping of driver errors, uniforms found."""

from __future__ import annotations

from pathlib import Path

import pytest

from raytracer.core.loader import load_scene
from raytracer.gpu.shader_source import ShaderConfig, assemble, ray_tracer_source

ROOT = Path(__file__).resolve().parent.parent


def test_defines_follow_version_and_lines_restart():
    src = ray_tracer_source(ShaderConfig(spheres=2, planes=0, lights=1, max_bounces=3))
    lines = src.text.splitlines()
    assert lines[0] == "#version 330 core"
    assert "#define SPHERE_COUNT 2" in lines and "#define HAS_PLANES 0" in lines
    assert src.files[0] == "shaders/raytrace.frag" and "shaders/lib/query.glsl" in src.files
    assert not any(line.lstrip().startswith("#include") for line in lines)


def test_specialisation_follows_the_scene():
    scene = load_scene(ROOT / "scenes" / "default.toml")
    c = ShaderConfig.for_scene(scene)
    assert (c.spheres, c.planes, c.lights, c.max_bounces) == (4, 1, 2, 5)
    assert c.transparent and c.absorption and c.reflective and c.checker


def test_driver_log_maps_to_file_and_line(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "main.frag").write_text('#version 330 core\n#include "lib/a.glsl"\nvoid main() {}\n')
    (tmp_path / "lib" / "a.glsl").write_text("// one\n// two\nfloat f() { return oops; }\n")
    src = assemble("main.frag", {"X": 1}, shader_dir=tmp_path)
    assert src.map_log("1:3(20): error: `oops' undeclared").endswith("lib/a.glsl:3:20: error: `oops' undeclared")


@pytest.mark.gl
def test_compile_error_names_the_glsl_file_line(gl, tmp_path):
    from raytracer.errors import ShaderCompileError
    from raytracer.gpu.program import link_program

    (tmp_path / "v.vert").write_text("#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n")
    (tmp_path / "lib").mkdir()
    frag = '#version 330 core\n#include "lib/b.glsl"\nout vec4 c;\nvoid main() { c = g(); }\n'
    (tmp_path / "f.frag").write_text(frag)
    (tmp_path / "lib" / "b.glsl").write_text("\n\nvec4 g() { return nope; }\n")
    with pytest.raises(ShaderCompileError) as e:
        link_program(assemble("v.vert", shader_dir=tmp_path), assemble("f.frag", shader_dir=tmp_path))
    assert "lib/b.glsl:3:" in str(e.value)


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_default_scene_finds_every_uniform(gl, general, capsys):
    from raytracer.gpu.renderer import GpuRenderer

    r = GpuRenderer(load_scene(ROOT / "scenes" / "default.toml"), general=general)
    try:
        assert r.active.uniforms.missing == []
    finally:
        r.delete()
    assert "not active" not in capsys.readouterr().err


_SPHERE = "[[sphere]]\nposition = [0.0, 1.0, 0.0]\nradius = 1.0\n"
_PLANE = "[[plane]]\nposition = [0.0, 0.0, 0.0]\n"
_GLASS = _SPHERE + "transparency = 1.0\n"  # eta only refracts, so without bounces nothing reads the medium
_NO_BOUNCES = "[render]\nmax_bounces = 0\n"


@pytest.mark.gl
@pytest.mark.parametrize("view", ["shaded", "normals"])
@pytest.mark.parametrize(
    "body",
    ["", _SPHERE, _PLANE, _NO_BOUNCES + _GLASS, _NO_BOUNCES + _GLASS + "absorption = [0.5, 0.1, 0.1]\n"],
    ids=["empty", "sphere", "plane", "clear glass, no bounces", "absorbing glass, no bounces"],
)
def test_sparse_scenes_find_every_required_uniform(gl, tmp_path, body, view, capsys):
    from raytracer.gpu.renderer import GpuRenderer

    (tmp_path / "s.toml").write_text(body)
    r = GpuRenderer(load_scene(tmp_path / "s.toml"), view=view)
    try:
        assert r.active.uniforms.missing == []
    finally:
        r.delete()
    assert "not active" not in capsys.readouterr().err
