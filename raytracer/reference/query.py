"""Batches of rays and the two scene queries on them, closest hit and shadow transmittance; the twin
of shaders/lib/query.glsl, under the same same-primitive rule (docs/model.md): a ray spawned on a
primitive ignores it when leaving it, and takes only the far root when going into its sphere.  Mesh triangles
follow no such rule: rays leave them from pbrt-v4's offset origin (mesh_scene.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh_scene import mesh_scene_hit, mesh_scene_transmittance
from .physics import beer_lambert, pla_intersect, sph_intersect
from .world import NO_PRIMITIVE, World


@dataclass(frozen=True)
class Batch:
    """Rays of one depth: origin, unit direction, path weight, pixel, spawning primitive, inward flag."""

    origin: np.ndarray  # (M, 3)
    direction: np.ndarray  # (M, 3)
    weight: np.ndarray  # (M, 3)
    pixel: np.ndarray  # (M,) int
    depth: int  # the depth its hits get
    source: np.ndarray  # (M,) primitive id it leaves, or NO_PRIMITIVE
    inward: np.ndarray  # (M,) bool: it goes into its source sphere

    @classmethod
    def primary(cls, origins: np.ndarray, directions: np.ndarray) -> Batch:
        """Rays from the camera: weight 1, one pixel each, no source."""
        n = len(directions)
        return cls(origins, directions, np.ones((n, 3)), np.arange(n), 0, np.full(n, NO_PRIMITIVE), np.zeros(n, bool))

    def take(self, mask: np.ndarray) -> Batch:
        return Batch(
            self.origin[mask],
            self.direction[mask],
            self.weight[mask],
            self.pixel[mask],
            self.depth,
            self.source[mask],
            self.inward[mask],
        )


def _sphere_candidate(near: np.ndarray, far: np.ndarray, own: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """Nearest t > 0 of one sphere under the same-primitive rule (NaN / <= 0: no hit)."""
    t = np.where(near > 0.0, near, far)
    own_t = np.where(inward, far, np.nan)  # into its own sphere: far root only; out of it: ignore
    return np.where(own, own_t, t)


def closest_hit(world: World, b: Batch) -> tuple[np.ndarray, np.ndarray]:
    """(primitive id or -1, t) of the nearest hit with t > 0 over all spheres, planes and mesh triangles."""
    best_t = np.full(len(b.pixel), np.inf)
    best_id = np.full(len(b.pixel), NO_PRIMITIVE)
    for s in range(world.n_spheres):
        near, far = sph_intersect(b.origin, b.direction, world.center[s], world.radius[s])
        t = _sphere_candidate(near, far, b.source == s, b.inward)
        closer = (t > 0.0) & (t < best_t)
        best_t, best_id = np.where(closer, t, best_t), np.where(closer, s, best_id)
    for p in range(world.n_planes):
        t = pla_intersect(b.origin, b.direction, world.p_point[p], world.p_normal[p])
        closer = (b.source != world.n_spheres + p) & (t > 0.0) & (t < best_t)  # leaving a plane: ignore it
        best_t, best_id = np.where(closer, t, best_t), np.where(closer, world.n_spheres + p, best_id)
    if world.mesh is not None:
        best_t, face = mesh_scene_hit(world.mesh, b.origin, b.direction, best_t)  # only hits nearer than best_t
        best_id = np.where(face >= 0, world.mesh_base + face, best_id)
    return best_id, best_t


def shadow_transmittance(
    world: World, p: np.ndarray, omega: np.ndarray, dist: np.ndarray, source: np.ndarray, inward: np.ndarray
) -> np.ndarray:
    """T of the segment p -> p + dist*omega: product of tau exp(-sigma chord) (12); a plane gives 0; meshes:
    0 if opaque, tau^c exp(-sigma l) if transparent (docs/model.md, "Meshes")."""
    trans = np.ones((len(dist), 3))
    for s in range(world.n_spheres):
        near, far = sph_intersect(p, omega, world.center[s], world.radius[s])
        chord = np.minimum(far, dist) - np.maximum(near, 0.0)  # |[0, dist] ∩ [t0, t1]|
        own_chord = np.where(inward, np.minimum(far, dist), np.nan)  # same-primitive rule
        chord = np.where(source == s, own_chord, chord)
        crossed = chord > 0.0
        trans[crossed] *= world.s_tau[s] * beer_lambert(world.s_sigma[s], chord[crossed][:, None])
    for q in range(world.n_planes):
        t = pla_intersect(p, omega, world.p_point[q], world.p_normal[q])
        blocked = (source != world.n_spheres + q) & (t > 0.0) & (t < dist)
        trans[blocked] = 0.0
    if world.mesh is not None:
        open_ = np.any(trans != 0.0, axis=1)  # rows a plane or opaque sphere already blocks stay 0
        trans[open_] *= mesh_scene_transmittance(world.mesh, p[open_], omega[open_], dist[open_])
    return trans
