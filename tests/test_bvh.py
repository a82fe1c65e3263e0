"""The sphere BVH: its structure (no GL), and the BVH shader path against the array path and the
float64 reference, up to 10,000 spheres."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raytracer import reference
from raytracer.gpu.bvh import LEAF_SIZE, MAX_DEPTH, build_bvh
from raytracer.tools import bench_scenes as bs


def random_spheres(n, seed=0, spread=50.0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-spread, spread, (n, 3)) + 1e5 * (seed % 2), rng.uniform(0.01, 3.0, n)


@pytest.mark.parametrize("n", [1, 5, 33, 1000, 10_000])
def test_every_sphere_is_in_exactly_one_leaf_whose_box_contains_it(n):
    centres, radii = random_spheres(n, seed=n)
    b = build_bvh(centres, radii)
    leaves = np.nonzero(b.count > 0)[0]
    slots = np.concatenate([np.arange(b.first[k], b.first[k] + b.count[k]) for k in leaves])
    assert np.array_equal(np.sort(slots), np.arange(n)) and np.array_equal(np.sort(b.order), np.arange(n))
    assert b.count.max() <= LEAF_SIZE and b.depth <= MAX_DEPTH
    for k in leaves:
        idx = b.order[b.first[k] : b.first[k] + b.count[k]]
        lo64 = (centres[idx] - radii[idx, None]).min(axis=0) - b.origin
        hi64 = (centres[idx] + radii[idx, None]).max(axis=0) - b.origin
        assert np.all(b.lo[k].astype(float) <= lo64) and np.all(b.hi[k].astype(float) >= hi64)  # rounded outwards
    for k in np.nonzero(b.count == 0)[0]:
        for child in (b.first[k], b.first[k] + 1):
            assert np.all(b.lo[child] >= b.lo[k]) and np.all(b.hi[child] <= b.hi[k])


@pytest.mark.gl
def test_bvh_path_equals_the_array_path(gl):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.objects import FullscreenQuad, RenderTarget
    from raytracer.gpu.renderer import TracerProgram
    from raytracer.gpu.shader_source import ShaderConfig

    scene = bs.with_size(bs.sphere_grid(48), 160, 100)
    config = ShaderConfig.for_scene(scene)
    assert config.bvh
    quad, images = FullscreenQuad(), []
    for cfg in (config, replace(config, bvh=False)):
        tracer, target = TracerProgram(scene, cfg, quad), RenderTarget(160, 100)
        tracer.draw(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), target)
        images.append(target.read())
        target.delete()
        tracer.delete()
    quad.delete()
    assert np.abs(images[0] - images[1]).max() <= 1e-6


@pytest.mark.gl
def test_bvh_scene_matches_the_reference(render_gpu):
    scene = bs.with_size(bs.sphere_grid(100), 120, 80)
    err = np.abs(render_gpu(scene) - reference.render_reference(scene))
    assert np.percentile(err.max(axis=-1), 99) <= 2e-3 and err.mean() <= 5e-4


@pytest.mark.gl
def test_ten_thousand_spheres_render_and_each_pixel_sees_the_right_sphere(gl):
    from tests.stability_cases import gpu_render, guard_band

    scene = bs.with_size(bs.sphere_grid(10_000), 96, 64)
    rgba = gpu_render(scene, view="id")
    assert np.isfinite(gpu_render(scene)).all()
    ids, _ = reference.primary_hits(scene)
    band = guard_band(ids)
    assert np.mean(rgba[..., 3][band] == ids[band]) == 1.0
    assert len(np.unique(ids)) > 100, "the view really sees many spheres"
