"""The scene's meshes as the shader reads them (shaders/lib/mesh.glsl, mesh_shading.glsl): buffer textures
(samplerBuffer, GL 3.1; no SSBOs, so macOS's 4.1 core context works) filled from core.mesh_world.MeshWorld
once per geometry and shared by every program of a renderer (MeshBufferCache: a material edit rewrites the
material texels, with file materials the per-slot tables too, and keeps the texture array while its layers stay),
and per frame only the offset from the shader's frame to the BVH's.

Textures (RGBA32F texels; integers stored as floats are exact below 2^24):

- uMeshNodes: the BVH entries, 2 texels each, as MeshBVH.nodes.
- uMeshTris: 3 texels per slot, MeshBVH.triangles with the mesh index in the second texel's w:
  (v0, face), (v1, mesh), (v2, 0).
- uMeshNormals: 3 texels per slot, the vertex normals of smooth meshes (zero for the others); one zero
  texel when no mesh is smooth.
- uMeshMaterial: 3 texels per mesh, (rho, k_r), (sigma_a, eta), (tau, smooth, 0, 0).

With file materials (MeshWorld.materials, HAS_MESH_MATERIALS; gpu/material_upload.py) the third uMeshTris
texel's w holds the slot's material, uMeshMaterial has 4 texels per material, and uMeshAttribs and the
texture array uMaterialTextures are added.
"""

from __future__ import annotations

import numpy as np

from ..core.mesh_world import MeshWorld, geometry_key, mesh_world
from ..core.scene import Scene
from .objects import BufferTexture

MATERIAL_TEXTURE_UNIT = 8  # uMaterialTextures (sampler2DArray); units 9-11 are the environment map's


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
    if world.materials is not None:  # per-triangle file materials (issue #27)
        from .material_upload import material_texels

        return {"uMeshNodes": bvh.nodes, "uMeshTris": tris.reshape(-1, 4), "uMeshNormals": normals.reshape(-1, 4),
                **material_texels(world, tris)}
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

    UNITS = {"uMeshNodes": 4, "uMeshTris": 5, "uMeshNormals": 6, "uMeshMaterial": 7, "uMeshAttribs": 12}

    def __init__(self, scene: Scene) -> None:
        world = mesh_world(scene)
        if world is None:
            raise ValueError("MeshBuffers needs a scene with meshes")
        self.world = world
        self.origin = world.bvh.origin
        texels = mesh_texels(world)
        self.nbytes = sum(int(t.nbytes) for t in texels.values())  # GPU memory of the buffers
        self.textures = {name: BufferTexture(t) for name, t in texels.items()}
        self.images = None  # the file materials' texture array (gpu/material_upload.py)
        if world.materials is not None:
            from .material_upload import MaterialTextures

            self.images = MaterialTextures(world.materials)
            self.nbytes += self.images.nbytes

    def set_materials(self, world: MeshWorld) -> None:
        """The same geometry with other materials (a panel edit): uMeshMaterial is written again; with file
        materials the per-slot tables too (the table may have changed shape), and the texture array only when
        its layers changed (mesh_world hands back the same array for the same layers)."""
        self.world = world
        if world.materials is not None or self.images is not None:
            texels = mesh_texels(world)
            for name in ("uMeshTris", "uMeshMaterial", "uMeshAttribs"):
                if name in texels:
                    if name in self.textures:
                        self.textures[name].delete()
                    self.textures[name] = BufferTexture(texels[name])
            layers = None if world.materials is None else world.materials.textures
            if self.images is not None and self.images.source is not layers:
                self.images.delete()
                self.images = None
            if layers is not None and self.images is None:
                from .material_upload import MaterialTextures

                self.images = MaterialTextures(world.materials)
            return
        self.textures["uMeshMaterial"].update(mesh_texels(world)["uMeshMaterial"])

    def frame_offset(self, origin: np.ndarray) -> np.ndarray:
        """uMeshFrame: the shader frame's origin minus the BVH's (float64, rounded once to float32 by GL):
        a position x in the shader's frame is x + uMeshFrame in the BVH's."""
        return np.asarray(origin, np.float64) - self.origin

    def bind(self) -> None:
        for name, texture in self.textures.items():
            texture.bind(self.UNITS[name])
        if self.images is not None:
            self.images.bind(MATERIAL_TEXTURE_UNIT)

    def delete(self) -> None:
        for texture in self.textures.values():
            texture.delete()
        self.textures.clear()
        if self.images is not None:
            self.images.delete()
            self.images = None


class MeshBufferCache:
    """The mesh buffers of the scene a renderer draws, shared by all its programs (a tile class's program
    would otherwise upload its own copy: 4 programs of a 102,720-triangle scene held 49 MB four times).
    Uploaded again when the meshes' geometry or transforms change; a material edit updates them in place."""

    def __init__(self) -> None:
        self._scene: Scene | None = None
        self._key: object = None
        self.buffers: MeshBuffers | None = None

    def get(self, scene: Scene) -> MeshBuffers | None:
        """The buffers of `scene`'s meshes (None: it has none); the scene drawn last costs an identity test."""
        if scene is self._scene:
            return self.buffers
        key = geometry_key(tuple(scene.meshes)) if scene.meshes else None
        if key is not None and self.buffers is not None and key == self._key:
            self.buffers.set_materials(mesh_world(scene))  # type: ignore[arg-type]
        else:
            self.delete()
            self.buffers = MeshBuffers(scene) if key is not None else None
        self._scene, self._key = scene, key
        return self.buffers

    def delete(self) -> None:
        if self.buffers is not None:
            self.buffers.delete()
        self.buffers, self._scene, self._key = None, None, None
