"""File materials on the GPU (issue #27; shaders/lib/material.glsl): the per-material texels, the per-slot
uv and vertex colours, and the base-colour textures as one sampler2DArray on texture unit 8.

The array is GL_RGB32F: the texels are the linear float32 values of core.mesh_world.MaterialTable.textures,
so the float64 reference filters exactly what the GPU holds (no float16 rounding to mirror; 12 bytes a
texel, within the 1 GiB budget of core/model_look.py).  Lookups are texelFetch only (lib/texture.glsl).
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

from ..core.mesh_world import MaterialTable, MeshWorld
from ..errors import SceneError


def material_texels(world: MeshWorld, tris: np.ndarray) -> dict[str, np.ndarray]:
    """(`tris`: mesh_texels' own copy of the triangles, written in place) uMeshTris with each slot's material in
    its third texel's w, uMeshMaterial (4 texels per material:
    (factor, k_r), (sigma_a, eta), (tau, smooth, thin, vertex colours), (layer, wrap u, wrap v, 0)) and
    uMeshAttribs (5 texels per slot: (uv0, uv1), (uv2, 0, 0), colour 0, 1, 2)."""
    table = world.materials
    assert table is not None
    order = world.bvh.order
    tris[:, 2, 3] = table.face_material[order]
    k = len(table.tau)
    material = np.zeros((k, 4, 4))
    material[:, 0, :3], material[:, 0, 3] = table.color, table.kr
    material[:, 1, :3], material[:, 1, 3] = table.sigma, table.ior
    material[:, 2, 0], material[:, 2, 1] = table.tau, world.smooth[table.mesh]
    material[:, 2, 2], material[:, 2, 3] = table.thin, table.vertex_colors
    material[:, 3, 0], material[:, 3, 1:3] = table.layer, table.wrap
    corners = world.faces[order]  # (slots, 3) vertex indices
    attribs = np.zeros((len(order), 5, 4))
    uv = table.uv[corners]
    attribs[:, 0, :2], attribs[:, 0, 2:], attribs[:, 1, :2] = uv[:, 0], uv[:, 1], uv[:, 2]
    attribs[:, 2:5, :3] = table.vertex_color[corners]
    return {
        "uMeshTris": tris.reshape(-1, 4),
        "uMeshMaterial": material.reshape(-1, 4).astype(np.float32),
        "uMeshAttribs": attribs.reshape(-1, 4).astype(np.float32),
    }


class MaterialTextures:
    """The scene's textures as one GL_TEXTURE_2D_ARRAY of RGB32F layers (a 1x1 layer when there are none)."""

    def __init__(self, table: MaterialTable) -> None:
        self.source = table.textures  # what was uploaded (MeshBuffers.set_materials keeps it while unchanged)
        layers = table.textures if len(table.textures) else np.ones((1, 1, 1, 3), np.float32)
        n, h, w, _ = layers.shape
        max_size = int(GL.glGetIntegerv(GL.GL_MAX_TEXTURE_SIZE))
        max_layers = int(GL.glGetIntegerv(GL.GL_MAX_ARRAY_TEXTURE_LAYERS))
        if w > max_size or h > max_size:
            raise SceneError(f"mesh textures of {w}x{h} exceed this OpenGL's GL_MAX_TEXTURE_SIZE {max_size}")
        if n > max_layers:
            raise SceneError(f"{n} mesh textures exceed this OpenGL's GL_MAX_ARRAY_TEXTURE_LAYERS {max_layers}")
        self.nbytes = int(layers.nbytes)
        self.texture = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D_ARRAY, self.texture)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 4)
        data = np.ascontiguousarray(layers, np.float32)  # row 0 = the file's top row = texelFetch's y = 0
        GL.glTexImage3D(GL.GL_TEXTURE_2D_ARRAY, 0, GL.GL_RGB32F, w, h, n, 0, GL.GL_RGB, GL.GL_FLOAT, data)
        for param in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
            GL.glTexParameteri(GL.GL_TEXTURE_2D_ARRAY, param, GL.GL_NEAREST)  # texelFetch only: level 0
        GL.glTexParameteri(GL.GL_TEXTURE_2D_ARRAY, GL.GL_TEXTURE_MAX_LEVEL, 0)
        GL.glBindTexture(GL.GL_TEXTURE_2D_ARRAY, 0)

    def bind(self, unit: int) -> None:
        GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
        GL.glBindTexture(GL.GL_TEXTURE_2D_ARRAY, self.texture)
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def delete(self) -> None:
        GL.glDeleteTextures(1, [self.texture])
