"""Shared fixtures: one headless GL context for the session, glGetError checked around each GL test."""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _private_bytecode_cache() -> None:
    """With PYTHONDONTWRITEBYTECODE every `python main.py` the tests start compiles the whole package
    again (~0.5 s each, hundreds of them). Then this run keeps its .pyc files in a folder of its own
    outside the checkout (PYTHONPYCACHEPREFIX, inherited by subprocesses and xdist workers), removed
    at exit: still nothing is written beside the sources, and every run starts cold."""
    if not sys.dont_write_bytecode or os.environ.get("PYTHONPYCACHEPREFIX") or os.environ.get("PYTEST_XDIST_WORKER"):
        return
    folder = tempfile.mkdtemp(prefix="raytracer-tests-pyc-")
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    os.environ["PYTHONPYCACHEPREFIX"] = folder
    sys.pycache_prefix, sys.dont_write_bytecode = folder, False


_private_bytecode_cache()

import raytracer  # noqa: E402,F401  (chooses PyOpenGL's EGL platform before any OpenGL import)

WHOLE_SUITE_WORKERS = "auto"  # pytest-xdist workers for a run of the whole suite: one per core


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook, which turns -n into workers
def pytest_cmdline_main(config: pytest.Config) -> None:
    """`python -m pytest -q` (no paths: the whole suite) runs on every core; a run of named files or
    tests stays in one process (quicker to start, and -x, --pdb and prints behave as they always have).
    An explicit `-n N` (`-n 0`: one process) or `-p no:xdist` wins. Workers get their own GL context
    (the session fixture below), Xvfb display and tmp_path; tests/_output files are per test module,
    and --dist loadfile keeps each module, with its module fixtures, on one worker."""
    if getattr(config.option, "numprocesses", 0) is not None or hasattr(config, "workerinput"):
        return  # no xdist, -n given, or this is a worker
    if config.args_source != pytest.Config.ArgsSource.TESTPATHS or config.option.usepdb or config.option.collectonly:
        return
    config.option.numprocesses = WHOLE_SUITE_WORKERS
    if config.option.dist == "no":
        config.option.dist = "loadfile"


@pytest.fixture(scope="session")
def gl_context():
    from raytracer.gl import open_context

    ctx = open_context()
    yield ctx
    ctx.close()


@pytest.fixture
def gl(gl_context):
    """A current GL context; the test fails if it leaves a GL error behind."""
    from OpenGL import GL

    assert GL.glGetError() == GL.GL_NO_ERROR, "a GL error was pending before the test"
    yield gl_context
    err = GL.glGetError()
    assert err == GL.GL_NO_ERROR, f"GL error 0x{err:x} after the test"


@pytest.fixture
def render_gpu(gl):
    """render_gpu(scene, time, general, naive, prune, spp, seed) -> float32 (H, W, 3) from the shader."""
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer

    renderers = []

    def render(scene, time=0.0, general=False, naive=False, prune=True, spp=1, seed=0, jitter=None):
        r = GpuRenderer(scene, general=general, naive_intersect=naive, prune=prune)
        renderers.append(r)
        cam = FlyCamera.from_scene(scene.camera)
        image = r.render(
            cam, scene.lights_at(time), scene.render.width, scene.render.height, spp=spp, seed=seed, jitter=jitter
        )
        assert np.isfinite(image).all(), "a render produced NaN or Inf"  # checked for every test render
        return image

    yield render
    for r in renderers:
        r.delete()


@pytest.fixture(scope="module")
def display():
    """A private Xvfb display ':N' for the window tests of one module."""
    from tests.xvfb import start_xvfb

    try:
        server, name = start_xvfb()
    except RuntimeError as e:
        pytest.fail(str(e))
    yield name
    server.terminate()
    server.wait(10)
