"""PyOpenGL's platform choice for both majors: 3.1.x (one platform per context API) and 4.x (one LinuxPlatform).

In-process tests stand in for an imported OpenGL.platform with an object of the class each major
defines (EGLPlatform, GLXPlatform, OSMesaPlatform in 3.1.x; LinuxPlatform, OSMesaPlatform in 4.x),
since one process can import only one PyOpenGL.  The subprocess tests use the real platform modules
of the PyOpenGL installed: CI runs them on the pinned 3.1.10 and, in its fresh venv, on the newest
release the range allows and on the range's lowest (.ci/run).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import types
from importlib import metadata
from pathlib import Path

import pytest

from raytracer import gl as gl_backends
from raytracer.errors import GLEnvironmentError
from raytracer.gl import platform
from raytracer.gl import pyopengl_platform as pp

ROOT = Path(__file__).resolve().parent.parent


def _platform_object(class_name: str) -> object:
    return type(class_name, (), {})()


@pytest.fixture
def imported(monkeypatch):
    """imported(class_name, linux_platform): pretend OpenGL.platform was imported with that PLATFORM."""

    def use(class_name: str | None, linux_platform: bool) -> None:
        monkeypatch.setattr(pp, "has_linux_platform", lambda: linux_platform)
        if class_name is None:
            monkeypatch.delitem(sys.modules, "OpenGL.platform", raising=False)
        else:
            module = types.ModuleType("OpenGL.platform")
            module.PLATFORM = _platform_object(class_name)
            monkeypatch.setitem(sys.modules, "OpenGL.platform", module)

    monkeypatch.setattr(platform, "_api", platform._api)
    monkeypatch.setenv("PYOPENGL_PLATFORM", os.environ.get("PYOPENGL_PLATFORM", "egl"))
    return use


def test_platform_classes_of_both_majors_have_their_names():
    names = {c: pp.name_of(_platform_object(c)) for c in ("EGLPlatform", "GLXPlatform", "OSMesaPlatform")}
    assert names == {"EGLPlatform": "egl", "GLXPlatform": "glx", "OSMesaPlatform": "osmesa"}
    assert pp.name_of(_platform_object("LinuxPlatform")) == "linux"
    assert pp.name_of(_platform_object("Win32Platform")) == "win32"


def test_keys_select_what_each_major_registers():
    for key in ("egl", "glx", "osmesa"):
        assert pp.name_of_key(key, linux_platform=False) == key
    for key in ("egl", "glx", "linux", "wayland", "x11", "xwayland"):
        assert pp.name_of_key(key, linux_platform=True) == "linux"
    assert pp.name_of_key("osmesa", linux_platform=True) == "osmesa"
    assert [pp.key_for(a, False) for a in pp.APIS] == ["egl", "glx", "osmesa"]
    assert [pp.key_for(a, True) for a in pp.APIS] == ["linux", "linux", "osmesa"]


@pytest.mark.parametrize(
    "class_name,api,candidates",
    [
        ("EGLPlatform", "egl", ["egl-device", "surfaceless", "glfw"]),
        ("GLXPlatform", "glx", ["glfw"]),
        ("OSMesaPlatform", "osmesa", ["osmesa"]),
        ("LinuxPlatform", "egl", ["egl-device", "surfaceless", "glfw"]),  # the user's 4.0 case: none before
        ("LinuxPlatform", "glx", ["glfw"]),  # auto found no EGL display: the window's native GLX
    ],
)
def test_what_auto_tries_on_each_platform(class_name, api, candidates):
    on = pp.name_of(_platform_object(class_name))
    assert [b for b in gl_backends.BACKENDS if gl_backends._compatible(b, on, api)] == candidates


def test_osmesa_skipped_on_4x_says_the_linux_platform_serves_egl_and_glx():
    why = gl_backends._why_not("osmesa", "linux")
    assert "'linux' platform" in why and "EGL and GLX, not OSMesa" in why
    assert gl_backends._why_not("glfw", "osmesa") == "PyOpenGL is on its 'osmesa' platform (fixed at its first import)"


def test_before_import_choose_sets_the_key_of_the_installed_major(imported):
    imported(None, linux_platform=True)
    assert platform.choose("egl") == "egl" and os.environ["PYOPENGL_PLATFORM"] == "linux" and platform.uses_egl()
    assert platform.effective() == "linux"
    platform.choose("glx")
    assert os.environ["PYOPENGL_PLATFORM"] == "linux" and not platform.uses_egl() and platform.api() == "glx"
    platform.choose("osmesa")
    assert os.environ["PYOPENGL_PLATFORM"] == "osmesa" and platform.effective() == "osmesa"
    imported(None, linux_platform=False)
    platform.choose("egl")
    assert os.environ["PYOPENGL_PLATFORM"] == "egl" and platform.effective() == "egl" and platform.uses_egl()
    os.environ["PYOPENGL_PLATFORM"] = "glx"  # a key set by hand: 3.1.x gives GLX for it, 4.x its LinuxPlatform
    assert platform.effective() == "glx"
    imported(None, linux_platform=True)
    assert platform.effective() == "linux"


def test_after_import_3x_keeps_its_one_api_and_4x_serves_egl_and_glx(imported):
    imported("EGLPlatform", linux_platform=False)
    platform.choose("egl")
    with pytest.raises(GLEnvironmentError, match="already runs on its 'egl' platform, but this backend needs 'glx'"):
        platform.choose("glx")
    imported("LinuxPlatform", linux_platform=True)
    before = os.environ["PYOPENGL_PLATFORM"]
    assert platform.choose("glx") == "glx" and not platform.uses_egl()
    assert platform.choose("egl") == "egl" and platform.uses_egl()
    assert os.environ["PYOPENGL_PLATFORM"] == before  # imported: the key no longer matters, so it is left
    with pytest.raises(GLEnvironmentError, match="'linux' platform, but this backend needs 'osmesa'"):
        platform.choose("osmesa")


def test_an_opengl_imported_first_decides_the_initial_api(imported, monkeypatch):
    for class_name, linux, api in [
        ("EGLPlatform", False, "egl"),
        ("GLXPlatform", False, "glx"),
        ("OSMesaPlatform", False, "osmesa"),
        ("LinuxPlatform", True, "egl"),  # both served: EGL, the headless backends' API
    ]:
        imported(class_name, linux)
        assert platform._initial_api() == api, class_name
    imported(None, True)
    monkeypatch.setenv("RAYTRACER_GL_BACKEND", "osmesa")
    assert platform._initial_api() == "osmesa"


# --- the real platform modules of the installed PyOpenGL, one process per key ---------------------


def _real(code: str, key: str | None) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("PYOPENGL_PLATFORM", "RAYTRACER_GL_BACKEND")}
    if key:
        env["PYOPENGL_PLATFORM"] = key
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout.strip()


def test_the_installed_pyopengl_gives_the_platform_predicted_for_each_key():
    major = int(metadata.version("PyOpenGL").split(".")[0])
    linux = pp.has_linux_platform()
    assert linux == (major >= 4), (metadata.version("PyOpenGL"), linux)  # found on disk, agrees with the version
    code = "import OpenGL.platform as p; print(type(p.PLATFORM).__name__)"
    for key in ("egl", "glx", "osmesa", *(("linux", "wayland") if linux else ())):
        got = pp.name_of(_platform_object(_real(code, key)))
        assert got == pp.name_of_key(key, linux), (key, got)


def test_importing_raytracer_puts_the_installed_pyopengl_on_a_platform_that_serves_egl():
    code = (
        "import os, raytracer; from raytracer.gl import platform; from OpenGL import GL, EGL; "
        "print(os.environ['PYOPENGL_PLATFORM'], platform.current(), platform.uses_egl())"
    )
    key, current, egl = _real(code, None).split()
    assert egl == "True" and pp.serves(current, "egl")
    assert (key, current) == (("linux", "linux") if pp.has_linux_platform() else ("egl", "egl"))


@pytest.mark.gl
def test_info_names_the_pyopengl_version_platform_and_api_auto_used():
    env = {k: v for k, v in os.environ.items() if k not in ("PYOPENGL_PLATFORM", "RAYTRACER_GL_BACKEND")}
    r = subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "--info"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads(r.stdout)
    platform_name = "linux" if pp.has_linux_platform() else "egl"
    assert info["pyopengl"] == f"{metadata.version('PyOpenGL')}, {platform_name}, egl", info
    assert info["backend"] == "egl-device" and info["notes"] == []  # the 4.0 report: every backend was skipped
