"""Run-time pruning of the ray tree: branches that cannot change a pixel by more than PRUNE_RADIANCE.

L is a weighted mean of sky radiances and local terms (docs/model.md: the branch weights sum to 1),
so a branch of weight w contributes at most w * radiance_bound(scene). No GL here.
"""

from __future__ import annotations

import numpy as np

from ..core.scene import Scene

PRUNE_RADIANCE = 2.0**-13  # a pruned branch changes its pixel by less than this (linear radiance)


def sky_bound(scene: Scene) -> float:
    """The largest value of sky(d) over every direction and time (docs/model.md, "The sky"): with
    follow_lights, per channel max(zenith, horizon, dusk) + glow * sum of the light colours."""
    s = scene.sky
    if s.environment is not None:  # the map's largest texel, scaled (bilinear weights sum to 1)
        return s.intensity * s.environment.max_value()
    if not s.follow_lights:
        return max(*s.zenith, *s.horizon)
    return max(
        max(s.zenith[c], s.horizon[c], s.dusk[c]) + s.glow * sum(o.color[c] for o in scene.lights) for c in range(3)
    )


def radiance_bound(scene: Scene) -> float:
    """An upper bound of any radiance in the scene: L is a weighted mean of sky and local terms.

    A local term is rho (ambient + sum of light colours [+ L1]); with one-bounce indirect light L1 is
    the sky or a local term without indirect, so it is bounded by the bound without indirect."""
    sky = sky_bound(scene)
    irradiance = [scene.render.ambient[c] + sum(light.color[c] for light in scene.lights) for c in range(3)]
    if scene.sky.environment is not None and scene.sky.light:  # image-based lighting: at most the map's maximum
        irradiance = [e + sky for e in irradiance]
    albedo = [o.color for o in (*scene.spheres, *scene.planes, *scene.meshes)] + [
        o.checker_color for o in scene.planes if o.checker_color
    ]
    local = max((rho[c] * irradiance[c] for rho in albedo for c in range(3)), default=0.0)
    bound = max(sky, local)
    if scene.render.indirect:
        bound = max(sky, max((rho[c] * (irradiance[c] + bound) for rho in albedo for c in range(3)), default=0.0))
    return bound


def prune_weight(scene: Scene, prune: bool) -> float:
    """Smallest branch weight worth tracing: PRUNE_RADIANCE / radiance_bound, or only > 0 when exact."""
    tiny = float(np.finfo(np.float32).tiny)
    bound = radiance_bound(scene)
    return max(PRUNE_RADIANCE / bound, tiny) if prune and bound > 0 else tiny
