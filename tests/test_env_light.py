"""Image-based lighting ([sky] light = true; docs/model.md, "Image-based lighting"): the furnace, the dome, the
sun against exact sums over texel solid angles, importance against cosine sampling, a chi-squared test of the
sampled directions against the pdf, and the GPU against the float64 reference in expectation.

Truth is written here from the model (closed forms, quadrature of the bilinear map with the shared lookup of
reference/texture.py), never taken from the estimator under test."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from raytracer.core.environment import STRATEGY_COSINE, STRATEGY_MAP, STRATEGY_MIS, EnvironmentMap
from raytracer.core.scene import Camera, Plane, Render, Scene, Sky, Sphere
from raytracer.reference import integrator
from raytracer.reference.env_light import pdf_direction, sample_map
from raytracer.reference.environment import EnvFrame
from raytracer.reference.texture import WRAP_CLAMP, WRAP_REPEAT, bilinear
from raytracer.reference.world import world_at


def direction(u, v, rotation=0.0):
    """The convention of the issue, inverted by hand: theta = pi v, phi = 2 pi (u - 1/2), then Ry(rotation)."""
    th, ph = math.pi * np.asarray(v, float), 2 * math.pi * (np.asarray(u, float) - 0.5)
    x, y, z = np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)
    a = math.radians(rotation)
    return np.stack([math.cos(a) * x + math.sin(a) * z, y, -math.sin(a) * x + math.cos(a) * z], -1)


def lit_scene(texels, rho=(1.0, 1.0, 1.0), rotation=0.0, **extra) -> Scene:
    return Scene(
        render=Render(width=8, height=8, ambient=(0.0, 0.0, 0.0)),
        sky=Sky(environment=EnvironmentMap(texels), light=True, rotation=rotation),
        spheres=(Sphere((0.0, 0.0, 0.0), 1.0, rho),),
        **extra,
    )


def estimates(scene: Scene, normal, n: int, strategy: int = STRATEGY_MIS, seed: int = 0) -> np.ndarray:
    """n independent one-sample estimates (n, 3) of the radiance of the unit sphere's point with this normal:
    rho * (ambient + IBL); n rays hit the same point, each with its own random numbers."""
    world = world_at(scene, 0.0)
    world = replace(world, sky=replace(world.sky, environment=replace(world.sky.environment, strategy=strategy)))
    nrm = np.asarray(normal, float) / np.linalg.norm(normal)
    o = np.broadcast_to(3.0 * nrm, (n, 3))
    d = np.broadcast_to(-nrm, (n, 3))
    return integrator._trace_chunks(world, o, d, seed, 0)


def within(samples: np.ndarray, truth: np.ndarray, z: float = 4.5) -> None:
    mean, se = samples.mean(axis=0), samples.std(axis=0, ddof=1) / math.sqrt(len(samples))
    assert np.all(np.abs(mean - truth) <= z * se + 1e-12), (mean, truth, se)


# ---- the furnace --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("strategy", [STRATEGY_MIS, STRATEGY_MAP, STRATEGY_COSINE])
def test_furnace_converges_to_rho_L_with_error_falling_as_one_over_sqrt_n(strategy):
    L, rho = 0.8, np.array([0.9, 0.6, 0.3])
    texels = np.full((32, 64, 3), L, np.float32)
    sc = lit_scene(texels, tuple(rho))
    truth = rho * np.float32(L)
    errors = {}
    for n in (1024, 16384):
        batches = [estimates(sc, (0.3, 0.8, -0.5), n, strategy, seed=s).mean(axis=0) for s in range(12)]
        errors[n] = math.sqrt(np.mean((np.array(batches) - truth) ** 2))
    if strategy == STRATEGY_COSINE:  # every cosine sample sees L: no variance at all
        assert errors[16384] <= 1e-12
        return
    within(estimates(sc, (0.3, 0.8, -0.5), 65536, strategy, seed=99), truth)
    ratio = errors[1024] / errors[16384]  # 16x the samples: 4x less error, within the spread of 12 batches
    assert 2.5 < ratio < 6.5, errors


# ---- the dome ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.0, 50.0, 90.0, 140.0])
def test_dome_gives_rho_L0_one_plus_cos_alpha_over_two(alpha):
    """L0 above the horizon, 0 below (an even number of rows: the horizon on a row boundary)."""
    L0, rho = 1.5, 0.7
    texels = np.zeros((128, 64, 3), np.float32)
    texels[:64] = L0
    sc = lit_scene(texels, (rho, rho, rho))
    a = math.radians(alpha)
    got = estimates(sc, (math.sin(a), math.cos(a), 0.0), 65536, seed=int(alpha))
    truth = rho * L0 * (1.0 + math.cos(a)) / 2.0
    # the bilinear lookup smears the step over half a row either side: second order, below 2e-3 relative
    mean, se = got.mean(axis=0), got.std(axis=0, ddof=1) / 256.0
    assert np.all(np.abs(mean - truth) <= 4.5 * se + 2e-3 * truth), (mean, truth, se)


# ---- the sun -------------------------------------------------------------------------------------------------


def sun_map():
    w, h = 64, 32
    t = np.zeros((h, w, 3), np.float32)
    t[8:10, 40:42] = (3000.0, 2000.0, 1000.0)  # a 2 x 2 block of texels
    return t


def sun_truth(texels, normal):
    """(1/pi) integral Le max(n.w, 0) dw by quadrature of the bilinear map over the block and its bleed
    (32 x 32 points per texel, in (phi, cos theta), where dw = dphi dz)."""
    h, w, _ = texels.shape
    k = 32
    us = (np.arange(38 * k, 44 * k) + 0.5) / (w * k)  # columns 38..43
    zs_edges = np.cos(math.pi * np.array([6, 12]) / h)  # rows 6..11
    zs = zs_edges[0] + (np.arange(6 * k) + 0.5) / (6 * k) * (zs_edges[1] - zs_edges[0])
    uu, zz = np.meshgrid(us, zs)
    vv = np.arccos(zz) / math.pi
    d = direction(uu.ravel(), vv.ravel())
    le = bilinear(texels, uu.ravel(), vv.ravel(), WRAP_REPEAT, WRAP_CLAMP)
    cos = np.maximum(d @ normal, 0.0)
    cell = (2 * math.pi / (w * k)) * abs(zs_edges[1] - zs_edges[0]) / (6 * k)
    return (le * cos[:, None]).sum(axis=0) * cell / math.pi


def test_sun_irradiance_is_the_sum_over_texel_solid_angles_and_importance_needs_ten_times_fewer_samples():
    texels = sun_map()
    h, w, _ = texels.shape
    n = direction(41 / 64, 9 / 32)  # toward the block's centre
    n = n / np.linalg.norm(n)
    # the closed form: sum over the block's texels of L cos(w_ij) dOmega_j / pi,
    # dOmega_j = (2 pi / W)(cos theta_top - cos theta_bottom)
    closed = np.zeros(3)
    for j in (8, 9):
        d_omega = (2 * math.pi / w) * (math.cos(math.pi * j / h) - math.cos(math.pi * (j + 1) / h))
        for i in (40, 41):
            closed += texels[j, i] * max(direction((i + 0.5) / w, (j + 0.5) / h) @ n, 0.0) * d_omega / math.pi
    truth = sun_truth(texels, n)
    np.testing.assert_allclose(truth, closed, rtol=2e-3)  # the bilinear bleed moves the integral to 2nd order
    sc = lit_scene(texels)
    results = {}
    for strategy in (STRATEGY_MAP, STRATEGY_COSINE, STRATEGY_MIS):
        got = estimates(sc, n, 60000, strategy, seed=7)
        within(got, truth)
        results[strategy] = got.var(axis=0, ddof=1).sum()
    # samples needed for a given error are proportional to the variance of one sample
    assert results[STRATEGY_COSINE] >= 10.0 * results[STRATEGY_MAP], results
    assert results[STRATEGY_COSINE] >= 10.0 * results[STRATEGY_MIS], results


# ---- the sampler against its pdf ------------------------------------------------------------------------------


def smooth_map(w=32, h=16):
    v, u = np.meshgrid((np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    lum = 0.2 + np.exp(-((u - 0.3) ** 2 + (v - 0.35) ** 2) / 0.02) * 5 + 0.5 * v
    return np.repeat(lum[..., None], 3, axis=2).astype(np.float32)


def _chi2_sf(x: float, dof: int) -> float:
    """P(chi2_dof > x) by the Wilson-Hilferty cube-root normal approximation (dof > 30)."""
    z = ((x / dof) ** (1 / 3) - (1 - 2 / (9 * dof))) / math.sqrt(2 / (9 * dof))
    return 0.5 * math.erfc(z / math.sqrt(2))


def test_sampled_directions_follow_the_pdf_chi_squared():
    texels = smooth_map()
    env = EnvFrame(EnvironmentMap(texels), 1.0, math.cos(math.radians(30)), math.sin(math.radians(30)), True)
    rng = np.random.default_rng(11)
    n = 400_000
    u, v, _, _ = sample_map(env.map.tables(), rng.random((n, 4)))
    d = direction(u, v, 30.0)
    # cells in world (phi, z = cos theta): dw = dphi dz, not aligned with the (rotated) texels
    nphi, nz = 24, 12
    phi = np.mod(np.arctan2(d[:, 2], d[:, 0]), 2 * math.pi)
    ci = np.minimum((phi / (2 * math.pi) * nphi).astype(int), nphi - 1)
    cj = np.minimum(((d[:, 1] + 1) / 2 * nz).astype(int), nz - 1)
    observed = np.bincount(cj * nphi + ci, minlength=nphi * nz).astype(float)
    k = 24  # quadrature points per cell side
    gp = (np.arange(nphi * k) + 0.5) / (nphi * k) * 2 * math.pi
    gz = (np.arange(nz * k) + 0.5) / (nz * k) * 2 - 1
    pp, zz = np.meshgrid(gp, gz)
    s = np.sqrt(1 - zz**2)
    grid = np.stack([s * np.cos(pp), zz, s * np.sin(pp)], -1).reshape(-1, 3)
    density = pdf_direction(env, grid).reshape(nz, k, nphi, k)
    expected = density.sum(axis=(1, 3)).ravel() * (2 * math.pi / (nphi * k)) * (2 / (nz * k)) * n
    assert abs(expected.sum() / n - 1) < 2e-3, "the pdf integrates to 1 over the sphere"
    keep = expected >= 5
    chi2 = float((((observed - expected) ** 2) / expected)[keep].sum())
    assert _chi2_sf(chi2, int(keep.sum()) - 1) > 0.01, (chi2, int(keep.sum()))


def test_tables_invert_exactly_and_the_pdf_integrates_to_one():
    tables = EnvironmentMap(smooth_map()).tables()
    h, w = tables.shape
    rng = np.random.default_rng(2)
    xi = rng.random((5000, 4))
    u, v, i, j = sample_map(tables, xi)
    assert np.all((np.floor(u * w) == i) & (np.floor(v * h) == j)), "a sample lies in the texel it chose"
    from raytracer.reference.env_light import pdf_uv

    ii, jj = np.meshgrid(np.arange(w), np.arange(h))
    assert abs(pdf_uv(tables, ii.ravel(), jj.ravel()).sum() / (w * h) - 1.0) < 1e-12


# ---- shadows and the GPU ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("tau", [0.0, 0.6])
def test_shadow_transmittance_follows_the_point_lights_rule(tau):
    """A floor point under a sphere (radius R, centre H above it) in a dome of L0: the sphere covers a cone
    whose cosine-weighted share of the hemisphere is (R/H)^2, and every ray through it carries T = tau
    (sigma = 0: tau^1 exp(0), the point lights' rule), so E = L0 (1 - (1 - tau)(R/H)^2)."""
    L0, R, H = 1.0, 1.0, 2.0
    texels = np.zeros((128, 32, 3), np.float32)
    texels[:64] = L0
    sc = Scene(
        render=Render(width=4, height=4, ambient=(0.0, 0.0, 0.0)),
        sky=Sky(environment=EnvironmentMap(texels), light=True),
        spheres=(Sphere((0.0, H, 0.0), R, (1.0, 1.0, 1.0), transparency=tau, ior=1.0),),
        planes=(Plane((0.0, 0.0, 0.0), color=(1.0, 1.0, 1.0)),),
    )
    n = 65536
    target = np.array([3.0, 0.5, 0.0])  # from the side, under the sphere, down to the point (0, 0, 0)
    o = np.broadcast_to(target, (n, 3))
    d = np.broadcast_to(-target / np.linalg.norm(target), (n, 3))
    got = integrator._trace_chunks(world_at(sc, 0.0), o, d, 5, 0)
    truth = L0 * (1.0 - (1.0 - tau) * (R / H) ** 2)
    mean, se = got.mean(axis=0), got.std(axis=0, ddof=1) / math.sqrt(n)
    assert np.all(np.abs(mean - truth) <= 4.5 * se + 1e-3), (mean, truth, se)


@pytest.mark.gl
def test_gpu_matches_the_reference_in_expectation(render_gpu):
    from raytracer.reference import render_reference

    rng = np.random.default_rng(4)
    texels = (smooth_map(48, 24) * rng.uniform(0.8, 1.2, (24, 48, 1))).astype(np.float32)
    sc = Scene(
        camera=Camera(position=(0.0, 1.2, 4.5), yaw=-90.0, pitch=-10.0, fov=55.0),
        render=Render(width=40, height=30, ambient=(0.0, 0.0, 0.0), max_bounces=2),
        sky=Sky(environment=EnvironmentMap(texels), light=True, rotation=25.0, intensity=0.6),
        spheres=(
            Sphere((-0.7, 0.8, 0.0), 0.8, (0.8, 0.5, 0.3)),
            Sphere((0.9, 0.6, 0.3), 0.6, (1.0, 1.0, 1.0), transparency=0.8, absorption=(0.5, 0.2, 0.1)),
        ),
        planes=(Plane((0.0, 0.0, 0.0), color=(0.7, 0.7, 0.7)),),
    )
    spp = 48
    gpu = render_gpu(sc, spp=spp).astype(np.float64)
    ref = render_reference(sc, spp=spp)
    diff = (gpu - ref).reshape(-1, 3)
    # independent pixels: the mean difference is 0 in expectation (both unbiased), so within 4.5 standard errors
    se = diff.std(axis=0, ddof=1) / math.sqrt(len(diff))
    assert np.all(np.abs(diff.mean(axis=0)) <= 4.5 * se), (diff.mean(axis=0), se)
    # and in 5 x 5 blocks of pixels too (a local bias, e.g. a wrong shadow, shows there)
    blocks = (gpu - ref).reshape(6, 5, 8, 5, 3).mean(axis=(1, 3))
    block_se = diff.std(axis=0, ddof=1) / 5.0
    assert np.all(np.abs(blocks) <= 5.0 * block_se), np.abs(blocks).max()
