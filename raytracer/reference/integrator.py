"""The integrator: the ray tree of docs/model.md and the entry points; the twin of
shaders/lib/integrator.glsl.

L = (1-tau)(1-k) local + [(1-tau)k + tau F] L_r + tau(1-F) L_t is linear in L_r and L_t, so it is
evaluated as a stack of ray batches, each ray carrying the RGB weight of its path and its pixel;
every local term and sky hit is scatter-added as weight * contribution.  Only rays of exactly zero
weight are pruned.  Rays are traced in chunks of CHUNK, chunk c of sample s drawing its random
numbers from (seed, s, STREAM_TRACE, c) (see `sampling`): a deterministic image does not depend on
CHUNK, and `render_reference(spp=1)` equals `trace_rays` of the pixel-centre rays with the same seed.
"""

from __future__ import annotations

import numpy as np

from ..core.scene import Scene
from .camera import jittered_rays, primary_rays
from .lights import local_term
from .physics import beer_lambert, fr_dielectric, fr_schlick, reflect, refract_dir
from .query import Batch, closest_hit
from .sampling import STREAM_JITTER, STREAM_TRACE, rng
from .sky import sky
from .surface import Surface, spawn_origin, surface_at
from .vectors import normalize
from .world import NO_PRIMITIVE, World, world_at

CHUNK = 65536  # primary rays traced together; bounds memory at any resolution


def reflectances(s: Surface, dn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Schlick k at cos = |dn| (0 where k_r = 0) and Fresnel F (8)-(11) (0 where tau = 0) at surface s."""
    k = np.where(s.kr > 0.0, fr_schlick(s.kr, np.abs(dn)), 0.0)
    # a thin wall is entered from whichever side the ray comes (glTF KHR_materials_transmission): F at |d.n|
    fresnel = np.where(s.tau > 0.0, fr_dielectric(np.where(s.thin, np.abs(dn), -dn), s.ior), 0.0)
    return k, fresnel


def branch_weights(s: Surface, dn: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(1-tau)(1-k), (1-tau)k + tau F, tau(1-F) at surface s hit with dn = d.n: Schlick k at
    cos = |dn| and Fresnel F (8)-(11)."""
    k, fresnel = reflectances(s, dn)
    return (1.0 - s.tau) * (1.0 - k), (1.0 - s.tau) * k + s.tau * fresnel, s.tau * (1.0 - fresnel)


def _spawn(
    h: Surface, b: Batch, weight: np.ndarray, keep: np.ndarray, direction: np.ndarray, inward: np.ndarray
) -> Batch | None:
    """The child batch of the rays with non-zero weight (None if none)."""
    keep = keep & np.any(weight != 0.0, axis=1)
    if not keep.any():
        return None
    origin = spawn_origin(h, direction)[keep]
    return Batch(origin, direction[keep], weight[keep], b.pixel[keep], b.depth + 1, h.prim[keep], inward[keep])


def child_rays(
    h: Surface, b: Batch, weight: np.ndarray, w_r: np.ndarray, w_t: np.ndarray
) -> tuple[Batch | None, Batch | None]:
    """(reflected, refracted) batches of the rays of non-zero weight; a ray goes into its sphere when
    reflected inside / refracted in.  `weight` is the path weight after this segment's (12)."""
    into = h.is_sphere & (h.d_dot_n > 0.0)
    reflected = _spawn(h, b, weight * w_r[:, None], np.ones_like(into), reflect(b.direction, h.normal), into)
    ok, wt = refract_dir(-b.direction, h.normal, h.ior)
    ok = np.where(h.thin, True, ok)  # thin-walled: the transmitted ray goes on in the same direction
    wt = np.where(h.thin[:, None], b.direction, wt)
    entering = h.is_sphere & (h.d_dot_n < 0.0)
    refracted = _spawn(h, b, weight * w_t[:, None], ok & (w_t > 0.0), wt, entering)
    return reflected, refracted


def segment_attenuation(h: Surface) -> np.ndarray:
    """(M, 3) the factor (12) of the segments ending at h: exp(-sigma t) on a sphere or mesh seen from inside,
    else 1."""
    from_inside = (h.is_sphere | h.is_mesh) & (h.d_dot_n > 0.0)
    return np.where(from_inside[:, None], beer_lambert(h.sigma, h.t[:, None]), 1.0)


def _shade(world: World, b: Batch, image: np.ndarray, generator: np.random.Generator | None) -> list[Batch]:
    """Add this batch's sky and local contributions to `image`; return the batches it spawns."""
    prim, t = closest_hit(world, b)
    miss = prim == NO_PRIMITIVE
    np.add.at(image, b.pixel[miss], b.weight[miss] * sky(b.direction[miss], world.sky))
    b, prim, t = b.take(~miss), prim[~miss], t[~miss]
    if len(t) == 0:
        return []
    h = surface_at(world, b, prim, t)
    weight = b.weight * segment_attenuation(h)  # (12)
    w_local, w_r, w_t = branch_weights(h, h.d_dot_n)
    lw = weight * w_local[:, None]
    shaded = np.any(lw != 0.0, axis=1)
    if shaded.any():
        np.add.at(image, b.pixel[shaded], lw[shaded] * local_term(world, h.take(shaded), generator, world.indirect))
    if b.depth >= world.max_bounces:
        return []  # depth max_bounces keeps only its local term
    return [c for c in child_rays(h, b, weight, w_r, w_t) if c is not None]


def _trace(
    world: World, origins: np.ndarray, directions: np.ndarray, generator: np.random.Generator | None = None
) -> np.ndarray:
    """Radiance (N, 3) of unit rays; the tree is walked depth-first so at most 2 batches per depth wait."""
    image = np.zeros((len(origins), 3))
    stack = [Batch.primary(origins, directions)]
    while stack:
        stack.extend(_shade(world, stack.pop(), image, generator))
    return image


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, not {seed!r}")
    return int(seed)


def _trace_chunks(world: World, o: np.ndarray, d: np.ndarray, seed: int, sample: int) -> np.ndarray:
    """Radiance (N, 3) of unit rays in chunks of CHUNK, chunk c drawing from (seed, sample, TRACE, c)."""
    out = np.empty_like(d)
    for c, start in enumerate(range(0, len(d), CHUNK)):
        generator = rng(seed, sample, STREAM_TRACE, c) if world.stochastic else None
        out[start : start + CHUNK] = _trace(world, o[start : start + CHUNK], d[start : start + CHUNK], generator)
    return out


def trace_rays(
    scene: Scene, origins: np.ndarray, directions: np.ndarray, time: float = 0.0, seed: int = 0
) -> np.ndarray:
    """Linear radiance (N, 3) along rays O + t d (directions are normalised here), lights at `time`.

    Spherical lights and indirect light are sampled once per evaluation from `seed` (sample 0);
    without them the result does not depend on the seed.
    """
    seed = _check_seed(seed)
    o = np.asarray(origins, float).reshape(-1, 3)
    d = normalize(np.asarray(directions, float).reshape(-1, 3))
    o = np.broadcast_to(o, d.shape)
    return _trace_chunks(world_at(scene, time), o, d, seed, 0)


def render_reference(scene: Scene, time: float = 0.0, spp: int = 1, seed: int = 0, first_sample: int = 0) -> np.ndarray:
    """The image (H, W, 3), float64 linear radiance, row 0 = top, per docs/model.md.

    spp == 1: one ray through each pixel centre (still sampling spherical lights and indirect
    light, if the scene has them).  spp > 1: the mean of spp passes, pass s through the jittered
    points (i + xi_1, j + xi_2), xi uniform in [0, 1)^2 from (seed, s, JITTER, 0).  `first_sample` S:
    the mean of passes S..S+spp-1 of the image of S+spp samples (jittered unless S + spp == 1).
    """
    if isinstance(spp, bool) or not isinstance(spp, (int, np.integer)) or spp < 1:
        raise ValueError(f"spp must be a positive integer, not {spp!r}")
    if isinstance(first_sample, bool) or not isinstance(first_sample, (int, np.integer)) or first_sample < 0:
        raise ValueError(f"first_sample must be a non-negative integer, not {first_sample!r}")
    first = int(first_sample)
    seed = _check_seed(seed)
    width, height = scene.render.width, scene.render.height
    world = world_at(scene, time)
    if first + spp == 1:
        d = normalize(primary_rays(scene.camera, width, height))  # normalised again, as trace_rays does
        o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
        return _trace_chunks(world, o, d, seed, 0).reshape(height, width, 3)
    total = np.zeros((height * width, 3))
    for s in range(first, first + int(spp)):
        xi = rng(seed, s, STREAM_JITTER, 0).random((height * width, 2))
        d = normalize(jittered_rays(scene.camera, width, height, xi))
        o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
        total += _trace_chunks(world, o, d, seed, s)
    return (total / spp).reshape(height, width, 3)


def primary_hits(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Which primitive each pixel's primary ray hits (-1: sky) and at what distance (-1: sky), (H, W) each."""
    width, height = scene.render.width, scene.render.height
    d = primary_rays(scene.camera, width, height)
    o = np.broadcast_to(np.asarray(scene.camera.position, float), d.shape)
    ids, t = closest_hit(world_at(scene, 0.0), Batch.primary(o, d))
    t = np.where(ids == NO_PRIMITIVE, -1.0, t)
    return ids.reshape(height, width), t.reshape(height, width)
