"""Float64 CPU reference renderer: docs/model.md evaluated directly, vectorised over rays.

Independent of the GPU path: it reads only the `Scene` (and its `Plane.tangent_frame`,
`Plane.unit_normal`, `Light.position_at`).  Equation numbers (1)-(12) are those of docs/model.md.

The ray tree L = (1-tau)(1-k) local + [(1-tau)k + tau F] L_r + tau(1-F) L_t is linear in L_r and
L_t, so it is evaluated as a stack of ray batches, each ray carrying the RGB weight of its path
and the pixel it belongs to; every local term and every sky hit is scatter-added as
weight * contribution into the image.  Only rays of exactly zero weight are pruned.

Monte Carlo options (docs/model.md, "Sampling"): jittered pixel samples (`spp > 1`), spherical
lights (`Light.radius > 0`, a point on the disc the light presents to P per evaluation) and
one-bounce diffuse indirect light (`Render.indirect`).  With all three off no random number is
drawn and every float operation is the deterministic model's, so the image is bit-for-bit the
same as without them.

Random numbers: each (seed, sample, stream, chunk) gets its own `np.random.default_rng` seeded
with `SeedSequence([seed, sample, stream, chunk])`; stream 0 is the pixel jitter of one sample
(drawn for the whole image at once, chunk 0), stream 1 the light / indirect sampling of one
chunk of CHUNK rays, consumed in the fixed order the ray tree is walked.  So the same call gives
the same image; a different CHUNK gives a different (equally valid) sample of a stochastic image,
while deterministic images do not depend on CHUNK at all.  `trace_rays` is sample 0, so a
`render_reference(spp=1)` equals `trace_rays` of the pixel-centre rays with the same seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import Camera, Scene

ArrayLike = np.ndarray | float

CHUNK = 65536  # primary rays traced together; bounds memory at any resolution
NO_PRIMITIVE = -1  # `source` of a primary ray: no surface to ignore
STREAM_JITTER = 0  # random stream of the sub-pixel offsets of one sample
STREAM_TRACE = 1  # random stream of the light-disc and indirect directions of one chunk


# --------------------------------------------------------------------------- vector helpers


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product in a fixed summation order (so dot(n, -d) == -dot(d, n) bit for bit)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.sqrt(_dot(v, v))[..., None]


def _onb(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (b1, b2) with (b1, b2, n) orthonormal, rows of unit n (Duff et al. 2017)."""
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    sign = np.where(z >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    b1 = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    b2 = np.stack([b, sign + y * y * a, -y], axis=1)
    return b1, b2


def _rng(seed: int, sample: int, stream: int, chunk: int) -> np.random.Generator:
    """The generator of one (seed, sample, stream, chunk); see the module docstring."""
    return np.random.default_rng(np.random.SeedSequence([seed, sample, stream, chunk]))


# --------------------------------------------------------------------------- physics (pbrt names)


def reflect(d: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Mirror direction d - 2(d.n)n of the model's recursion."""
    d, n = np.asarray(d, float), np.asarray(n, float)
    return d - 2.0 * _dot(d, n)[..., None] * n


def _sin2_theta_t(cos_theta_i: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Snell's law squared, sin^2 t = sin^2 i / eta^2; shared so Fresnel and Refract agree on TIR (11)."""
    return np.maximum(0.0, 1.0 - cos_theta_i * cos_theta_i) / (eta * eta)


def fr_dielectric(cos_theta_i: ArrayLike, eta: ArrayLike) -> ArrayLike:
    """Exact unpolarised dielectric Fresnel reflectance, eqs (8)-(11); pbrt-v4 FrDielectric.

    cos_theta_i = cos of the angle between the direction towards the viewer and the outward
    normal; cos < 0 means the ray arrives from inside and flips eta (= eta_t / eta_i outside -> in).
    Returns 1 on total internal reflection and exactly 0 when eta == 1 (no interface).
    """
    cos_i = np.clip(np.asarray(cos_theta_i, float), -1.0, 1.0)
    eta_in = np.asarray(eta, float)
    eta_rel = np.where(cos_i < 0.0, 1.0 / eta_in, eta_in)
    cos_i = np.abs(cos_i)
    sin2_t = _sin2_theta_t(cos_i, eta_rel)
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    with np.errstate(invalid="ignore", divide="ignore"):
        r_parl = (eta_rel * cos_i - cos_t) / (eta_rel * cos_i + cos_t)
        r_perp = (cos_i - eta_rel * cos_t) / (cos_i + eta_rel * cos_t)
    r = 0.5 * (r_parl * r_parl + r_perp * r_perp)  # (10)
    r = np.where(sin2_t >= 1.0, 1.0, r)  # (11)
    return np.where(eta_in == 1.0, 0.0, r)[()]


def fr_schlick(f0: ArrayLike, cos_theta: ArrayLike) -> ArrayLike:
    """Schlick's approximation k = F0 + (1 - F0)(1 - cos)^5."""
    f0, c = np.asarray(f0, float), np.asarray(cos_theta, float)
    x = 1.0 - c
    return (f0 + (1.0 - f0) * (x * x) * (x * x) * x)[()]


def refract(wi: np.ndarray, n: np.ndarray, eta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Snell refraction, pbrt-v4 Refract: wi points away from the surface, n is the outward normal.

    If wi is on the inside (n.wi < 0) eta is inverted and n flipped.  Returns (ok, wt) with
    wt = -wi/eta + (cos_i/eta - cos_t) n; ok is False on total internal reflection, where wt = 0.
    """
    wi, n = np.asarray(wi, float), np.asarray(n, float)
    cos_i = _dot(n, wi)
    inside = cos_i < 0.0
    eta_rel = np.where(inside, 1.0 / np.asarray(eta, float), eta)
    n_side = np.where(inside[..., None], -n, n)
    cos_i = np.abs(cos_i)
    sin2_t = _sin2_theta_t(cos_i, eta_rel)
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


def sph_intersect(
    ro: np.ndarray, rd: np.ndarray, center: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Roots (t_near, t_far) of |ro + t rd - C|^2 = R^2, eqs (2)-(4), rd unit; NaN where none.

    Ray Tracing Gems ch. 7 stable form: b' = f.d, disc = R^2 - |f - b'd|^2,
    q = -b' - sign(b') sqrt(disc) with sign(0) = +1, roots c/q and q, returned sorted.
    """
    ro, rd, center = np.asarray(ro, float), np.asarray(rd, float), np.asarray(center, float)
    f = ro - center
    b = _dot(f, rd)
    fd = f - b[..., None] * rd
    disc = radius * radius - _dot(fd, fd)
    c = _dot(f, f) - radius * radius
    with np.errstate(invalid="ignore", divide="ignore"):
        q = -b - np.where(b >= 0.0, 1.0, -1.0) * np.sqrt(disc)
        t_c = np.where(q == 0.0, 0.0, c / q)  # q = 0 only for b' = disc = c = 0: double root 0
    hit = disc >= 0.0
    near = np.where(hit, np.minimum(t_c, q), np.nan)
    far = np.where(hit, np.maximum(t_c, q), np.nan)
    return near, far


def plane_intersect(ro: np.ndarray, rd: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """t = N.(P0 - O) / (N.D), eq (7); NaN where N.D = 0 (no hit).  May be negative."""
    ro, rd = np.asarray(ro, float), np.asarray(rd, float)
    point, normal = np.asarray(point, float), np.asarray(normal, float)
    denom = _dot(np.broadcast_to(normal, rd.shape), rd)
    num = _dot(np.broadcast_to(normal, ro.shape), point - ro)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denom == 0.0, np.nan, num / denom)


# --------------------------------------------------------------------------- camera


def camera_basis(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, right, up of the model (pitch clamped to [-89, 89] degrees)."""
    yaw = math.radians(camera.yaw)
    pitch = math.radians(min(89.0, max(-89.0, camera.pitch)))
    f = np.array([math.cos(yaw) * math.cos(pitch), math.sin(pitch), math.sin(yaw) * math.cos(pitch)])
    r = _normalize(np.cross(f, np.array([0.0, 1.0, 0.0])))
    u = np.cross(r, f)
    return f, r, u


def primary_rays(camera: Camera, width: int, height: int) -> np.ndarray:
    """Unit directions (H*W, 3) through the pixel centres, row 0 = top, eq (1)."""
    f, r, u = camera_basis(camera)
    focal = math.tan(math.radians(camera.fov) / 2.0)
    x = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * (width / height) * focal
    y = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * focal
    d = f + x[None, :, None] * r + y[:, None, None] * u
    return _normalize(d).reshape(-1, 3)


def jittered_rays(camera: Camera, width: int, height: int, xi: np.ndarray) -> np.ndarray:
    """Unit directions (H*W, 3) through (i + xi_1, j + xi_2) of each pixel; xi is (H*W, 2), row-major.

    xi = 0.5 everywhere gives the pixel centres of `primary_rays` (the same float operations).
    """
    f, r, u = camera_basis(camera)
    focal = math.tan(math.radians(camera.fov) / 2.0)
    i = np.tile(np.arange(width), height)
    j = np.repeat(np.arange(height), width)
    x = (2.0 * (i + xi[:, 0]) / width - 1.0) * (width / height) * focal
    y = (1.0 - 2.0 * (j + xi[:, 1]) / height) * focal
    return _normalize(f + x[:, None] * r + y[:, None] * u)


# --------------------------------------------------------------------------- scene as arrays


@dataclass(frozen=True)
class _World:
    """The scene's primitives, materials and lights (at one time) as float64 arrays.

    Primitive ids: spheres 0..S-1, planes S..S+P-1.
    """

    center: np.ndarray  # (S, 3)
    radius: np.ndarray  # (S,)
    s_color: np.ndarray  # (S, 3)
    s_kr: np.ndarray  # (S,)
    s_tau: np.ndarray  # (S,)
    s_sigma: np.ndarray  # (S, 3)
    s_ior: np.ndarray  # (S,)
    p_point: np.ndarray  # (P, 3)
    p_normal: np.ndarray  # (P, 3)
    p_tangent: np.ndarray  # (P, 3)
    p_bitangent: np.ndarray  # (P, 3)
    p_color: np.ndarray  # (P, 3)
    p_checker: np.ndarray  # (P, 3), = p_color for plain planes
    p_size: np.ndarray  # (P,)
    p_kr: np.ndarray  # (P,)
    light_pos: np.ndarray  # (L, 3)
    light_color: np.ndarray  # (L, 3)
    light_radius: np.ndarray  # (L,), 0 = point light
    ambient: np.ndarray
    zenith: np.ndarray
    horizon: np.ndarray
    max_bounces: int
    indirect: bool

    @property
    def n_spheres(self) -> int:
        return len(self.radius)

    @property
    def n_planes(self) -> int:
        return len(self.p_kr)

    @property
    def stochastic(self) -> bool:
        """Whether tracing draws random numbers (spherical lights or indirect light)."""
        return self.indirect or bool(np.any(self.light_radius > 0.0))


def _rows(values: list, width: int = 3) -> np.ndarray:
    return np.array(values, dtype=float).reshape(-1, width)


def _world(scene: Scene, time: float) -> _World:
    sp, pl = scene.spheres, scene.planes
    frames = [p.tangent_frame() for p in pl]
    return _World(
        center=_rows([s.position for s in sp]),
        radius=np.array([s.radius for s in sp], float),
        s_color=_rows([s.color for s in sp]),
        s_kr=np.array([s.reflectivity for s in sp], float),
        s_tau=np.array([s.transparency for s in sp], float),
        s_sigma=_rows([s.absorption for s in sp]),
        s_ior=np.array([s.ior for s in sp], float),
        p_point=_rows([p.position for p in pl]),
        p_normal=_rows([p.unit_normal for p in pl]),
        p_tangent=_rows([t for t, _ in frames]),
        p_bitangent=_rows([b for _, b in frames]),
        p_color=_rows([p.color for p in pl]),
        p_checker=_rows([p.checker_color if p.checker_color is not None else p.color for p in pl]),
        p_size=np.array([p.checker_size for p in pl], float),
        p_kr=np.array([p.reflectivity for p in pl], float),
        light_pos=_rows(list(scene.lights_at(time))),
        light_color=_rows([light.color for light in scene.lights]),
        light_radius=np.array([light.radius for light in scene.lights], float),
        ambient=np.array(scene.render.ambient, float),
        zenith=np.array(scene.sky.zenith, float),
        horizon=np.array(scene.sky.horizon, float),
        max_bounces=scene.render.max_bounces,
        indirect=bool(scene.render.indirect),
    )


# --------------------------------------------------------------------------- ray batches


@dataclass(frozen=True)
class _Batch:
    """Rays of one depth: origin, unit direction, path weight, pixel, spawning primitive, inward flag."""

    origin: np.ndarray  # (M, 3)
    direction: np.ndarray  # (M, 3)
    weight: np.ndarray  # (M, 3)
    pixel: np.ndarray  # (M,) int
    depth: int  # the depth its hits get
    source: np.ndarray  # (M,) primitive id it leaves, or NO_PRIMITIVE
    inward: np.ndarray  # (M,) bool: it goes into its source sphere

    def take(self, mask: np.ndarray) -> _Batch:
        return _Batch(
            self.origin[mask], self.direction[mask], self.weight[mask], self.pixel[mask],
            self.depth, self.source[mask], self.inward[mask],
        )  # fmt: skip


@dataclass(frozen=True)
class _Hit:
    """Surface data at the hits of a batch (one row per ray that hit)."""

    t: np.ndarray
    prim: np.ndarray
    is_sphere: np.ndarray
    point: np.ndarray
    normal: np.ndarray  # outward
    d_dot_n: np.ndarray
    color: np.ndarray
    kr: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    ior: np.ndarray


def _sphere_candidate(near: np.ndarray, far: np.ndarray, own: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """Nearest t > 0 of one sphere under the same-primitive rule (NaN / <= 0: no hit)."""
    t = np.where(near > 0.0, near, far)
    own_t = np.where(inward, far, np.nan)  # into its own sphere: far root only; out of it: ignore
    return np.where(own, own_t, t)


def _nearest_hit(w: _World, b: _Batch) -> tuple[np.ndarray, np.ndarray]:
    """(primitive id or -1, t) of the nearest hit with t > 0 over all spheres and planes."""
    best_t = np.full(len(b.pixel), np.inf)
    best_id = np.full(len(b.pixel), NO_PRIMITIVE)
    for s in range(w.n_spheres):
        near, far = sph_intersect(b.origin, b.direction, w.center[s], w.radius[s])
        t = _sphere_candidate(near, far, b.source == s, b.inward)
        closer = (t > 0.0) & (t < best_t)
        best_t, best_id = np.where(closer, t, best_t), np.where(closer, s, best_id)
    for p in range(w.n_planes):
        t = plane_intersect(b.origin, b.direction, w.p_point[p], w.p_normal[p])
        closer = (b.source != w.n_spheres + p) & (t > 0.0) & (t < best_t)  # leaving a plane: ignore it
        best_t, best_id = np.where(closer, t, best_t), np.where(closer, w.n_spheres + p, best_id)
    return best_id, best_t


def _gather(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """values[index]; zeros when there are no such primitives (the rows are then masked out)."""
    if len(values) == 0:
        return np.zeros((len(index),) + values.shape[1:])
    return values[index]


def _checker_color(w: _World, plane: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Plane colour: `color` where floor(u/s) + floor(v/s) is even, else `checker_color`."""
    rel = point - _gather(w.p_point, plane)
    size = _gather(w.p_size, plane)
    u = _dot(rel, _gather(w.p_tangent, plane)) / size
    v = _dot(rel, _gather(w.p_bitangent, plane)) / size
    even = (np.floor(u) + np.floor(v)) % 2.0 == 0.0
    return np.where(even[:, None], _gather(w.p_color, plane), _gather(w.p_checker, plane))


def _surface(w: _World, b: _Batch, prim: np.ndarray, t: np.ndarray) -> _Hit:
    """Hit point, outward normal and material; sphere points re-projected onto the surface (2)."""
    is_sphere = prim < w.n_spheres
    s = np.where(is_sphere, prim, 0)
    p = np.where(is_sphere, 0, prim - w.n_spheres)
    sph = is_sphere[:, None]
    raw = b.origin + t[:, None] * b.direction  # (1)
    center = _gather(w.center, s)
    with np.errstate(invalid="ignore", divide="ignore"):
        sn = _normalize(raw - center)
        plane_color = _checker_color(w, p, raw)
    normal = np.where(sph, sn, _gather(w.p_normal, p))
    return _Hit(
        t=t, prim=prim, is_sphere=is_sphere,
        point=np.where(sph, center + _gather(w.radius, s)[:, None] * sn, raw),
        normal=normal,
        d_dot_n=_dot(b.direction, normal),
        color=np.where(sph, _gather(w.s_color, s), plane_color),
        kr=np.where(is_sphere, _gather(w.s_kr, s), _gather(w.p_kr, p)),
        tau=np.where(is_sphere, _gather(w.s_tau, s), 0.0),  # planes: tau = 0
        sigma=np.where(sph, _gather(w.s_sigma, s), 0.0),
        ior=np.where(is_sphere, _gather(w.s_ior, s), 1.0),
    )  # fmt: skip


def _sky(w: _World, d: np.ndarray) -> np.ndarray:
    """sky(d) = horizon + (zenith - horizon) max(d.y, 0)."""
    return w.horizon + (w.zenith - w.horizon) * np.maximum(d[:, 1], 0.0)[:, None]


# --------------------------------------------------------------------------- local term


def _transmittance(
    w: _World, p: np.ndarray, omega: np.ndarray, dist: np.ndarray, source: np.ndarray, inward: np.ndarray
) -> np.ndarray:
    """T of the segment p -> p + dist*omega: product of tau exp(-sigma chord) (12); a plane gives 0."""
    trans = np.ones((len(dist), 3))
    for s in range(w.n_spheres):
        near, far = sph_intersect(p, omega, w.center[s], w.radius[s])
        chord = np.minimum(far, dist) - np.maximum(near, 0.0)  # |[0, dist] ∩ [t0, t1]|
        own_chord = np.where(inward, np.minimum(far, dist), np.nan)  # same-primitive rule
        chord = np.where(source == s, own_chord, chord)
        crossed = chord > 0.0
        trans[crossed] *= w.s_tau[s] * beer_lambert(w.s_sigma[s], chord[crossed][:, None])
    for q in range(w.n_planes):
        t = plane_intersect(p, omega, w.p_point[q], w.p_normal[q])
        blocked = (source != w.n_spheres + q) & (t > 0.0) & (t < dist)
        trans[blocked] = 0.0
    return trans


def _disc_points(center: np.ndarray, radius: float, p: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Per row of p, a point uniform on the disc (centre, radius) perpendicular to centre - p."""
    with np.errstate(invalid="ignore", divide="ignore"):  # p at the centre: NaN, i.e. unlit
        axis = _normalize(center - p)
        b1, b2 = _onb(axis)
    xi = rng.random((len(p), 2))
    r = radius * np.sqrt(xi[:, 0])
    phi = 2.0 * math.pi * xi[:, 1]
    return center + (r * np.cos(phi))[:, None] * b1 + (r * np.sin(phi))[:, None] * b2


def _local(w: _World, h: _Hit, rng: np.random.Generator | None = None, indirect: bool = False) -> np.ndarray:
    """local = rho ⊙ (ambient + Σ_l T_l color_l max(0, n_f.ω_l) [+ L_1]), no distance fall-off.

    A light of radius R > 0 is evaluated toward a point q uniform on its disc (one per row); with
    `indirect` the irradiance gains L_1 along one cosine-distributed direction about n_f.
    """
    n_f = np.where((h.d_dot_n < 0.0)[:, None], h.normal, -h.normal)
    light = np.broadcast_to(w.ambient, h.point.shape).copy()
    for pos, color, radius in zip(w.light_pos, w.light_color, w.light_radius, strict=True):
        if radius > 0.0:
            pos = _disc_points(pos, float(radius), h.point, rng)  # type: ignore[arg-type]
        to_light = pos - h.point
        dist = np.sqrt(_dot(to_light, to_light))
        with np.errstate(invalid="ignore", divide="ignore"):
            omega = to_light / dist[:, None]
        cos = _dot(n_f, omega)
        lit = cos > 0.0  # no shadow ray for lights behind the facing normal
        inward = _dot(h.normal[lit], omega[lit]) < 0.0
        trans = _transmittance(w, h.point[lit], omega[lit], dist[lit], h.prim[lit], inward)
        light[lit] += trans * color * cos[lit][:, None]
    if indirect:
        light += _indirect(w, h, n_f, rng)  # type: ignore[arg-type]
    return h.color * light


def _indirect(w: _World, h: _Hit, n_f: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """L_1(P, ω), ω cosine-distributed about n_f: sky(ω) on a miss, else the local term (no indirect)
    of the surface hit, times exp(-σ t) if that is a sphere seen from inside.

    ω is on the n_f side, so the ray goes into P's own sphere exactly when P was hit from inside
    (same-primitive rule, as for the reflected ray).
    """
    n = len(h.t)
    xi = rng.random((n, 2))
    b1, b2 = _onb(n_f)
    r = np.sqrt(xi[:, 0])
    phi = 2.0 * math.pi * xi[:, 1]
    z = np.sqrt(1.0 - xi[:, 0])  # > 0: xi in [0, 1)
    omega = _normalize((r * np.cos(phi))[:, None] * b1 + (r * np.sin(phi))[:, None] * b2 + z[:, None] * n_f)
    into = h.is_sphere & (h.d_dot_n > 0.0)
    b = _Batch(h.point, omega, np.ones((n, 3)), np.arange(n), 0, h.prim, into)
    prim, t = _nearest_hit(w, b)
    miss = prim == NO_PRIMITIVE
    out = np.empty((n, 3))
    out[miss] = _sky(w, omega[miss])
    hit = ~miss
    if hit.any():
        hh = _surface(w, b.take(hit), prim[hit], t[hit])
        from_inside = hh.is_sphere & (hh.d_dot_n > 0.0)
        atten = np.where(from_inside[:, None], beer_lambert(hh.sigma, hh.t[:, None]), 1.0)
        out[hit] = atten * _local(w, hh, rng, indirect=False)
    return out


# --------------------------------------------------------------------------- recursion


def _branch_weights(h: _Hit) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(1-tau)(1-k), (1-tau)k + tau F, tau(1-F): Schlick k (cos = |d.n|) and Fresnel F (8)-(11)."""
    k = np.where(h.kr > 0.0, fr_schlick(h.kr, np.abs(h.d_dot_n)), 0.0)
    fresnel = np.where(h.tau > 0.0, fr_dielectric(-h.d_dot_n, h.ior), 0.0)
    return (1.0 - h.tau) * (1.0 - k), (1.0 - h.tau) * k + h.tau * fresnel, h.tau * (1.0 - fresnel)


def _spawn(
    h: _Hit, b: _Batch, weight: np.ndarray, keep: np.ndarray, direction: np.ndarray, inward: np.ndarray
) -> list[_Batch]:
    """The child batch of the rays with non-zero weight (empty list if none)."""
    keep = keep & np.any(weight != 0.0, axis=1)
    if not keep.any():
        return []
    return [
        _Batch(h.point[keep], direction[keep], weight[keep], b.pixel[keep], b.depth + 1, h.prim[keep], inward[keep])
    ]


def _children(h: _Hit, b: _Batch, weight: np.ndarray, w_r: np.ndarray, w_t: np.ndarray) -> list[_Batch]:
    """Reflected and refracted batches; a ray goes into its sphere when reflected inside / refracted in."""
    into = h.is_sphere & (h.d_dot_n > 0.0)
    reflected = _spawn(h, b, weight * w_r[:, None], np.ones_like(into), reflect(b.direction, h.normal), into)
    ok, wt = refract(-b.direction, h.normal, h.ior)
    entering = h.is_sphere & (h.d_dot_n < 0.0)
    refracted = _spawn(h, b, weight * w_t[:, None], ok & (w_t > 0.0), wt, entering)
    return reflected + refracted


def _shade(w: _World, b: _Batch, image: np.ndarray, rng: np.random.Generator | None) -> list[_Batch]:
    """Add this batch's sky and local contributions to `image`; return the batches it spawns."""
    prim, t = _nearest_hit(w, b)
    miss = prim == NO_PRIMITIVE
    np.add.at(image, b.pixel[miss], b.weight[miss] * _sky(w, b.direction[miss]))
    b, prim, t = b.take(~miss), prim[~miss], t[~miss]
    if len(t) == 0:
        return []
    h = _surface(w, b, prim, t)
    from_inside = h.is_sphere & (h.d_dot_n > 0.0)
    weight = b.weight * np.where(from_inside[:, None], beer_lambert(h.sigma, t[:, None]), 1.0)  # (12)
    w_local, w_r, w_t = _branch_weights(h)
    lw = weight * w_local[:, None]
    shaded = np.any(lw != 0.0, axis=1)
    if shaded.any():
        np.add.at(image, b.pixel[shaded], lw[shaded] * _local(w, _take_hit(h, shaded), rng, w.indirect))
    if b.depth >= w.max_bounces:
        return []  # depth max_bounces keeps only its local term
    return _children(h, b, weight, w_r, w_t)


def _take_hit(h: _Hit, mask: np.ndarray) -> _Hit:
    return _Hit(**{name: getattr(h, name)[mask] for name in h.__dataclass_fields__})


def _trace(
    w: _World, origins: np.ndarray, directions: np.ndarray, rng: np.random.Generator | None = None
) -> np.ndarray:
    """Radiance (N, 3) of unit rays; the tree is walked depth-first so at most 2 batches per depth wait."""
    n = len(origins)
    image = np.zeros((n, 3))
    stack = [
        _Batch(origins, directions, np.ones((n, 3)), np.arange(n), 0, np.full(n, NO_PRIMITIVE), np.zeros(n, bool))
    ]
    while stack:
        stack.extend(_shade(w, stack.pop(), image, rng))
    return image


# --------------------------------------------------------------------------- public entry points


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, not {seed!r}")
    return int(seed)


def _trace_chunks(w: _World, o: np.ndarray, d: np.ndarray, seed: int, sample: int) -> np.ndarray:
    """Radiance (N, 3) of unit rays in chunks of CHUNK, chunk c drawing from (seed, sample, TRACE, c)."""
    out = np.empty_like(d)
    for c, start in enumerate(range(0, len(d), CHUNK)):
        rng = _rng(seed, sample, STREAM_TRACE, c) if w.stochastic else None
        out[start : start + CHUNK] = _trace(w, o[start : start + CHUNK], d[start : start + CHUNK], rng)
    return out


def trace_rays(
    scene: Scene, origins: np.ndarray, directions: np.ndarray, time: float = 0.0, seed: int = 0
) -> np.ndarray:
    """Linear radiance (N, 3) along rays O + t d (directions are normalised here), lights at `time`.

    Spherical lights and indirect light are sampled once per evaluation from `seed` (sample 0 of
    the module docstring's scheme); without them the result does not depend on the seed.
    """
    seed = _check_seed(seed)
    o = np.asarray(origins, float).reshape(-1, 3)
    d = _normalize(np.asarray(directions, float).reshape(-1, 3))
    o = np.broadcast_to(o, d.shape)
    return _trace_chunks(_world(scene, time), o, d, seed, 0)


def render_reference(scene: Scene, time: float = 0.0, spp: int = 1, seed: int = 0) -> np.ndarray:
    """The image (H, W, 3), float64 linear radiance, row 0 = top, per docs/model.md.

    spp == 1: one ray through each pixel centre (still sampling spherical lights and indirect
    light, if the scene has them).  spp > 1: the mean of spp passes, pass s through the jittered
    points (i + xi_1, j + xi_2), xi uniform in [0, 1)^2 from (seed, s, JITTER, 0).
    """
    if isinstance(spp, bool) or not isinstance(spp, (int, np.integer)) or spp < 1:
        raise ValueError(f"spp must be a positive integer, not {spp!r}")
    seed = _check_seed(seed)
    width, height = scene.render.width, scene.render.height
    w = _world(scene, time)
    if spp == 1:
        d = _normalize(primary_rays(scene.camera, width, height))  # normalised again, as trace_rays does
        o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
        return _trace_chunks(w, o, d, seed, 0).reshape(height, width, 3)
    total = np.zeros((height * width, 3))
    for s in range(int(spp)):
        xi = _rng(seed, s, STREAM_JITTER, 0).random((height * width, 2))
        d = _normalize(jittered_rays(scene.camera, width, height, xi))
        o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
        total += _trace_chunks(w, o, d, seed, s)
    return (total / spp).reshape(height, width, 3)


def primary_hits(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Which primitive each pixel's primary ray hits (-1: sky) and at what distance (-1: sky), (H, W) each."""
    width, height = scene.render.width, scene.render.height
    d = primary_rays(scene.camera, width, height)
    o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
    w = _world(scene, 0.0)
    n = len(d)
    batch = _Batch(o, d, np.ones((n, 3)), np.arange(n), 0, np.full(n, NO_PRIMITIVE), np.zeros(n, bool))
    ids, t = _nearest_hit(w, batch)
    t = np.where(ids == NO_PRIMITIVE, -1.0, t)
    return ids.reshape(height, width), t.reshape(height, width)
