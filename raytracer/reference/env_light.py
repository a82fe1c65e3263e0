"""Image-based lighting: the twin of shaders/lib/env_light.glsl (docs/model.md, "Image-based lighting").

A diffuse surface with [sky] light = true adds to its irradiance the estimate of

    (1/pi) integral T(w) Le(w) max(n_f . w, 0) dw,    Le = intensity * E   (local = rho * irradiance)

from two samples combined by multiple importance sampling (Veach 1997, the power heuristic):
    w_1 from the map's piecewise-constant distribution, pdf p_m(w) = p(u, v) / (2 pi^2 sin theta);
    w_2 cosine-distributed about n_f, pdf p_c(w) = max(n_f . w, 0) / pi;
    estimate = f(w_1)/p_m(w_1) * p_m^2/(p_m^2 + p_c^2) at w_1  +  f(w_2)/p_c(w_2) * p_c^2/(p_m^2 + p_c^2) at w_2,
f = (1/pi) T Le max(n_f . w, 0).  STRATEGY_MAP and STRATEGY_COSINE keep one sample with weight 1 (for the tests
and the benchmark's comparison).  Each row draws six numbers: the row, the column, the offsets in the texel,
then the two of the cosine sample, in that order (as the shader calls rand()).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.environment import STRATEGY_MAP, STRATEGY_MIS, SamplingTables
from .environment import EnvFrame, env_uv, environment, texel_of, uv_to_dir
from .query import shadow_transmittance
from .sampling import cosine_direction
from .surface import Surface, spawn_origin
from .vectors import dot

SHADOW_DISTANCE = 1e30  # a segment to the sky: as far as the shader's NO_HIT


def sample_map(tables: SamplingTables, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(u, v, i, j) of xi (N, 4): row j with cdf_m[j] <= xi_0 < cdf_m[j+1], column i of that row likewise from xi_1,
    then u = (i + xi_2) / W, v = (j + xi_3) / H (uniform inside the texel)."""
    h, w = tables.shape
    j = np.clip(np.searchsorted(tables.marginal_cdf, xi[:, 0], side="right") - 1, 0, h - 1)
    # every row's CDF in [0, 1], shifted by 2 per row: one increasing array, one search for all rows
    flat = (tables.conditional_cdf + 2.0 * np.arange(h)[:, None]).ravel()
    i = np.searchsorted(flat, xi[:, 1] + 2.0 * j, side="right") - 1 - j * (w + 1)
    i = np.clip(i, 0, w - 1)
    return (i + xi[:, 2]) / w, (j + xi[:, 3]) / h, i, j


def pdf_uv(tables: SamplingTables, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """p(u, v) on texel (i, j) from the stored CDFs: (cdf_m[j+1] - cdf_m[j]) H (cdf_c[j, i+1] - cdf_c[j, i]) W."""
    h, w = tables.shape
    m, c = tables.marginal_cdf, tables.conditional_cdf
    return (m[j + 1] - m[j]) * h * (c[j, i + 1] - c[j, i]) * w


def pdf_direction(env: EnvFrame, d: np.ndarray) -> np.ndarray:
    """p_m(d) = p(u, v) / (2 pi^2 sin theta) of unit rows d (0 at the poles, where sin theta = 0)."""
    tables = env.map.tables()
    h, w = tables.shape
    u, v = env_uv(d, env.cos_r, env.sin_r)
    i, j = texel_of(u, v, w, h)
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - d[:, 1] * d[:, 1]))  # the rotation is about y: theta is d's
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sin_theta > 0.0, pdf_uv(tables, i, j) / (2.0 * math.pi**2 * sin_theta), 0.0)


def power_heuristic(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a^2 / (a^2 + b^2) (Veach's power heuristic, beta = 2); 0 where both are 0."""
    a2, b2 = a * a, b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a2 + b2 > 0.0, a2 / (a2 + b2), 0.0)


@dataclass(frozen=True)
class EnvSample:
    """One strategy's sample at each row: direction, Le, pdf of its strategy, the other pdf, cos, T, MIS weight,
    and its term (its share of the irradiance: T Le cos / (pi pdf) * weight; 0 where cos <= 0)."""

    direction: np.ndarray  # (N, 3)
    radiance: np.ndarray  # (N, 3) intensity * E(w)
    pdf: np.ndarray  # (N,) pdf of the strategy that drew it
    other_pdf: np.ndarray  # (N,) pdf of the other strategy at w
    cos: np.ndarray  # (N,) n_f . w
    transmittance: np.ndarray  # (N, 3) T (0 where no shadow ray was traced)
    weight: np.ndarray  # (N,) MIS weight (1 for a strategy alone)
    term: np.ndarray  # (N, 3)


def env_samples(
    world, h: Surface, n_f: np.ndarray, generator: np.random.Generator, strategy: int = STRATEGY_MIS
) -> tuple[EnvSample, EnvSample]:
    """The map's and the cosine sample at the rows of h (six random numbers a row)."""
    env: EnvFrame = world.sky.environment
    tables = env.map.tables()
    n = len(h.t)
    xi = generator.random((n, 6))
    u, v, i, j = sample_map(tables, xi[:, :4])
    w1 = uv_to_dir(u, v, env.cos_r, env.sin_r)
    sin1 = np.sin(math.pi * v)
    with np.errstate(divide="ignore", invalid="ignore"):
        pm1 = np.where(sin1 > 0.0, pdf_uv(tables, i, j) / (2.0 * math.pi**2 * sin1), 0.0)
    w2 = cosine_direction(n_f, xi[:, 4:6])  # the cosine sample, as sampling.sample_cosine forms it
    samples = []
    for w_dir, is_map in ((w1, True), (w2, False)):
        cos = dot(n_f, w_dir)
        pc = np.maximum(cos, 0.0) / math.pi
        pm = pm1 if is_map else pdf_direction(env, w_dir)
        pdf, other = (pm, pc) if is_map else (pc, pm)
        used = strategy == STRATEGY_MIS or (strategy == STRATEGY_MAP) == is_map
        weight = power_heuristic(pdf, other) if strategy == STRATEGY_MIS else np.ones(n)
        lit = used & (cos > 0.0) & (pdf > 0.0)
        trans = np.zeros((n, 3))
        if lit.any():
            inward = dot(h.normal[lit], w_dir[lit]) < 0.0
            origin = spawn_origin(h.take(lit), w_dir[lit])
            dist = np.full(int(lit.sum()), SHADOW_DISTANCE)
            trans[lit] = shadow_transmittance(world, origin, w_dir[lit], dist, h.prim[lit], inward)
        le = environment(w_dir, env)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(lit, cos / (math.pi * np.where(lit, pdf, 1.0)) * weight, 0.0)
        term = trans * le * scale[:, None]
        samples.append(EnvSample(w_dir, le, pdf, other, cos, trans, np.where(used, weight, 0.0), term))
    return samples[0], samples[1]


def env_irradiance(
    world, h: Surface, n_f: np.ndarray, generator: np.random.Generator, strategy: int = STRATEGY_MIS
) -> np.ndarray:
    """(N, 3) the estimate of (1/pi) integral T Le max(n_f . w, 0) dw at the rows of h."""
    a, b = env_samples(world, h, n_f, generator, strategy)
    return a.term + b.term
