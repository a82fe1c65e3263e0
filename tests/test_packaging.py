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
        # ruff, the Mitsuba yardstick and the docs site (dev, bench, docs): tools beside the program, not pinned
        if extra not in ("dev", "bench", "docs"):
            assert set(map(_name, names)) <= pinned, f"extra {extra!r} names a package requirements.txt does not pin"
    if "imgui-bundle" in pinned:  # the window's panel
        assert "imgui-bundle" in map(_name, extras.get("gui", [])), "the gui extra must carry imgui-bundle"


def _declared() -> list[str]:
    """Every requirement pyproject declares: the runtime dependencies, each extra's, the build backend."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    extras = [r for names in data["project"]["optional-dependencies"].values() for r in names]
    return [*data["project"]["dependencies"], *extras, *data["build-system"]["requires"]]


def test_every_declared_dependency_has_a_range_that_ends_before_an_untested_major():
    from packaging.requirements import Requirement
    from packaging.version import Version

    for line in _declared():
        req = Requirement(line)
        lower = [Version(s.version) for s in req.specifier if s.operator == ">="]
        upper = [Version(s.version) for s in req.specifier if s.operator == "<"]
        assert len(lower) == 1 and len(upper) == 1, f"{line}: needs one >= and one < bound"
        (low,), (high,) = lower, upper
        major = Version(f"{high.major}") if high.major else Version(f"0.{high.minor}")  # 0.x: minors break
        assert high == major and high > low, f"{line}: the upper bound must be a major release above {low}"


def test_every_pin_lies_in_its_declared_range():
    from packaging.requirements import Requirement

    pins = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            pins[_name(name)] = version.strip()
    for line in _declared():
        req = Requirement(line)
        if _name(req.name) in pins:
            assert req.specifier.contains(pins[_name(req.name)]), f"requirements.txt pins {req.name} outside {line}"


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


def fresh_venv_seeing_these_packages(venv: Path) -> Path:
    """A new venv whose python also sees the packages of the one running the tests; returns its python.

    `--system-site-packages` would give the base interpreter's packages, not those of a venv the tests
    run in (README's setup), so a .pth file names this interpreter's site-packages (site.getsitepackages
    includes the base's only where this interpreter sees them).  The venv's own site-packages stay first.
    """
    import site

    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout.strip()
    paths = [*site.getsitepackages(), *([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])]
    (Path(purelib) / "_parent_site_packages.pth").write_text("".join(f"{p}\n" for p in paths if Path(p).is_dir()))
    return python


def test_the_fresh_venv_sees_this_interpreters_packages_and_its_own_first(tmp_path):
    python = fresh_venv_seeing_these_packages(tmp_path / "venv")
    code = (
        "import numpy, os, sys, sysconfig; print(numpy.__file__); "
        "print(sys.path.index(sysconfig.get_path('purelib'))); "
        "print(sys.path.index(os.path.dirname(numpy.__path__[0])))"
    )
    r = subprocess.run([str(python), "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-3000:]
    numpy_file, own, inherited = r.stdout.splitlines()
    assert Path(numpy_file) == Path(np.__file__)  # the numpy of the interpreter running the tests
    assert int(own) < int(inherited)  # what is installed into the venv wins over what it inherits


@pytest.mark.slow
@pytest.mark.gl
def test_installed_wheel_renders_from_another_folder(wheel, tmp_path):
    """pip install into a fresh venv (this interpreter's packages: no download), then render where no checkout is."""
    venv = tmp_path / "venv"
    python = fresh_venv_seeing_these_packages(venv)
    # --ignore-installed: a raytracer installed where the tests run (pip install .) must not count as this one
    install = ["install", "-q", "--no-deps", "--no-index", "--ignore-installed", str(wheel)]
    r = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), *install],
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
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert run(str(venv / "bin" / "raytracer"), "--version").stdout == f"raytracer {version}\n"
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


def test_version_is_the_installed_metadata_or_the_checkouts_pyproject(monkeypatch):
    from importlib import metadata

    from raytracer import version as v

    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    r = subprocess.run([sys.executable, str(ROOT / "main.py"), "--version"], capture_output=True, text=True, timeout=60)
    assert (r.returncode, r.stdout) == (0, f"main.py {pyproject}\n"), r.stderr

    class Dist:  # what importlib.metadata gives for a raytracer installed at `where`
        def __init__(self, where: Path) -> None:
            self.where, self.version = where, "9.9.9"

        def locate_file(self, name: str) -> Path:
            return self.where / name

    monkeypatch.setattr(metadata, "distribution", lambda name: Dist(Path("/elsewhere/site-packages")))
    assert v.version() == pyproject  # another copy is installed: this checkout says its own version
    monkeypatch.setattr(metadata, "distribution", lambda name: Dist(v.PACKAGE.parent))
    assert v.version() == "9.9.9"  # this very package is the installed one: pip's record
