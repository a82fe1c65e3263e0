"""Banded frames (sampling.Bands): a pass that traces only some rows writes exactly those rows, with
the same values a whole frame gives them, and leaves the others as they were."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core.schedule import Bands
from raytracer.tools import bench_scenes as bs


def test_bands_cover_every_row_once_over_their_phases():
    rows = [r for phase in range(3) for r in Bands(phase, 3, 8).rows(100)]
    covered = sorted(y for y0, y1 in rows for y in range(y0, y1))
    assert covered == list(range(100))
    with pytest.raises(ValueError):
        Bands(3, 3)


def test_a_banded_pass_writes_its_rows_only(gl):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer

    scene = bs.with_size(bs.default_scene(), 64, 40)
    renderer = GpuRenderer(scene)
    camera = FlyCamera.from_scene(scene.camera)
    before, after = scene.lights_at(0.0), scene.lights_at(3.0)
    target = renderer.new_target(64, 40)
    try:
        renderer.draw(camera, before, target)
        old = target.read()
        renderer.draw(camera, after, target)
        new = target.read()
        renderer.draw(camera, before, target)
        bands = Bands(1, 3, 4)
        renderer.draw(camera, after, target, bands=bands)
        mixed = target.read()
    finally:
        target.delete()
        renderer.delete()
    assert np.abs(new - old).max() > 0.01  # the light moved
    traced = np.zeros(40, bool)
    for y0, y1 in bands.rows(40):
        traced[y0:y1] = True
    traced = traced[::-1]  # read() returns row 0 = top; bands count GL rows from the bottom
    np.testing.assert_array_equal(mixed[traced], new[traced])
    np.testing.assert_array_equal(mixed[~traced], old[~traced])
