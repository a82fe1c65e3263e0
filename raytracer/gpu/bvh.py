"""A bounding volume hierarchy over the spheres, built once on the CPU with NumPy.

Median split on the longest axis of the centroids, leaves of at most LEAF_SIZE spheres, the two
children of a node stored next to each other. Boxes are kept relative to `origin` (the centre of the
scene's bounds) in float32 and rounded outwards, so a float32 box never loses a point of a sphere.
The shader traverses it with a small stack (shaders/lib/bvh.glsl).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEAF_SIZE = 4
MAX_DEPTH = 40  # the shader's traversal stack holds one pending child per level


@dataclass(frozen=True)
class BVH:
    order: np.ndarray  # (N,) scene index of the sphere in each leaf slot
    lo: np.ndarray  # (M, 3) float32 node boxes relative to origin, rounded down
    hi: np.ndarray  # (M, 3) float32, rounded up
    first: np.ndarray  # (M,) leaf: first slot; interior: index of the left child (right = left + 1)
    count: np.ndarray  # (M,) leaf: number of spheres; interior: 0
    origin: np.ndarray  # (3,) float64
    depth: int

    def texels(self) -> np.ndarray:
        """(2M, 4) float32: (lo, first) and (hi, count) per node; the integers are exact below 2^24."""
        a = np.column_stack([self.lo, self.first.astype(np.float32)])
        b = np.column_stack([self.hi, self.count.astype(np.float32)])
        return np.ascontiguousarray(np.stack([a, b], axis=1).reshape(-1, 4), dtype=np.float32)


def _outward(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo32, hi32 = lo.astype(np.float32), hi.astype(np.float32)
    lo32 = np.where(lo32.astype(np.float64) > lo, np.nextafter(lo32, np.float32(-np.inf)), lo32)
    hi32 = np.where(hi32.astype(np.float64) < hi, np.nextafter(hi32, np.float32(np.inf)), hi32)
    return lo32, hi32


def build_bvh(centres: np.ndarray, radii: np.ndarray, leaf_size: int = LEAF_SIZE) -> BVH:
    centres = np.asarray(centres, np.float64).reshape(-1, 3)
    radii = np.asarray(radii, np.float64)
    n = len(radii)
    if n == 0:
        raise ValueError("a BVH needs at least one sphere")
    lo_all, hi_all = centres - radii[:, None], centres + radii[:, None]
    origin = 0.5 * (lo_all.min(axis=0) + hi_all.max(axis=0))
    order = np.arange(n)
    lo_nodes, hi_nodes, first, count = [], [], [], []

    def new_node(start: int, end: int) -> int:
        idx = order[start:end]
        lo_nodes.append(lo_all[idx].min(axis=0))
        hi_nodes.append(hi_all[idx].max(axis=0))
        first.append(start)
        count.append(end - start)
        return len(count) - 1

    stack = [(new_node(0, n), 0, n, 0)]
    depth = 0
    while stack:
        node, start, end, level = stack.pop()
        depth = max(depth, level)
        if end - start <= leaf_size:
            continue
        c = centres[order[start:end]]
        axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
        mid = (end - start) // 2
        part = np.argpartition(c[:, axis], mid)
        order[start:end] = order[start:end][part]
        left = new_node(start, start + mid)
        new_node(start + mid, end)
        first[node], count[node] = left, 0
        stack.append((left + 1, start + mid, end, level + 1))
        stack.append((left, start, start + mid, level + 1))
    if depth + 1 > MAX_DEPTH:
        raise ValueError(f"BVH depth {depth + 1} exceeds the shader's stack ({MAX_DEPTH})")
    lo, hi = _outward(np.array(lo_nodes) - origin, np.array(hi_nodes) - origin)
    return BVH(order, lo, hi, np.array(first, np.int64), np.array(count, np.int64), origin, depth + 1)
