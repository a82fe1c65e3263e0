"""A short soak (tests/soak.py): 300 headless frames with flat memory and GL objects.

The long runs (10,000 frames; 2 minutes of window under Xvfb) are `python -m tests.soak`,
with their numbers in docs/robustness.md.
"""

from __future__ import annotations

import pytest

from tests.soak import KINDS, GLCounter, headless_failures, soak_headless

pytestmark = [pytest.mark.gl, pytest.mark.slow]

# RSS may move by a few MiB while malloc arenas and Mesa's caches settle (the 10,000-frame run
# grows ~2 MiB, then stays); a leak of one frame's uniform arrays would be ~0.5 MiB per 300
# frames and a leaked 64x48 float target ~48 KiB each, so the GL counts catch what RSS cannot.
MAX_RSS_GROWTH_MIB = 8.0
MAX_SLOWDOWN = 2.0  # 10th-percentile frame time, last 10 % vs first; lenient for a shared CI machine


def test_the_counters_see_a_leak(gl):
    from OpenGL import GL

    original = GL.glGenTextures
    counter = GLCounter().install()
    try:
        texture = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        assert counter.live()["texture"] == 1 and counter.driver_live()["texture"] >= 1
        GL.glDeleteTextures(1, [texture])
        assert counter.live()["texture"] == 0
    finally:
        counter.uninstall()
    assert GL.glGenTextures is original, "uninstall restores PyOpenGL's functions"


@pytest.mark.soak  # measures frame-time drift: CI runs it alone (-m soak), not beside the parallel suite
def test_300_frames_keep_memory_and_gl_objects_flat(gl):
    report = soak_headless(300, 64, 48, samples=6, resize_every=100, warmup=30)
    print(report.summary())
    assert report.gl_growth() == {}, report.summary()
    assert all(report.samples[0].live[k] == report.samples[-1].live[k] for k in KINDS)
    assert report.nonfinite_frames == 0
    assert headless_failures(report, MAX_RSS_GROWTH_MIB, MAX_SLOWDOWN) == [], report.summary()


def test_the_soak_cleans_up_after_itself(gl):
    counter = GLCounter().install()
    try:
        soak_headless(20, 16, 12, samples=2, resize_every=5, warmup=2)
    finally:
        counter.uninstall()
    assert counter.live() == dict.fromkeys(KINDS, 0), "GpuRenderer.delete and RenderTarget.delete free everything"
