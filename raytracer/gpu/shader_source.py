"""Assemble GLSL from shaders/: resolve #include, insert generated #defines, keep line numbers true.

Each file becomes its own GLSL source-string number through `#line LINE FILE`, so a driver
message such as Mesa's ``3:12(5): error: ...`` maps back to ``shaders/lib/query.glsl:12``.
Only integers produced by `ShaderConfig` are ever formatted into the source: no scene text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..core.mesh_materials import mesh_materials, uses_file
from ..resources import SHADER_DIR  # inside the package when installed, beside it in a checkout

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
_MESA_LOCATION = re.compile(r"^(\d+):(\d+)\((\d+)\)")  # source:line(column)
_NVIDIA_LOCATION = re.compile(r"^(\d+)\((\d+)\)")  # source(line)


@dataclass(frozen=True)
class Source:
    text: str
    files: tuple[str, ...]  # GLSL source-string number -> path relative to the repo

    def map_log(self, log: str) -> str:
        """Rewrite driver locations ``N:L(C)`` into ``file:L:C``."""

        def name(n: str) -> str:
            i = int(n)
            return self.files[i] if i < len(self.files) else f"<source {i}>"

        out = []
        for line in log.splitlines():
            m = _MESA_LOCATION.match(line)
            if m:
                line = f"{name(m[1])}:{m[2]}:{m[3]}{line[m.end() :]}"
            else:
                m = _NVIDIA_LOCATION.match(line)
                if m:
                    line = f"{name(m[1])}:{m[2]}{line[m.end() :]}"
            out.append(line)
        return "\n".join(out)


def _relative(path: Path) -> str:
    try:
        return path.relative_to(SHADER_DIR.parent).as_posix()
    except ValueError:
        return path.as_posix()


def assemble(
    name: str, defines: dict[str, int] | None = None, shader_dir: Path = SHADER_DIR, version: str | None = None
) -> Source:
    """Read shaders/<name>, splice includes once each, and put `defines` right after #version
    (replaced by `version`, e.g. "400 core" for doubles, when given)."""
    files: list[str] = []
    seen: set[Path] = set()

    def expand(path: Path) -> list[str]:
        index = len(files)
        files.append(_relative(path))
        lines = path.read_text(encoding="utf-8").splitlines()
        out: list[str] = []
        for number, line in enumerate(lines, start=1):
            m = _INCLUDE.match(line)
            if m:
                target = (path.parent / m[1]).resolve()
                if target not in seen:
                    seen.add(target)
                    out.extend(expand(target))
                out.append(f"#line {number + 1} {index}")
            elif number == 1 and line.startswith("#version"):
                out.append(f"#version {version}" if version and index == 0 else line)
                out.extend(f"#define {key} {int(value)}" for key, value in (defines or {}).items())
                out.append(f"#line 2 {index}")
            else:
                out.append(line)
        if not (lines and lines[0].startswith("#version")):
            out.insert(0, f"#line 1 {index}")
        return out

    root = (shader_dir / name).resolve()
    seen.add(root)
    return Source("\n".join(expand(root)) + "\n", tuple(files))


BVH_MIN_SPHERES = 14  # more spheres than this: traverse a BVH (the measured break-even, docs/performance.md)
# Spheres whose transparency a specialised shader knows one by one: bits of a positive int literal
# (GLSL 3.30 rejects an int literal too large for a signed int, so bit 31 stays unused).
GLASS_MASK_BITS = 31
MAX_ARRAY_SPHERES = 256  # spheres that fit the uniform arrays (the float64 variant's limit)


_MASKS = ("primary_spheres", "primary_planes", "child_spheres", "child_planes")


def _bits(objects, test) -> int:
    """Bit i set where test(objects[i]); -1 past GLASS_MASK_BITS objects (the shader then reads the materials)."""
    if len(objects) > GLASS_MASK_BITS:
        return -1
    return sum(1 << i for i, o in enumerate(objects) if test(o))


def _glass_mask(spheres) -> int:
    return _bits(spheres, lambda o: o.transparency > 0.0)


def _dark_mask(objects) -> int:
    """Bit i: object i shades nothing, its local weight (1 - tau)(1 - k) being 0 at every angle (tau = 1, or
    k_r = 1 so that Schlick's k = 1; a plane has no tau)."""
    return _bits(objects, lambda o: getattr(o, "transparency", 0.0) == 1.0 or o.reflectivity == 1.0)


@dataclass(frozen=True)
class ShaderConfig:
    """What the ray-tracing shader is compiled for; hashable, so compiled programs can be cached.

    In a specialised shader the counts are literals and unused features compile out; the general
    shader (`general()`) reads counts from uniforms and has every feature on.
    """

    spheres: int
    planes: int
    lights: int
    max_bounces: int
    reflective: bool = True
    transparent: bool = True
    absorption: bool = True
    checker: bool = True
    area_lights: bool = True
    indirect: bool = True
    sky_lights: bool = True  # the sky follows the lights ([sky] follow_lights)
    double: bool = False  # float64 arithmetic (GLSL 4.00 doubles)
    bvh: bool = False  # spheres in buffer textures, traversed through a BVH
    counts_are_uniforms: bool = False
    naive_intersect: bool = False
    view: int = 0  # index into VIEWS
    glass_mask: int = -1  # bit i: sphere i has transparency > 0; -1: not known at compile time
    dark_spheres: int = -1  # bit i: sphere i shades nothing (transparency or reflectivity 1); -1: not known
    dark_planes: int = -1  # the same for the planes
    # A class of screen tiles (screen_tiles.TileClass): the spheres / planes that primary and secondary
    # rays test (bit masks, -1: all), and whether the tree can shade glass.
    primary_spheres: int = -1
    primary_planes: int = -1
    child_spheres: int = -1
    child_planes: int = -1
    shades_glass: bool = True
    meshes: bool = False  # triangle meshes in buffer textures (HAS_MESHES; float32 even with `double`)
    mesh_glass: bool = False  # some mesh is transparent: shadow rays sum crossings instead of any-hit
    env_map: bool = False  # [sky] image: the environment map is the sky (HAS_ENV_MAP)
    env_light: bool = False  # [sky] light: image-based lighting of diffuse surfaces (HAS_ENV_LIGHT)
    env_strategy: int = 0  # its samples (core.environment.STRATEGY_*): 0 MIS, 1 the map's, 2 the cosine one
    mesh_materials: bool = False  # some mesh has its file's materials, textures or vertex colours (issue #27)
    mesh_smooth: bool = False  # some mesh is smooth: its shadow rays start from the terminator offset

    @classmethod
    def for_scene(cls, scene, naive_intersect: bool = False, view: int = 0, double: bool = False) -> ShaderConfig:
        s, p, m = scene.spheres, scene.planes, scene.meshes
        f = tuple(x for o in m if uses_file(o) for x in mesh_materials(o))  # the meshes' file materials
        return cls(
            spheres=len(s),
            planes=len(p),
            lights=len(scene.lights),
            max_bounces=scene.render.max_bounces,
            reflective=any(o.reflectivity > 0.0 for o in (*s, *p, *m, *f)),
            transparent=any(o.transparency > 0.0 for o in (*s, *m, *f)),
            absorption=any(o.transparency > 0.0 and max(o.absorption) > 0.0 for o in (*s, *m, *f)),
            checker=any(o.checker_color is not None for o in p),
            area_lights=any(light.radius > 0.0 for light in scene.lights),
            indirect=scene.render.indirect,
            sky_lights=scene.sky.follow_lights,
            naive_intersect=naive_intersect,
            view=view,
            double=double,
            bvh=len(s) > BVH_MIN_SPHERES and not double,
            glass_mask=_glass_mask(s),
            dark_spheres=_dark_mask(s),
            dark_planes=_dark_mask(p),
            meshes=bool(m),
            **environment_fields(scene),
            mesh_glass=any(o.transparency > 0.0 for o in (*m, *f)),
            mesh_materials=any(uses_file(o) for o in m),
            mesh_smooth=any(o.smooth for o in m),
        )

    @classmethod
    def general(cls, naive_intersect: bool = False, view: int = 0, double: bool = False) -> ShaderConfig:
        from ..core.rules import MAX_BOUNCES, MAX_LIGHTS, MAX_PLANES, MAX_SPHERES

        spheres = MAX_SPHERES if not double else MAX_ARRAY_SPHERES
        return cls(
            spheres,
            MAX_PLANES,
            MAX_LIGHTS,
            MAX_BOUNCES,
            counts_are_uniforms=True,
            naive_intersect=naive_intersect,
            view=view,
            double=double,
            bvh=not double,
            meshes=True,
            mesh_glass=True,
        )

    def defines(self) -> dict[str, int]:
        # fmt: off
        counts = {
            "SPHERE": self.spheres, "PLANE": self.planes, "LIGHT": self.lights,
        }
        # fmt: on
        d: dict[str, int] = {"COUNTS_ARE_UNIFORMS": int(self.counts_are_uniforms)}
        for key, n in counts.items():
            d[f"{key}_CAP"] = max(n, 1)  # GLSL arrays cannot be empty
        d["MAX_BOUNCES_CAP"] = self.max_bounces
        d["HAS_PLANES"] = int(self.planes > 0)
        d["HAS_LIGHTS"] = int(self.lights > 0)
        d["HAS_REFLECTIVE"] = int(self.reflective)
        d["HAS_TRANSPARENT"] = int(self.transparent)
        d["HAS_ABSORPTION"] = int(self.absorption and self.transparent)
        d["HAS_CHECKER"] = int(self.checker and self.planes > 0)
        d["HAS_AREA_LIGHTS"] = int(self.area_lights and self.lights > 0)
        d["HAS_INDIRECT"] = int(self.indirect and ((self.spheres + self.planes) > 0 or self.meshes))
        d["HAS_SKY_LIGHTS"] = int(self.sky_lights and self.lights > 0)
        d["NAIVE_INTERSECT"] = int(self.naive_intersect)
        d["VIEW"] = self.view
        d["DOUBLE_PRECISION"] = int(self.double)
        d["USE_BVH"] = int(self.bvh)
        known = self.glass_mask >= 0 and self.dark_spheres >= 0 and self.dark_planes >= 0
        known = known and not (self.counts_are_uniforms or self.bvh)
        d["KNOWN_GLASS"] = int(known)  # opaque spheres then compile to the cheap shadow test
        for key in _MASKS:
            d[key.upper()] = getattr(self, key)
        d["SHADES_GLASS"] = int(self.transparent and self.shades_glass)  # refraction, the ray stack, F
        d["SHADES_SPHERES"] = int(self.spheres > 0 and (self.primary_spheres | self.child_spheres) != 0)
        d["SHADES_PLANES"] = int(self.planes > 0 and (self.primary_planes | self.child_planes) != 0)
        d["GLASS_MASK"] = self.glass_mask if known else 0
        d["DARK_SPHERES"] = self.dark_spheres if known else 0  # integrator.glsl's shadesNothing
        d["DARK_PLANES"] = self.dark_planes if known else 0
        d["HAS_MESHES"] = int(self.meshes)
        d["HAS_MESH_GLASS"] = int(self.meshes and self.mesh_glass and self.transparent)
        d["HAS_MESH_MATERIALS"] = int(self.meshes and self.mesh_materials)  # 0: the code compiles out
        full = all(getattr(self, k) == -1 for k in _MASKS) and self.shades_glass  # the full tracer, no tile's
        d["HAS_TERMINATOR"] = int(self.meshes and self.mesh_smooth and full)
        # only the full tracer's closest-hit rays test meshes: tiles.py makes every tile that may see one FULL
        d["SHADES_MESHES"] = int(self.meshes and full)
        d["HAS_ENV_MAP"] = int(self.env_map)
        d["HAS_ENV_LIGHT"] = int(self.env_map and self.env_light)
        d["ENV_STRATEGY"] = self.env_strategy
        if not self.counts_are_uniforms:
            d.update({f"{key}_COUNT": n for key, n in counts.items()})
            d["MAX_BOUNCES"] = self.max_bounces
        return d


def environment_fields(scene) -> dict[str, bool]:
    """The ShaderConfig fields of a scene's environment map (the general shader takes them from the scene too:
    without a map every shader is today's, bit for bit)."""
    env = scene.sky.environment is not None
    return {"env_map": env, "env_light": env and scene.sky.light}


def ray_tracer_source(config: ShaderConfig) -> Source:
    return assemble("raytrace.frag", config.defines(), version="400 core" if config.double else None)
