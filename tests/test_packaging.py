"""The package as pip installs it: dependencies, the wheel's contents, and a render from another folder."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


def _name(requirement: str) -> str:
    """The normalised project name of a requirement line ('PyOpenGL>=3.1.9' -> 'pyopengl')."""
    return re.split(r"[<>=!~ ;\[]", requirement.strip(), maxsplit=1)[0].lower().replace("_", "-")


def _requirements() -> dict[str, list[str]]:
    """requirements.txt's sections (by their '# ' heading's first word) -> the pinned names."""
    sections: dict[str, list[str]] = {}
    current = ""
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        if line.startswith("#"):
            current = line[1:].split()[0].lower()
        elif line.strip():
            assert "==" in line, f"requirements.txt pins every package: {line}"
            sections.setdefault(current, []).append(_name(line))
    return sections


def test_runtime_dependencies_match_requirements_runtime_part():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert sorted(map(_name, project["dependencies"])) == sorted(_requirements()["runtime"])
    pinned = {n for names in _requirements().values() for n in names}
    extras = project["optional-dependencies"]
    assert {"report", "test"} <= set(extras)
    for extra, names in extras.items():
        if extra != "dev":
            assert set(map(_name, names)) <= pinned, f"extra {extra!r} names a package requirements.txt does not pin"
    if "imgui-bundle" in pinned:  # the window's panel
        assert "imgui-bundle" in map(_name, extras.get("gui", [])), "the gui extra must carry imgui-bundle"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-build-isolation",
            "--no-deps",
            "--no-index",
            "-w",
            str(out),
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    if r.returncode != 0 and "hatchling" in r.stderr and "No module named" in r.stderr:
        pytest.fail("hatchling is not installed: pip install -r requirements.txt")
    assert r.returncode == 0, r.stderr[-3000:]
    (path,) = out.glob("raytracer-*.whl")
    return path


@pytest.mark.slow
def test_the_wheel_carries_every_shader_and_scene(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder in ("shaders", "scenes"):
        for f in (ROOT / folder).rglob("*"):
            if f.is_file():
                assert f"raytracer/{f.relative_to(ROOT).as_posix()}" in names, f
    assert "raytracer/gl/egl_device.py" in names and "raytracer/reference/__init__.py" in names
    assert not any(n.startswith(("tests/", "shaders/", "scenes/")) for n in names)  # only inside the package


@pytest.mark.slow
@pytest.mark.gl
def test_installed_wheel_renders_from_another_folder(wheel, tmp_path):
    """pip install into a fresh venv (system site-packages: no download), then render where no checkout is."""
    venv = tmp_path / "venv"
    subprocess.run(
        [sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], check=True, timeout=120
    )
    python = venv / "bin" / "python"
    r = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DISPLAY", "RAYTRACER_GL_BACKEND")}
    size = ["--width", "40", "--height", "30"]

    def run(*cmd: str) -> subprocess.CompletedProcess:
        return subprocess.run(cmd, cwd=elsewhere, env=env, capture_output=True, text=True, timeout=120)

    r = run(str(venv / "bin" / "raytracer"), "--output", "script.png", *size)  # the console script
    assert r.returncode == 0 and r.stderr == "", r.stderr
    r = run(str(python), "-m", "raytracer", "--output", "module.npy", *size)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    from PIL import Image

    assert Image.open(elsewhere / "script.png").size == (40, 30)
    # The installed package renders what the checkout renders (in a subprocess: this one's context stays).
    r = subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "--output", str(tmp_path / "checkout.npy"), *size],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert np.array_equal(np.load(elsewhere / "module.npy"), np.load(tmp_path / "checkout.npy"))
    where = run(
        str(python),
        "-c",
        "import raytracer.resources as r, raytracer.cli.run as c; print(r.INSTALLED, "
        "r.SHADER_DIR); print(c._reload_targets(str(r.DEFAULT_SCENE))[1])",
    )
    installed, shader_dir = where.stdout.splitlines()[0].split()
    assert installed == "True" and Path(shader_dir).is_relative_to(venv), where.stdout
    assert "nothing to reload in an installed package" in where.stdout.splitlines()[1]


def test_a_checkout_reloads_its_shaders():
    from raytracer import resources
    from raytracer.cli.run import _reload_targets

    assert not resources.INSTALLED and resources.SHADER_DIR == ROOT / "shaders"
    assert _reload_targets(str(ROOT / "scenes" / "default.toml")) == (ROOT / "shaders", None)
