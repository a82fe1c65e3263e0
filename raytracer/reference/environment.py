"""The environment map as the sky: the twin of shaders/lib/environment.glsl (docs/model.md, "The environment map").

env_uv(d) is the direction-to-texture map of core/environment.py (three.js's convention), environment(d) the
radiance intensity * E(d), E bilinear with REPEAT in u and CLAMP in v (reference/texture.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.environment import EnvironmentMap, rotation_cos_sin
from .texture import WRAP_CLAMP, WRAP_REPEAT, bilinear


@dataclass(frozen=True)
class EnvFrame:
    """What the shader's uEnv* uniforms hold: the map, its scale and (cos, sin) of its rotation."""

    map: EnvironmentMap
    intensity: float
    cos_r: float
    sin_r: float
    light: bool
    strategy: int = 0  # image-based lighting's samples: core.environment.STRATEGY_MIS (0), _MAP (1), _COSINE (2)

    @classmethod
    def of(cls, sky) -> EnvFrame | None:
        if sky.environment is None:
            return None
        return cls(sky.environment, sky.intensity, *rotation_cos_sin(sky.rotation), sky.light)


def rotate_to_map(d: np.ndarray, cos_r: float, sin_r: float) -> np.ndarray:
    """d' = Ry(-rotation) d for rows d: (cos r x - sin r z, y, sin r x + cos r z)."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    return np.stack([cos_r * x - sin_r * z, y, sin_r * x + cos_r * z], axis=1)


def env_uv(d: np.ndarray, cos_r: float, sin_r: float) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of unit rows d: u = 0.5 + atan2(d'.z, d'.x) / 2pi, v = acos(clamp(d'.y, -1, 1)) / pi."""
    dp = rotate_to_map(d, cos_r, sin_r)
    u = 0.5 + np.arctan2(dp[:, 2], dp[:, 0]) / (2.0 * math.pi)
    v = np.arccos(np.clip(dp[:, 1], -1.0, 1.0)) / math.pi
    return u, v


def uv_to_dir(u: np.ndarray, v: np.ndarray, cos_r: float, sin_r: float) -> np.ndarray:
    """The unit direction d with env_uv(d) = (u, v): d' = (sin th cos ph, cos th, sin th sin ph), th = pi v,
    ph = 2 pi (u - 1/2), then d = Ry(rotation) d'."""
    theta, phi = math.pi * np.asarray(v, float), 2.0 * math.pi * (np.asarray(u, float) - 0.5)
    s = np.sin(theta)
    x, y, z = s * np.cos(phi), np.cos(theta), s * np.sin(phi)
    return np.stack([cos_r * x + sin_r * z, y, -sin_r * x + cos_r * z], axis=1)


def texel_of(u: np.ndarray, v: np.ndarray, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """The texel (i, j) holding (u, v) of a W x H map: REPEAT in u (u = 1 is column 0), CLAMP in v."""
    i = np.mod(np.floor(np.asarray(u) * w).astype(np.int64), w)
    j = np.clip(np.floor(np.asarray(v) * h).astype(np.int64), 0, h - 1)
    return i, j


def env_value(u: np.ndarray, v: np.ndarray, env: EnvFrame) -> np.ndarray:
    """E at (u, v) (N, 3): bilinear with REPEAT in u and CLAMP in v, unscaled."""
    return bilinear(env.map.texels, u, v, WRAP_REPEAT, WRAP_CLAMP)


def environment(d: np.ndarray, env: EnvFrame) -> np.ndarray:
    """intensity * E(d) (N, 3) for unit rows d."""
    u, v = env_uv(d, env.cos_r, env.sin_r)
    return env.intensity * env_value(u, v, env)
