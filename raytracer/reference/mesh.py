"""Ray queries on a triangle-mesh BVH (raytracer/core/mesh_bvh.py), float64 twins of shaders/lib/mesh.glsl.

They read the same texel arrays the shader gets (`MeshBVH.nodes`, `MeshBVH.triangles`, float32 values
taken exactly into float64) and traverse them the same way: nearest child first with a stack, boxes
tested at their parent. Rays are in the BVH's frame (world minus `MeshBVH.origin`), one per row; the
traversal is per ray in plain Python floats, so these are for tests and references, not for speed.

- `mesh_closest_hit`: nearest t in (deltaT, t_max) (the intersector's deltaT, triangle.py).
- `mesh_any_hit`: is there a hit with t < t_max (shadow rays of opaque meshes).
- `mesh_inside_length`: for a closed mesh, the length l of [0, t_max] inside it and the number c of
  inside pieces, so a transparent mesh transmits tau^c exp(-sigma l) (`mesh_transmittance`): entries
  (rd . n < 0) and exits (rd . n > 0) in the segment give l = sum t_exit - sum t_entry + t_max if the
  segment ends inside. Whether it ends inside is read off the first crossing past t_max (an exit:
  inside); whether it starts inside follows, s0 = s1 + exits - entries, and c = entries + s0.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .physics import beer_lambert
from .triangle import tri_gamma, tri_intersect_scalar, tri_ray

if TYPE_CHECKING:
    from ..core.mesh_bvh import MeshBVH

CLOSEST, ANY, CROSSINGS = 0, 1, 2  # the traversal's modes, as MESH_CLOSEST, MESH_ANY, MESH_CROSSINGS in GLSL
TINY = 1e-30


def mesh_inverse_dir(d: np.ndarray) -> np.ndarray:
    """1/d with components below 1e-30 in magnitude replaced by +-1e-30, so slabs stay finite (no 0 * inf)."""
    d = np.asarray(d, float)
    tiny = np.where(d >= 0.0, TINY, -TINY)
    return 1.0 / np.where(np.abs(d) < TINY, tiny, d)


def mesh_box_enter(lo, hi, ro, inv_d, t_max: float) -> float:
    """Slab test: the entry t >= 0 of the box, or -1 if the ray misses it before t_max. The exit is
    widened by 1 + 2 gamma_3 (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013), so rounding of the
    slabs never culls a box the ray touches."""
    tn, tf = 0.0, math.inf
    for i in range(3):
        t0, t1 = (lo[i] - ro[i]) * inv_d[i], (hi[i] - ro[i]) * inv_d[i]
        tn, tf = max(tn, min(t0, t1)), min(tf, max(t0, t1))
    tf = min(tf * (1.0 + 2.0 * tri_gamma(3)), t_max)
    return tn if tn <= tf else -1.0


def _tables(bvh: MeshBVH) -> tuple[list, list]:
    nodes = bvh.nodes.astype(np.float64).reshape(-1, 2, 4)
    entries = [(tuple(n[0, :3]), tuple(n[1, :3]), int(n[0, 3]), int(n[1, 3])) for n in nodes]
    tris = bvh.triangles.astype(np.float64).reshape(-1, 3, 4)
    triangles = [(tuple(t[0, :3]), tuple(t[1, :3]), tuple(t[2, :3])) for t in tris]
    return entries, triangles


def mesh_traverse(mode: int, tables: tuple[list, list], ro, rd, t_max: float):
    """One ray through the BVH; returns (any hit found, (t, slot, bary) of the hit kept, acc).

    CLOSEST keeps the nearest hit with t in (deltaT, t_max); ANY stops at the first hit with t < t_max;
    CROSSINGS sums acc = (sum t_entry, sum t_exit, entries, exits) over hits in (deltaT, t_max] and
    keeps the nearest hit past t_max."""
    entries, triangles = tables
    ro = tuple(float(x) for x in ro)
    ray = tri_ray(np.asarray(rd, float))
    inv_d = tuple(mesh_inverse_dir(rd))
    limit = math.inf if mode == CROSSINGS else t_max
    best = (math.inf if mode == CROSSINGS else t_max, -1, (0.0, 0.0, 0.0, 0.0))
    acc = [0.0, 0.0, 0.0, 0.0]
    lo, hi, ref, count = entries[0]
    if mesh_box_enter(lo, hi, ro, inv_d, limit) < 0.0:
        return False, best, acc
    stack: list[tuple[int, int, float]] = []
    while True:
        if count > 0:
            for k in range(ref, ref + count):
                v0, v1, v2 = triangles[k]
                t, bary = tri_intersect_scalar(ro, ray, v0, v1, v2)
                if t < 0.0:
                    continue
                if mode == ANY:
                    if t < t_max:
                        return True, (t, k, bary), acc
                elif mode == CROSSINGS and t <= t_max:
                    i = 0 if bary[3] > 0.0 else 1  # entering: rd . n < 0
                    acc[i] += t
                    acc[2 + i] += 1.0
                elif t < best[0]:
                    best, limit = (t, k, bary), t
        else:
            lo_l, hi_l, ref_l, count_l = entries[ref]
            lo_r, hi_r, ref_r, count_r = entries[ref + 1]
            t_l = mesh_box_enter(lo_l, hi_l, ro, inv_d, limit)
            t_r = mesh_box_enter(lo_r, hi_r, ro, inv_d, limit)
            if t_l >= 0.0 or t_r >= 0.0:
                left_first = t_l >= 0.0 and (t_r < 0.0 or t_l <= t_r)
                if t_l >= 0.0 and t_r >= 0.0:  # both: the far one waits on the stack
                    stack.append((ref_r, count_r, t_r) if left_first else (ref_l, count_l, t_l))
                ref, count = (ref_l, count_l) if left_first else (ref_r, count_r)
                continue
        found = False
        while stack and not found:  # pop, skipping entries the ray now reaches after the limit
            ref, count, t_near = stack.pop()
            found = t_near <= limit
        if not found:
            return False, best, acc


def _rows(ro: np.ndarray, rd: np.ndarray, t_max) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ro, rd = np.atleast_2d(np.asarray(ro, float)), np.atleast_2d(np.asarray(rd, float))
    return ro, rd, np.broadcast_to(np.asarray(t_max, float), (len(ro),))


def mesh_closest_hit(bvh: MeshBVH, ro: np.ndarray, rd: np.ndarray, t_max=math.inf):
    """(t, slot, bary) per ray: the nearest hit with t in (deltaT, t_max); slot -1 and t = t_max on a
    miss. `mesh_face` maps slots to input faces."""
    ro, rd, t_max = _rows(ro, rd, t_max)
    tables = _tables(bvh)
    t, slot, bary = np.empty(len(ro)), np.empty(len(ro), np.int64), np.empty((len(ro), 4))
    for i in range(len(ro)):
        _, (t[i], slot[i], b), _ = mesh_traverse(CLOSEST, tables, ro[i], rd[i], float(t_max[i]))
        bary[i] = b
    return t, slot, bary


def mesh_triangle(bvh: MeshBVH, slot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The float32 vertices (as float64, in the BVH's frame) of the triangles in `slot`."""
    tri = bvh.triangles.reshape(-1, 3, 4)[np.asarray(slot)].astype(np.float64)
    return tri[..., 0, :3], tri[..., 1, :3], tri[..., 2, :3]


def mesh_face(bvh: MeshBVH, slot: np.ndarray) -> np.ndarray:
    """The input face index of the triangles in `slot` (-1 stays -1)."""
    slot = np.asarray(slot)
    return np.where(slot >= 0, bvh.order[np.maximum(slot, 0)], -1)


def mesh_any_hit(bvh: MeshBVH, ro: np.ndarray, rd: np.ndarray, t_max) -> np.ndarray:
    """Per ray: does the mesh block ro + t rd for some t in (deltaT, t_max)?"""
    ro, rd, t_max = _rows(ro, rd, t_max)
    tables = _tables(bvh)
    return np.array([mesh_traverse(ANY, tables, ro[i], rd[i], float(t_max[i]))[0] for i in range(len(ro))], bool)


def mesh_inside_length(bvh: MeshBVH, ro: np.ndarray, rd: np.ndarray, t_max) -> tuple[np.ndarray, np.ndarray]:
    """(l, c) per ray for a closed mesh and unit rd: the length of [0, t_max] inside the mesh and the
    number of inside pieces (module docstring)."""
    ro, rd, t_max = _rows(ro, rd, t_max)
    tables = _tables(bvh)
    ell, c = np.empty(len(ro)), np.empty(len(ro))
    for i in range(len(ro)):
        _, (_, slot, bary), (sum_in, sum_out, n_in, n_out) = mesh_traverse(
            CROSSINGS, tables, ro[i], rd[i], float(t_max[i])
        )
        end_inside = 1.0 if slot >= 0 and bary[3] < 0.0 else 0.0  # the next crossing leaves the mesh
        start_inside = end_inside + n_out - n_in
        ell[i] = sum_out - sum_in + end_inside * t_max[i]
        c[i] = n_in + start_inside
    return ell, c


def mesh_transmittance(inside: np.ndarray, tau, sigma: np.ndarray) -> np.ndarray:
    """tau^c exp(-sigma l) of a shadow segment with (l, c) = inside (eq. (12) once per inside piece)."""
    inside = np.asarray(inside, float)
    ell, c = inside[..., 0], inside[..., 1]
    tau_c = np.where(c == 0.0, 1.0, np.power(np.asarray(tau, float), c))  # pow(0, 0) is undefined in GLSL
    return tau_c[..., None] * beer_lambert(np.asarray(sigma, float), ell[..., None])
