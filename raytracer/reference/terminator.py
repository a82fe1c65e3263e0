"""The shadow terminator fix for smooth meshes (issue #27): Hanika, "Hacking the Shadow Terminator", Ray Tracing
Gems II, ch. 4 (2021).  The twin of shaders/lib/terminator.glsl.

A smooth low-poly surface is shaded with interpolated normals, but its shadow rays start on the flat triangle,
which near the shadow line lies below the smooth surface it stands for: the neighbouring triangles shadow it
(saw-tooth dark patches).  The shadow rays start instead from P' = sum_i b_i q_i, q_i = P - min(0, (P - v_i) . n_i)
n_i: P lifted onto the tangent plane of each vertex that it lies below, blended with the barycentrics.  Flat
triangles and points above every vertex plane keep P' = P."""

from __future__ import annotations

import numpy as np

from .vectors import dot


def terminator_point(p: np.ndarray, bary: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray,
                     n0: np.ndarray, n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """(M, 3) the shadow-ray origin P' of hits p (M, 3) with barycentrics bary (M, 3) on triangles (v0, v1, v2)
    with unit vertex normals (n0, n1, n2) on the side the ray came from."""
    # sum_i b_i q_i = P - sum_i b_i min(0, (P - v_i) . n_i) n_i (sum b_i = 1): exactly P where nothing lifts
    d0 = np.minimum(0.0, dot(p - v0, n0))[:, None]
    d1 = np.minimum(0.0, dot(p - v1, n1))[:, None]
    d2 = np.minimum(0.0, dot(p - v2, n2))[:, None]
    return p - (bary[:, 0:1] * d0 * n0 + bary[:, 1:2] * d1 * n1 + bary[:, 2:3] * d2 * n2)
