"""The scene's meshes as the shader reads them (shaders/lib/mesh.glsl, mesh_shading.glsl): buffer textures
(samplerBuffer, GL 3.1; no SSBOs, so macOS's 4.1 core context works) filled once per scene from
core.mesh_world.MeshWorld, and per frame only the offset from the shader's frame to the BVH's.

Textures (RGBA32F texels; integers stored as floats are exact below 2^24):

- uMeshNodes: the BVH entries, 2 texels each, as MeshBVH.nodes.
- uMeshTris: 3 texels per slot, MeshBVH.triangles with the mesh index in the second texel's w:
  (v0, face), (v1, mesh), (v2, 0).
- uMeshNormals: 3 texels per slot, the vertex normals of smooth meshes (zero for the others); one zero
  texel when no mesh is smooth.
- uMeshMaterial: 3 texels per mesh, (rho, k_r), (sigma_a, eta), (tau, smooth, 0, 0).
"""

from __future__ import annotations

import numpy as np

from ..core.mesh_world import MeshWorld, mesh_world
from ..core.scene import Scene
from .objects import BufferTexture


def mesh_texels(world: MeshWorld) -> dict[str, np.ndarray]:
    """The float32 texels of each buffer texture (GL-free, so tests and the benchmark can size them)."""
    bvh = world.bvh
    tris = bvh.triangles.reshape(-1, 3, 4).copy()
    tris[:, 1, 3] = world.face_mesh[bvh.order]  # the mesh of each slot
    if np.any(world.smooth):
        normals = np.zeros((len(bvh.order), 3, 4), np.float32)
        normals[:, :, :3] = world.normals[world.faces[bvh.order]]  # (slot, corner, xyz)
    else:
        normals = np.zeros((1, 4), np.float32)
    material = np.zeros((world.n_meshes, 3, 4))
    material[:, 0, :3], material[:, 0, 3] = world.color, world.kr
    material[:, 1, :3], material[:, 1, 3] = world.sigma, world.ior
    material[:, 2, 0], material[:, 2, 1] = world.tau, world.smooth
    return {
        "uMeshNodes": bvh.nodes,
        "uMeshTris": tris.reshape(-1, 4),
        "uMeshNormals": normals.reshape(-1, 4),
        "uMeshMaterial": material.reshape(-1, 4).astype(np.float32),
    }


class MeshBuffers:
    """The buffer textures of one scene's meshes, and the per-frame uMeshFrame."""

    UNITS = {"uMeshNodes": 4, "uMeshTris": 5, "uMeshNormals": 6, "uMeshMaterial": 7}

    def __init__(self, scene: Scene) -> None:
        world = mesh_world(scene)
        if world is None:
            raise ValueError("MeshBuffers needs a scene with meshes")
        self.world = world
        self.origin = world.bvh.origin
        texels = mesh_texels(world)
        self.nbytes = sum(int(t.nbytes) for t in texels.values())  # GPU memory of the buffers
        self.textures = {name: BufferTexture(t) for name, t in texels.items()}

    def frame_offset(self, origin: np.ndarray) -> np.ndarray:
        """uMeshFrame: the shader frame's origin minus the BVH's (float64, rounded once to float32 by GL):
        a position x in the shader's frame is x + uMeshFrame in the BVH's."""
        return np.asarray(origin, np.float64) - self.origin

    def bind(self) -> None:
        for name, texture in self.textures.items():
            texture.bind(self.UNITS[name])

    def delete(self) -> None:
        for texture in self.textures.values():
            texture.delete()
        self.textures.clear()
