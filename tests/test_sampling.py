"""The shader's Monte Carlo options (docs/model.md, "Sampling"): seeded, unbiased where a closed form
exists, and exactly the deterministic model when they are off."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core.loader import parse_scene

pytestmark = pytest.mark.gl
SKY = [0.6, 0.7, 0.9]


def scene(lights=(), ambient=0.0, indirect=False, spheres=(), width=48, height=32, bounces=0, sky=SKY):
    return parse_scene(
        {
            "camera": {"position": [0, 2, 0.5], "pitch": -60, "fov": 40},
            "render": {
                "width": width,
                "height": height,
                "max_bounces": bounces,
                "ambient": ambient,
                "indirect": indirect,
            },
            "sky": {"zenith": sky, "horizon": sky},
            "sphere": list(spheres),
            "light": list(lights),
            "plane": [{"position": [0, 0, 0], "color": [0.5, 0.8, 0.3]}],
        }
    )


def test_one_sample_without_options_is_the_deterministic_model(render_gpu):
    s = scene(lights=[{"position": [1, 3, 1]}], ambient=0.1, spheres=[{"position": [0, 0.5, -1], "radius": 0.5}])
    assert np.array_equal(render_gpu(s), render_gpu(s, seed=123)), "no option on: the seed cannot matter"


def test_seeded_and_reproducible(render_gpu):
    s = scene(lights=[{"position": [1, 3, 1], "radius": 0.8}], spheres=[{"position": [0, 0.5, -1], "radius": 0.5}])
    a, b = render_gpu(s, spp=4, seed=1), render_gpu(s, spp=4, seed=1)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, render_gpu(s, spp=4, seed=2))


def test_indirect_under_a_uniform_sky_is_exact(render_gpu):
    # Every cosine-sampled ray from the open plane sees the sky S: L = rho * S with zero variance.
    image = render_gpu(scene(indirect=True), seed=5)
    rho = np.array([0.5, 0.8, 0.3])
    plane = image[image.shape[0] // 2 :]  # the camera looks down at the plane
    assert np.allclose(plane, rho * np.array(SKY), rtol=1e-6)


def test_spherical_light_converges_to_the_disc_average(render_gpu):
    # An unoccluded plane under a light of radius R: the estimate converges to rho times the cosine
    # averaged over the disc facing each point, integrated here by quadrature from the model's camera.
    from tests.util import primary_rays

    R, c = 1.0, np.array([0.0, 1.5, -1.0])
    s = scene(lights=[{"position": list(c), "radius": R}], width=8, height=6)
    spp = 1024
    image = render_gpu(s, spp=spp, seed=9, jitter=False)[..., 1].astype(float)  # green: rho_g = 0.8
    d = primary_rays(s.camera.position, s.camera.yaw, s.camera.pitch, s.camera.fov, 8, 6)
    o = np.asarray(s.camera.position)
    p = o + (-o[1] / d[..., 1])[..., None] * d  # hits on y = 0
    r, phi = np.meshgrid((np.arange(64) + 0.5) / 64, (np.arange(64) + 0.5) / 64 * 2 * np.pi)
    disc = np.stack([np.sqrt(r) * np.cos(phi), np.sqrt(r) * np.sin(phi)], -1).reshape(-1, 2) * R  # equal-area cells
    expected, sigma = np.empty((6, 8)), np.empty((6, 8))
    for j in range(6):
        for i in range(8):
            w = (c - p[j, i]) / np.linalg.norm(c - p[j, i])
            t = np.cross(w, [0.0, 0.0, 1.0])
            t /= np.linalg.norm(t)
            b = np.cross(w, t)
            q = c + disc[:, :1] * t + disc[:, 1:] * b
            cos = (q[:, 1] - p[j, i, 1]) / np.linalg.norm(q - p[j, i], axis=1)
            value = 0.8 * np.clip(cos, 0, None)
            expected[j, i], sigma[j, i] = value.mean(), value.std() / np.sqrt(spp)
    z = np.abs(image - expected) / (sigma + 1e-6)
    assert z.max() < 4.5, z.max()  # 48 pixels: 4.5 standard errors is rarer than 1 in 10^4


def test_soft_shadow_has_a_penumbra(render_gpu):
    blocker = [{"position": [0, 0.8, -1], "radius": 0.3}]
    hard = render_gpu(scene(lights=[{"position": [0, 3, -1]}], spheres=blocker, width=96, height=64))
    soft = render_gpu(
        scene(lights=[{"position": [0, 3, -1], "radius": 0.6}], spheres=blocker, width=96, height=64), spp=64
    )
    dark_hard, dark_soft = (hard[..., 1] < 0.05).sum(), (soft[..., 1] < 0.05).sum()
    between = ((soft[..., 1] > 0.05) & (soft[..., 1] < hard[..., 1].max() * 0.95)).sum()
    assert dark_soft < dark_hard and between > 50, (dark_hard, dark_soft, between)
