"""The ray inspector: the ray tree of one pixel with every term of docs/model.md, from the float64 reference.

The tree is the pixel-centre ray (sample 0, unjittered) traced by the reference's own functions
(raytracer/reference/: closest_hit, surface_at, branch_weights, child_rays, light_sample, ...) on a
batch of one ray, walked in the order `reference.integrator._trace` walks it, so the random numbers of
area lights and indirect light are those `trace_rays` draws for this ray alone (seed 0, sample 0,
chunk 0).  Nothing is pruned: every ray of non-zero weight is a node (a weight of exactly 0 is no ray,
as in the reference); the rays the GPU would not trace (raytracer/core/pruning.py, `worthTracing` in
shaders/lib/integrator.glsl) are flagged `gpu_pruned`.  Every node carries its own contribution to
the pixel and `RayTree.radiance` is their sum.  No OpenGL here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

FORMAT, VERSION = "raytracer-inspect", 1
KINDS = ("primary", "reflected", "refracted", "indirect")
MAX_RAYS = 100_000  # a tree larger than this is refused (max_bounces 32 between two glass spheres: 2^32 rays)
SEED = 0  # the reference's default seed: sample 0 of `render_reference` / `trace_rays`

Vec3 = tuple[float, float, float]


def _v(a: Any) -> Vec3:
    """A 3-vector as a tuple of Python floats (float64, so sums stay exact to the reference's)."""
    x, y, z = np.asarray(a, float).reshape(3)
    return float(x), float(y), float(z)


@dataclass(frozen=True)
class LightTerm:
    """Light `light` at a hit: n_f.ω_l, the shadow segment's transmittance T_l and the term ρ ⊙ T_l color_l n_f.ω_l."""

    light: int
    n_dot_l: float
    transmittance: Vec3  # with n_f.ω_l <= 0 the model traces no shadow ray and the term is 0; T is shown anyway
    term: Vec3
    point: Vec3  # where the light was evaluated: its position, or the point q on its disc (radius > 0)

    def to_dict(self) -> dict:
        t = list(self.transmittance)
        return {"light": self.light, "n_dot_l": self.n_dot_l, "transmittance": t, "term": list(self.term)}


@dataclass(frozen=True)
class EnvSampleTerm:
    """One sample of image-based lighting (reference/env_light.py): its strategy ("map" or "cosine"), direction,
    Le = intensity E, the pdf of its strategy, T, the MIS weight and the term ρ ⊙ T Le cos / (π pdf) w."""

    strategy: str
    direction: Vec3
    radiance: Vec3
    pdf: float
    transmittance: Vec3
    mis_weight: float
    term: Vec3

    def to_dict(self) -> dict:
        return {
            "strategy": self.strategy, "direction": list(self.direction), "E": list(self.radiance), "pdf": self.pdf,
            "transmittance": list(self.transmittance), "mis_weight": self.mis_weight, "term": list(self.term),
        }  # fmt: skip


@dataclass(frozen=True)
class LocalTerm:
    """The local term taken apart: value = ambient + Σ term (+ Σ IBL terms) (+ ρ ⊙ L_1 with indirect light), all
    with ρ applied."""

    ambient: Vec3  # ρ ⊙ ambient
    value: Vec3  # reference.local_term at this hit
    lights: tuple[LightTerm, ...]
    environment: tuple[EnvSampleTerm, ...] = ()  # [sky] light = true: the map's and the cosine sample

    def to_dict(self) -> dict:
        out = {
            "ambient": list(self.ambient),
            "value": list(self.value),
            "lights": [light.to_dict() for light in self.lights],
        }
        if self.environment:
            out["environment"] = [s.to_dict() for s in self.environment]
        return out


@dataclass(frozen=True)
class EnvLookup:
    """Where a ray that leaves the scene reads the environment map: (u, v), the texel (i, j) it falls in, E."""

    uv: tuple[float, float]
    texel: tuple[int, int]  # (column, row), row 0 = the file's top row
    value: Vec3  # E(d), the bilinear map value (the sky radiance is intensity x E)

    def to_dict(self) -> dict:
        return {"uv": list(self.uv), "texel": list(self.texel), "E": list(self.value)}


@dataclass(frozen=True)
class Hit:
    """The surface a ray hits and every quantity of the model there."""

    object: str  # "sphere[i]", "plane[i]" or "mesh[i]"
    prim: int  # the reference's primitive id (spheres first, then planes, then the meshes' combined faces)
    t: float  # (4) or (7)
    point: Vec3  # (1), a sphere's re-projected onto it (2)
    normal: Vec3  # outward
    inside: bool  # a sphere or transparent mesh seen from inside (d.n > 0)
    cos_i: float
    n1: float
    n2: float
    sin2_theta_t: float  # (11)
    tir: bool
    cos_t: float | None  # None on TIR
    rs: float | None  # (8), None on TIR
    rp: float | None  # (9), None on TIR
    fresnel: float  # (10): F on a transparent surface (1 on TIR), 0 on an opaque one
    schlick: float  # k (0 where k_r = 0)
    beer_lambert: Vec3  # (12) of the segment that ends here
    w_local: float
    w_reflect: float
    w_refract: float
    local: LocalTerm
    triangle: int | None = None  # a mesh's triangle: its index in Mesh.world_faces() (None off meshes)
    material: MeshMaterialHit | None = None  # a mesh hit's file material (issue #27; None without file materials)

    def to_dict(self) -> dict:
        where = {"triangle": self.triangle} if self.triangle is not None else {}  # meshes only
        if self.material is not None:
            where["material"] = self.material.to_dict()
        return {
            "object": self.object,
            **where,
            "t": self.t,
            "point": list(self.point),
            "normal": list(self.normal),
            "inside": self.inside,
            "cos_i": self.cos_i,
            "n1": self.n1,
            "n2": self.n2,
            "sin2_theta_t": self.sin2_theta_t,
            "tir": self.tir,
            "cos_t": self.cos_t,
            "rs": self.rs,
            "rp": self.rp,
            "fresnel": self.fresnel,
            "schlick": self.schlick,
            "beer_lambert": list(self.beer_lambert),
            "w_local": self.w_local,
            "w_reflect": self.w_reflect,
            "w_refract": self.w_refract,
            "local": self.local.to_dict(),
        }


@dataclass(frozen=True)
class MeshMaterialHit:
    """What a mesh hit's file material gave: its name and index, the uv, the linear texel (None without a
    texture) and the rho used (factor x texel x vertex colour)."""

    name: str
    index: int  # in the mesh's materials (core.mesh_materials.mesh_materials)
    uv: tuple[float, float]  # interpolated, trimesh's convention (v up); looked up at (u, 1 - v)
    texel: Vec3 | None
    rho: Vec3

    def to_dict(self) -> dict:
        texel = None if self.texel is None else list(self.texel)
        return {"name": self.name, "index": self.index, "uv": list(self.uv), "texel": texel, "rho": list(self.rho)}


@dataclass(frozen=True)
class RayNode:
    """One ray of the tree: where it starts and goes, its path weight, what it hits or the sky it sees."""

    kind: str  # one of KINDS
    depth: int  # the depth of the hit it makes (primary: 0)
    origin: Vec3
    direction: Vec3
    weight: Vec3  # the product of the branch weights (and (12) factors) of the path before this ray
    gpu_pruned: bool  # the GPU does not trace this ray (its weight is below uPruneWeight, or its parent's is)
    sky: Vec3 | None  # the sky radiance when the ray leaves the scene
    hit: Hit | None
    contribution: Vec3  # weight * beer_lambert * w_local * (local without L_1), or weight * sky
    children: tuple[RayNode, ...] = field(default=())
    environment: EnvLookup | None = None  # a ray that leaves a scene with an environment map

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "depth": self.depth,
            "origin": list(self.origin),
            "direction": list(self.direction),
            "weight": list(self.weight),
            "gpu_pruned": self.gpu_pruned,
            "sky": None if self.sky is None else list(self.sky),
            "hit": None if self.hit is None else self.hit.to_dict(),
            "contribution": list(self.contribution),
            "children": [c.to_dict() for c in self.children],
            **({"environment": self.environment.to_dict()} if self.environment is not None else {}),
        }

    def walk(self) -> list[RayNode]:
        """This node and its descendants, depth first, children in order."""
        out = [self]
        for c in self.children:
            out.extend(c.walk())
        return out


@dataclass(frozen=True)
class RayTree:
    """The ray tree of pixel (x, y) of a w×h image (row 0 at the top) at light time `time`."""

    pixel: tuple[int, int]
    size: tuple[int, int]
    time: float
    radiance: Vec3  # the sum of every node's contribution: the float64 reference's pixel
    gpu_radiance: Vec3 | None  # the GPU renderer's value of this pixel, if one was asked for
    root: RayNode
    prune_weight: float  # the GPU's uPruneWeight for this scene (raytracer/core/pruning.py)
    monte_carlo: bool  # area lights or indirect light: sample 0's random numbers decide the tree

    @property
    def rays(self) -> int:
        return len(self.root.walk())

    def to_dict(self) -> dict:
        """The --json document (format "raytracer-inspect", version 1)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "pixel": list(self.pixel),
            "size": list(self.size),
            "time": self.time,
            "radiance": list(self.radiance),
            "gpu_radiance": None if self.gpu_radiance is None else list(self.gpu_radiance),
            "rays": self.rays,
            "root": self.root.to_dict(),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1, allow_nan=False)

    def with_gpu_radiance(self, value: Any) -> RayTree:
        """The same tree with the GPU renderer's value of its pixel."""
        return replace(self, gpu_radiance=_v(value))

    @property
    def notes(self) -> tuple[str, ...]:
        """What the reader must know to read the numbers: the random numbers, the pruning rule."""
        out = []
        if self.monte_carlo:
            out.append(
                "Monte Carlo: area lights / indirect light use sample 0's random numbers (seed 0, chunk 0) "
                "of this ray traced alone, as reference.trace_rays does; the image's pixel (and the GPU's "
                "generator) agree with it in expectation, not sample by sample"
            )
        out.append(f"gpu-pruned: rays the GPU does not trace (path weight < uPruneWeight = {self.prune_weight:.3g})")
        return tuple(out)

    def __str__(self) -> str:
        w, h = self.size
        lines = [f"pixel ({self.pixel[0]}, {self.pixel[1]}) of {w}x{h}, light time {self.time:g}: {self.rays} rays"]
        lines.append(f"radiance {_fmt3(self.radiance)}  (sum of the contributions, float64 reference)")
        if self.gpu_radiance is not None:
            lines.append(f"gpu      {_fmt3(self.gpu_radiance)}  (the GPU renderer's pixel)")
        lines.extend(f"note: {n}" for n in self.notes)
        _node_text(self.root, "", lines)
        return "\n".join(lines)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def _fmt3(v: Vec3 | None) -> str:
    return "-" if v is None else "[" + ", ".join(f"{c:.6g}" for c in v) + "]"


def hit_lines(hit: Hit) -> list[str]:
    """The hit's terms as text lines, each with its equation numbers (also the panel's text)."""
    eq = "(2)-(4)" if hit.object.startswith("sphere") else "(7)" if hit.object.startswith("plane") else "(Meshes)"
    side = "inside" if hit.inside else "outside"
    what = hit.object if hit.triangle is None else f"{hit.object} triangle {hit.triangle}"
    lines = [
        f"hit {what} {side}  t={_fmt(hit.t)} {eq}  point={_fmt3(hit.point)} (1)  normal={_fmt3(hit.normal)}",
        f"cos_i={_fmt(hit.cos_i)}  n1={_fmt(hit.n1)} n2={_fmt(hit.n2)}  sin2_t={_fmt(hit.sin2_theta_t)}"
        f"  TIR={'yes' if hit.tir else 'no'} (11)  cos_t={_fmt(hit.cos_t)}",
        f"Rs={_fmt(hit.rs)} (8)  Rp={_fmt(hit.rp)} (9)  F={_fmt(hit.fresnel)} (10)  Schlick k={_fmt(hit.schlick)}",
        f"Beer-Lambert {_fmt3(hit.beer_lambert)} (12)  weights: local {_fmt(hit.w_local)}"
        f"  reflect {_fmt(hit.w_reflect)}  refract {_fmt(hit.w_refract)}",
        f"local {_fmt3(hit.local.value)} = ambient {_fmt3(hit.local.ambient)}"
        + "".join(f" + light {lt.light} {_fmt3(lt.term)}" for lt in hit.local.lights),
    ]
    if hit.material is not None:
        m = hit.material
        texel = "none" if m.texel is None else _fmt3(m.texel)
        lines.append(f"material {m.index} {m.name!r}  uv=({_fmt(m.uv[0])}, {_fmt(m.uv[1])})  texel={texel}"
                     f"  rho={_fmt3(m.rho)}")
    for lt in hit.local.lights:
        shadow = f"T={_fmt3(lt.transmittance)}" + (" (behind: not traced)" if lt.n_dot_l <= 0.0 else "")
        lines.append(f"  light {lt.light}: n.l={_fmt(lt.n_dot_l)}  {shadow}  term={_fmt3(lt.term)}")
    for es in hit.local.environment:
        lines.append(
            f"  IBL {es.strategy} sample: dir={_fmt3(es.direction)}  E={_fmt3(es.radiance)}  pdf={_fmt(es.pdf)}"
            f"  T={_fmt3(es.transmittance)}  MIS w={_fmt(es.mis_weight)}  term={_fmt3(es.term)}"
        )
    return lines


def sky_line(node: RayNode) -> str:
    """The sky a ray sees, with the environment map's (u, v), texel and E when the scene has one."""
    text = f"sky {_fmt3(node.sky)}"
    env = node.environment
    if env is not None:
        text += f"  map (u, v)=({env.uv[0]:.6g}, {env.uv[1]:.6g})  texel {env.texel}  E={_fmt3(env.value)}"
    return text


def node_title(node: RayNode) -> str:
    """One line naming the ray: kind, depth, what it meets, its contribution."""
    what = node.hit.object if node.hit is not None else "sky"
    pruned = "  [gpu-pruned]" if node.gpu_pruned else ""
    return (
        f"{node.kind} depth {node.depth} -> {what}  weight {_fmt3(node.weight)}"
        f"  contribution {_fmt3(node.contribution)}{pruned}"
    )


def _node_text(node: RayNode, indent: str, lines: list[str]) -> None:
    lines.append(indent + node_title(node))
    inner = indent + "    "
    lines.append(f"{inner}origin {_fmt3(node.origin)}  direction {_fmt3(node.direction)} (1)")
    if node.hit is None:
        lines.append(inner + sky_line(node))
    else:
        lines.extend(inner + line for line in hit_lines(node.hit))
    for c in node.children:
        _node_text(c, indent + "  ", lines)
