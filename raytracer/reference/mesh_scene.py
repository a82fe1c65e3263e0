"""The scene's meshes in the reference's queries (docs/model.md, "Meshes"): closest hit, shadow crossings and
the hit's surface over core.mesh_world's combined triangles, float64 and vectorised over rays.

Every ray is tested against every triangle with triangle.py's watertight `tri_intersect` (rays x triangles in
chunks of at most PAIRS pairs), so the result does not depend on any BVH: it is the ground truth the GPU's
traversal (and reference/mesh.py's twin of it) must reproduce.  Hits count where t > deltaT (pbrt-v4's bound),
and rays leave a mesh from `tri_spawn_origin`, so a spawned ray never re-hits the triangle it leaves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.mesh_world import MeshWorld
from .mesh import mesh_transmittance
from .terminator import terminator_point
from .triangle import tri_hit_point, tri_intersect, tri_ray, tri_spawn_origin
from .vectors import dot, normalize

LEAF = 32  # triangles per culling box
RAYS = 2048  # rays per block of the box test: bounds the (rays x boxes) and pair temporaries
MARGIN = 1e-9  # relative growth of the culling boxes, far above float64 rounding: culling never drops a hit


def _morton(c: np.ndarray) -> np.ndarray:
    """Interleaved 10-bit codes of points c (n, 3) in their bounding box: a space-filling order."""
    lo, hi = c.min(axis=0), c.max(axis=0)
    q = ((c - lo) / np.where(hi > lo, hi - lo, 1.0) * 1023.0).astype(np.int64)
    code = np.zeros(len(c), np.int64)
    for bit in range(10):
        for axis in range(3):
            code |= ((q[:, axis] >> bit) & 1) << (3 * bit + axis)
    return code


@dataclass(frozen=True, eq=False)
class MeshTriangles:
    """The combined triangles as corner arrays (F, 3) each, the MeshWorld they came from, and boxes of LEAF
    triangles each (in Morton order of their centroids) that only cull: a ray is tested against every
    triangle of every box its segment touches, so the hits are those of a test against all triangles."""

    mesh: MeshWorld
    v0: np.ndarray
    v1: np.ndarray
    v2: np.ndarray
    box_faces: np.ndarray  # (C * LEAF,) face indices, box c holding [c LEAF, (c + 1) LEAF); -1 pads the last
    box_lo: np.ndarray  # (C, 3) grown by MARGIN
    box_hi: np.ndarray  # (C, 3)

    @classmethod
    def of(cls, mesh: MeshWorld) -> MeshTriangles:
        v = mesh.vertices[mesh.faces]
        order = np.argsort(_morton(v.mean(axis=1)), kind="stable")
        n_box = -(-len(order) // LEAF)
        faces = np.full(n_box * LEAF, -1, np.int64)
        faces[: len(order)] = order
        corners = v[np.maximum(faces, 0)].reshape(n_box, LEAF * 3, 3)
        lo, hi = corners.min(axis=1), corners.max(axis=1)
        grow = MARGIN * (np.maximum(np.abs(lo), np.abs(hi)) + (hi - lo)) + 1e-300
        return cls(mesh, v[:, 0], v[:, 1], v[:, 2], faces, lo - grow, hi + grow)


def _pairs(tris: MeshTriangles, ro: np.ndarray, rd: np.ndarray, t_max: np.ndarray):
    """Per block of rays: (rows, faces, t, s) of every hit t > deltaT of a triangle in a box the ray meets
    before t_max (the slab test, widened by MARGIN)."""
    with np.errstate(divide="ignore"):
        inv = 1.0 / rd
    for a in range(0, len(ro), RAYS):
        o, iv, tm = ro[a : a + RAYS, None], inv[a : a + RAYS, None], t_max[a : a + RAYS, None]
        with np.errstate(invalid="ignore"):
            t0, t1 = (tris.box_lo[None] - o) * iv, (tris.box_hi[None] - o) * iv
            t0, t1 = np.where(np.isnan(t0), -np.inf, t0), np.where(np.isnan(t1), np.inf, t1)  # 0 * inf: on the slab
        near = np.maximum(np.minimum(t0, t1).max(axis=2), 0.0)
        far = np.minimum(np.maximum(t0, t1).min(axis=2), tm) * (1.0 + MARGIN)
        rows, boxes = np.nonzero(near <= far)
        rows = np.repeat(rows, LEAF) + a
        faces = tris.box_faces[(boxes[:, None] * LEAF + np.arange(LEAF)).ravel()]
        rows, faces = rows[faces >= 0], faces[faces >= 0]
        t, bary = tri_intersect(ro[rows], tri_ray(rd[rows]), tris.v0[faces], tris.v1[faces], tris.v2[faces])
        hit = t > 0.0  # misses are -1
        yield rows[hit], faces[hit], t[hit], bary[hit, 3]


def _first(keys: np.ndarray, t: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Index of the smallest t per key (ties: the lower face)."""
    order = np.lexsort((faces, t, keys))
    _, first = np.unique(keys[order], return_index=True)
    return order[first]


def mesh_scene_hit(
    tris: MeshTriangles, ro: np.ndarray, rd: np.ndarray, t_max: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(t, face) per ray: the nearest hit with deltaT < t < t_max over all triangles; face -1 (t = t_max) if none.
    Ties go to the lower face index."""
    best_t = np.array(t_max, float, copy=True)
    best_f = np.full(len(ro), -1, np.int64)
    for rows, faces, t, _ in _pairs(tris, ro, rd, best_t):
        keep = t < best_t[rows]
        rows, faces, t = rows[keep], faces[keep], t[keep]
        k = _first(rows, t, faces)
        best_t[rows[k]], best_f[rows[k]] = t[k], faces[k]
    return best_t, best_f


def mesh_scene_transmittance(tris: MeshTriangles, ro: np.ndarray, rd: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """(M, 3) product over meshes of the segment ro -> ro + dist rd: 0 if an opaque mesh is hit at t < dist; for
    a transparent one tau^c exp(-sigma l) with (l, c) from its crossings (reference/mesh.py, mesh_inside_length:
    l = sum t_exit - sum t_entry (+ dist if it ends inside), c = entries + (1 if it starts inside))."""
    mw = tris.mesh
    table = mw.materials
    n, m = (mw.n_meshes if table is None else len(table.tau)), len(ro)
    group = mw.face_mesh if table is None else table.face_material  # closed volumes: per mesh, or per material
    taus = mw.tau if table is None else table.tau
    sigmas = mw.sigma if table is None else table.sigma
    trans = np.ones((m, 3))
    if m == 0:
        return trans
    acc = np.zeros((4, m * n))  # sum t_entry, sum t_exit, entries, exits in (deltaT, dist] per (ray, mesh)
    blocked = np.zeros(m * n, bool)
    next_s = np.zeros(m * n)  # s of the nearest crossing past dist (0: none)
    next_t = np.full(m * n, np.inf)
    for rows, faces, t, s in _pairs(tris, ro, rd, np.full(m, np.inf)):
        key = rows * n + group[faces]
        within = t <= dist[rows]
        blocked[key[t < dist[rows]]] = True  # read only for opaque meshes
        for j, (pick, weight) in enumerate(((s > 0.0, t), (s < 0.0, t), (s > 0.0, 1.0), (s < 0.0, 1.0))):
            sel = within & pick
            acc[j] += np.bincount(key[sel], np.broadcast_to(weight, t.shape)[sel], minlength=m * n)
        past = ~within
        k = _first(key[past], t[past], faces[past])
        kk, tk, sk = key[past][k], t[past][k], s[past][k]
        nearer = tk < next_t[kk]
        next_t[kk[nearer]], next_s[kk[nearer]] = tk[nearer], sk[nearer]
    acc, blocked, next_s = acc.reshape(4, m, n), blocked.reshape(m, n), next_s.reshape(m, n)
    for i in range(n):
        if taus[i] == 0.0:
            trans[blocked[:, i]] = 0.0
            continue
        if table is not None and table.thin[i]:  # thin-walled: tau per crossing before dist, no volume
            trans *= (taus[i] ** (acc[2, :, i] + acc[3, :, i]))[:, None]
            continue
        end_inside = np.where(next_s[:, i] < 0.0, 1.0, 0.0)  # the next crossing leaves the mesh
        start_inside = end_inside + acc[3, :, i] - acc[2, :, i]
        ell = acc[1, :, i] - acc[0, :, i] + end_inside * dist
        c = acc[2, :, i] + start_inside
        crossed = c > 0.0
        trans[crossed] *= mesh_transmittance(np.stack([ell[crossed], c[crossed]], axis=-1), taus[i], sigmas[i])
    return trans


@dataclass(frozen=True)
class MeshSurface:
    """A mesh hit's geometry: the point and its error bound, the face normal, the shading normal."""

    point: np.ndarray  # (M, 3) b0 v0 + b1 v1 + b2 v2 (tri_hit_point)
    error: np.ndarray  # (M, 3) pbrt-v4's bound on its rounding error
    face_normal: np.ndarray  # (M, 3) n = normalize((v1 - v0) x (v2 - v0)): decides inside and outside
    normal: np.ndarray  # (M, 3) the shading normal: n, or for smooth meshes the interpolated one (see below)
    bary: np.ndarray | None = None  # (M, 3) the barycentrics (b0, b1, b2) of the hit
    shadow_point: np.ndarray | None = None  # (M, 3) where shadow rays start: the terminator offset on smooth meshes


def mesh_surface(tris: MeshTriangles, ro: np.ndarray, rd: np.ndarray, face: np.ndarray) -> MeshSurface:
    """Point, error bound and normals at the hits of rays ro + t rd on combined faces `face` (one per row).

    The barycentrics come from tri_intersect on the one triangle again (elementwise: the same values as in
    mesh_scene_hit).  Smooth meshes shade with n_s = normalize(b0 n_0 + b1 n_1 + b2 n_2); where d.n_s and d.n
    differ in sign (a silhouette of the interpolation) the face normal n is kept, so the side stays n's.
    """
    mw = tris.mesh
    v0, v1, v2 = tris.v0[face], tris.v1[face], tris.v2[face]
    _, bary = tri_intersect(ro, tri_ray(rd), v0, v1, v2)
    point, error = tri_hit_point(bary[:, :3], v0, v1, v2)
    n = mw.face_normals[face]
    smooth = mw.smooth[mw.face_mesh[face]]
    normal = n
    shadow_point = point
    if smooth.any():
        corner = mw.normals[mw.faces[face]]  # (M, 3 corners, 3)
        with np.errstate(invalid="ignore", divide="ignore"):
            ns = normalize(bary[:, 0:1] * corner[:, 0] + bary[:, 1:2] * corner[:, 1] + bary[:, 2:3] * corner[:, 2])
        agree = smooth & (dot(rd, ns) * dot(rd, n) > 0.0)  # also rejects a NaN n_s
        normal = np.where(agree[:, None], ns, n)
        side = np.where(dot(rd, n) < 0.0, 1.0, -1.0)[:, None]  # the vertex normals on the side the ray came from
        lifted = terminator_point(point, bary[:, :3], v0, v1, v2, side * corner[:, 0], side * corner[:, 1],
                                  side * corner[:, 2])
        shadow_point = np.where(smooth[:, None], lifted, point)
    return MeshSurface(point, error, n, normal, bary[:, :3], shadow_point)


def mesh_spawn_origin(point: np.ndarray, error: np.ndarray, face_normal: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The origin of a ray leaving a mesh hit toward w: tri_spawn_origin past the point's error box along n."""
    return tri_spawn_origin(point, error, face_normal, w)
