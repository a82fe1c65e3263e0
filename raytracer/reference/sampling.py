"""Random numbers and sample warps of the Monte Carlo options; the twin of shaders/lib/sampling.glsl.

Each (seed, sample, stream, chunk) gets its own `np.random.default_rng` seeded with
`SeedSequence([seed, sample, stream, chunk])`: stream 0 is the pixel jitter of one sample (drawn for
the whole image at once, chunk 0), stream 1 the light and indirect sampling of one chunk of rays,
consumed in the fixed order the ray tree is walked.  So the same call gives the same image, and a
deterministic scene draws no random number at all (docs/model.md, "Sampling").
"""

from __future__ import annotations

import math

import numpy as np

from .vectors import normalize

STREAM_JITTER = 0  # random stream of the sub-pixel offsets of one sample
STREAM_TRACE = 1  # random stream of the light-disc and indirect directions of one chunk


def rng(seed: int, sample: int, stream: int, chunk: int) -> np.random.Generator:
    """The generator of one (seed, sample, stream, chunk)."""
    return np.random.default_rng(np.random.SeedSequence([seed, sample, stream, chunk]))


def basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (b1, b2) with (b1, b2, n) orthonormal, rows of unit n (Duff et al. 2017)."""
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    sign = np.where(z >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    b1 = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    b2 = np.stack([b, sign + y * y * a, -y], axis=1)
    return b1, b2


def sample_cosine(n_f: np.ndarray, generator: np.random.Generator) -> np.ndarray:
    """Per row of unit n_f, a unit direction cosine-distributed about it (Malley's method)."""
    return cosine_direction(n_f, generator.random((len(n_f), 2)))


def cosine_direction(n_f: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Malley's method on the numbers xi (N, 2) in [0, 1): a point uniform on the unit disc, lifted to the
    hemisphere about n_f."""
    b1, b2 = basis(n_f)
    r = np.sqrt(xi[:, 0])
    phi = 2.0 * math.pi * xi[:, 1]
    z = np.sqrt(1.0 - xi[:, 0])  # > 0: xi in [0, 1)
    return normalize((r * np.cos(phi))[:, None] * b1 + (r * np.sin(phi))[:, None] * b2 + z[:, None] * n_f)
