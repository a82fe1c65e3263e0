"""Sample offsets: render(spp=K, first_sample=S) is samples S..S+K-1 of the sequence spp=S+K draws, so
batches merged in float64 equal one long render within the float32 rounding of the running mean.

The bound (docs/distributed.md, "Sample batches").  The GPU keeps the running mean in RGBA32F: pass k of
a render (k = 0..n-1) writes m_k = a_k x_k + (1 - a_k) m_{k-1} with a_k = 1/(k+1), each pass rounding
the constant, 1 - a_k, two products and a sum to float32 (u = 2^-24): an error of at most C u M,
C = 4, M = max_k |x_k| of that pixel and channel.  An error made at pass k is scaled by
prod_{j>k} (1 - a_j) = (k+1)/n afterwards, so the mean of n samples is off the exact mean by at most
C u M sum_k (k+1)/n = C u M (n+1)/2.  Batches of K merged in float64, weighted by K, are off by the
weighted mean of their errors, at most C u M (K+1)/2, plus u |m| for the final cast to float32; so

    |merge(batches) - render(spp=N)| <= C u M ((K+1)/2 + (N+1)/2) + u |m|.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import raytracer
from raytracer import cli
from raytracer.errors import UserError

ROOT = Path(__file__).resolve().parent.parent
GLASS = ROOT / "tests" / "scenes" / "glass_shadows.toml"
U = 2.0**-24
C = 4.0


def stochastic_scene(width: int, height: int) -> raytracer.Scene:
    """Glass, soft shadows (spherical lights) and one-bounce indirect light: every sample draws random numbers."""
    scene = raytracer.load_scene(GLASS).with_overrides(width, height, 3)
    lights = tuple(dataclasses.replace(light, radius=0.4) for light in scene.lights)
    return dataclasses.replace(scene, lights=lights, render=dataclasses.replace(scene.render, indirect=True))


def merge(batches: list[tuple[int, np.ndarray]]) -> np.ndarray:
    """The float64 mean of batch means weighted by their counts, in job order (the test's own merge)."""
    total = sum(n * m.astype(np.float64) for n, m in batches)
    return total / sum(n for n, _ in batches)


def test_gpu_batches_merge_to_the_long_render_within_the_stated_bound(render_gpu):
    n_total, k = 16, 4
    scene = stochastic_scene(32, 24)
    with raytracer.Renderer(scene) as r:
        single = r.render(spp=n_total, seed=5)
        batches = [(k, r.render(spp=k, seed=5, first_sample=s)) for s in range(0, n_total, k)]
        samples = [r.render(spp=1, seed=5, first_sample=i) for i in range(1, n_total)]  # one pass: no blending
    samples.insert(0, render_gpu(scene, spp=1, seed=5, jitter=True))  # sample 0, jittered as in spp=16
    x = np.stack(samples).astype(np.float64)
    big_m, exact = np.abs(x).max(axis=0), x.mean(axis=0)
    merged = merge(batches).astype(np.float32)

    # the single render and the batches each meet their own bound against the exact mean of their samples
    assert np.all(np.abs(single - exact) <= C * U * big_m * (n_total + 1) / 2 + 1e-30)
    for b, (_, m) in enumerate(batches):
        exact_b = x[b * k : (b + 1) * k].mean(axis=0)
        assert np.all(np.abs(m - exact_b) <= C * U * big_m * (k + 1) / 2 + 1e-30)
    bound = C * U * big_m * ((k + 1) / 2 + (n_total + 1) / 2) + U * np.abs(exact)
    assert np.all(np.abs(merged.astype(np.float64) - single) <= bound)
    # the bound is tight enough to matter: the samples differ from each other by far more than it
    assert np.abs(x[1:] - x[:-1]).max() > 1000 * bound.max()
    # and batch 1 is not batch 0 again (an ignored offset would repeat the first K samples)
    assert not np.array_equal(batches[0][1], batches[1][1])


def test_first_sample_zero_is_the_plain_render_bit_for_bit():
    scene = stochastic_scene(24, 16)
    with raytracer.Renderer(scene) as r:
        assert np.array_equal(r.render(spp=3, seed=2), r.render(spp=3, seed=2, first_sample=0))
        # spp=1 from 0 is the pixel-centre image of --spp 1; from 1 on it is jittered, as spp >= 2 is
        centre = r.render(spp=1, seed=2)
        assert np.array_equal(centre, r.render(spp=1, seed=2, first_sample=0))
        assert not np.array_equal(centre, r.render(spp=1, seed=2, first_sample=1))


def test_reference_batches_merge_to_the_long_render_in_float64():
    from raytracer.reference import render_reference

    scene = stochastic_scene(10, 8)
    single = render_reference(scene, spp=6, seed=3)
    batches = [(2, render_reference(scene, spp=2, seed=3, first_sample=s)) for s in (0, 2, 4)]
    merged = merge(batches)
    # float64 sums in another order: a few ulps of the mean
    np.testing.assert_allclose(merged, single, rtol=1e-13, atol=1e-15)
    assert not np.allclose(batches[0][1], batches[1][1], rtol=1e-3)


def test_the_cli_first_sample_is_the_api_bit_for_bit(tmp_path):
    scene = stochastic_scene(20, 12)
    path = tmp_path / "s.toml"
    from raytracer.core.writer import save_scene

    save_scene(scene, path)
    out = tmp_path / "b.npy"
    argv = ["--scene", str(path), "--spp", "3", "--seed", "4", "--first-sample", "5", "--output", str(out)]
    assert cli.main(argv) == 0
    api = raytracer.render(raytracer.load_scene(path), spp=3, seed=4, first_sample=5)
    assert np.array_equal(np.load(out), api)


@pytest.mark.parametrize("value", [-1, 2**32, 1.5, "3", True])
def test_a_bad_first_sample_is_a_user_error_naming_it(value):
    scene = stochastic_scene(8, 8)
    with pytest.raises(UserError, match="render: first_sample"):
        raytracer.render(scene, first_sample=value)


def test_first_sample_without_output_is_one_line_exit_2(capsys):
    assert cli.main(["--first-sample", "4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--first-sample: only for a headless render" in err
