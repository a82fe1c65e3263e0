"""The sky: the radiance of a ray that hits nothing; the twin of shaders/lib/sky.glsl."""

from __future__ import annotations

import numpy as np

from ..scene import Sky


def sky(d: np.ndarray, params: Sky) -> np.ndarray:
    """sky(d) = horizon + (zenith - horizon) max(d.y, 0) for unit rows d; `params` are GLSL's uSky* uniforms."""
    zenith, horizon = np.array(params.zenith, float), np.array(params.horizon, float)
    return horizon + (zenith - horizon) * np.maximum(d[:, 1], 0.0)[:, None]
