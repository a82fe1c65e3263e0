"""Shared fixtures: one headless GL context for the session, glGetError checked around each GL test."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import raytracer  # noqa: E402,F401  (chooses PyOpenGL's EGL platform before any OpenGL import)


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
