"""Texture lookup in float64: the twin of shaders/lib/texture.glsl, shared by mesh textures and the environment map.

Conventions (docs/model.md, "Textures"):
- texels are linear (already decoded from sRGB where the file was 8-bit), shape (H, W, C) or, for a layered
  texture, (L, H, W, C); row 0 is the image file's top row;
- (u, v) are texture coordinates with v = 0 at row 0 and u = 0 at column 0, so a mesh passes (u, 1 - v) in
  trimesh's convention and the environment map passes (u, theta / pi);
- texel centres lie at (i + 0.5) / size; filtering is bilinear on level 0 with each axis wrapped by its mode.
"""

from __future__ import annotations

import numpy as np

from ..core.model_look import WRAP_CLAMP, WRAP_MIRROR, WRAP_REPEAT  # the one definition of the wrap modes

__all__ = ["WRAP_CLAMP", "WRAP_MIRROR", "WRAP_REPEAT", "bilinear", "bilinear_layer", "bilinear_weights", "wrap_texel"]


def wrap_texel(i: np.ndarray, size: int, mode: int) -> np.ndarray:
    """The texel index that integer index i reads along an axis of `size` texels under wrap `mode`."""
    i = np.asarray(i, np.int64)
    if mode == WRAP_CLAMP:
        return np.clip(i, 0, size - 1)
    if mode == WRAP_MIRROR:
        k = np.mod(i, 2 * size)  # period 2 size: 0..size-1 forward, then size-1..0
        return np.where(k < size, k, 2 * size - 1 - k)
    return np.mod(i, size)


def bilinear_weights(x: np.ndarray, size: int, mode: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Along one axis: the two texels around coordinate x in [0, 1) units and the weight of the second.

    x * size - 1/2 is the position in texel-centre units; its floor is the first texel."""
    s = np.asarray(x, np.float64) * size - 0.5
    i0 = np.floor(s)
    f = s - i0
    i0 = i0.astype(np.int64)
    return wrap_texel(i0, size, mode), wrap_texel(i0 + 1, size, mode), f


def bilinear(texels: np.ndarray, u: np.ndarray, v: np.ndarray, wrap_u: int = WRAP_REPEAT,
             wrap_v: int = WRAP_REPEAT) -> np.ndarray:
    """The bilinear value (N, C) of an (H, W, C) texture at texture coordinates (u, v), each (N,)."""
    return bilinear_layer(texels[None], np.zeros(np.shape(u), np.int64), u, v, wrap_u, wrap_v)


def bilinear_layer(layers: np.ndarray, layer: np.ndarray, u: np.ndarray, v: np.ndarray,
                   wrap_u: int | np.ndarray = WRAP_REPEAT, wrap_v: int | np.ndarray = WRAP_REPEAT) -> np.ndarray:
    """The bilinear value (N, C) of layer `layer` (N,) of an (L, H, W, C) texture array at (u, v).

    wrap_u and wrap_v are one mode, or one per ray (N,) (each material its sampler's)."""
    layers = np.asarray(layers)  # gathered as stored: float32 -> float64 in the weights' products is exact
    _, h, w, _ = layers.shape
    layer = np.asarray(layer, np.int64)
    u = np.asarray(u, np.float64)
    v = np.asarray(v, np.float64)
    wrap_u = np.broadcast_to(np.asarray(wrap_u, np.int64), u.shape)
    wrap_v = np.broadcast_to(np.asarray(wrap_v, np.int64), v.shape)
    out = np.zeros(u.shape + (layers.shape[3],), np.float64)
    for mu in np.unique(wrap_u):
        for mv in np.unique(wrap_v):
            m = (wrap_u == mu) & (wrap_v == mv)
            if not m.any():
                continue
            x0, x1, fx = bilinear_weights(u[m], w, int(mu))
            y0, y1, fy = bilinear_weights(v[m], h, int(mv))
            k = layer[m]
            fx, fy = fx[:, None], fy[:, None]
            top = layers[k, y0, x0] * (1.0 - fx) + layers[k, y0, x1] * fx
            bottom = layers[k, y1, x0] * (1.0 - fx) + layers[k, y1, x1] * fx
            out[m] = top * (1.0 - fy) + bottom * fy
    return out
