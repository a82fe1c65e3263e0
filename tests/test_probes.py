"""The probe shaders of `--suite probes` (shaders/probes/): they compute what their stage computes,
checked against the tracer and the float64 reference, so their timings are floors of real work."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raytracer.tools import bench_scenes as bs
from raytracer.tools.stage_probes import PROBES

W, H = 120, 80


def _probe_image(name, scene):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.objects import FullscreenQuad, RenderTarget
    from raytracer.tools.stage_probes import ProbeProgram

    quad = FullscreenQuad()
    program = ProbeProgram(name, scene, quad)
    target = RenderTarget(W, H)
    try:
        program.draw(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), target)
        return target.read(channels=4)
    finally:
        target.delete()
        program.delete()
        quad.delete()


def test_every_stage_has_a_probe():
    assert [p for _, _, p in bs.probe_stages()][: len(bs.profile_stages())] == list(bs.STAGE_PROBES)
    assert set(bs.STAGE_PROBES) == set(PROBES)


def test_sky_probe_is_the_tracers_empty_scene(gl, render_gpu):
    scene = bs.with_size(bs.probe_stages()[0][1], W, H)
    probe = _probe_image("sky", scene)
    np.testing.assert_allclose(probe[..., :3], render_gpu(scene), atol=2e-6)


def test_closest_hit_probe_finds_the_references_primitives(gl):
    """Ambient-shaded primary hits: rho * ambient where the float64 reference hits, the sky elsewhere."""
    from raytracer.reference import primary_hits

    scene = bs.with_size(bs.default_scene(), W, H, 0)
    probe = _probe_image("closest_hit", replace(scene, lights=()))[..., :3]
    ids, _ = primary_hits(scene)
    colors = np.array([o.color for o in (*scene.spheres, *scene.planes)])
    expected = colors[ids] * np.array(scene.render.ambient)
    sky = probe[ids < 0]
    assert sky.min(axis=1).min() > 0.2  # the sky gradient, brighter than any ambient term
    wrong = ~np.isclose(probe, expected, atol=1e-5).all(axis=2) & (ids >= 0)
    assert wrong.sum() <= 0.005 * W * H, wrong.sum()  # only silhouette pixels may disagree


@pytest.mark.parametrize("name", ["occlusion", "tree"])
def test_shadow_and_tree_probes_trace_more_rays_than_primaries(gl, name):
    scene = bs.with_size(bs.default_scene(), W, H)
    image = _probe_image(name, scene)
    assert np.isfinite(image).all()
    rays = image[..., 3]
    assert rays.min() >= 1.0 and rays.sum() > 1.5 * W * H
