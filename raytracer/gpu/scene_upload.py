"""The scene as the shader reads it: float64 arrays prepared once (the camera is subtracted per frame),
and for the BVH path the spheres in BVH order in buffer textures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.mesh_world import mesh_world
from ..core.scene import Scene
from .objects import BufferTexture


@dataclass(frozen=True)
class SceneArrays:
    """The scene as float64 arrays, prepared once; per frame only the camera is subtracted."""

    sphere_centres: np.ndarray
    sphere_radii: np.ndarray
    plane_normals: np.ndarray
    plane_points: np.ndarray
    plane_tangents: np.ndarray
    plane_bitangents: np.ndarray
    mesh_centres: np.ndarray  # (N, 3) centre of each mesh's world bounding box
    mesh_radii: np.ndarray  # (N,) half its diagonal: the sphere that holds the mesh (screen tiles)

    @classmethod
    def of(cls, scene: Scene) -> SceneArrays:
        frames = [p.tangent_frame() for p in scene.planes]
        centres, radii = mesh_bounds(scene)
        return cls(
            np.array([s.position for s in scene.spheres], dtype=np.float64).reshape(-1, 3),
            np.array([s.radius for s in scene.spheres], dtype=np.float64),
            np.array([p.unit_normal for p in scene.planes], dtype=np.float64).reshape(-1, 3),
            np.array([p.position for p in scene.planes], dtype=np.float64).reshape(-1, 3),
            np.array([t for t, _ in frames], dtype=np.float64).reshape(-1, 3),
            np.array([b for _, b in frames], dtype=np.float64).reshape(-1, 3),
            centres,
            radii,
        )


def mesh_bounds(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(centres (N, 3), radii (N,)): per mesh the sphere about its world bounding box, float64."""
    world = mesh_world(scene)
    if world is None:
        return np.zeros((0, 3)), np.zeros(0)
    v = world.vertices
    starts = world.vertex_start
    lo = np.array([v[a:b].min(axis=0) for a, b in zip(starts[:-1], starts[1:], strict=True)])
    hi = np.array([v[a:b].max(axis=0) for a, b in zip(starts[:-1], starts[1:], strict=True)])
    return 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo, axis=1)


class SphereBuffers:
    """Spheres in BVH order for the USE_BVH shader: nodes and materials once, positions per frame."""

    UNITS = {"uBvhNodes": 1, "uSphereFrame": 2, "uSphereMaterial": 3}

    def __init__(self, scene: Scene, arrays: SceneArrays) -> None:
        from .bvh import build_bvh

        self.bvh = build_bvh(arrays.sphere_centres, arrays.sphere_radii)
        order = self.bvh.order
        self.centres, self.radii = arrays.sphere_centres[order], arrays.sphere_radii[order]
        sp = [scene.spheres[i] for i in order]
        material = np.stack(
            [
                np.array([(*o.color, o.reflectivity) for o in sp]),
                np.array([(*o.absorption, o.ior) for o in sp]),
                np.column_stack([[o.transparency for o in sp], order, np.zeros((len(sp), 2))]),
            ],
            axis=1,
        )
        self.nodes = BufferTexture(self.bvh.texels())
        self.material = BufferTexture(material)
        self.frame = BufferTexture(np.zeros((2 * len(sp), 4)), dynamic=True)
        extent = float(np.abs(np.concatenate([self.bvh.lo, self.bvh.hi])).max())
        self._extent = extent

    def upload(self, origin: np.ndarray, camera: np.ndarray) -> tuple[np.ndarray, float]:
        """Per-frame positions relative to `origin`; returns uFrameToBvh and uBoxSlack."""
        rel = self.centres - origin
        dist = np.linalg.norm(self.centres - camera, axis=1)
        c = (dist - self.radii) * (dist + self.radii)  # |f|^2 - r^2 without cancellation
        texels = np.zeros((len(self.radii), 2, 4))
        texels[:, 0, :3], texels[:, 0, 3], texels[:, 1, 0] = rel, self.radii, c
        self.frame.update(texels)
        offset = origin - self.bvh.origin
        # float32 rounding of the ray origin in the BVH frame, with a wide margin (2^-18 relative)
        slack = 2.0**-18 * (float(np.abs(offset).max()) + self._extent)
        return offset, slack

    def bind(self) -> None:
        self.nodes.bind(1)
        self.frame.bind(2)
        self.material.bind(3)

    def delete(self) -> None:
        for b in (self.nodes, self.material, self.frame):
            b.delete()
