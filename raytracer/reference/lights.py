"""Lights: local = rho (ambient + sum_l T_l color_l max(0, n_f . w_l) [+ one-bounce indirect]), no
distance fall-off; the twin of shaders/lib/lights.glsl (docs/model.md, "Local term", "Sampling")."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .physics import beer_lambert
from .query import Batch, closest_hit, shadow_transmittance
from .sampling import basis, sample_cosine
from .sky import sky
from .surface import Surface, spawn_origin, surface_at
from .vectors import dot, normalize
from .world import NO_PRIMITIVE, World


def light_point(center: np.ndarray, radius: float, p: np.ndarray, generator: np.random.Generator) -> np.ndarray:
    """Per row of p, a point uniform on the disc (centre, radius) perpendicular to centre - p."""
    with np.errstate(invalid="ignore", divide="ignore"):  # p at the centre: NaN, i.e. unlit
        axis = normalize(center - p)
        b1, b2 = basis(axis)
    xi = generator.random((len(p), 2))
    r = radius * np.sqrt(xi[:, 0])
    phi = 2.0 * math.pi * xi[:, 1]
    return center + (r * np.cos(phi))[:, None] * b1 + (r * np.sin(phi))[:, None] * b2


@dataclass(frozen=True)
class LightSample:
    """Light l seen from the rows of a surface: the point evaluated, n_f.ω_l, and T_l color_l n_f.ω_l where lit."""

    point: np.ndarray  # (N, 3) the light's position, or the point q on its disc (radius > 0)
    cos: np.ndarray  # (N,) n_f . ω_l
    lit: np.ndarray  # (N,) bool: cos > 0, so a shadow ray is traced
    transmittance: np.ndarray  # (n_lit, 3) T_l of the lit rows' shadow segments
    term: np.ndarray  # (n_lit, 3) T_l color_l cos of the lit rows


def facing_normal(h: Surface) -> np.ndarray:
    """n_f: the outward normal, flipped to face the ray."""
    return np.where((h.d_dot_n < 0.0)[:, None], h.normal, -h.normal)


def light_sample(
    world: World, h: Surface, n_f: np.ndarray, light: int, generator: np.random.Generator | None
) -> LightSample:
    """Light `light` at the rows of h: a point q on its disc if its radius is > 0 (two random numbers a
    row), ω_l toward it, and for the rows with n_f.ω_l > 0 the shadow transmittance and the term."""
    pos, color, radius = world.light_pos[light], world.light_color[light], world.light_radius[light]
    if radius > 0.0:
        pos = light_point(pos, float(radius), h.point, generator)  # type: ignore[arg-type]
    to_light = pos - h.point
    dist = np.sqrt(dot(to_light, to_light))
    with np.errstate(invalid="ignore", divide="ignore"):
        omega = to_light / dist[:, None]
    cos = dot(n_f, omega)
    lit = cos > 0.0  # no shadow ray for lights behind the facing normal
    inward = dot(h.normal[lit], omega[lit]) < 0.0
    origin = spawn_origin(h.take(lit), omega[lit])  # meshes: pbrt-v4's offset point, toward the light
    trans = shadow_transmittance(world, origin, omega[lit], dist[lit], h.prim[lit], inward)
    point = np.broadcast_to(pos, h.point.shape)
    return LightSample(point, cos, lit, trans, trans * color * cos[lit][:, None])


def local_term(
    world: World, h: Surface, generator: np.random.Generator | None = None, indirect: bool = False
) -> np.ndarray:
    """local = rho ⊙ (ambient + Σ_l T_l color_l max(0, n_f.ω_l) [+ L_1]).

    A light of radius R > 0 is evaluated toward a point q uniform on its disc (one per row); with
    `indirect` the irradiance gains L_1 along one cosine-distributed direction about n_f.
    """
    n_f = facing_normal(h)
    light = np.broadcast_to(world.ambient, h.point.shape).copy()
    lifted = replace(h, point=h.shadow_point)  # shadow rays: from the terminator offset on smooth meshes
    for index in range(len(world.light_pos)):
        sample = light_sample(world, lifted, n_f, index, generator)
        light[sample.lit] += sample.term
    env = world.sky.environment
    if env is not None and env.light:  # image-based lighting (reference/env_light.py), before indirect light
        from .env_light import env_irradiance

        light += env_irradiance(world, h, n_f, generator, env.strategy)  # type: ignore[arg-type]
    if indirect:
        light += indirect_light(world, h, n_f, generator)  # type: ignore[arg-type]
    return h.color * light


def indirect_ray(h: Surface, n_f: np.ndarray, generator: np.random.Generator) -> Batch:
    """The rays of L_1: from each hit point along ω cosine-distributed about n_f (two random numbers a row).

    ω is on the n_f side, so the ray goes into P's own sphere exactly when P was hit from inside
    (same-primitive rule, as for the reflected ray).
    """
    n = len(h.t)
    omega = sample_cosine(n_f, generator)
    into = h.is_sphere & (h.d_dot_n > 0.0)
    return Batch(spawn_origin(h, omega), omega, np.ones((n, 3)), np.arange(n), 0, h.prim, into)


def indirect_light(world: World, h: Surface, n_f: np.ndarray, generator: np.random.Generator) -> np.ndarray:
    """L_1(P, ω), ω cosine-distributed about n_f: sky(ω) on a miss, else the local term (no indirect)
    of the surface hit, times exp(-σ t) if that is a sphere seen from inside."""
    b = indirect_ray(h, n_f, generator)
    omega, n = b.direction, len(b.pixel)
    prim, t = closest_hit(world, b)
    miss = prim == NO_PRIMITIVE
    out = np.empty((n, 3))
    out[miss] = sky(omega[miss], world.sky)
    hit = ~miss
    if hit.any():
        hh = surface_at(world, b.take(hit), prim[hit], t[hit])
        from_inside = (hh.is_sphere | hh.is_mesh) & (hh.d_dot_n > 0.0)
        atten = np.where(from_inside[:, None], beer_lambert(hh.sigma, hh.t[:, None]), 1.0)
        out[hit] = atten * local_term(world, hh, generator, indirect=False)
    return out
