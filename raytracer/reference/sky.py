"""The sky: the radiance of a ray that hits nothing; the twin of shaders/lib/sky.glsl (docs/model.md, "The sky").

The shader's sky(d) reads its uniforms; here they are the explicit `SkyFrame`, built from the
Scene and the time alone (independent of the GPU path and its uploads).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.scene import Scene
from .environment import EnvFrame, environment

HALF_POWER = 2.0 ** (2.0 / 3.0) - 1.0  # g(x) = (1 + a x)^(-3/2) = 1/2  <=>  a x = 2^(2/3) - 1


def smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    """GLSL smoothstep: u^2 (3 - 2u), u = clamp((x - edge0) / (edge1 - edge0), 0, 1)."""
    u = np.clip((np.asarray(x, float) - edge0) / (edge1 - edge0), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def glow_coefficient(glow_size: float) -> float:
    """a of g(x) = (1 + a x)^(-3/2), x = |d - s|^2, so that g = 1/2 at glow_size degrees from s."""
    return HALF_POWER / (4.0 * math.sin(math.radians(glow_size) / 2.0) ** 2)


def light_directions(scene: Scene, time: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions (L, 3) from each light's orbit_center to the light at `time`, and which lights have one."""
    rel = np.array(scene.lights_at(time), float).reshape(-1, 3)
    rel -= np.array([light.orbit_center for light in scene.lights], float).reshape(-1, 3)
    length = np.sqrt(np.sum(rel * rel, axis=1))
    has = length > 0.0
    return np.where(has[:, None], rel / np.where(has, length, 1.0)[:, None], 0.0), has


@dataclass(frozen=True)
class SkyFrame:
    """The sky at one time: the gradient, and with follow_lights its dimming D, warmed horizon h' and glows."""

    zenith: np.ndarray  # (3,)
    horizon: np.ndarray  # (3,) h', the horizon colour after warming (the plain one without follow_lights)
    dim: float  # D in [night, 1]
    glow_colors: np.ndarray  # (L, 3) glow * color_l of the lights that have a direction
    directions: np.ndarray  # (L, 3) their unit directions s_l
    glow_a: float
    follow: bool
    environment: EnvFrame | None = None  # [sky] image: the map replaces the gradient (reference/environment.py)

    @classmethod
    def of(cls, scene: Scene, time: float = 0.0) -> SkyFrame:
        sky = scene.sky
        zenith, horizon = np.array(sky.zenith, float), np.array(sky.horizon, float)
        if not sky.follow_lights:
            return cls(zenith, horizon, 1.0, np.zeros((0, 3)), np.zeros((0, 3)), 0.0, False, EnvFrame.of(sky))
        s, has = light_directions(scene, time)
        s = s[has]
        colors = np.array([light.color for light in scene.lights], float).reshape(-1, 3)[has]
        set_fraction, warmth = dusk_state(s[:, 1], colors.max(axis=1, initial=0.0), sky.dusk_elevation)
        dim = 1.0 - (1.0 - sky.night) * set_fraction
        warmed = horizon + (np.array(sky.dusk, float) - horizon) * warmth
        return cls(zenith, warmed, dim, sky.glow * colors, s, glow_coefficient(sky.glow_size), True)


def dusk_state(elevation: np.ndarray, weight: np.ndarray, dusk_elevation: float) -> tuple[float, float]:
    """(N, W): the lights' weighted mean of how far each has set, 1 - S(-sigma, sigma, e), and of its
    warmth, 1 - S(0, sigma, |e|), with sigma = sin(dusk_elevation); (0, 0) when the weights sum to 0."""
    total = float(np.sum(weight))
    if not total > 0.0:
        return 0.0, 0.0
    sigma = math.sin(math.radians(dusk_elevation))
    set_l = 1.0 - smoothstep(-sigma, sigma, elevation)
    warm_l = 1.0 - smoothstep(0.0, sigma, np.abs(elevation))
    return float(np.sum(weight * set_l)) / total, float(np.sum(weight * warm_l)) / total


def sky(d: np.ndarray, params: SkyFrame) -> np.ndarray:
    """sky(d) for unit rows d: D (h' + (zenith - h') max(d.y, 0)) + sum_l glow color_l g(|d - s_l|^2);
    `params` are GLSL's uSky* uniforms (without follow_lights: D = 1, h' = horizon, no glow); with an
    environment map, intensity * E(d) instead."""
    if params.environment is not None:
        return environment(d, params.environment)
    gradient = params.horizon + (params.zenith - params.horizon) * np.maximum(d[:, 1], 0.0)[:, None]
    if not params.follow:
        return gradient
    out = params.dim * gradient
    for s, color in zip(params.directions, params.glow_colors, strict=True):
        v = d - s
        q = 1.0 / (1.0 + params.glow_a * np.sum(v * v, axis=1))
        out += color * (q * np.sqrt(q))[:, None]  # (1 + a x)^(-3/2)
    return out
