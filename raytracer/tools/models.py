"""The example models in scenes/models/, made here (nothing is downloaded): python -m raytracer.tools.models [DIR]

An icosphere, a torus and a capsule from trimesh.creation, and the Utah teapot tessellated from Martin
Newell's Bezier patches (1975; public domain): 32 bicubic patches over 306 control points, z up, in
the data's own units, as published e.g. in Frank Crow, "The Origins of the Teapot", IEEE Computer
Graphics and Applications 7(1), 1987.  Bounding box ~[-3, 3.43] x [-2, 2] x [0, 3.15].

The teapot as Newell made it is not closed: the lid rests in the rim with a gap (radii 1.3 and 1.4 at
z = 2.4), and the spout and handle are open tubes pushed into the body.  `teapot` is that surface,
welded (corners shared by position) with the zero-area triangles at the lid's and bottom's poles
dropped: fine for an opaque mesh.  `teapot_closed` is for glass: the gap between lid and rim is
bridged by a flat ring at z = 2.4, so body, bottom, rim and lid form one closed shell, and the spout
and handle are capped at both ends into closed shells of their own, which still pass into the body
(three closed pieces that overlap: docs/model.md, "Meshes", says how inside length counts then).

GL-free; needs numpy and trimesh.  Every model is written as OBJ and PLY (raytracer.core.mesh's writers:
exact doubles) and checked to load back.
"""

from __future__ import annotations

import argparse
import sys
from math import comb
from pathlib import Path

import numpy as np

from ..core.mesh import MeshGeometry, closed_defect, read_geometry, write_geometry
from ..resources import SCENE_DIR

# fmt: off
# Newell's patches: 16 control-point numbers (1-based, as published) per patch, row by row.
TEAPOT_PATCHES = (
    # rim
    (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16),
    (4, 17, 18, 19, 8, 20, 21, 22, 12, 23, 24, 25, 16, 26, 27, 28),
    (19, 29, 30, 31, 22, 32, 33, 34, 25, 35, 36, 37, 28, 38, 39, 40),
    (31, 41, 42, 1, 34, 43, 44, 5, 37, 45, 46, 9, 40, 47, 48, 13),
    # body
    (13, 14, 15, 16, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60),
    (16, 26, 27, 28, 52, 61, 62, 63, 56, 64, 65, 66, 60, 67, 68, 69),
    (28, 38, 39, 40, 63, 70, 71, 72, 66, 73, 74, 75, 69, 76, 77, 78),
    (40, 47, 48, 13, 72, 79, 80, 49, 75, 81, 82, 53, 78, 83, 84, 57),
    (57, 58, 59, 60, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95, 96),
    (60, 67, 68, 69, 88, 97, 98, 99, 92, 100, 101, 102, 96, 103, 104, 105),
    (69, 76, 77, 78, 99, 106, 107, 108, 102, 109, 110, 111, 105, 112, 113, 114),
    (78, 83, 84, 57, 108, 115, 116, 85, 111, 117, 118, 89, 114, 119, 120, 93),
    # handle
    (121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135, 136),
    (124, 137, 138, 121, 128, 139, 140, 125, 132, 141, 142, 129, 136, 143, 144, 133),
    (133, 134, 135, 136, 145, 146, 147, 148, 149, 150, 151, 152, 69, 153, 154, 155),
    (136, 143, 144, 133, 148, 156, 157, 145, 152, 158, 159, 149, 155, 160, 161, 69),
    # spout
    (162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 172, 173, 174, 175, 176, 177),
    (165, 178, 179, 162, 169, 180, 181, 166, 173, 182, 183, 170, 177, 184, 185, 174),
    (174, 175, 176, 177, 186, 187, 188, 189, 190, 191, 192, 193, 194, 195, 196, 197),
    (177, 184, 185, 174, 189, 198, 199, 186, 193, 200, 201, 190, 197, 202, 203, 194),
    # lid
    (204, 204, 204, 204, 207, 208, 209, 210, 211, 211, 211, 211, 212, 213, 214, 215),
    (204, 204, 204, 204, 210, 217, 218, 219, 211, 211, 211, 211, 215, 220, 221, 222),
    (204, 204, 204, 204, 219, 224, 225, 226, 211, 211, 211, 211, 222, 227, 228, 229),
    (204, 204, 204, 204, 226, 230, 231, 207, 211, 211, 211, 211, 229, 232, 233, 212),
    (212, 213, 214, 215, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244, 245),
    (215, 220, 221, 222, 237, 246, 247, 248, 241, 249, 250, 251, 245, 252, 253, 254),
    (222, 227, 228, 229, 248, 255, 256, 257, 251, 258, 259, 260, 254, 261, 262, 263),
    (229, 232, 233, 212, 257, 264, 265, 234, 260, 266, 267, 238, 263, 268, 269, 242),
    # bottom
    (270, 270, 270, 270, 279, 280, 281, 282, 275, 276, 277, 278, 271, 272, 273, 274),
    (270, 270, 270, 270, 282, 289, 290, 291, 278, 286, 287, 288, 274, 283, 284, 285),
    (270, 270, 270, 270, 291, 298, 299, 300, 288, 295, 296, 297, 285, 292, 293, 294),
    (270, 270, 270, 270, 300, 305, 306, 279, 297, 303, 304, 275, 294, 301, 302, 271),
)

# The 306 control points (x, y, z), numbered from 1 in the order listed.
TEAPOT_POINTS = (
    (1.4, 0.0, 2.4), (1.4, -0.784, 2.4), (0.784, -1.4, 2.4), (0.0, -1.4, 2.4),
    (1.3375, 0.0, 2.53125), (1.3375, -0.749, 2.53125), (0.749, -1.3375, 2.53125), (0.0, -1.3375, 2.53125),
    (1.4375, 0.0, 2.53125), (1.4375, -0.805, 2.53125), (0.805, -1.4375, 2.53125), (0.0, -1.4375, 2.53125),
    (1.5, 0.0, 2.4), (1.5, -0.84, 2.4), (0.84, -1.5, 2.4), (0.0, -1.5, 2.4),
    (-0.784, -1.4, 2.4), (-1.4, -0.784, 2.4), (-1.4, 0.0, 2.4),
    (-0.749, -1.3375, 2.53125), (-1.3375, -0.749, 2.53125), (-1.3375, 0.0, 2.53125),
    (-0.805, -1.4375, 2.53125), (-1.4375, -0.805, 2.53125), (-1.4375, 0.0, 2.53125),
    (-0.84, -1.5, 2.4), (-1.5, -0.84, 2.4), (-1.5, 0.0, 2.4),
    (-1.4, 0.784, 2.4), (-0.784, 1.4, 2.4), (0.0, 1.4, 2.4),
    (-1.3375, 0.749, 2.53125), (-0.749, 1.3375, 2.53125), (0.0, 1.3375, 2.53125),
    (-1.4375, 0.805, 2.53125), (-0.805, 1.4375, 2.53125), (0.0, 1.4375, 2.53125),
    (-1.5, 0.84, 2.4), (-0.84, 1.5, 2.4), (0.0, 1.5, 2.4),
    (0.784, 1.4, 2.4), (1.4, 0.784, 2.4),
    (0.749, 1.3375, 2.53125), (1.3375, 0.749, 2.53125),
    (0.805, 1.4375, 2.53125), (1.4375, 0.805, 2.53125),
    (0.84, 1.5, 2.4), (1.5, 0.84, 2.4),
    (1.75, 0.0, 1.875), (1.75, -0.98, 1.875), (0.98, -1.75, 1.875), (0.0, -1.75, 1.875),
    (2.0, 0.0, 1.35), (2.0, -1.12, 1.35), (1.12, -2.0, 1.35), (0.0, -2.0, 1.35),
    (2.0, 0.0, 0.9), (2.0, -1.12, 0.9), (1.12, -2.0, 0.9), (0.0, -2.0, 0.9),
    (-0.98, -1.75, 1.875), (-1.75, -0.98, 1.875), (-1.75, 0.0, 1.875),
    (-1.12, -2.0, 1.35), (-2.0, -1.12, 1.35), (-2.0, 0.0, 1.35),
    (-1.12, -2.0, 0.9), (-2.0, -1.12, 0.9), (-2.0, 0.0, 0.9),
    (-1.75, 0.98, 1.875), (-0.98, 1.75, 1.875), (0.0, 1.75, 1.875),
    (-2.0, 1.12, 1.35), (-1.12, 2.0, 1.35), (0.0, 2.0, 1.35),
    (-2.0, 1.12, 0.9), (-1.12, 2.0, 0.9), (0.0, 2.0, 0.9),
    (0.98, 1.75, 1.875), (1.75, 0.98, 1.875),
    (1.12, 2.0, 1.35), (2.0, 1.12, 1.35),
    (1.12, 2.0, 0.9), (2.0, 1.12, 0.9),
    (2.0, 0.0, 0.45), (2.0, -1.12, 0.45), (1.12, -2.0, 0.45), (0.0, -2.0, 0.45),
    (1.5, 0.0, 0.225), (1.5, -0.84, 0.225), (0.84, -1.5, 0.225), (0.0, -1.5, 0.225),
    (1.5, 0.0, 0.15), (1.5, -0.84, 0.15), (0.84, -1.5, 0.15), (0.0, -1.5, 0.15),
    (-1.12, -2.0, 0.45), (-2.0, -1.12, 0.45), (-2.0, 0.0, 0.45),
    (-0.84, -1.5, 0.225), (-1.5, -0.84, 0.225), (-1.5, 0.0, 0.225),
    (-0.84, -1.5, 0.15), (-1.5, -0.84, 0.15), (-1.5, 0.0, 0.15),
    (-2.0, 1.12, 0.45), (-1.12, 2.0, 0.45), (0.0, 2.0, 0.45),
    (-1.5, 0.84, 0.225), (-0.84, 1.5, 0.225), (0.0, 1.5, 0.225),
    (-1.5, 0.84, 0.15), (-0.84, 1.5, 0.15), (0.0, 1.5, 0.15),
    (1.12, 2.0, 0.45), (2.0, 1.12, 0.45),
    (0.84, 1.5, 0.225), (1.5, 0.84, 0.225),
    (0.84, 1.5, 0.15), (1.5, 0.84, 0.15),
    # 121: handle
    (-1.6, 0.0, 2.025), (-1.6, -0.3, 2.025), (-1.5, -0.3, 2.25), (-1.5, 0.0, 2.25),
    (-2.3, 0.0, 2.025), (-2.3, -0.3, 2.025), (-2.5, -0.3, 2.25), (-2.5, 0.0, 2.25),
    (-2.7, 0.0, 2.025), (-2.7, -0.3, 2.025), (-3.0, -0.3, 2.25), (-3.0, 0.0, 2.25),
    (-2.7, 0.0, 1.8), (-2.7, -0.3, 1.8), (-3.0, -0.3, 1.8), (-3.0, 0.0, 1.8),
    (-1.5, 0.3, 2.25), (-1.6, 0.3, 2.025), (-2.5, 0.3, 2.25), (-2.3, 0.3, 2.025),
    (-3.0, 0.3, 2.25), (-2.7, 0.3, 2.025), (-3.0, 0.3, 1.8), (-2.7, 0.3, 1.8),
    (-2.7, 0.0, 1.575), (-2.7, -0.3, 1.575), (-3.0, -0.3, 1.35), (-3.0, 0.0, 1.35),
    (-2.5, 0.0, 1.125), (-2.5, -0.3, 1.125), (-2.65, -0.3, 0.9375), (-2.65, 0.0, 0.9375),
    (-2.0, -0.3, 0.9), (-1.9, -0.3, 0.6), (-1.9, 0.0, 0.6),
    (-3.0, 0.3, 1.35), (-2.7, 0.3, 1.575), (-2.65, 0.3, 0.9375), (-2.5, 0.3, 1.125),
    (-1.9, 0.3, 0.6), (-2.0, 0.3, 0.9),
    # 162: spout
    (1.7, 0.0, 1.425), (1.7, -0.66, 1.425), (1.7, -0.66, 0.6), (1.7, 0.0, 0.6),
    (2.6, 0.0, 1.425), (2.6, -0.66, 1.425), (3.1, -0.66, 0.825), (3.1, 0.0, 0.825),
    (2.3, 0.0, 2.1), (2.3, -0.25, 2.1), (2.4, -0.25, 2.025), (2.4, 0.0, 2.025),
    (2.7, 0.0, 2.4), (2.7, -0.25, 2.4), (3.3, -0.25, 2.4), (3.3, 0.0, 2.4),
    (1.7, 0.66, 0.6), (1.7, 0.66, 1.425), (3.1, 0.66, 0.825), (2.6, 0.66, 1.425),
    (2.4, 0.25, 2.025), (2.3, 0.25, 2.1), (3.3, 0.25, 2.4), (2.7, 0.25, 2.4),
    (2.8, 0.0, 2.475), (2.8, -0.25, 2.475), (3.525, -0.25, 2.49375), (3.525, 0.0, 2.49375),
    (2.9, 0.0, 2.475), (2.9, -0.15, 2.475), (3.45, -0.15, 2.5125), (3.45, 0.0, 2.5125),
    (2.8, 0.0, 2.4), (2.8, -0.15, 2.4), (3.2, -0.15, 2.4), (3.2, 0.0, 2.4),
    (3.525, 0.25, 2.49375), (2.8, 0.25, 2.475), (3.45, 0.15, 2.5125), (2.9, 0.15, 2.475),
    (3.2, 0.15, 2.4), (2.8, 0.15, 2.4),
    # 204: lid (205, 206, 216 and 223 are in the data but in no patch)
    (0.0, 0.0, 3.15), (0.0, -0.002, 3.15), (0.002, 0.0, 3.15),
    (0.8, 0.0, 3.15), (0.8, -0.45, 3.15), (0.45, -0.8, 3.15), (0.0, -0.8, 3.15),
    (0.0, 0.0, 2.85),
    (0.2, 0.0, 2.7), (0.2, -0.112, 2.7), (0.112, -0.2, 2.7), (0.0, -0.2, 2.7),
    (-0.002, 0.0, 3.15), (-0.45, -0.8, 3.15), (-0.8, -0.45, 3.15), (-0.8, 0.0, 3.15),
    (-0.112, -0.2, 2.7), (-0.2, -0.112, 2.7), (-0.2, 0.0, 2.7),
    (0.0, 0.002, 3.15), (-0.8, 0.45, 3.15), (-0.45, 0.8, 3.15), (0.0, 0.8, 3.15),
    (-0.2, 0.112, 2.7), (-0.112, 0.2, 2.7), (0.0, 0.2, 2.7),
    (0.45, 0.8, 3.15), (0.8, 0.45, 3.15),
    (0.112, 0.2, 2.7), (0.2, 0.112, 2.7),
    (0.4, 0.0, 2.55), (0.4, -0.224, 2.55), (0.224, -0.4, 2.55), (0.0, -0.4, 2.55),
    (1.3, 0.0, 2.55), (1.3, -0.728, 2.55), (0.728, -1.3, 2.55), (0.0, -1.3, 2.55),
    (1.3, 0.0, 2.4), (1.3, -0.728, 2.4), (0.728, -1.3, 2.4), (0.0, -1.3, 2.4),
    (-0.224, -0.4, 2.55), (-0.4, -0.224, 2.55), (-0.4, 0.0, 2.55),
    (-0.728, -1.3, 2.55), (-1.3, -0.728, 2.55), (-1.3, 0.0, 2.55),
    (-0.728, -1.3, 2.4), (-1.3, -0.728, 2.4), (-1.3, 0.0, 2.4),
    (-0.4, 0.224, 2.55), (-0.224, 0.4, 2.55), (0.0, 0.4, 2.55),
    (-1.3, 0.728, 2.55), (-0.728, 1.3, 2.55), (0.0, 1.3, 2.55),
    (-1.3, 0.728, 2.4), (-0.728, 1.3, 2.4), (0.0, 1.3, 2.4),
    (0.224, 0.4, 2.55), (0.4, 0.224, 2.55),
    (0.728, 1.3, 2.55), (1.3, 0.728, 2.55),
    (0.728, 1.3, 2.4), (1.3, 0.728, 2.4),
    # 270: bottom
    (0.0, 0.0, 0.0),
    (1.5, 0.0, 0.15), (1.5, 0.84, 0.15), (0.84, 1.5, 0.15), (0.0, 1.5, 0.15),
    (1.5, 0.0, 0.075), (1.5, 0.84, 0.075), (0.84, 1.5, 0.075), (0.0, 1.5, 0.075),
    (1.425, 0.0, 0.0), (1.425, 0.798, 0.0), (0.798, 1.425, 0.0), (0.0, 1.425, 0.0),
    (-0.84, 1.5, 0.15), (-1.5, 0.84, 0.15), (-1.5, 0.0, 0.15),
    (-0.84, 1.5, 0.075), (-1.5, 0.84, 0.075), (-1.5, 0.0, 0.075),
    (-0.798, 1.425, 0.0), (-1.425, 0.798, 0.0), (-1.425, 0.0, 0.0),
    (-1.5, -0.84, 0.15), (-0.84, -1.5, 0.15), (0.0, -1.5, 0.15),
    (-1.5, -0.84, 0.075), (-0.84, -1.5, 0.075), (0.0, -1.5, 0.075),
    (-1.425, -0.798, 0.0), (-0.798, -1.425, 0.0), (0.0, -1.425, 0.0),
    (0.84, -1.5, 0.15), (1.5, -0.84, 0.15),
    (0.84, -1.5, 0.075), (1.5, -0.84, 0.075),
    (0.798, -1.425, 0.0), (1.425, -0.798, 0.0),
)
# fmt: on
TEAPOT_PARTS = {
    "rim": range(0, 4),
    "body": range(4, 12),
    "handle": range(12, 16),
    "spout": range(16, 20),
    "lid": range(20, 28),
    "bottom": range(28, 32),
}  # fmt: skip


def control_points(patch: int) -> np.ndarray:
    """Patch `patch` (0-based)'s control net, (4, 4, 3): [row][column]."""
    return np.array([TEAPOT_POINTS[k - 1] for k in TEAPOT_PATCHES[patch]], dtype=np.float64).reshape(4, 4, 3)


def bernstein(t: np.ndarray) -> np.ndarray:
    """Cubic Bernstein basis B_i(t) = C(3, i) t^i (1 - t)^(3 - i), shape (len(t), 4)."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    i = np.arange(4)
    return np.array([comb(3, k) for k in i]) * t**i * (1.0 - t) ** (3 - i)


def evaluate_patch(patch: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """P(u, v) = sum_ij B_i(u) B_j(v) P_ij over the grid u x v: (len(u), len(v), 3); u runs down the rows."""
    return np.einsum("ai,bj,ijk->abk", bernstein(u), bernstein(v), control_points(patch))


def _grid(points: np.ndarray) -> np.ndarray:
    """Two triangles per cell of an (n+1, n+1) grid of vertex numbers, (2 n^2, 3)."""
    a, b = points[:-1, :-1].ravel(), points[:-1, 1:].ravel()
    c, d = points[1:, 1:].ravel(), points[1:, :-1].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def weld(vertices: np.ndarray, faces: np.ndarray, decimals: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """Share corners that agree to `decimals` places (a patch edge is evaluated once per neighbour, in
    either direction, so the two copies may differ in the last bits); drop faces left with a repeated
    corner (the poles of the lid and the bottom, where a row of control points is one point)."""
    _, first, inverse = np.unique(np.round(vertices, decimals) + 0.0, axis=0, return_index=True, return_inverse=True)
    f = inverse.reshape(-1)[faces]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])]
    return np.round(vertices[first], decimals) + 0.0, f


def teapot_parts(n: int = 10) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each part of the teapot (TEAPOT_PARTS) tessellated n x n per patch and welded, oriented outward."""
    u = np.linspace(0.0, 1.0, n + 1)
    out = {}
    for part, patches in TEAPOT_PARTS.items():
        vs, fs = [], []
        for p in patches:
            fs.append(_grid(np.arange((n + 1) ** 2).reshape(n + 1, n + 1)) + sum(len(v) for v in vs))
            vs.append(evaluate_patch(p, u, u).reshape(-1, 3))
        out[part] = weld(np.concatenate(vs), np.concatenate(fs))
    return out


def _merge(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    vs, fs, base = [], [], 0
    for v, f in parts:
        vs.append(v)
        fs.append(f + base)
        base += len(v)
    return weld(np.concatenate(vs), np.concatenate(fs))


def _boundary(faces: np.ndarray) -> dict[int, int]:
    """Directed edges a -> b whose reverse is in no face: the holes, as a map a -> b."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    present = set(map(tuple, edges.tolist()))
    return {a: b for a, b in edges.tolist() if (b, a) not in present}


def _loops(faces: np.ndarray) -> list[list[int]]:
    """The holes' boundary loops, each in the direction its faces run."""
    nxt, loops = _boundary(faces), []
    while nxt:
        start, _ = next(iter(nxt.items()))
        loop, a = [], start
        while a in nxt:
            loop.append(a)
            a = nxt.pop(a)
        loops.append(loop)
    return loops


def cap(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close each hole with a fan to its centroid, wound against the loop so every edge pairs up."""
    vs, fs = [vertices], [faces]
    n = len(vertices)
    for loop in _loops(faces):
        centre = vertices[loop].mean(axis=0)
        vs.append(centre[None])
        fs.append(np.array([(b, a, n) for a, b in zip(loop, loop[1:] + loop[:1], strict=True)]))
        n += 1
    return np.concatenate(vs), np.concatenate(fs)


def _ring(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces bridging two concentric horizontal loops (the rim's inner edge and the lid's): vertex k of
    one is joined to the vertex at the same angle on the other."""
    loops = _loops(faces)
    assert len(loops) == 2 and len(loops[0]) == len(loops[1]), [len(x) for x in loops]
    outer, inner = sorted(loops, key=lambda lp: -np.hypot(*vertices[lp[0], :2]))
    a_out = np.arctan2(vertices[outer, 1], vertices[outer, 0])
    a_in = np.arctan2(vertices[inner, 1], vertices[inner, 0])
    gap = np.abs(np.angle(np.exp(1j * (a_in[None, :] - a_out[:, None]))))  # angle between each pair
    match = {o: inner[int(k)] for o, k in zip(outer, gap.argmin(axis=1), strict=True)}
    ring = []
    for a, b in zip(outer, outer[1:] + outer[:1], strict=True):  # outer runs a -> b; the ring runs b -> a
        ring += [(b, a, match[a]), (b, match[a], match[b])]
    return np.array(ring)


def teapot(n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Newell's surface, welded: open (see the module docstring)."""
    return _merge(list(teapot_parts(n).values()))


def teapot_closed(n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Body, bottom, rim and lid joined by a ring into one closed shell; spout and handle capped."""
    p = teapot_parts(n)
    v, f = _merge([p["rim"], p["body"], p["bottom"], p["lid"]])
    shell = (v, np.concatenate([f, _ring(v, f)]))
    return _merge([shell, cap(*p["spout"]), cap(*p["handle"])])


def _trimesh_models() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    import trimesh

    made = {
        "icosphere": trimesh.creation.icosphere(subdivisions=3, radius=1.0),
        "torus": trimesh.creation.torus(major_radius=1.0, minor_radius=0.35, major_sections=64, minor_sections=32),
        "capsule": trimesh.creation.capsule(height=1.0, radius=0.5, count=[32, 32]),
    }
    return {name: (np.asarray(m.vertices), np.asarray(m.faces)) for name, m in made.items()}


CLOSED = ("icosphere", "torus", "capsule", "teapot_closed")


def models(teapot_n: int = 10) -> dict[str, MeshGeometry]:
    """Every example model by name, checked: the closed ones pass the glass check."""
    out = {name: MeshGeometry(v, f) for name, (v, f) in _trimesh_models().items()}
    out["teapot"] = MeshGeometry(*teapot(teapot_n))
    out["teapot_closed"] = MeshGeometry(*teapot_closed(teapot_n))
    for name in CLOSED:
        defect = closed_defect(out[name].vertices, out[name].faces)
        assert defect is None, f"{name}: {defect}"
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m raytracer.tools.models", description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default=str(SCENE_DIR / "models"), help="default: scenes/models")
    parser.add_argument("--teapot-n", type=int, default=10, help="teapot tessellation per patch (n x n cells)")
    args = parser.parse_args(argv)
    folder = Path(args.folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, geometry in models(args.teapot_n).items():
        for suffix in (".obj", ".ply"):
            path = folder / f"{name}{suffix}"
            write_geometry(geometry, path)
            assert read_geometry(path) == geometry, path
            size = path.stat().st_size
            print(f"{path}: {len(geometry.faces)} triangles, {size / 1e3:.0f} kB", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
