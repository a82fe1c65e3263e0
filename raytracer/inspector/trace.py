"""The ray tree of one pixel traced with the float64 reference's own functions (docs/model.md, "The
ray inspector"): every node's terms come from raytracer/reference, nothing is derived again here."""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np

from ..core.pruning import prune_weight
from ..core.scene import Scene, Vec3
from ..errors import UserError
from ..reference.camera import primary_rays
from ..reference.integrator import branch_weights, child_rays, reflectances, segment_attenuation
from ..reference.lights import facing_normal, indirect_ray, light_sample
from ..reference.physics import fr_dielectric_terms
from ..reference.query import Batch, closest_hit, shadow_transmittance
from ..reference.sampling import STREAM_TRACE, rng
from ..reference.sky import sky
from ..reference.surface import Surface, spawn_origin, surface_at
from ..reference.vectors import normalize
from ..reference.world import NO_PRIMITIVE, World, world_at
from .tree import (
    MAX_RAYS,
    SEED,
    EnvLookup,
    EnvSampleTerm,
    Hit,
    LightTerm,
    LocalTerm,
    MeshMaterialHit,
    RayNode,
    RayTree,
    _v,
)


def env_lookup(world: World, direction: np.ndarray) -> EnvLookup | None:
    """The environment map's (u, v), texel and E along one escaping direction (1, 3); None without a map."""
    env = world.sky.environment
    if env is None:
        return None
    from ..reference.environment import env_uv, env_value, texel_of

    u, v = env_uv(direction, env.cos_r, env.sin_r)
    i, j = texel_of(u, v, env.map.width, env.map.height)
    value = env_value(u, v, env)[0]
    return EnvLookup((float(u[0]), float(v[0])), (int(i[0]), int(j[0])), _v(value))


def object_name(world: World, prim: int) -> str:
    """The hit's object as the panel and the scene file's order name it."""
    if prim >= world.mesh_base:
        return f"mesh[{int(world.mesh.mesh.face_mesh[prim - world.mesh_base])}]"  # type: ignore[union-attr]
    return f"sphere[{prim}]" if prim < world.n_spheres else f"plane[{prim - world.n_spheres}]"


def _unused_transmittance(world: World, h: Surface, light: np.ndarray) -> Vec3:
    """T_l of a light behind the surface (n_f.ω_l <= 0), which the model never traces (its term is 0): the
    reference's shadow_transmittance of the segment to it, so the format's field always holds a colour."""
    to_light = light - h.point[0]
    dist = float(np.sqrt(to_light @ to_light))
    omega = (to_light / dist)[None]
    inward = (h.normal[:1] * omega).sum(axis=1) < 0.0
    origin = spawn_origin(h.take(np.array([True])), omega)  # as light_sample: meshes' offset point
    return _v(shadow_transmittance(world, origin, omega, np.array([dist]), h.prim[:1], inward)[0])


def material_hit(world: World, h: Surface, prim: int) -> MeshMaterialHit | None:
    """A mesh hit's file material: name, index in its mesh, uv, texel and rho (reference/material.py)."""
    table = None if prim < world.mesh_base else world.mesh.mesh.materials  # type: ignore[union-attr]
    if table is None:
        return None
    from ..reference.material import mesh_texel, mesh_uv

    face = np.array([prim - world.mesh_base])
    k = table.face_material[face]
    mw = world.mesh.mesh  # type: ignore[union-attr]
    corners = mw.faces[face]
    v = mw.vertices[corners[0]]
    bary = _barycentrics(v, h.point[0])
    uv = mesh_uv(table, corners, bary[None])
    texel = mesh_texel(table, k, uv)[0] if table.layer[k[0]] >= 0 else None
    first = int(np.flatnonzero(table.mesh == table.mesh[k[0]])[0])
    return MeshMaterialHit(
        table.names[int(k[0])],
        int(k[0]) - first,
        (float(uv[0, 0]), float(uv[0, 1])),
        None if texel is None else _v(texel),
        _v(h.color[0]),
    )


def _barycentrics(v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(b0, b1, b2) of point p in triangle v (3, 3), least squares (p lies on it)."""
    m = np.stack([v[1] - v[0], v[2] - v[0]], axis=1)
    b12 = np.linalg.lstsq(m, p - v[0], rcond=None)[0]
    return np.array([1.0 - b12.sum(), b12[0], b12[1]])


def triangle_index(world: World, prim: int) -> int | None:
    """A mesh hit's triangle: its index in its mesh's world_faces() (None for spheres and planes)."""
    if prim < world.mesh_base:
        return None
    _, k = world.mesh.mesh.face_triangle(np.array(prim - world.mesh_base))  # type: ignore[union-attr]
    return int(k)


class _Tracer:
    """Walks one ray's tree with the reference's functions, in `_trace`'s order (refracted child first)."""

    def __init__(self, world: World, generator: np.random.Generator | None, threshold: float) -> None:
        self.world, self.generator, self.threshold = world, generator, threshold
        self.count = 0

    def _count(self) -> None:
        self.count += 1
        if self.count > MAX_RAYS:
            raise UserError(f"inspect: the tree has more than {MAX_RAYS} rays; lower max_bounces")

    def _local(
        self,
        h: Surface,
        generator: np.random.Generator | None,
        indirect: bool,
        lw: np.ndarray,
        depth: int,
        pruned: bool,
    ) -> tuple[LocalTerm, np.ndarray, tuple[RayNode, ...]]:
        """reference.local_term at the one hit of h, taken apart in its order with light_sample (and
        indirect_ray): the LocalTerm, the direct part ρ ⊙ (ambient + Σ_l T_l color_l n_f.ω_l), and the
        node of the L_1 ray when `indirect` (its weight lw ⊙ ρ: L_1 enters the pixel through ρ ⊙ L_1)."""
        world = self.world
        n_f = facing_normal(h)
        irradiance = np.broadcast_to(world.ambient, h.point.shape).copy()
        lights = []
        lifted = replace(h, point=h.shadow_point)  # as local_term: the terminator offset on smooth meshes
        for index in range(len(world.light_pos)):
            s = light_sample(world, lifted, n_f, index, generator)
            irradiance[s.lit] += s.term
            lit = bool(s.lit[0])
            term = h.color[0] * s.term[0] if lit else np.zeros(3)
            transmittance = _v(s.transmittance[0]) if lit else _unused_transmittance(world, lifted, s.point[0])
            lights.append(LightTerm(index, float(s.cos[0]), transmittance, _v(term), _v(s.point[0])))
        env_terms: tuple[EnvSampleTerm, ...] = ()
        env = world.sky.environment
        if env is not None and env.light:  # local_term's image-based lighting, before L_1 (its random numbers)
            from ..reference.env_light import env_samples

            samples = env_samples(world, h, n_f, generator, env.strategy)  # type: ignore[arg-type]
            for name, s in zip(("map", "cosine"), samples, strict=True):
                irradiance += s.term
                env_terms += (
                    EnvSampleTerm(name, _v(s.direction[0]), _v(s.radiance[0]), float(s.pdf[0]),
                                  _v(s.transmittance[0]), float(s.weight[0]), _v(h.color[0] * s.term[0])),
                )  # fmt: skip
        direct = h.color * irradiance  # local_term's last step, without L_1
        children: tuple[RayNode, ...] = ()
        total = direct
        if indirect:
            b = indirect_ray(h, n_f, generator)  # type: ignore[arg-type]
            node, l1 = self._indirect(b, lw * h.color, depth + 1, pruned, generator)
            total = h.color * (irradiance + l1)  # local_term: light += indirect_light(...); rho * light
            children = (node,)
        return LocalTerm(_v(h.color[0] * world.ambient), _v(total[0]), tuple(lights), env_terms), direct, children

    def _indirect(
        self, b: Batch, weight: np.ndarray, depth: int, pruned: bool, generator: np.random.Generator | None
    ) -> tuple[RayNode, np.ndarray]:
        """The L_1 ray of reference.indirect_light as a node, and L_1 (1, 3): sky(ω) on a miss, else the
        local term without indirect light of the surface hit, times (12) if seen from inside."""
        self._count()
        common = {"kind": "indirect", "depth": depth, "origin": _v(b.origin[0]), "direction": _v(b.direction[0])}
        common |= {"weight": _v(weight[0]), "gpu_pruned": pruned}
        prim, t = closest_hit(self.world, b)
        if prim[0] == NO_PRIMITIVE:
            l1 = sky(b.direction, self.world.sky)
            lookup = env_lookup(self.world, b.direction)
            node = RayNode(**common, sky=_v(l1[0]), hit=None, contribution=_v(weight[0] * l1[0]), environment=lookup)
            return node, l1
        h = surface_at(self.world, b, prim, t)
        attenuation = segment_attenuation(h)  # (12)
        local, direct, _ = self._local(h, generator, False, weight, depth, pruned)
        l1 = attenuation * direct
        hit = self._hit(h, prim[0], attenuation[0], branch_weights(h, h.d_dot_n), local)
        return RayNode(**common, sky=None, hit=hit, contribution=_v(weight[0] * l1[0])), l1

    def node(self, b: Batch, kind: str, pruned: bool) -> RayNode:
        """The node of the one ray in b and its subtree, as reference.integrator._shade treats it."""
        self._count()
        world = self.world
        common = {"kind": kind, "depth": b.depth, "origin": _v(b.origin[0]), "direction": _v(b.direction[0])}
        common |= {"weight": _v(b.weight[0]), "gpu_pruned": pruned}
        prim, t = closest_hit(world, b)
        if prim[0] == NO_PRIMITIVE:
            radiance = sky(b.direction, world.sky)
            contribution = _v(b.weight[0] * radiance[0])
            return RayNode(**common, sky=_v(radiance[0]), hit=None, contribution=contribution,
                           environment=env_lookup(world, b.direction))  # fmt: skip
        h = surface_at(world, b, prim, t)
        attenuation = segment_attenuation(h)  # (12)
        weight = b.weight * attenuation
        w_local, w_r, w_t = branch_weights(h, h.d_dot_n)
        lw = weight * w_local[:, None]
        shaded = bool(np.any(lw != 0.0))
        # The reference evaluates the local term only where it counts; elsewhere it is shown from a copy of
        # the generator, so the rest of the tree draws the random numbers the reference draws.
        generator = self.generator if shaded or self.generator is None else copy.deepcopy(self.generator)
        local, direct, children = self._local(h, generator, world.indirect, lw, b.depth, pruned)
        contribution = lw[0] * direct[0] if shaded else np.zeros(3)
        hit = self._hit(h, prim[0], attenuation[0], (w_local, w_r, w_t), local)
        if b.depth < world.max_bounces:  # depth max_bounces keeps only its local term
            reflected, refracted = child_rays(h, b, weight, w_r, w_t)
            later: list[RayNode] = []
            if refracted is not None:  # _trace pops the refracted batch first: its random numbers come first
                later.append(self.node(refracted, "refracted", pruned or self._prunes(refracted)))
            if reflected is not None:
                later.insert(0, self.node(reflected, "reflected", pruned or self._prunes(reflected)))
            children = children + tuple(later)
        return RayNode(**common, sky=None, hit=hit, contribution=_v(contribution), children=children)

    def _hit(self, h: Surface, prim: int, attenuation: np.ndarray, weights: tuple, local: LocalTerm) -> Hit:
        dn = float(h.d_dot_n[0])
        has_inside = bool(h.is_sphere[0] or (h.is_mesh[0] and h.tau[0] > 0.0))
        # planes and opaque meshes are two-sided (docs/model.md): the side the ray sees is its outside
        side_dn = h.d_dot_n if has_inside else -np.abs(h.d_dot_n)
        f = fr_dielectric_terms(-side_dn, h.ior)  # (8)-(11) as fr_dielectric forms them
        k, fresnel = reflectances(h, h.d_dot_n)
        entering = float(side_dn[0]) < 0.0
        ior = float(h.ior[0])
        sin2 = float(f.sin2_t[0])
        tir = sin2 >= 1.0  # (11): fr_dielectric's F = 1 and refract_dir's "no ray" there
        interface = ior != 1.0  # fr_dielectric: exactly 0 when eta == 1 (no interface), so (8) and (9) too
        rs = None if tir else float(f.r_perp[0] ** 2) if interface else 0.0
        rp = None if tir else float(f.r_parl[0] ** 2) if interface else 0.0
        return Hit(
            object=object_name(self.world, prim),
            prim=int(prim),
            t=float(h.t[0]),
            point=_v(h.point[0]),
            normal=_v(h.normal[0]),
            inside=has_inside and dn > 0.0,
            cos_i=float(f.cos_i[0]),
            n1=1.0 if entering else ior,
            n2=ior if entering else 1.0,
            sin2_theta_t=sin2,
            tir=tir,
            cos_t=None if tir else float(f.cos_t[0]),
            rs=rs,
            rp=rp,
            fresnel=float(fresnel[0]),
            schlick=float(k[0]),
            beer_lambert=_v(attenuation),
            w_local=float(weights[0][0]),
            w_reflect=float(weights[1][0]),
            w_refract=float(weights[2][0]),
            local=local,
            triangle=triangle_index(self.world, prim),
            material=material_hit(self.world, h, prim),
        )

    def _prunes(self, b: Batch) -> bool:
        """worthTracing's test, negated: the GPU does not trace a child whose largest weight is below uPruneWeight."""
        return bool(np.max(b.weight[0]) < self.threshold)


def inspect_scene(scene: Scene, x: int, y: int, time: float = 0.0) -> RayTree:
    """The ray tree of pixel (x, y) (row 0 at the top) of `scene` as its [render] and [camera] say."""
    width, height = scene.render.width, scene.render.height
    for name, value, size in (("x", x, width), ("y", y, height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise UserError(f"inspect: {name}: must be an integer pixel coordinate, got {value!r}")
        if not 0 <= value < size:
            raise UserError(f"inspect: pixel ({x}, {y}) is outside the {width}x{height} image")
    world = world_at(scene, time)
    d = normalize(primary_rays(scene.camera, width, height)[y * width + x][None, :])  # as render_reference
    o = np.asarray(scene.camera.position, float)[None, :]
    generator = rng(SEED, 0, STREAM_TRACE, 0) if world.stochastic else None
    tracer = _Tracer(world, generator, prune_weight(scene, True))
    root = tracer.node(Batch.primary(o, d), "primary", False)
    total = np.zeros(3)
    for node in _visit_order(root):
        total = total + np.asarray(node.contribution)
    return RayTree(
        (int(x), int(y)), (width, height), float(time), _v(total), None, root, tracer.threshold, world.stochastic
    )


def _visit_order(node: RayNode) -> list[RayNode]:
    """The nodes in the order the reference adds them to the pixel: a node, then its refracted subtree, then the
    reflected one (an indirect child's part belongs to its parent's local term)."""
    out = [node]
    for kind in ("indirect", "refracted", "reflected"):
        for c in node.children:
            if c.kind == kind:
                out.extend(_visit_order(c))
    return out
