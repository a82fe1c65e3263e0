"""Debug views in float64 (issue #27): the `albedo` view, the twin of VIEW_ALBEDO in shaders/lib/views.glsl."""

from __future__ import annotations

import numpy as np

from ..core.scene import Scene
from .camera import primary_rays
from .query import Batch, closest_hit
from .surface import surface_at
from .world import NO_PRIMITIVE, world_at


def albedo_reference(scene: Scene) -> np.ndarray:
    """(H, W, 3) the linear rho at each pixel centre's primary hit, unlit (texture x factor x vertex colour on
    meshes, the colour or checker on spheres and planes); 0 where the ray sees the sky."""
    width, height = scene.render.width, scene.render.height
    d = primary_rays(scene.camera, width, height)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
    world = world_at(scene, 0.0)
    b = Batch.primary(o, d)
    prim, t = closest_hit(world, b)
    out = np.zeros((len(d), 3))
    hit = prim != NO_PRIMITIVE
    if hit.any():
        out[hit] = surface_at(world, b.take(hit), prim[hit], t[hit]).color
    return out.reshape(height, width, 3)
