"""Surface lookup: the hit point, outward normal and material at each hit of a batch; the twin of
shaders/lib/surface.glsl."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .query import Batch
from .vectors import dot, normalize
from .world import World, gather


@dataclass(frozen=True)
class Surface:
    """Surface data at the hits of a batch (one row per ray that hit)."""

    t: np.ndarray
    prim: np.ndarray
    is_sphere: np.ndarray
    point: np.ndarray
    normal: np.ndarray  # outward
    d_dot_n: np.ndarray
    color: np.ndarray
    kr: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    ior: np.ndarray

    def take(self, mask: np.ndarray) -> Surface:
        return Surface(**{f.name: getattr(self, f.name)[mask] for f in fields(self)})


def plane_color(world: World, plane: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Plane colour: `color` where floor(u/s) + floor(v/s) is even, else `checker_color`."""
    rel = point - gather(world.p_point, plane)
    size = gather(world.p_size, plane)
    u = dot(rel, gather(world.p_tangent, plane)) / size
    v = dot(rel, gather(world.p_bitangent, plane)) / size
    even = (np.floor(u) + np.floor(v)) % 2.0 == 0.0
    return np.where(even[:, None], gather(world.p_color, plane), gather(world.p_checker, plane))


def surface_at(world: World, b: Batch, prim: np.ndarray, t: np.ndarray) -> Surface:
    """Hit point, outward normal and material; sphere points re-projected onto the surface (2)."""
    is_sphere = prim < world.n_spheres
    s = np.where(is_sphere, prim, 0)
    p = np.where(is_sphere, 0, prim - world.n_spheres)
    sph = is_sphere[:, None]
    raw = b.origin + t[:, None] * b.direction  # (1)
    center = gather(world.center, s)
    with np.errstate(invalid="ignore", divide="ignore"):
        sn = normalize(raw - center)
        color = plane_color(world, p, raw)
    normal = np.where(sph, sn, gather(world.p_normal, p))
    return Surface(
        t=t,
        prim=prim,
        is_sphere=is_sphere,
        point=np.where(sph, center + gather(world.radius, s)[:, None] * sn, raw),
        normal=normal,
        d_dot_n=dot(b.direction, normal),
        color=np.where(sph, gather(world.s_color, s), color),
        kr=np.where(is_sphere, gather(world.s_kr, s), gather(world.p_kr, p)),
        tau=np.where(is_sphere, gather(world.s_tau, s), 0.0),  # planes: tau = 0
        sigma=np.where(sph, gather(world.s_sigma, s), 0.0),
        ior=np.where(is_sphere, gather(world.s_ior, s), 1.0),
    )
