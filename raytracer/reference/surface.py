"""Surface lookup: the hit point, outward normal and material at each hit of a batch; the twin of
shaders/lib/surface.glsl."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .material import mesh_rho
from .mesh_scene import mesh_spawn_origin, mesh_surface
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
    normal: np.ndarray  # outward; on a smooth mesh the interpolated normal on the face normal's side
    d_dot_n: np.ndarray
    color: np.ndarray
    kr: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    ior: np.ndarray
    is_mesh: np.ndarray  # (M,) bool: a mesh triangle (prim >= S + P)
    face_normal: np.ndarray  # (M, 3) the geometric normal n (= normal off meshes): the side rays leave to
    error: np.ndarray  # (M, 3) bound on the rounding error of point (0 off meshes: no offset)
    thin: np.ndarray  # (M,) bool: a thin-walled transmissive mesh material (straight through, no volume)
    shadow_point: np.ndarray  # (M, 3) where shadow rays start: point, or on smooth meshes the terminator offset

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


def spawn_origin(h: Surface, w: np.ndarray) -> np.ndarray:
    """Where a ray leaving h toward w starts: the hit point, or on a mesh pbrt-v4's offset point on w's side."""
    if not h.is_mesh.any():
        return h.point
    offset = mesh_spawn_origin(h.point, h.error, h.face_normal, w)
    return np.where(h.is_mesh[:, None], offset, h.point)


def surface_at(world: World, b: Batch, prim: np.ndarray, t: np.ndarray) -> Surface:
    """Hit point, outward normal and material; sphere points re-projected onto the surface (2); mesh points
    from the barycentrics, two-sided as planes, and with their mesh's material (mesh_scene.mesh_surface)."""
    is_sphere = prim < world.n_spheres
    is_mesh = prim >= world.mesh_base
    s = np.where(is_sphere, prim, 0)
    p = np.where(is_sphere | is_mesh, 0, prim - world.n_spheres)
    sph = is_sphere[:, None]
    raw = b.origin + t[:, None] * b.direction  # (1)
    center = gather(world.center, s)
    with np.errstate(invalid="ignore", divide="ignore"):
        sn = normalize(raw - center)
        color = plane_color(world, p, raw)
    normal = np.where(sph, sn, gather(world.p_normal, p))
    h = Surface(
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
        is_mesh=is_mesh,
        face_normal=normal,
        error=np.zeros_like(normal),
        thin=np.zeros(len(t), bool),
        shadow_point=np.where(sph, center + gather(world.radius, s)[:, None] * sn, raw),
    )
    return _with_meshes(world, b, h) if is_mesh.any() else h


def _with_meshes(world: World, b: Batch, h: Surface) -> Surface:
    """h with its mesh rows filled in: geometry from mesh_surface, material from the hit face's mesh."""
    m = h.is_mesh
    mw = world.mesh.mesh  # type: ignore[union-attr]
    face = h.prim[m] - world.mesh_base
    ms = mesh_surface(world.mesh, b.origin[m], b.direction[m], face)  # type: ignore[arg-type]
    i = mw.face_mesh[face]
    values = {name: getattr(h, name).copy() for name in ("point", "normal", "face_normal", "error", "d_dot_n")}
    values.update({name: getattr(h, name).copy() for name in ("color", "kr", "tau", "sigma", "ior")})
    values["point"][m], values["error"][m] = ms.point, ms.error
    values["normal"][m], values["face_normal"][m] = ms.normal, ms.face_normal
    values["d_dot_n"][m] = dot(b.direction[m], ms.normal)  # its sign is d.n's (mesh_surface)
    values["thin"] = h.thin.copy()
    values["shadow_point"] = h.shadow_point.copy()
    values["shadow_point"][m] = ms.shadow_point
    table = mw.materials
    if table is not None:  # per-triangle file materials (reference/material.py)
        k = table.face_material[face]
        values["color"][m] = mesh_rho(table, k, mw.faces[face], ms.bary)
        for name, per in (("kr", table.kr), ("tau", table.tau), ("ior", table.ior)):
            values[name][m] = per[k]
        solid = (table.tau[k] > 0.0) & ~table.thin[k]  # thin-walled and opaque materials have no inside
        values["sigma"][m] = np.where(solid[:, None], table.sigma[k], 0.0)
        values["thin"][m] = table.thin[k]
        return Surface(t=h.t, prim=h.prim, is_sphere=h.is_sphere, is_mesh=m, **values)
    for name, per_mesh in (("color", mw.color), ("kr", mw.kr), ("tau", mw.tau), ("ior", mw.ior)):
        values[name][m] = per_mesh[i]
    values["sigma"][m] = np.where((mw.tau[i] > 0.0)[:, None], mw.sigma[i], 0.0)  # open opaque meshes: no inside
    return Surface(t=h.t, prim=h.prim, is_sphere=h.is_sphere, is_mesh=m, **values)
