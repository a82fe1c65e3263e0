"""Triangle meshes' geometry core (issue #24): the watertight intersector, the binned-SAH BVH and its
queries, in float64 (no GL) and on the GPU (marked gl), against truth computed here independently:
exact rational arithmetic, Moller-Trumbore, brute force, slab and Cyrus-Beck clipping."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from raytracer.core.mesh_bvh import MESH_STACK, MeshBVH, build_mesh_bvh
from raytracer.reference.mesh import (
    mesh_any_hit,
    mesh_closest_hit,
    mesh_face,
    mesh_inside_length,
    mesh_transmittance,
    mesh_triangle,
)
from raytracer.reference.triangle import (
    tri_hit_point,
    tri_intersect,
    tri_intersect_scalar,
    tri_normal,
    tri_ray,
    tri_spawn_origin,
)

U32 = 2.0**-24  # float32 unit roundoff


# ---------------------------------------------------------------- meshes, built here


def icosphere(level: int, radius: float = 1.0, centre=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Closed, outward-wound: an icosahedron, each triangle split in four `level` times, vertices on the sphere."""
    g = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g)]
    verts += [(0, -1, -g), (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2)]
    faces += [(10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5)]
    faces += [(2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in verts]
    cache: dict[tuple[int, int], int] = {}  # edge -> its midpoint's index: shared by both faces

    def mid(i: int, j: int) -> int:
        key = (min(i, j), max(i, j))
        if key not in cache:
            m = v[i] + v[j]
            v.append(m / np.linalg.norm(m))
            cache[key] = len(v) - 1
        return cache[key]

    for _ in range(level):
        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(v) * radius + np.asarray(centre, float), np.array(faces)


def cube(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """A box of 12 outward-wound triangles."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[(hi if (k >> i) & 1 else lo)[i] for i in range(3)] for k in range(8)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, np.array([f for a, b, c, d in quads for f in ((a, b, c), (a, c, d))])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Outward faces of the hull of points in general position, by brute force over all triples."""
    n, faces = len(points), []
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(j + 1, n):
                normal = np.cross(points[j] - points[i], points[k] - points[i])
                side = (points - points[i]) @ normal
                side[[i, j, k]] = 0.0
                if np.all(side <= 0.0):
                    faces.append((i, j, k))
                elif np.all(side >= 0.0):
                    faces.append((i, k, j))
    return np.array(faces)


def random_hull(n: int, seed: int, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    p = np.random.default_rng(seed).normal(size=(n, 3))
    p = radius * p / np.linalg.norm(p, axis=1, keepdims=True)
    return p, convex_hull(p)


def soup(m: int, seed: int, spread: float = 10.0, offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """m random triangles (not closed), sizes comparable to their spacing."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-spread, spread, (m, 1, 3)) + offset
    v = (c + rng.normal(scale=2.0 * spread / m ** (1 / 3), size=(m, 3, 3))).reshape(-1, 3)
    return v, np.arange(3 * m).reshape(m, 3)


def edges(faces: np.ndarray) -> np.ndarray:
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def local(bvh: MeshBVH, v: np.ndarray) -> np.ndarray:
    """The float32 vertices the BVH holds, in its frame, as float64."""
    return (np.asarray(v, float) - bvh.origin).astype(np.float32).astype(np.float64)


def unit(d: np.ndarray) -> np.ndarray:
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


# ---------------------------------------------------------------- independent truth


def moller_trumbore(ro, rd, v0, v1, v2):
    """(t, b1, b2, margin) by Moller-Trumbore in float64; margin = min barycentric (< 0: outside)."""
    e1, e2 = v1 - v0, v2 - v0
    p = np.cross(rd, e2)
    det = np.sum(e1 * p, axis=-1)
    s = ro - v0
    b1 = np.sum(s * p, axis=-1) / det
    q = np.cross(s, e1)
    b2 = np.sum(rd * q, axis=-1) / det
    t = np.sum(e2 * q, axis=-1) / det
    return t, b1, b2, np.minimum(np.minimum(b1, b2), 1.0 - b1 - b2)


def exact_hit(ro, rd, v0, v1, v2) -> tuple[Fraction, Fraction, Fraction]:
    """(t, b1, b2) solving ro + t rd = v0 + b1 (v1 - v0) + b2 (v2 - v0) exactly (Cramer's rule)."""
    f = [[Fraction(float(x)) for x in p] for p in (ro, rd, v0, v1, v2)]
    o, d, a, b, c = f
    e1 = [b[i] - a[i] for i in range(3)]
    e2 = [c[i] - a[i] for i in range(3)]
    s = [o[i] - a[i] for i in range(3)]
    cols = [e1, e2, [-x for x in d]]

    def det3(m):
        return (
            m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2])
            - m[1][0] * (m[0][1] * m[2][2] - m[2][1] * m[0][2])
            + m[2][0] * (m[0][1] * m[1][2] - m[1][1] * m[0][2])
        )

    det = det3(cols)
    b1 = det3([s, e2, cols[2]]) / det
    b2 = det3([e1, s, cols[2]]) / det
    t = det3([e1, e2, s]) / det
    return t, b1, b2


def slab_chord(ro, rd, t_max, lo, hi) -> np.ndarray:
    """Length of [0, t_max] inside the box [lo, hi] (Kay-Kajiya slabs, float64)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (lo - ro) / rd, (hi - ro) / rd
    tn = np.maximum(np.max(np.minimum(t0, t1), axis=-1), 0.0)
    tf = np.minimum(np.min(np.maximum(t0, t1), axis=-1), t_max)
    return np.maximum(tf - tn, 0.0)


def cyrus_beck(ro, rd, t_max, v, f) -> np.ndarray:
    """Length of [0, t_max] inside a convex mesh, clipping against each face's plane (float64)."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    num = np.einsum("fk,fk->f", n, v[f[:, 0]])[None] - ro @ n.T  # n . (p0 - ro)
    den = rd @ n.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    enter = np.max(np.where(den < 0.0, t, -np.inf), axis=1)
    leave = np.min(np.where(den > 0.0, t, np.inf), axis=1)
    return np.maximum(np.minimum(leave, t_max) - np.maximum(enter, 0.0), 0.0)


BRUTE_CHUNK = 256  # rays per (rays x triangles) block: the same values, ~1.6x quicker than one block


def brute_closest(bvh: MeshBVH, ro: np.ndarray, rd: np.ndarray, t_max=np.inf):
    """(t, slot) of the nearest hit over all triangles, by the vectorised intersector."""
    if len(ro) > BRUTE_CHUNK:
        t_max = np.broadcast_to(np.asarray(t_max), (len(ro),))
        parts = [
            brute_closest(bvh, ro[i : i + BRUTE_CHUNK], rd[i : i + BRUTE_CHUNK], t_max[i : i + BRUTE_CHUNK])
            for i in range(0, len(ro), BRUTE_CHUNK)
        ]
        return np.concatenate([t for t, _ in parts]), np.concatenate([s for _, s in parts])
    v0, v1, v2 = mesh_triangle(bvh, np.arange(bvh.triangle_count))
    t, _ = tri_intersect(ro[:, None], tri_ray(rd)[:, None], v0[None], v1[None], v2[None])
    t = np.where((t > 0.0) & (t < np.asarray(t_max)[..., None]), t, np.inf)
    slot = np.argmin(t, axis=1)
    best = t[np.arange(len(ro)), slot]
    return best, np.where(np.isfinite(best), slot, -1)


# ---------------------------------------------------------------- the intersector


def test_tri_intersect_matches_exact_rational_arithmetic():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(200):
        v = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-3, 4)
        ro = v.mean(axis=0) + rng.normal(size=3) * 10.0 ** rng.uniform(-2, 5)
        rd = unit(v[0] + rng.uniform(-0.5, 1.5, 2) @ (v[1:] - v[0]) - ro)
        t_ex, b1, b2 = exact_hit(ro, rd, *v)
        margin = min(b1, b2, 1 - b1 - b2)
        if abs(margin) < 1e-6:  # too close to an edge for a float64 decision to be asserted
            continue
        t, bary = tri_intersect(ro, tri_ray(rd), *v)
        if margin > 0 and t_ex > 0:
            assert t == pytest.approx(float(t_ex), rel=1e-10)
            assert bary[1] == pytest.approx(float(b1), abs=1e-10) and bary[2] == pytest.approx(float(b2), abs=1e-10)
            assert bary[3] == -np.sign(np.dot(rd, tri_normal(*v)))
        else:
            assert t == -1.0
        checked += 1
    assert checked > 150


def test_tri_intersect_agrees_with_moller_trumbore_on_random_rays():
    rng = np.random.default_rng(5)
    n = 20_000
    v = rng.normal(size=(n, 3, 3))
    ro = rng.normal(size=(n, 3)) * 3.0
    target = (
        v[:, 0]
        + rng.uniform(-0.3, 1.0, (n, 1)) * (v[:, 1] - v[:, 0])
        + rng.uniform(-0.3, 1.0, (n, 1)) * (v[:, 2] - v[:, 0])
    )
    rd = unit(target - ro)
    t, bary = tri_intersect(ro, tri_ray(rd), v[:, 0], v[:, 1], v[:, 2])
    t_mt, b1, b2, margin = moller_trumbore(ro, rd, v[:, 0], v[:, 1], v[:, 2])
    clear = np.abs(margin) > 1e-9
    hit_mt = (margin > 0) & (t_mt > 0)
    assert np.array_equal((t > 0)[clear], hit_mt[clear])
    both = clear & hit_mt
    assert both.sum() > 5000
    np.testing.assert_allclose(t[both], t_mt[both], rtol=1e-9)
    np.testing.assert_allclose(bary[both, 1], b1[both], atol=1e-9)
    np.testing.assert_allclose(bary[both, 2], b2[both], atol=1e-9)
    assert np.all(bary[both, 0] + bary[both, 1] + bary[both, 2] == pytest.approx(1.0, abs=1e-12))
    n_face = tri_normal(v[both, 0], v[both, 1], v[both, 2])
    assert np.array_equal(bary[both, 3], -np.sign(np.sum(rd[both] * n_face, axis=1)))


def test_scalar_and_vectorised_intersectors_are_bitwise_equal():
    rng = np.random.default_rng(8)
    v = rng.normal(size=(3000, 3, 3))
    ro = rng.normal(size=(3000, 3))
    rd = unit(v.mean(axis=1) + 0.5 * rng.normal(size=(3000, 3)) - ro)
    ray = tri_ray(rd)
    t, bary = tri_intersect(ro, ray, v[:, 0], v[:, 1], v[:, 2])
    assert (t > 0).sum() > 500
    for i in range(3000):
        ts, bs = tri_intersect_scalar(tuple(ro[i]), ray[i], *(tuple(p) for p in v[i]))
        assert ts == t[i] and bs == tuple(bary[i]) or (ts == -1.0 and t[i] == -1.0)


def test_tri_ray_shears_the_direction_onto_plus_z():
    rd = unit(np.random.default_rng(1).normal(size=(1000, 3)))
    sheared = np.einsum("nij,nj->ni", tri_ray(rd), rd)
    np.testing.assert_allclose(sheared[:, :2], 0.0, atol=1e-15)
    np.testing.assert_allclose(sheared[:, 2], 1.0, rtol=1e-15)
    assert np.all(np.linalg.det(tri_ray(rd)) > 0.0)  # the paper's swap keeps the winding


def _axis_rays(coords, axis, sign):
    """Rays along +-axis from far away through the grid points `coords` of the other two axes."""
    others = [i for i in range(3) if i != axis]
    ro, rd = [], []
    for a in coords:
        for b in coords:
            o = np.zeros(3)
            o[others[0]], o[others[1]], o[axis] = a, b, -5.0 * sign
            d = np.zeros(3)
            d[axis] = sign
            ro.append(o)
            rd.append(d)
    return np.array(ro), np.array(rd)


def _hits(ro, rd, v, f):
    t, bary = tri_intersect(ro[:, None], tri_ray(rd)[:, None], v[f[:, 0]][None], v[f[:, 1]][None], v[f[:, 2]][None])
    return t > 0.0, bary[..., 3]


def test_exact_edge_and_vertex_hits_of_the_cube_are_owned_once():
    """Axis rays through the cube's diagonals, edges and corners make edge functions exactly 0: inside the
    square each ray enters and leaves exactly once; on its boundary it crosses 0 or 2 times, never 1 or 3."""
    v, f = cube()
    coords = [-1.0, -0.5, 0.0, 0.25, 0.5, 1.0]
    for axis in range(3):
        for sign in (1.0, -1.0):
            ro, rd = _axis_rays(coords, axis, sign)
            hit, s = _hits(ro, rd, v, f)
            entries, exits = (hit & (s > 0)).sum(axis=1), (hit & (s < 0)).sum(axis=1)
            others = [i for i in range(3) if i != axis]
            strictly_inside = np.all(np.abs(ro[:, others]) < 1.0, axis=1)
            assert np.all(entries[strictly_inside] == 1) and np.all(exits[strictly_inside] == 1)
            assert np.all(entries == exits) and np.all(entries <= 1)
            assert (~strictly_inside).sum() > 0


def test_a_fan_around_a_vertex_owns_the_vertex_and_each_spoke_once():
    """Six triangles around a vertex in the plane z = 0, hit along z exactly at the vertex and the spokes."""
    ring = [(2.0, 0.0), (1.0, 2.0), (-1.0, 2.0), (-2.0, 0.0), (-1.0, -2.0), (1.0, -2.0)]
    v = np.array([(0.0, 0.0, 0.0)] + [(x, y, 0.0) for x, y in ring])
    f = np.array([(0, 1 + i, 1 + (i + 1) % 6) for i in range(6)])
    targets = [(0.0, 0.0)] + [(x * s, y * s) for x, y in ring for s in (0.25, 0.5)]
    for sign in (1.0, -1.0):
        ro = np.array([(x, y, -3.0 * sign) for x, y in targets])
        rd = np.tile([0.0, 0.0, sign], (len(targets), 1))
        hit, _ = _hits(ro, rd, v, f)
        assert np.all(hit.sum(axis=1) == 1), hit.sum(axis=1)


# ---------------------------------------------------------------- the BVH


@pytest.mark.parametrize(
    "m,leaf_size,seed", [(1, 4, 0), (5, 4, 1), (1000, 4, 2), (20_000, 4, 3), (3000, 1, 4), (3000, 8, 5)]
)
def test_every_triangle_is_in_exactly_one_leaf_whose_box_contains_it(m, leaf_size, seed):
    v, f = soup(m, seed, offset=1e4 * (seed % 2))
    b = build_mesh_bvh(v, f, leaf_size=leaf_size)
    nodes = b.nodes.reshape(-1, 2, 4)
    lo, hi, ref, count = nodes[:, 0, :3], nodes[:, 1, :3], nodes[:, 0, 3].astype(int), nodes[:, 1, 3].astype(int)
    assert len(nodes) == b.node_count and b.triangle_count == m
    leaves = np.nonzero(count > 0)[0]
    assert len(leaves) == b.leaf_count and count.max() <= leaf_size
    slots = np.concatenate([np.arange(ref[k], ref[k] + count[k]) for k in leaves])
    assert np.array_equal(np.sort(slots), np.arange(m)) and np.array_equal(np.sort(b.order), np.arange(m))
    tri = b.triangles.reshape(-1, 3, 4)
    assert np.array_equal(tri[:, 0, 3].astype(int), b.order)
    np.testing.assert_array_equal(tri[:, :, :3], local(b, v[f[b.order]]).astype(np.float32))
    for k in leaves:
        t = tri[ref[k] : ref[k] + count[k], :, :3]
        assert np.all(lo[k] <= t.min(axis=(0, 1))) and np.all(hi[k] >= t.max(axis=(0, 1)))
    depth = np.zeros(len(nodes), int)
    for k in range(len(nodes)):  # children come after their parent
        if count[k] == 0:
            for child in (ref[k], ref[k] + 1):
                assert child > k and np.all(lo[child] >= lo[k]) and np.all(hi[child] <= hi[k])
                depth[child] = depth[k] + 1
    assert b.depth == depth.max() + 1 <= MESH_STACK + 1
    assert b.nbytes == 16 * (2 * b.node_count + 3 * m)


def test_sah_beats_halving_on_a_clustered_mesh():
    """The SAH split puts two far clusters in different children at once; the root's children are tight."""
    a, fa = soup(500, 1, spread=1.0)
    b, fb = soup(50, 2, spread=1.0, offset=100.0)
    bvh = build_mesh_bvh(np.concatenate([a, b]), np.concatenate([fa, fb + len(a)]))
    nodes = bvh.nodes.reshape(-1, 2, 4)
    kids = nodes[[1, 2]]
    extents = (kids[:, 1, :3] - kids[:, 0, :3]).max(axis=1)
    assert np.all(extents < 20.0), extents


def test_build_rejects_bad_input():
    v, f = cube()
    for bad_v, bad_f in [(v[:, :2], f), (v, f[:, :2]), (v, f + 8), (v, f - 1), (v, f[:0]), (v, f.astype(float))]:
        with pytest.raises(ValueError):
            build_mesh_bvh(bad_v, bad_f)
    with pytest.raises(ValueError):
        build_mesh_bvh(np.where(v > 0, np.nan, v), f)
    for leaf_size in (0, 16):
        with pytest.raises(ValueError):
            build_mesh_bvh(v, f, leaf_size=leaf_size)


def _random_rays(bvh: MeshBVH, n: int, seed: int, spread: float):
    rng = np.random.default_rng(seed)
    ro = rng.uniform(-1.5 * spread, 1.5 * spread, (n, 3))
    target = rng.uniform(-spread, spread, (n, 3))
    return ro, unit(target - ro)


@pytest.mark.parametrize("m,seed", [(200, 1), (3000, 2)])
def test_bvh_closest_and_any_hit_equal_brute_force(m, seed):
    v, f = soup(m, seed, offset=50.0 * seed)
    bvh = build_mesh_bvh(v, f)
    ro, rd = _random_rays(bvh, 400, seed, 10.0)
    t_max = np.random.default_rng(seed).uniform(0.5, 12.0, len(ro))  # many rays end before a hit
    t, slot, bary = mesh_closest_hit(bvh, ro, rd, t_max)
    t_bf, slot_bf = brute_closest(bvh, ro, rd, t_max)
    hit = slot >= 0
    assert 50 < hit.sum() < len(ro) - 50
    assert np.array_equal(hit, slot_bf >= 0)
    assert np.array_equal(t[hit], t_bf[hit])  # the same float64 intersector: the same nearest t, bit for bit
    v0, v1, v2 = mesh_triangle(bvh, slot[hit])
    t_own, bary_own = tri_intersect(ro[hit], tri_ray(rd[hit]), v0, v1, v2)
    assert np.array_equal(t_own, t[hit]) and np.array_equal(bary_own, bary[hit])
    assert np.array_equal(t[~hit], t_max[~hit])
    assert np.array_equal(mesh_face(bvh, slot[hit]), bvh.order[slot[hit]])
    assert np.array_equal(mesh_any_hit(bvh, ro, rd, t_max), hit)


# ---------------------------------------------------------------- closed meshes: watertight, inside length


def closed_meshes():
    return {
        "icosphere": icosphere(2, radius=2.0, centre=(0.3, -0.2, 0.1)),
        "cube": cube((-1.0, -2.0, -0.5), (1.5, 1.0, 2.0)),
        "hull": random_hull(40, seed=11, radius=1.5),
    }


def _edge_and_vertex_targets(v, f, seed):
    rng = np.random.default_rng(seed)
    e = edges(f)
    lam = np.concatenate([np.full(len(e), 0.5), rng.uniform(0.0, 1.0, len(e))])[:, None]
    e2 = np.concatenate([e, e])
    return np.concatenate([v, v[e2[:, 0]] + lam * (v[e2[:, 1]] - v[e2[:, 0]])])


@pytest.mark.parametrize("name", ["icosphere", "cube", "hull"])
def test_rays_through_every_vertex_and_edge_of_a_closed_mesh_hit_once(name):
    v, f = closed_meshes()[name]
    bvh = build_mesh_bvh(v, f)
    vl = local(bvh, v)
    centre = vl.mean(axis=0)  # inside: the meshes are convex
    targets = _edge_and_vertex_targets(vl, f, seed=1)
    rd = unit(targets - centre)
    ro = np.tile(centre, (len(rd), 1))
    dist = np.linalg.norm(targets - centre, axis=1)
    t, slot, _ = mesh_closest_hit(bvh, ro, rd)
    assert np.all(slot >= 0), f"{np.sum(slot < 0)} of {len(rd)} rays through edges and vertices escaped"
    np.testing.assert_allclose(t, dist, rtol=1e-12)
    ell, c = mesh_inside_length(bvh, ro, rd, 10.0 * dist)  # one exit, counted once: one piece from 0 to it
    assert np.all(c == 1.0), np.unique(c, return_counts=True)
    np.testing.assert_allclose(ell, dist, rtol=1e-12)
    # from outside, aimed at the same points from the side where they are on the front
    normal = unit(targets - centre)
    ro_out = targets + 3.0 * normal
    t_out, slot_out, _ = mesh_closest_hit(bvh, ro_out, -normal)
    assert np.all(slot_out >= 0)
    ell_out, c_out = mesh_inside_length(bvh, ro_out, -normal, 4.0)  # enters at the target, stays inside
    assert np.all(c_out == 1.0)
    chord = cyrus_beck(ro_out, -normal, 4.0, vl, f)
    np.testing.assert_allclose(ell_out, chord, rtol=1e-9, atol=1e-12)


def test_inside_length_of_a_box_matches_the_slabs():
    lo, hi = np.array([-1.0, -2.0, -0.5]), np.array([1.5, 1.0, 2.0])
    bvh = build_mesh_bvh(*cube(lo, hi))
    rng = np.random.default_rng(4)
    n = 600
    ro = rng.uniform(-2.5, 2.5, (n, 3)) - bvh.origin  # starts both inside and outside
    rd = unit(rng.normal(size=(n, 3)))
    t_max = rng.uniform(0.0, 8.0, n)  # ends both inside and outside
    ell, c = mesh_inside_length(bvh, ro, rd, t_max)
    expected = slab_chord(ro, rd, t_max, lo - bvh.origin, hi - bvh.origin)
    np.testing.assert_allclose(ell, expected, rtol=1e-9, atol=1e-12)
    assert np.array_equal(c, (expected > 0).astype(float))
    inside_start = np.all((ro > lo - bvh.origin) & (ro < hi - bvh.origin), axis=1)
    assert 50 < inside_start.sum() < n - 50 and 50 < (expected == 0).sum()


@pytest.mark.parametrize("name", ["icosphere", "hull"])
def test_inside_length_of_convex_meshes_matches_cyrus_beck(name):
    v, f = closed_meshes()[name]
    bvh = build_mesh_bvh(v, f)
    vl = local(bvh, v)
    rng = np.random.default_rng(6)
    ro = rng.uniform(-3.0, 3.0, (500, 3))
    rd = unit(rng.uniform(-1.0, 1.0, (500, 3)) - ro)  # mostly through the mesh
    t_max = rng.uniform(0.0, 6.0, 500)
    ell, c = mesh_inside_length(bvh, ro, rd, t_max)
    expected = cyrus_beck(ro, rd, t_max, vl, f)
    np.testing.assert_allclose(ell, expected, rtol=1e-9, atol=1e-12)
    assert np.array_equal(c, (expected > 0).astype(float)) and 100 < (expected > 0).sum()


def test_inside_length_counts_the_pieces_of_two_boxes_and_the_transmittance_follows():
    va, fa = cube((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    vb, fb = cube((3.0, 0.0, 0.0), (5.0, 1.0, 1.0))
    bvh = build_mesh_bvh(np.concatenate([va, vb]), np.concatenate([fa, fb + 8]))
    o = bvh.origin
    ro = np.array([[-1.0, 0.5, 0.5], [0.5, 0.5, 0.5], [-1.0, 0.5, 0.5], [4.0, 0.3, 0.6], [2.0, 0.5, 0.5]]) - o
    rd = np.array([[1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0]])
    t_max = np.array([10.0, 10.0, 4.5, 10.0, 10.0])  # the third ends inside the second box
    ell, c = mesh_inside_length(bvh, ro, rd, t_max)
    np.testing.assert_allclose(ell, [3.0, 2.5, 1.5, 2.0, 0.0], rtol=1e-12)
    assert np.array_equal(c, [2.0, 2.0, 2.0, 2.0, 0.0])
    sigma = np.array([0.5, 1.0, 2.0])
    tr = mesh_transmittance(np.stack([ell, c], axis=1), 0.8, sigma)
    np.testing.assert_allclose(tr[0], 0.8**2 * np.exp(-3.0 * sigma), rtol=1e-12)
    np.testing.assert_allclose(tr[4], 1.0)
    assert np.all(mesh_transmittance(np.array([0.0, 0.0]), 0.0, sigma) == 1.0)  # no piece: tau^0 = 1, even tau = 0


# ---------------------------------------------------------------- self-intersection


def _spawn_case(scale: float, seed: int, n: int = 300):
    """An icosphere of radius `scale` away from the origin, rays from outside onto it, a light per ray on
    the outer side of the face it hits (a convex mesh cannot block it) and one inside the mesh."""
    rng = np.random.default_rng(seed)
    v, f = icosphere(2, radius=scale, centre=rng.uniform(-3.0, 3.0, 3) * scale)
    bvh = build_mesh_bvh(v, f)
    vl = local(bvh, v)
    centre = vl.mean(axis=0)
    ro = centre + unit(rng.normal(size=(n, 3))) * 4.0 * scale
    rd = unit(centre + rng.uniform(-0.9, 0.9, (n, 3)) * scale - ro)
    return bvh, vl, f, ro, rd, rng


@pytest.mark.parametrize("scale", [1e-3, 1e-1, 1.0, 1e2, 1e4])
def test_spawned_shadow_rays_do_not_hit_their_own_surface(scale):
    bvh, vl, f, ro, rd, rng = _spawn_case(scale, seed=int(math.log10(scale)) + 10)
    t, slot, bary = mesh_closest_hit(bvh, ro, rd)
    hit = slot >= 0
    assert hit.sum() > 200
    v0, v1, v2 = mesh_triangle(bvh, slot[hit])
    n = tri_normal(v0, v1, v2)
    p, p_err = tri_hit_point(bary[hit], v0, v1, v2)
    np.testing.assert_allclose(p, ro[hit] + t[hit, None] * rd[hit], atol=1e-12 * scale)
    # lights just above the face (grazing and steep) and far away: never occluded by the convex mesh
    tangent = unit(np.cross(n, rng.normal(size=n.shape)))
    for height, reach in ((1e-3, 1.0), (1.0, 1.0), (0.05, 30.0)):
        light = p + scale * reach * (tangent + height * n)
        po = tri_spawn_origin(p, p_err, n, light - p)
        w = light - po
        dist = np.linalg.norm(w, axis=1)
        assert not mesh_any_hit(bvh, po, w / dist[:, None], dist).any()
    # inward: the spawned ray leaves through the far side, where Cyrus-Beck says
    w = unit(-n + 0.5 * tangent)
    po = tri_spawn_origin(p, p_err, n, w)
    t_in, slot_in, _ = mesh_closest_hit(bvh, po, w)
    assert np.all(slot_in >= 0) and np.all(slot_in != slot[hit])
    np.testing.assert_allclose(t_in, cyrus_beck(po, w, np.inf, vl, f), rtol=1e-9)


# ---------------------------------------------------------------- on the GPU (shaders/mesh_kernels.frag)

KERNEL_CLOSEST, KERNEL_ANY, KERNEL_INSIDE, KERNEL_SPAWN_SHADOW = 0, 1, 2, 3
ROW = 256  # fragments per row of the input textures


def f32(a) -> np.ndarray:
    """Rounded to float32 and back: the values both sides get."""
    return np.asarray(a, np.float32).astype(np.float64)


def run_mesh_kernel(kernel: int, bvh: MeshBVH, in0: np.ndarray, in1: np.ndarray, in2: np.ndarray | None = None):
    """(N, 4) float32 from one fragment per row of the (N, 4) inputs, with the BVH in buffer textures."""
    from OpenGL import GL

    from raytracer.gpu.objects import BufferTexture, FullscreenQuad, RenderTarget
    from raytracer.gpu.program import Uniforms, link_program
    from raytracer.gpu.shader_source import assemble

    n = len(in0)
    width, height = min(n, ROW), -(-n // ROW)
    blocks = []
    for data in (in0, in1, in2):
        block = np.zeros((width * height, 4), np.float32)
        if data is not None:
            block[:n] = np.asarray(data, np.float32)
        blocks.append(block)
    program = link_program(assemble("fullscreen.vert"), assemble("mesh_kernels.frag", {"KERNEL": kernel}))
    names = ["uIn0", "uIn1", "uIn2", "uMeshNodes", "uMeshTris"]
    uniforms = Uniforms(program, names, "mesh_kernels.frag", required=[])
    quad, target = FullscreenQuad(), RenderTarget(width, height)
    nodes, tris = BufferTexture(bvh.nodes), BufferTexture(bvh.triangles)
    textures = list(GL.glGenTextures(3))
    try:
        for tex, block in zip(textures, blocks, strict=True):
            GL.glBindTexture(GL.GL_TEXTURE_2D, tex)
            GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA32F, width, height, 0, GL.GL_RGBA, GL.GL_FLOAT, block)
            GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_NEAREST)
            GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, target.fbo)
        GL.glViewport(0, 0, width, height)
        GL.glUseProgram(program)
        for unit_, tex in enumerate(textures):
            GL.glActiveTexture(GL.GL_TEXTURE0 + unit_)
            GL.glBindTexture(GL.GL_TEXTURE_2D, tex)
        GL.glActiveTexture(GL.GL_TEXTURE0)
        nodes.bind(3)
        tris.bind(4)
        for unit_, name in enumerate(names):
            if uniforms[name] >= 0:
                GL.glUniform1i(uniforms[name], unit_)
        quad.draw()
        GL.glUseProgram(0)
        out = target.read(channels=4)[::-1].reshape(-1, 4)  # undo read()'s flip: texel order
    finally:
        for unit_ in range(5):
            GL.glActiveTexture(GL.GL_TEXTURE0 + unit_)
            GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
            GL.glBindTexture(GL.GL_TEXTURE_BUFFER, 0)
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glDeleteTextures(3, textures)
        nodes.delete()
        tris.delete()
        target.delete()
        quad.delete()
        GL.glDeleteProgram(program)
    return out[:n]


def gpu_rays(ro: np.ndarray, rd: np.ndarray, t_max) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Float32 rays (ro, unit rd, t_max) as both sides see them, and the kernel's two inputs."""
    ro, rd = f32(ro), f32(unit(f32(rd)))
    t_max = f32(np.broadcast_to(np.asarray(t_max, float), (len(ro),)))
    return ro, rd, t_max, (np.column_stack([ro, t_max]), np.column_stack([rd, np.zeros(len(ro))]))


def gamma32(n: int) -> float:
    return n * U32 / (1.0 - n * U32)


def float32_t_bound(bvh: MeshBVH, ro: np.ndarray, rd: np.ndarray, slot: np.ndarray) -> np.ndarray:
    """pbrt-v4's bound (PBR 4th ed. sec. 6.8.7) on the float32 rounding error of the watertight t of each
    ray's triangle, evaluated in float64 with float32's gamma: the tolerance of GPU-against-float64 t."""
    m = tri_ray(rd)
    sheared = [np.einsum("nij,nj->ni", m, v - ro) for v in mesh_triangle(bvh, slot)]
    x, y, z = (np.abs(np.stack([p[:, i] for p in sheared])).max(axis=0) for i in range(3))
    a, b, c = sheared
    e = np.stack([c[:, 0] * b[:, 1] - c[:, 1] * b[:, 0], a[:, 0] * c[:, 1] - a[:, 1] * c[:, 0]])
    e = np.concatenate([e, [b[:, 0] * a[:, 1] - b[:, 1] * a[:, 0]]])
    max_e, det = np.abs(e).max(axis=0), e.sum(axis=0)
    dz, dx, dy = gamma32(3) * z, gamma32(5) * (x + z), gamma32(5) * (y + z)
    de = 2.0 * (gamma32(2) * x * y + dy * x + dx * y)
    return 3.0 * (gamma32(3) * max_e * z + de * z + dz * max_e) / np.abs(det)


def crossing_bound(bvh: MeshBVH, ro: np.ndarray, rd: np.ndarray, t_max: np.ndarray) -> np.ndarray:
    """The tolerance of a GPU l: the float32 t bounds of the float64 crossings in (0, t_max], plus
    gamma_k (sum |t| + t_max) for the k float32 additions that sum them and t_max (Higham, eq. 3.5)."""
    m = bvh.triangle_count
    v0, v1, v2 = mesh_triangle(bvh, np.arange(m))
    t, _ = tri_intersect(ro[:, None], tri_ray(rd)[:, None], v0[None], v1[None], v2[None])
    crossed = (t > 0.0) & (t <= t_max[:, None])
    rows, slots = np.nonzero(crossed)
    total = np.zeros(len(ro))
    np.add.at(total, rows, float32_t_bound(bvh, ro[rows], rd[rows], slots))
    k = crossed.sum(axis=1) + 2
    sums = np.where(crossed, t, 0.0).sum(axis=1) + t_max
    return total + (k * U32 / (1.0 - k * U32)) * sums


@pytest.mark.gl
def test_gpu_closest_and_any_hit_match_float64_brute_force(gl):
    v, f = soup(2000, 7, offset=300.0)
    bvh = build_mesh_bvh(v, f)
    ro, rd, t_max, ins = gpu_rays(*_random_rays(bvh, 4096, 7, 10.0), 1e30)
    out = run_mesh_kernel(KERNEL_CLOSEST, bvh, *ins)
    t_bf, slot_bf = brute_closest(bvh, ro, rd)
    hit = slot_bf >= 0
    assert 1000 < hit.sum() and np.array_equal(out[:, 1] >= 0, hit)
    assert np.array_equal(out[hit, 1], mesh_face(bvh, slot_bf[hit]))
    assert np.all(np.abs(out[hit, 0] - t_bf[hit]) <= float32_t_bound(bvh, ro[hit], rd[hit], slot_bf[hit]))
    v0, v1, v2 = mesh_triangle(bvh, slot_bf[hit])
    _, bary = tri_intersect(ro[hit], tri_ray(rd[hit]), v0, v1, v2)
    np.testing.assert_allclose(out[hit, 2:], bary[:, 1:3], atol=1e-3)  # barycentrics of the same hit
    # any hit against segments that end before, near and after the nearest hit
    t_seg = f32(np.where(hit, t_bf * np.random.default_rng(1).uniform(0.5, 1.5, len(ro)), 5.0))
    occluded = run_mesh_kernel(KERNEL_ANY, bvh, np.column_stack([ro, t_seg]), ins[1])[:, 0] == 1.0
    bound = np.where(hit, float32_t_bound(bvh, ro, rd, np.maximum(slot_bf, 0)), 0.0)
    clear = np.abs(t_seg - t_bf) > bound  # not within rounding of the hit
    assert clear.sum() > 4000 and np.array_equal(occluded[clear], (t_bf < t_seg)[clear])


@pytest.mark.gl
@pytest.mark.parametrize("name", ["icosphere", "cube", "hull"])
def test_gpu_rays_through_every_vertex_and_edge_of_a_closed_mesh_hit_once(gl, name):
    v, f = closed_meshes()[name]
    bvh = build_mesh_bvh(v, f)
    vl = local(bvh, v)
    centre = f32(vl.mean(axis=0))
    targets = _edge_and_vertex_targets(vl, f, seed=2)
    ro, rd, t_max, ins = gpu_rays(np.tile(centre, (len(targets), 1)), targets - centre, 1e30)
    out = run_mesh_kernel(KERNEL_CLOSEST, bvh, *ins)
    assert np.all(out[:, 1] >= 0), f"{np.sum(out[:, 1] < 0)} of {len(ro)} rays through edges and vertices escaped"
    t_bf, slot_bf = brute_closest(bvh, ro, rd)
    assert np.all(slot_bf >= 0)
    assert np.all(np.abs(out[:, 0] - t_bf) <= float32_t_bound(bvh, ro, rd, slot_bf))
    t_seg = f32(3.0 * t_bf)
    inside = run_mesh_kernel(KERNEL_INSIDE, bvh, np.column_stack([ro, t_seg]), ins[1])
    assert np.all(inside[:, 1] == 1.0), np.unique(inside[:, 1], return_counts=True)  # one exit, counted once
    assert np.all(np.abs(inside[:, 0] - t_bf) <= float32_t_bound(bvh, ro, rd, slot_bf))
    ro_out, rd_out, _, ins_out = gpu_rays(targets + 3.0 * unit(targets - centre), centre - targets, 1e30)
    out = run_mesh_kernel(KERNEL_CLOSEST, bvh, *ins_out)
    assert np.all(out[:, 1] >= 0), f"{np.sum(out[:, 1] < 0)} of {len(ro)} rays onto edges and vertices missed"


@pytest.mark.gl
@pytest.mark.parametrize("name", ["icosphere", "cube", "hull"])
def test_gpu_inside_length_matches_clipping(gl, name):
    v, f = closed_meshes()[name]
    bvh = build_mesh_bvh(v, f)
    vl = local(bvh, v)
    rng = np.random.default_rng(9)
    start = rng.uniform(-2.5, 2.5, (2048, 3))
    ro, rd, t_max, ins = gpu_rays(start, rng.uniform(-1.0, 1.0, (2048, 3)) - start, rng.uniform(0.0, 6.0, 2048))
    out = run_mesh_kernel(KERNEL_INSIDE, bvh, *ins)
    expected = cyrus_beck(ro, rd, t_max, vl, f)
    assert 500 < (expected > 0).sum() < 1900
    assert np.all(np.abs(out[:, 0] - expected) <= crossing_bound(bvh, ro, rd, t_max) + 1e-30)
    assert np.array_equal(out[:, 1], (expected > 0).astype(np.float32))


@pytest.mark.gl
@pytest.mark.parametrize("scale", [1e-3, 1e-1, 1.0, 1e2, 1e4])
def test_gpu_spawned_shadow_rays_do_not_hit_their_own_surface(gl, scale):
    bvh, vl, f, ro0, rd0, rng = _spawn_case(scale, seed=int(math.log10(scale)) + 20, n=2048)
    ro, rd, t_max, ins = gpu_rays(ro0, rd0, 1e30)
    t, slot, bary = mesh_closest_hit(bvh, ro, rd)
    hit = slot >= 0
    v0, v1, v2 = mesh_triangle(bvh, np.maximum(slot, 0))
    n = tri_normal(v0, v1, v2)
    p = np.where(hit[:, None], ro + t[:, None] * rd, 0.0)
    tangent = unit(np.cross(n, rng.normal(size=n.shape)))
    centre = vl.mean(axis=0)
    for light in (
        p + scale * (tangent + 1e-3 * n),
        p + scale * (tangent + n),
        p + 30.0 * scale * n,
        np.broadcast_to(centre, p.shape),
    ):
        out = run_mesh_kernel(KERNEL_SPAWN_SHADOW, bvh, *ins, np.column_stack([light, np.zeros(len(p))]))
        assert np.array_equal(out[:, 0] == 1.0, hit) and hit.sum() > 1500
        lit = hit & (out[:, 3] != 0.0)  # the light off the face's plane as the GPU computed it
        assert lit.sum() > 0.95 * hit.sum()
        assert not np.any(out[lit, 1] == 1.0), f"{np.sum(out[lit, 1] == 1.0)} false occlusions at scale {scale}"


@pytest.mark.gl
def test_gpu_exact_edge_and_vertex_hits_of_the_cube_are_owned_once(gl):
    """The float64 test's axis rays (exactly zero edge functions) on the GPU: crossed once in and once out."""
    bvh = build_mesh_bvh(*cube())
    coords = [-1.0, -0.5, 0.0, 0.25, 0.5, 1.0]
    rays = [_axis_rays(coords, axis, sign) for axis in range(3) for sign in (1.0, -1.0)]
    ro, rd = np.concatenate([r[0] for r in rays]), np.concatenate([r[1] for r in rays])
    inside = run_mesh_kernel(
        KERNEL_INSIDE, bvh, np.column_stack([ro, np.full(len(ro), 20.0)]), np.column_stack([rd, 0 * ro[:, 0]])
    )
    others = np.abs(np.where(rd != 0.0, 0.0, ro))
    strictly_inside = np.sort(others, axis=1)[:, 2] < 1.0
    assert np.all(inside[strictly_inside][:, :2] == [2.0, 1.0])
    assert np.all((inside[:, 1] == 0.0) & (inside[:, 0] == 0.0) | (inside[:, 1] == 1.0) & (inside[:, 0] == 2.0))
