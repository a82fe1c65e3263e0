"""The sky's uniforms (shaders/lib/sky.glsl): constants per scene, the lights' directions per frame.

GL-free: the renderer passes these arrays to glUniform*.  Directions are formed in float64 here, so
the shader never subtracts two large camera-relative positions.
"""

from __future__ import annotations

import math

import numpy as np

from .scene import Scene, Sky, Vec3


def sky_constants(sky: Sky) -> dict[str, float | Vec3]:
    """uSkyDusk, uSkyGlow, uSkyGlowA (g = 1/2 at glow_size from the light), uSkySinDusk, uSkyNight."""
    half_angle = math.radians(sky.glow_size) / 2.0
    return {
        "uSkyDusk": sky.dusk,
        "uSkyGlow": sky.glow,
        "uSkyGlowA": (2.0 ** (2.0 / 3.0) - 1.0) / (4.0 * math.sin(half_angle) ** 2),
        "uSkySinDusk": math.sin(math.radians(sky.dusk_elevation)),
        "uSkyNight": sky.night,
    }


def sky_lights(scene: Scene, lights: tuple[Vec3, ...]) -> np.ndarray:
    """(L, 4): per light the unit direction from its orbit_center to `lights[l]` and 1, or zeros
    for a light on its orbit_center (no direction: the sky leaves it out)."""
    out = np.zeros((len(lights), 4))
    for row, light, position in zip(out, scene.lights, lights, strict=True):
        rel = np.asarray(position, np.float64) - np.asarray(light.orbit_center, np.float64)
        length = math.sqrt(float(rel @ rel))
        if length > 0.0:
            row[:3], row[3] = rel / length, 1.0
    return out
