"""The scene as float64 arrays at one time (the role of shaders/lib/scene.glsl's uniforms)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.mesh_world import mesh_world
from ..core.scene import Scene
from .mesh_scene import MeshTriangles
from .sky import SkyFrame

NO_PRIMITIVE = -1  # `source` of a primary ray: no surface to ignore


@dataclass(frozen=True)
class World:
    """The scene's primitives, materials and lights (at one time) as float64 arrays.

    Primitive ids: spheres 0..S-1, planes S..S+P-1, mesh triangles S+P+f for face f of core.mesh_world's
    combined faces (its face_mesh and face_start name the mesh and its triangle).
    """

    center: np.ndarray  # (S, 3)
    radius: np.ndarray  # (S,)
    s_color: np.ndarray  # (S, 3)
    s_kr: np.ndarray  # (S,)
    s_tau: np.ndarray  # (S,)
    s_sigma: np.ndarray  # (S, 3)
    s_ior: np.ndarray  # (S,)
    p_point: np.ndarray  # (P, 3)
    p_normal: np.ndarray  # (P, 3)
    p_tangent: np.ndarray  # (P, 3)
    p_bitangent: np.ndarray  # (P, 3)
    p_color: np.ndarray  # (P, 3)
    p_checker: np.ndarray  # (P, 3), = p_color for plain planes
    p_size: np.ndarray  # (P,)
    p_kr: np.ndarray  # (P,)
    light_pos: np.ndarray  # (L, 3)
    light_color: np.ndarray  # (L, 3)
    light_radius: np.ndarray  # (L,), 0 = point light
    ambient: np.ndarray
    sky: SkyFrame  # at this time
    max_bounces: int
    indirect: bool
    mesh: MeshTriangles | None = None  # all meshes' triangles; None without meshes

    @property
    def n_spheres(self) -> int:
        return len(self.radius)

    @property
    def n_planes(self) -> int:
        return len(self.p_kr)

    @property
    def mesh_base(self) -> int:
        """The primitive id of combined face 0: S + P."""
        return len(self.radius) + len(self.p_kr)

    @property
    def stochastic(self) -> bool:
        """Whether tracing draws random numbers (spherical lights or indirect light)."""
        env = self.sky.environment
        return self.indirect or bool(np.any(self.light_radius > 0.0)) or (env is not None and env.light)


def _rows(values: list, width: int = 3) -> np.ndarray:
    return np.array(values, dtype=float).reshape(-1, width)


def world_at(scene: Scene, time: float) -> World:
    sp, pl = scene.spheres, scene.planes
    frames = [p.tangent_frame() for p in pl]
    meshes = mesh_world(scene)
    return World(
        center=_rows([s.position for s in sp]),
        radius=np.array([s.radius for s in sp], float),
        s_color=_rows([s.color for s in sp]),
        s_kr=np.array([s.reflectivity for s in sp], float),
        s_tau=np.array([s.transparency for s in sp], float),
        s_sigma=_rows([s.absorption for s in sp]),
        s_ior=np.array([s.ior for s in sp], float),
        p_point=_rows([p.position for p in pl]),
        p_normal=_rows([p.unit_normal for p in pl]),
        p_tangent=_rows([t for t, _ in frames]),
        p_bitangent=_rows([b for _, b in frames]),
        p_color=_rows([p.color for p in pl]),
        p_checker=_rows([p.checker_color if p.checker_color is not None else p.color for p in pl]),
        p_size=np.array([p.checker_size for p in pl], float),
        p_kr=np.array([p.reflectivity for p in pl], float),
        light_pos=_rows(list(scene.lights_at(time))),
        light_color=_rows([light.color for light in scene.lights]),
        light_radius=np.array([light.radius for light in scene.lights], float),
        ambient=np.array(scene.render.ambient, float),
        sky=SkyFrame.of(scene, time),
        max_bounces=scene.render.max_bounces,
        indirect=bool(scene.render.indirect),
        mesh=None if meshes is None else MeshTriangles.of(meshes),
    )


def gather(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """values[index]; zeros when there are no such primitives (the rows are then masked out)."""
    if len(values) == 0:
        return np.zeros((len(index),) + values.shape[1:])
    return values[index]
