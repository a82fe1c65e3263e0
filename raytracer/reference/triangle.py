"""Ray/triangle geometry, float64 twins of shaders/lib/triangle.glsl (same names in snake_case).

Intersection: Woop, Benthin, Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013. The ray is
sheared once (`tri_ray`) so that it becomes the +z axis through the origin; each vertex is then
projected on its own, and a triangle is hit where the three 2D edge functions U, V, W agree in sign.
Two changes to the paper, made so that float32 GLSL stays watertight without its double fallback:

- Each edge function is evaluated with its two vertices in a canonical (lexicographic) order and
  negated when the triangle runs the edge the other way: the two triangles of a shared edge run the
  same instructions on the same operands and get the same value of opposite sign, even where a
  compiler fuses a*b - c*d into an FMA (which would break the paper's exact antisymmetry).
- An edge function that is exactly 0 (the paper's double-precision case) is decided by a symbolic
  perturbation of the ray by (eps, eps^2) in the sheared plane: the sign of e.y, else of -e.x, for the
  edge vector e. The two triangles of a shared edge see opposite e, so exactly one owns the edge, and
  at a vertex exactly one triangle of the fan owns it (the same half-open rule as a rasteriser).

The hit is rejected unless t > deltaT, pbrt-v4's conservative bound on the rounding error of t
(Pharr, Jakob, Humphreys, PBR 4th ed., sec. 6.8.7, "Conservative Ray-Triangle t Values"), so a ray
spawned by `tri_spawn_origin` (sec. 6.8.6, "Robust Spawned Ray Origins") never re-hits its triangle.

`EPS` is float64's unit roundoff here, float32's in the GLSL: each side bounds its own arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .vectors import dot

EPS = 2.0**-53  # unit roundoff of float64 (GLSL: 2^-24)


def tri_gamma(n: int) -> float:
    """pbrt's gamma_n = n u / (1 - n u), the bound on n chained roundings (PBR 4th ed. sec. 6.8.1)."""
    return n * EPS / (1.0 - n * EPS)


def tri_ray(rd: np.ndarray) -> np.ndarray:
    """(..., 3, 3) shear of Woop et al. sec. 3: rows e_kx - Sx e_kz, e_ky - Sy e_kz, Sz e_kz.

    kz is the dominant axis of rd (first of equals), kx, ky the next two cyclically, swapped when
    rd[kz] < 0 so the winding is kept; S = (d_kx / d_kz, d_ky / d_kz, 1 / d_kz). Applied to v - ro it
    gives the paper's (v_kx - Sx v_kz, v_ky - Sy v_kz, Sz v_kz): the ones and zeros are exact.
    """
    d = np.asarray(rd, float)
    a = np.abs(d)
    kz = np.where(a[..., 0] > a[..., 1], np.where(a[..., 0] > a[..., 2], 0, 2), np.where(a[..., 1] > a[..., 2], 1, 2))
    kx, ky = (kz + 1) % 3, (kz + 2) % 3
    neg = np.take_along_axis(d, kz[..., None], -1)[..., 0] < 0.0
    kx, ky = np.where(neg, ky, kx), np.where(neg, kx, ky)
    dz = np.take_along_axis(d, kz[..., None], -1)[..., 0]
    dx = np.take_along_axis(d, kx[..., None], -1)[..., 0]
    dy = np.take_along_axis(d, ky[..., None], -1)[..., 0]
    eye = np.eye(3)
    m = np.empty(d.shape[:-1] + (3, 3))
    m[..., 0, :] = eye[kx] - (dx / dz)[..., None] * eye[kz]
    m[..., 1, :] = eye[ky] - (dy / dz)[..., None] * eye[kz]
    m[..., 2, :] = (1.0 / dz)[..., None] * eye[kz]
    return m


def _shear(m: np.ndarray, a: np.ndarray) -> np.ndarray:
    """m . a row by row, summed left to right as GLSL's v * mat3 (exact zeros and ones: the paper's form)."""
    return np.stack([dot(a, m[..., 0, :]), dot(a, m[..., 1, :]), dot(a, m[..., 2, :])], axis=-1)


def tri_edge(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """2D edge function q.x p.y - q.y p.x of the edge p -> q at the origin (the paper's U for p=B, q=C),
    evaluated with the lexicographically smaller vertex first and negated if that swapped them."""
    swap = (p[..., 0] > q[..., 0]) | ((p[..., 0] == q[..., 0]) & (p[..., 1] > q[..., 1]))
    lo = np.where(swap[..., None], q, p)
    hi = np.where(swap[..., None], p, q)
    e = hi[..., 0] * lo[..., 1] - hi[..., 1] * lo[..., 0]
    return np.where(swap, -e, e)


def tri_owns(e: np.ndarray, p: np.ndarray, q: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Is the origin inside edge p -> q of a triangle whose projected area has sign s?  e is its edge
    function; e == 0 is decided by perturbing the ray by (eps, eps^2): sign(q.y - p.y), else sign(p.x - q.x)."""
    ey, ex = q[..., 1] - p[..., 1], q[..., 0] - p[..., 0]
    tie = np.where(ey != 0.0, ey * s > 0.0, ex * s < 0.0)
    return np.where(e != 0.0, e * s > 0.0, tie)


def tri_intersect(
    ro: np.ndarray, ray: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Watertight ray/triangle test, broadcast over rays and triangles.

    ray = tri_ray(rd). Returns (t, bary): t > deltaT of the hit, -1 on a miss; bary = (b0, b1, b2, s),
    the hit point b0 v0 + b1 v1 + b2 v2, and s = +1 where the ray enters (rd . n < 0 for
    n = (v1 - v0) x (v2 - v0)), -1 where it leaves. Both faces are hit (no culling).
    """
    ro = np.asarray(ro, float)
    a = _shear(ray, np.asarray(v0, float) - ro)
    b = _shear(ray, np.asarray(v1, float) - ro)
    c = _shear(ray, np.asarray(v2, float) - ro)
    u, v, w = tri_edge(b, c), tri_edge(c, a), tri_edge(a, b)  # the paper's U, V, W
    det = u + v + w  # twice the projected area: > 0 where the ray enters
    s = np.where(det < 0.0, -1.0, 1.0)
    inside = tri_owns(u, b, c, s) & tri_owns(v, c, a, s) & tri_owns(w, a, b, s) & (det != 0.0)
    big_t = u * a[..., 2] + v * b[..., 2] + w * c[..., 2]  # the paper's T = U Az + V Bz + W Cz
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_det = 1.0 / det
        t = big_t * inv_det
        # pbrt-v4 sec. 6.8.7: deltaT bounds the rounding error of t, so t > deltaT proves t > 0
        max_z = np.maximum(np.maximum(np.abs(a[..., 2]), np.abs(b[..., 2])), np.abs(c[..., 2]))
        max_x = np.maximum(np.maximum(np.abs(a[..., 0]), np.abs(b[..., 0])), np.abs(c[..., 0]))
        max_y = np.maximum(np.maximum(np.abs(a[..., 1]), np.abs(b[..., 1])), np.abs(c[..., 1]))
        max_e = np.maximum(np.maximum(np.abs(u), np.abs(v)), np.abs(w))
        delta_t = tri_delta_t(max_x, max_y, max_z, max_e, inv_det)
        hit = inside & (t > delta_t)
        bary = np.stack([u * inv_det, v * inv_det, w * inv_det, s], axis=-1)
    return np.where(hit, t, -1.0), np.where(hit[..., None], bary, 0.0)


def tri_delta_t(max_x: np.ndarray, max_y: np.ndarray, max_z: np.ndarray, max_e: np.ndarray, inv_det: np.ndarray):
    """pbrt-v4's bound on |t - fl(t)| from the largest sheared |x|, |y|, |z| and edge function (sec. 6.8.7)."""
    delta_z = tri_gamma(3) * max_z
    delta_x = tri_gamma(5) * (max_x + max_z)
    delta_y = tri_gamma(5) * (max_y + max_z)
    delta_e = 2.0 * (tri_gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y)
    return 3.0 * (tri_gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * np.abs(inv_det)


def tri_intersect_scalar(
    ro: tuple[float, float, float], ray: np.ndarray, v0: tuple, v1: tuple, v2: tuple
) -> tuple[float, tuple[float, float, float, float]]:
    """tri_intersect for one ray and one triangle in plain Python floats, line for line the GLSL
    (the traversal twins call it per leaf triangle; the tests check it equals the vectorised one)."""
    m = [[float(x) for x in row] for row in ray]

    def shear(v) -> tuple[float, float, float]:
        d = (v[0] - ro[0], v[1] - ro[1], v[2] - ro[2])
        return tuple(d[0] * r[0] + d[1] * r[1] + d[2] * r[2] for r in m)

    def edge(p, q) -> float:
        if p[0] > q[0] or (p[0] == q[0] and p[1] > q[1]):
            return -(p[0] * q[1] - p[1] * q[0])
        return q[0] * p[1] - q[1] * p[0]

    def owns(e: float, p, q, s: float) -> bool:
        if e != 0.0:
            return e * s > 0.0
        ey, ex = q[1] - p[1], q[0] - p[0]
        return ey * s > 0.0 if ey != 0.0 else ex * s < 0.0

    a, b, c = shear(v0), shear(v1), shear(v2)
    u, v, w = edge(b, c), edge(c, a), edge(a, b)
    det = u + v + w
    s = -1.0 if det < 0.0 else 1.0
    miss = (-1.0, (0.0, 0.0, 0.0, 0.0))
    if det == 0.0 or not (owns(u, b, c, s) and owns(v, c, a, s) and owns(w, a, b, s)):
        return miss
    inv_det = 1.0 / det
    t = (u * a[2] + v * b[2] + w * c[2]) * inv_det
    max_x = max(abs(a[0]), abs(b[0]), abs(c[0]))
    max_y = max(abs(a[1]), abs(b[1]), abs(c[1]))
    max_z = max(abs(a[2]), abs(b[2]), abs(c[2]))
    max_e = max(abs(u), abs(v), abs(w))
    if not t > float(tri_delta_t(max_x, max_y, max_z, max_e, inv_det)):
        return miss
    return t, (u * inv_det, v * inv_det, w * inv_det, s)


def tri_normal(v0: np.ndarray, v1: np.ndarray, v2: np.ndarray) -> np.ndarray:
    """The face normal convention of the meshes: normalize((v1 - v0) x (v2 - v0))."""
    n = np.cross(np.asarray(v1, float) - v0, np.asarray(v2, float) - v0)
    return n / np.sqrt(dot(n, n))[..., None]


def tri_hit_point(bary: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p, p_error): p = b0 v0 + b1 v1 + b2 v2 from the barycentrics (not ro + t rd, whose error grows
    with the ray's length) and pbrt-v4's bound |p - fl(p)| <= gamma_7 sum |b_i v_i| (sec. 6.8.5)."""
    b = np.asarray(bary, float)
    terms = [b[..., i : i + 1] * np.asarray(v, float) for i, v in enumerate((v0, v1, v2))]
    p = terms[0] + terms[1] + terms[2]
    return p, tri_gamma(7) * (np.abs(terms[0]) + np.abs(terms[1]) + np.abs(terms[2]))


def tri_spawn_origin(p: np.ndarray, p_error: np.ndarray, n: np.ndarray, w: np.ndarray) -> np.ndarray:
    """pbrt-v4 OffsetRayOrigin (sec. 6.8.6): move p along n, to the side of w, by d = |n| . p_error, past
    the error box of p, then one float further away from p in each moved coordinate."""
    p, n = np.asarray(p, float), np.asarray(n, float)
    d = dot(np.abs(n), np.asarray(p_error, float))
    offset = d[..., None] * n
    offset = np.where((dot(np.asarray(w, float), n) < 0.0)[..., None], -offset, offset)
    po = p + offset
    po = np.where(offset > 0.0, np.nextafter(po, math.inf), po)
    return np.where(offset < 0.0, np.nextafter(po, -math.inf), po)
