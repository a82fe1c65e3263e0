"""The float64 shader variant (GLSL 4.00 doubles): it compiles for every view and, where float32 is
only close to the float64 reference, it matches it to the float32 rounding of the output."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer import reference
from raytracer.core.rules import VIEWS
from raytracer.tools import bench_scenes as bs
from tests.stability_cases import CASES

pytestmark = pytest.mark.gl


@pytest.mark.parametrize(
    "name,scene",
    [
        ("default", bs.with_size(bs.default_scene(), 160, 100)),
        ("small far sphere", CASES[0].scene),
        ("far from origin", CASES[6].scene),
    ],
    ids=["default", "small-far-sphere", "far-from-origin"],
)
def test_double_shader_matches_the_float64_reference(gl, name, scene):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer

    ref = reference.render_reference(scene)
    images = {}
    for double in (False, True):
        r = GpuRenderer(scene, double=double, prune=False)
        try:
            images[double] = r.render(
                FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), scene.render.width, scene.render.height
            )
        finally:
            r.delete()
    err64, err32 = np.abs(images[True] - ref), np.abs(images[False] - ref)
    assert err64.max() < 1e-6, err64.max()  # float32 output rounding of values up to ~1
    assert err64.mean() <= err32.mean()


@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
def test_double_variant_compiles_for_every_view(gl, general):
    from raytracer.gpu.renderer import GpuRenderer

    r = GpuRenderer(bs.full_featured(), double=True, general=general)
    try:
        for view in VIEWS:
            r.set_view(view)
            assert r.active.config.double
    finally:
        r.delete()
