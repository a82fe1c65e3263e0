"""envAtan2 (shaders/lib/environment.glsl), the polynomial atan2 of the map's u, against float64 arctan2 on the
same float32 inputs: the whole circle, the axes, signed zeros and the seam at +-pi."""

from __future__ import annotations

import numpy as np
import pytest

from tests.gl_kernels import run_kernel

pytestmark = pytest.mark.gl
BOUND = 1e-6  # radians; 5.2e-7 measured (the comment beside envAtan2), and u's float32 spacing near 1 is 6e-8 * 2pi


def _gpu_atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    return run_kernel("envAtan2", np.column_stack([y, x, np.zeros((len(y), 2))]))[:, 0].astype(float)


def test_whole_circle_within_bound(gl):
    rng = np.random.default_rng(7)
    phi = np.concatenate([rng.uniform(-np.pi, np.pi, 200_000), np.linspace(-np.pi, np.pi, 4097)])
    r = np.exp(rng.uniform(np.log(1e-20), np.log(1e20), len(phi)))  # the ratio is all that counts, at any scale
    y, x = (r * np.sin(phi)).astype(np.float32), (r * np.cos(phi)).astype(np.float32)
    err = _gpu_atan2(y, x) - np.arctan2(y.astype(float), x.astype(float))
    err = (err + np.pi) % (2 * np.pi) - np.pi  # -pi and pi are one direction: the seam, where u wraps
    assert np.max(np.abs(err)) <= BOUND, np.max(np.abs(err))


def test_axes_zeros_and_seam_exact_enough(gl):
    pi = np.pi
    cases = [  # (y, x, atan2 as the map reads it)
        (0.0, 1.0, 0.0), (1.0, 0.0, pi / 2), (0.0, -1.0, pi), (-1.0, 0.0, -pi / 2),
        (0.0, 0.0, 0.0), (-0.0, 0.0, 0.0), (1.0, 1.0, pi / 4), (-1.0, -1.0, -3 * pi / 4),
        (1e-30, -1.0, pi), (-1e-30, -1.0, -pi), (2e-37, 2e-37, pi / 4),  # the smallest normal floats
    ]
    y, x, want = (np.array(c, np.float32) for c in zip(*cases, strict=True))
    got = _gpu_atan2(y, x)
    assert np.all(np.abs(got - want.astype(float)) <= BOUND), np.column_stack([y, x, got, want])
    assert np.all(np.sign(got[[1, 6]]) > 0) and np.all(np.sign(got[[3, 7, 9]]) < 0)  # the half it lies in
