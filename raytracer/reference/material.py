"""A mesh hit's file material (issue #27): rho = factor x texture(u, 1 - v) x vertex colour, in float64; the
twin of shaders/lib/material.glsl.  The texture is the MaterialTable's (already linear, one common size), so
the reference filters exactly the float32 values the GPU holds."""

from __future__ import annotations

import numpy as np

from ..core.mesh_world import MaterialTable
from .texture import bilinear_layer


def mesh_uv(table: MaterialTable, corners: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(M, 2) the interpolated uv b0 uv0 + b1 uv1 + b2 uv2 (trimesh's convention, v up) at hits on the
    triangles of vertex indices `corners` (M, 3)."""
    uv = table.uv[corners]
    return bary[:, 0:1] * uv[:, 0] + bary[:, 1:2] * uv[:, 1] + bary[:, 2:3] * uv[:, 2]


def mesh_texel(table: MaterialTable, material: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(M, 3) the linear texel of each hit's material at uv, looked up at (u, 1 - v); 1 without a texture."""
    out = np.ones((len(material), 3))
    layer = table.layer[material]
    has = layer >= 0
    if has.any():
        wrap = table.wrap[material[has]]
        out[has] = bilinear_layer(table.textures, layer[has], uv[has, 0], 1.0 - uv[has, 1], wrap[:, 0], wrap[:, 1])
    return out


def mesh_rho(table: MaterialTable, material: np.ndarray, corners: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(M, 3) rho = factor x texel x interpolated vertex colour (each where the material uses it)."""
    rho = table.color[material] * mesh_texel(table, material, mesh_uv(table, corners, bary))
    vc = table.vertex_color[corners]
    colour = bary[:, 0:1] * vc[:, 0] + bary[:, 1:2] * vc[:, 1] + bary[:, 2:3] * vc[:, 2]
    return np.where(table.vertex_colors[material][:, None], rho * colour, rho)
