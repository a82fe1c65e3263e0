"""A binned-SAH bounding volume hierarchy over a triangle mesh, built on the host in NumPy (no GL).

Input is plain arrays: vertices (n, 3) in world space, faces (m, 3) of vertex indices. The build is
level-synchronous: all nodes of one level are binned and split together, so the Python loop runs once
per level and NumPy does the per-triangle work (binned SAH after Wald, "On fast Construction of
SAH-based Bounding Volume Hierarchies", IEEE RT 2007: `bins` bins of the centroid bounds per axis,
the split of least A_L N_L + A_R N_R). Nodes with at most `leaf_size` triangles are leaves; a node
whose centroids all coincide is halved in place.

The result is laid out for two RGBA32F buffer textures (`samplerBuffer`, GL 3.1+, read with
texelFetch in shaders/lib/mesh.glsl):

- `nodes`: 2 texels per entry, (lo.xyz, ref) and (hi.xyz, count). Entry 0 is the root. count > 0: a
  leaf of triangle slots [ref, ref + count); count == 0: an interior node whose children are the
  entries ref and ref + 1 (tested at the parent, nearest first). Integers are stored as floats,
  exact below 2^24.
- `triangles`: 3 texels per slot in leaf order, (v0, face), (v1, 0), (v2, 0): the vertices and the
  index of the face in the input.

Everything is relative to `origin` (the centre of the mesh's bounds): vertices are rounded to float32
once each, so triangles that share a vertex share its float32 value (the intersector's watertightness
needs that), and the boxes are the exact float32 bounds of those values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEAF_SIZE = 4
BINS = 16
MAX_LEAF_SIZE = 15  # mesh.glsl packs a leaf's count into 4 bits of its stack entries
MESH_STACK = 40  # mesh.glsl's traversal stack: one pending child per level below the root
MAX_EXACT = 2**24  # integers stored in float32 texels are exact below this


@dataclass(frozen=True)
class MeshBVH:
    nodes: np.ndarray  # (2E, 4) float32 texels: (lo, ref), (hi, count) per entry
    triangles: np.ndarray  # (3M, 4) float32 texels: (v0, face), (v1, 0), (v2, 0) per slot
    order: np.ndarray  # (M,) input face index of each slot
    origin: np.ndarray  # (3,) float64: world = origin + texel coordinates
    leaf_size: int
    bins: int
    node_count: int  # entries E (interior nodes and leaves)
    leaf_count: int
    depth: int  # levels of entries, the root's included

    @property
    def nbytes(self) -> int:
        return int(self.nodes.nbytes + self.triangles.nbytes)

    @property
    def triangle_count(self) -> int:
        return len(self.order)


def _half_area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Half the surface area of boxes given as (3, ...) corners; an empty box (lo > hi) has 0."""
    d = np.maximum(hi - lo, 0.0)
    return d[0] * d[1] + d[1] * d[2] + d[2] * d[0]


def _interleave(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(2 * len(a), dtype=np.result_type(a, b))
    out[0::2], out[1::2] = a, b
    return out


def _validate(vertices: np.ndarray, faces: np.ndarray, leaf_size: int, bins: int) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must be (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        raise ValueError(f"faces must be (m, 3) with m >= 1, got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise ValueError(f"faces must be integers, got {f.dtype}")
    if f.min() < 0 or f.max() >= len(v):
        raise ValueError(f"a face index is outside 0..{len(v) - 1}")
    if not np.isfinite(v).all():
        raise ValueError("vertices must be finite")
    if len(f) >= MAX_EXACT:
        raise ValueError(f"{len(f)} faces: at most {MAX_EXACT - 1} fit the float texels exactly")
    if not 1 <= leaf_size <= MAX_LEAF_SIZE:
        raise ValueError(f"leaf_size must be in 1..{MAX_LEAF_SIZE}, got {leaf_size}")
    if not 2 <= bins <= 256:
        raise ValueError(f"bins must be in 2..256, got {bins}")
    return v, f.astype(np.int64)


def _scan(reduce: np.ufunc, a: np.ndarray) -> np.ndarray:
    """Inclusive scan of `reduce` along axis 1 of (3, bins, k): one whole-row operation per bin, which is
    several times faster than ufunc.accumulate along a middle axis."""
    out = a.copy()
    for i in range(1, a.shape[1]):
        reduce(out[:, i - 1], out[:, i], out=out[:, i])
    return out


def _best_splits(
    seg: np.ndarray, bin_of: np.ndarray, lo_t: np.ndarray, hi_t: np.ndarray, extent: np.ndarray, k: int, bins: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(axis, last bin of the left side, finite) of the least SAH cost split of each of k nodes.

    seg: node of each triangle; bin_of, lo_t, hi_t: (3, N) bins and bounds per axis; extent: (3, k)."""
    costs = np.full((3, bins - 1, k), np.inf)
    for axis in range(3):
        key = seg * bins + bin_of[axis]  # a node's triangles scatter into its own few bins: cache-friendly
        count = np.bincount(key, minlength=k * bins).reshape(k, bins).T
        n_left = np.cumsum(count, axis=0)[:-1]
        n_right = count.sum(axis=0) - n_left
        sides = []
        for reduce, start, values in ((np.minimum, np.inf, lo_t), (np.maximum, -np.inf, hi_t)):
            per_bin = np.full((3, k * bins), start, np.float32)
            for c in range(3):
                reduce.at(per_bin[c], key, values[c])  # 1-D ufunc.at: NumPy's fast path
            per_bin = per_bin.reshape(3, k, bins).transpose(0, 2, 1)  # (3, bins, k) for the scans
            left = _scan(reduce, per_bin)[:, :-1]
            right = _scan(reduce, per_bin[:, ::-1])[:, ::-1][:, 1:]
            sides.append((left, right))
        (left_lo, right_lo), (left_hi, right_hi) = sides
        cost = _half_area(left_lo, left_hi) * n_left + _half_area(right_lo, right_hi) * n_right
        ok = (n_left > 0) & (n_right > 0) & (extent[axis] > 0.0)
        costs[axis] = np.where(ok, cost, np.inf)
    flat = costs.reshape(3 * (bins - 1), k).T
    best = np.argmin(flat, axis=1)
    return best // (bins - 1), best % (bins - 1), np.isfinite(flat[np.arange(k), best])


def build_mesh_bvh(vertices: np.ndarray, faces: np.ndarray, leaf_size: int = LEAF_SIZE, bins: int = BINS) -> MeshBVH:
    v, f = _validate(vertices, faces, leaf_size, bins)
    m = len(f)
    used = np.zeros(len(v), bool)
    used[f.ravel()] = True
    corners = v if used.all() else v[used]
    origin = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
    tri = (v - origin).astype(np.float32)[f]  # (m, 3, 3): each vertex rounded once
    # per triangle, in the order of the current level's nodes: bounds and centroid (3, N), face index
    lo = np.ascontiguousarray(tri.min(axis=1).T)
    hi = np.ascontiguousarray(tri.max(axis=1).T)
    cen = np.float32(0.5) * (lo + hi)
    ids = np.arange(m)

    order = np.arange(m)
    entry_lo = np.empty((3, 2 * m), np.float32)
    entry_hi = np.empty((3, 2 * m), np.float32)
    ref = np.zeros(2 * m, np.int64)
    cnt = np.zeros(2 * m, np.int64)
    entry_lo[:, 0], entry_hi[:, 0] = lo.min(axis=1), hi.max(axis=1)
    entries, starts, counts = np.array([0]), np.array([0]), np.array([m])
    next_entry, level, depth = 1, 0, 1
    while True:
        leaf = counts <= leaf_size
        if leaf.any():
            ref[entries[leaf]], cnt[entries[leaf]] = starts[leaf], counts[leaf]
            keep = np.repeat(~leaf, counts)
            lo, hi, cen = (np.compress(keep, a, axis=1) for a in (lo, hi, cen))
            ids = ids[keep]
            entries, starts, counts = entries[~leaf], starts[~leaf], counts[~leaf]
        k = len(entries)
        if k == 0:
            break
        depth = level + 2
        n = len(ids)
        offs = np.concatenate([[0], np.cumsum(counts)[:-1]])
        seg = np.repeat(np.arange(k, dtype=np.int32), counts)
        local = np.arange(n) - offs[seg]  # position inside its node
        cmin = np.stack([np.minimum.reduceat(row, offs) for row in cen])
        extent = np.stack([np.maximum.reduceat(row, offs) for row in cen]) - cmin
        scale = np.where(extent > 0.0, bins / np.where(extent > 0.0, extent, 1.0), 0.0).astype(np.float32)
        scaled = cen * np.take(scale, seg, axis=1) - np.take(cmin * scale, seg, axis=1)  # (c - cmin) bins / extent
        bin_of = np.minimum(scaled.astype(np.int32), bins - 1)  # truncation maps a rounded -0.x to 0
        axis, split, ok = _best_splits(seg, bin_of, lo, hi, extent, k, bins)
        on_axis = bin_of.ravel()[axis[seg] * n + np.arange(n)]
        left = np.where(ok[seg], on_axis <= split[seg], local < counts[seg] // 2)
        # stable partition of each node's slots: its left triangles first, then its right ones
        gl = left.astype(np.int64)
        before = np.cumsum(gl) - gl
        left_rank = before - before[offs][seg]
        n_left = np.add.reduceat(gl, offs)
        new_place = offs[seg] + np.where(left, left_rank, n_left[seg] + (local - left_rank))
        inverse = np.empty_like(new_place)
        inverse[new_place] = np.arange(n)
        lo, hi, cen = (np.take(a, inverse, axis=1) for a in (lo, hi, cen))
        ids = ids[inverse]
        order[starts[seg] + local] = ids
        # children: entries next_entry + 2i and + 2i + 1, bounds of their triangles
        child = next_entry + 2 * np.arange(k)
        next_entry += 2 * k
        ref[entries], cnt[entries] = child, 0
        child_offs = _interleave(offs, offs + n_left)
        kids = _interleave(child, child + 1)
        for row in range(3):
            entry_lo[row, kids] = np.minimum.reduceat(lo[row], child_offs)
            entry_hi[row, kids] = np.maximum.reduceat(hi[row], child_offs)
        entries = kids
        starts = _interleave(starts, starts + n_left)
        counts = _interleave(n_left, counts - n_left)
        level += 1
    if depth - 1 > MESH_STACK:
        raise ValueError(f"mesh BVH depth {depth} exceeds the shader's stack ({MESH_STACK} + 1)")
    if next_entry >= MAX_EXACT:
        raise ValueError(f"{next_entry} BVH entries: at most {MAX_EXACT - 1} fit the float texels exactly")
    e = next_entry
    nodes = np.empty((e, 2, 4), np.float32)
    nodes[:, 0, :3], nodes[:, 0, 3] = entry_lo[:, :e].T, ref[:e]  # exact bounds of the float32 vertices
    nodes[:, 1, :3], nodes[:, 1, 3] = entry_hi[:, :e].T, cnt[:e]
    tris = np.zeros((m, 3, 4), np.float32)
    tris[:, :, :3] = tri[order]
    tris[:, 0, 3] = order
    return MeshBVH(
        nodes=nodes.reshape(-1, 4),
        triangles=tris.reshape(-1, 4),
        order=order,
        origin=origin,
        leaf_size=leaf_size,
        bins=bins,
        node_count=e,
        leaf_count=int(np.count_nonzero(cnt[:e])),
        depth=depth,
    )
