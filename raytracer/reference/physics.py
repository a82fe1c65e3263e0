"""The paper's equations, float64 twins of shaders/lib/fresnel.glsl and intersect.glsl (pbrt names).

Each function has the GLSL function's name in snake_case and its arguments in the same order; the
GLSL intersectors take the primitive packed as the host uploads it, these take it as the Scene
holds it.  The table in docs/model.md ("Equations and their code") lists the pairs and their tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .vectors import ArrayLike, dot


def reflect(d: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Mirror direction d - 2(d.n)n of the model's recursion (GLSL's built-in reflect)."""
    d, n = np.asarray(d, float), np.asarray(n, float)
    return d - 2.0 * dot(d, n)[..., None] * n


def sin2_theta_t(cos_theta_i: ArrayLike, eta: ArrayLike) -> ArrayLike:
    """Snell's law squared, sin^2 t = sin^2 i / eta^2; >= 1 is total internal reflection (11).

    Shared by fr_dielectric and refract_dir, so the two agree on TIR."""
    return np.maximum(0.0, 1.0 - cos_theta_i * cos_theta_i) / (eta * eta)


@dataclass(frozen=True)
class FresnelTerms:
    """The quantities of (8)-(11) at one interface, as fr_dielectric forms them (arrays or scalars)."""

    eta: ArrayLike  # eta_2 / eta_1, flipped when the ray arrives from inside
    cos_i: ArrayLike  # |cos theta_i|, clipped to [0, 1]
    sin2_t: ArrayLike  # sin^2 theta_t; >= 1 is total internal reflection (11)
    cos_t: ArrayLike  # sqrt(max(0, 1 - sin^2 theta_t))
    r_parl: ArrayLike  # amplitude ratio, parallel polarisation (9) before squaring
    r_perp: ArrayLike  # amplitude ratio, perpendicular polarisation (8) before squaring


def fr_dielectric_terms(cos_theta_i: ArrayLike, eta: ArrayLike) -> FresnelTerms:
    """The terms of fr_dielectric (same arguments): relative eta, cosines, sin^2 t and the two amplitude ratios."""
    cos_i = np.clip(np.asarray(cos_theta_i, float), -1.0, 1.0)
    eta_in = np.asarray(eta, float)
    eta_rel = np.where(cos_i < 0.0, 1.0 / eta_in, eta_in)
    cos_i = np.abs(cos_i)
    sin2_t = sin2_theta_t(cos_i, eta_rel)
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    with np.errstate(invalid="ignore", divide="ignore"):
        r_parl = (eta_rel * cos_i - cos_t) / (eta_rel * cos_i + cos_t)
        r_perp = (cos_i - eta_rel * cos_t) / (cos_i + eta_rel * cos_t)
    return FresnelTerms(eta_rel, cos_i, sin2_t, cos_t, r_parl, r_perp)


def fr_dielectric(cos_theta_i: ArrayLike, eta: ArrayLike) -> ArrayLike:
    """Exact unpolarised dielectric Fresnel reflectance, eqs (8)-(11); pbrt-v4 FrDielectric.

    cos_theta_i = cos of the angle between the direction towards the viewer and the outward
    normal; cos < 0 means the ray arrives from inside and flips eta (= eta_t / eta_i outside -> in).
    Returns 1 on total internal reflection and exactly 0 when eta == 1 (no interface).
    """
    f = fr_dielectric_terms(cos_theta_i, eta)
    r = 0.5 * (f.r_parl * f.r_parl + f.r_perp * f.r_perp)  # (10)
    r = np.where(f.sin2_t >= 1.0, 1.0, r)  # (11)
    return np.where(np.asarray(eta, float) == 1.0, 0.0, r)[()]


def fr_schlick(f0: ArrayLike, cos_theta: ArrayLike) -> ArrayLike:
    """Schlick's approximation k = F0 + (1 - F0)(1 - cos)^5."""
    f0, c = np.asarray(f0, float), np.asarray(cos_theta, float)
    x = 1.0 - c
    return (f0 + (1.0 - f0) * (x * x) * (x * x) * x)[()]


def refract_dir(wi: np.ndarray, n: np.ndarray, eta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Snell refraction, pbrt-v4 Refract: wi points away from the surface, n is the outward normal.

    If wi is on the inside (n.wi < 0) eta is inverted and n flipped.  Returns (ok, wt) with
    wt = -wi/eta + (cos_i/eta - cos_t) n; ok is False on total internal reflection, where wt = 0.
    """
    wi, n = np.asarray(wi, float), np.asarray(n, float)
    cos_i = dot(n, wi)
    inside = cos_i < 0.0
    eta_rel = np.where(inside, 1.0 / np.asarray(eta, float), eta)
    n_side = np.where(inside[..., None], -n, n)
    cos_i = np.abs(cos_i)
    sin2_t = sin2_theta_t(cos_i, eta_rel)
    ok = sin2_t < 1.0
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    wt = -wi / eta_rel[..., None] + (cos_i / eta_rel - cos_t)[..., None] * n_side
    return ok, np.where(ok[..., None], wt, 0.0)


def beer_lambert(sigma_a: ArrayLike, distance: ArrayLike) -> ArrayLike:
    """Transmittance exp(-sigma d), eq (12); 0 * inf is taken as 0 so the result is never NaN."""
    sigma, dist = np.asarray(sigma_a, float), np.asarray(distance, float)
    with np.errstate(invalid="ignore"):
        x = np.where((sigma == 0.0) | (dist == 0.0), 0.0, sigma * dist)
    return np.exp(-x)[()]


def sph_intersect(ro: np.ndarray, rd: np.ndarray, center: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Roots (t_near, t_far) of |ro + t rd - C|^2 = R^2, eqs (2)-(4), rd unit; NaN where none.

    Ray Tracing Gems ch. 7 stable form: b' = f.d, disc = R^2 - |f - b'd|^2,
    q = -b' - sign(b') sqrt(disc) with sign(0) = +1, roots c/q and q, returned sorted.
    """
    ro, rd, center = np.asarray(ro, float), np.asarray(rd, float), np.asarray(center, float)
    f = ro - center
    b = dot(f, rd)
    fd = f - b[..., None] * rd
    disc = radius * radius - dot(fd, fd)
    c = dot(f, f) - radius * radius
    with np.errstate(invalid="ignore", divide="ignore"):
        q = -b - np.where(b >= 0.0, 1.0, -1.0) * np.sqrt(disc)
        t_c = np.where(q == 0.0, 0.0, c / q)  # q = 0 only for b' = disc = c = 0: double root 0
    hit = disc >= 0.0
    near = np.where(hit, np.minimum(t_c, q), np.nan)
    far = np.where(hit, np.maximum(t_c, q), np.nan)
    return near, far


def sph_occludes(ro: np.ndarray, rd: np.ndarray, t_max: ArrayLike, center: np.ndarray, radius: float) -> np.ndarray:
    """Whether the segment ro + t rd, 0 <= t <= t_max, passes closer to C than R (the opaque shadow test).

    Its closest point decides, no root needed: |f + clamp(-f.d, 0, t_max) d|^2 < R^2, f = ro - C.
    """
    ro, rd, center = np.asarray(ro, float), np.asarray(rd, float), np.asarray(center, float)
    f = ro - center
    g = f + np.clip(-dot(f, rd), 0.0, t_max)[..., None] * rd
    return dot(g, g) < radius * radius


def pla_intersect(ro: np.ndarray, rd: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """t = N.(P0 - O) / (N.D), eq (7); NaN where N.D = 0 (no hit).  May be negative."""
    ro, rd = np.asarray(ro, float), np.asarray(rd, float)
    point, normal = np.asarray(point, float), np.asarray(normal, float)
    denom = dot(np.broadcast_to(normal, rd.shape), rd)
    num = dot(np.broadcast_to(normal, ro.shape), point - ro)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denom == 0.0, np.nan, num / denom)
