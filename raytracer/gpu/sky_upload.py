"""The sky's uniforms (shaders/lib/sky.glsl), formed on the host in float64 (GL-free).

Per scene: the glow's shape constant.  Per frame: each light's direction from its orbit_center, and
what does not depend on the ray direction, the dusk dimming D and the warmed horizon h' (docs/model.md,
"The sky"), so the shader evaluates only the glows per ray.  Written from the document, apart from
the CPU reference's twin.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.scene import Scene, Vec3

GLOW_HALF = 2.0 ** (2.0 / 3.0) - 1.0  # (1 + a x)^(-3/2) = 1/2 where a x = 2^(2/3) - 1


def _smoothstep(edge0: float, edge1: float, x: float) -> float:
    u = min(1.0, max(0.0, (x - edge0) / (edge1 - edge0)))
    return u * u * (3.0 - 2.0 * u)


def sky_glow_a(scene: Scene) -> float:
    """uSkyGlowA: the lobe's a, so that the glow is half its peak at glow_size (|d - s|^2 = 4 sin^2(theta/2))."""
    return GLOW_HALF / (4.0 * math.sin(math.radians(scene.sky.glow_size) / 2.0) ** 2)


def sky_uniforms(scene: Scene, lights: tuple[Vec3, ...]) -> dict[str, np.ndarray]:
    """uSkyDim, uSkyDuskHorizon, uSkyLightDir (L, 3), uSkyGlowColor (L, 3) for lights at `lights`."""
    sky = scene.sky
    sigma = math.sin(math.radians(sky.dusk_elevation))
    dirs, glows = np.zeros((len(lights), 3)), np.zeros((len(lights), 3))
    total = set_sum = warm_sum = 0.0
    for i, (light, position) in enumerate(zip(scene.lights, lights, strict=True)):
        rel = np.asarray(position, np.float64) - np.asarray(light.orbit_center, np.float64)
        length = math.sqrt(float(rel @ rel))
        if length == 0.0:
            continue  # on its orbit centre: no direction, left out of the sky
        dirs[i] = rel / length
        glows[i] = sky.glow * np.asarray(light.color, np.float64)
        e, weight = float(dirs[i][1]), max(light.color)
        total += weight
        set_sum += weight * (1.0 - _smoothstep(-sigma, sigma, e))
        warm_sum += weight * (1.0 - _smoothstep(0.0, sigma, abs(e)))
    set_mean, warm_mean = (set_sum / total, warm_sum / total) if total > 0.0 else (0.0, 0.0)
    horizon, dusk = np.asarray(sky.horizon, np.float64), np.asarray(sky.dusk, np.float64)
    return {
        "uSkyDim": np.array([1.0 - (1.0 - sky.night) * set_mean]),
        "uSkyDuskHorizon": horizon + (dusk - horizon) * warm_mean,
        "uSkyLightDir": dirs,
        "uSkyGlowColor": glows,
    }
