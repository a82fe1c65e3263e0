"""Row-wise vector helpers shared by the reference's modules."""

from __future__ import annotations

import numpy as np

ArrayLike = np.ndarray | float


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product in a fixed summation order (so dot(n, -d) == -dot(d, n) bit for bit)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def normalize(v: np.ndarray) -> np.ndarray:
    return v / np.sqrt(dot(v, v))[..., None]
