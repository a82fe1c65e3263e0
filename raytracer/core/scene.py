"""The scene: one frozen description that the loader fills, the GPU uploads and the CPU reference reads.

Units are arbitrary scene units; colours are linear RGB; angles are degrees.  Every dataclass checks
its fields on construction (the rules of raytracer/core/rules.py, shared with the loader), so an
object built in Python or changed with `dataclasses.replace` is as valid as one read from a file:
`replace(sphere, radius=-1)` raises `SceneError("Sphere.radius: must be > 0, got -1.0")`.
Numbers are normalised on the way in (ints to float, lists to tuples), so equal scenes compare equal.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import SceneError, one_line
from . import rules
from .environment import EnvironmentMap
from .mesh import MeshGeometry, read_geometry, rotation_matrix, vertex_normals

Vec3 = tuple[float, float, float]


def _validate(obj: Any, field_rules: dict[str, rules.Rule]) -> None:
    """Run each field's rule and store the normalised value; the first broken rule is a SceneError."""
    for name, rule in field_rules.items():
        try:
            value = rule(name, getattr(obj, name))
        except rules.Invalid as e:
            raise SceneError(f"{type(obj).__name__}.{e.key}: {e.problem}", key=e.key, problem=e.problem) from None
        object.__setattr__(obj, name, value)  # frozen: the normalised value replaces the given one


@dataclass(frozen=True)
class Camera:
    position: Vec3 = (0.0, 1.0, 5.0)
    yaw: float = -90.0  # degrees; -90 looks down -Z
    pitch: float = 0.0  # degrees, clamped to [-89, 89] by the camera
    fov: float = 60.0  # vertical field of view in degrees, 0 < fov < 180

    def __post_init__(self) -> None:
        _validate(self, _CAMERA_RULES)


@dataclass(frozen=True)
class Render:
    width: int = 1200
    height: int = 800
    max_bounces: int = 5
    ambient: Vec3 = (0.1, 0.1, 0.1)
    indirect: bool = False  # one-bounce diffuse indirect light (Monte Carlo, docs/model.md)
    exposure: float = 0.0  # EV for display: radiance times 2^exposure before tone_map (docs/model.md)
    tone_map: str = "clamp"  # display curve: clamp, reinhard, aces, agx, neutral (core/tonemap.py)

    def __post_init__(self) -> None:
        _validate(self, _RENDER_RULES)


@dataclass(frozen=True)
class Sky:
    zenith: Vec3 = (0.25, 0.45, 0.85)
    horizon: Vec3 = (0.85, 0.9, 1.0)
    follow_lights: bool = False  # the sky follows the lights (docs/model.md, "The sky"); the rest is for it
    glow: float = 1.0  # peak of a light's glow, times its colour
    glow_size: float = 6.0  # degrees from the light where its glow is half the peak
    dusk: Vec3 = (1.0, 0.45, 0.2)  # horizon colour with the lights on the horizon
    dusk_elevation: float = 15.0  # degrees: lights at least this high leave the gradient as it is
    night: float = 0.05  # gradient brightness with every light dusk_elevation or more below the horizon
    # The environment map (docs/model.md, "The environment map"): an .hdr or .exr file replaces the gradient.
    image: str | None = field(default=None, compare=False)  # the map's file (relative: to the scene's folder);
    # not compared (as Mesh.file): equal texels and values are equal skies
    intensity: float = 1.0  # the map's radiance scale, >= 0
    rotation: float = 0.0  # degrees about +Y; the map turns counter-clockwise seen from above
    light: bool = False  # the map lights diffuse surfaces (image-based lighting)
    environment: EnvironmentMap | None = field(default=None, repr=False, metadata={"key": False})  # the texels

    def __post_init__(self) -> None:
        _validate(self, _SKY_RULES)
        _check_environment(self)


def _sky_fail(key: str, problem: str) -> SceneError:
    return SceneError(f"Sky.{key}: {problem}", key=key, problem=problem)


def _check_environment(sky: Sky) -> None:
    """The map's rules: it is read (once per file: a replace() keeping `image` keeps the texels), it cannot
    follow the lights, and a map that lights the scene must have something to sample."""
    env = sky.environment
    if env is not None and not isinstance(env, EnvironmentMap):
        raise _sky_fail("environment", f"must be an EnvironmentMap, got {rules.kind(env)}")
    if sky.image is None:
        if env is not None and env.source is not None:
            env = None  # the file was unset: its texels go with it
        if sky.light and env is None:
            raise _sky_fail("light", "image-based lighting needs an environment map ([sky] image)")
    elif env is None or env.source != sky.image:
        from .hdr_io import HdrError, read_environment

        try:
            env = EnvironmentMap(read_environment(sky.image), source=sky.image)
        except HdrError as e:
            raise _sky_fail("image", f"{one_line(sky.image, 200)}: {e}") from None
    object.__setattr__(sky, "environment", env)
    if env is not None and sky.follow_lights:
        raise _sky_fail("follow_lights", "the sky cannot follow the lights with an environment map ([sky] image)")
    if sky.light and env is not None and not env.tables().total > 0.0:
        raise _sky_fail("light", "the environment map is black everywhere: image-based lighting has nothing to sample")


@dataclass(frozen=True)
class Sphere:
    position: Vec3
    radius: float
    color: Vec3 = (0.8, 0.8, 0.8)
    reflectivity: float = 0.0  # Schlick F0, k_r
    transparency: float = 0.0  # tau
    absorption: Vec3 = (0.0, 0.0, 0.0)  # sigma_a per unit length (Beer-Lambert)
    ior: float = 1.5  # eta

    def __post_init__(self) -> None:
        _validate(self, _SPHERE_RULES)


@dataclass(frozen=True)
class Plane:
    position: Vec3
    normal: Vec3 = (0.0, 1.0, 0.0)  # any non-zero length; see unit_normal
    color: Vec3 = (0.8, 0.8, 0.8)
    reflectivity: float = 0.0
    checker_color: Vec3 | None = None  # second colour of a checkerboard, or plain
    checker_size: float = 1.0  # edge length of one checker square

    def __post_init__(self) -> None:
        _validate(self, _PLANE_RULES)

    @property
    def unit_normal(self) -> Vec3:
        n = math.sqrt(sum(c * c for c in self.normal))
        return (self.normal[0] / n, self.normal[1] / n, self.normal[2] / n)

    def tangent_frame(self) -> tuple[Vec3, Vec3]:
        """Checker axes (t, b): t = x-axis (z-axis for normals near x) made orthogonal to n, b = n x t."""
        n = self.unit_normal
        a = (0.0, 0.0, 1.0) if abs(n[0]) > 0.9 else (1.0, 0.0, 0.0)
        an = sum(x * y for x, y in zip(a, n, strict=False))
        t = tuple(x - an * y for x, y in zip(a, n, strict=False))
        tl = math.sqrt(sum(c * c for c in t))
        t = (t[0] / tl, t[1] / tl, t[2] / tl)
        b = (n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0])
        return t, b


@dataclass(frozen=True)
class Light:
    position: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    orbit_speed: float = 0.0  # degrees per second about the vertical axis through orbit_center
    orbit_center: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 0.0  # > 0: a spherical light sampled stochastically (soft shadows)

    def __post_init__(self) -> None:
        _validate(self, _LIGHT_RULES)

    def position_at(self, time: float) -> Vec3:
        """Position after `time` seconds of orbiting (counter-clockwise seen from +Y)."""
        if self.orbit_speed == 0.0:
            return self.position
        angle = math.radians(self.orbit_speed * time)
        c, s = math.cos(angle), math.sin(angle)
        dx = self.position[0] - self.orbit_center[0]
        dz = self.position[2] - self.orbit_center[2]
        return (self.orbit_center[0] + c * dx + s * dz, self.position[1], self.orbit_center[2] - s * dx + c * dz)


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh (docs/model.md, "Meshes"): model-space `geometry`, placed by
    world = position + Rz(rz) Ry(ry) Rx(rx) (scale * v), with the sphere's material.

    `Mesh(file="models/teapot.obj", ...)` reads the file (relative to the working folder; the loader
    resolves a scene's `file` against the scene's folder); `Mesh.from_arrays(vertices, faces, ...)` takes
    arrays.  `geometry` always holds the file's content when `file` is set: `replace(mesh, color=...)`
    keeps it, `replace(mesh, file=other)` reads the other file.  `file` is not compared (as Scene.source):
    equal geometry and values are equal meshes.  A transparent mesh must be closed, consistently wound and
    outward (MeshGeometry.closed_defect), or construction fails naming `transparency`.
    """

    file: str | None = field(default=None, compare=False)
    position: Vec3 = (0.0, 0.0, 0.0)
    scale: Vec3 = (1.0, 1.0, 1.0)  # a number in a file means it on every axis; negative mirrors
    rotation: Vec3 = (0.0, 0.0, 0.0)  # degrees about x, then y, then z
    color: Vec3 = (0.8, 0.8, 0.8)
    reflectivity: float = 0.0  # Schlick F0, k_r
    transparency: float = 0.0  # tau; > 0 needs a closed mesh
    ior: float = 1.5  # eta
    absorption: Vec3 = (0.0, 0.0, 0.0)  # sigma_a per unit length (Beer-Lambert)
    smooth: bool = False  # shade with interpolated vertex normals; inside/outside stays the face normal's
    materials: str = "file"  # "file": the model file's materials (core/mesh_materials.py); "scene": ignore them
    material: tuple = ()  # per file material, by name: ((name, ((key, value), ...)), ...); TOML [mesh.material.NAME]
    geometry: MeshGeometry | None = field(default=None, repr=False, metadata={"key": False})  # no TOML key
    overrides: tuple[str, ...] = field(default=(), metadata={"key": False})  # material keys the scene file set

    def __post_init__(self) -> None:
        _validate(self, _MESH_RULES)
        geometry = self.geometry
        if geometry is not None and not isinstance(geometry, MeshGeometry):
            problem = f"must be a MeshGeometry, got {rules.kind(geometry)}"
            raise SceneError(f"Mesh.geometry: {problem}", key="geometry", problem=problem)
        if self.file is not None and (geometry is None or geometry.source != self.file):
            try:
                geometry = read_geometry(self.file)
            except SceneError as e:
                raise SceneError(f"Mesh.file: {e}", key="file", problem=str(e)) from None
        if geometry is None:
            problem = "a mesh needs a file or geometry (Mesh.from_arrays)"
            raise SceneError(f"Mesh.geometry: {problem}", key="geometry", problem=problem)
        object.__setattr__(self, "geometry", geometry)
        from .mesh_materials import check_material, mesh_materials, needs_closed, overridden, uses_file

        # normalised: the keys that win over the file's (none without file materials), so equal meshes compare equal
        object.__setattr__(self, "overrides", tuple(sorted(overridden(self))) if uses_file(self) else ())

        if uses_file(self):
            materials = mesh_materials(self)  # resolved once, for their checks and the closedness rule
            for m in materials:
                if (problem := check_material(m)) is not None:
                    what = one_line(geometry.source or "the mesh", 300)
                    problem = f"{what}: material {one_line(m.name, 60)}: {problem}"
                    raise SceneError(f"Mesh.materials: {problem}", key="materials", problem=problem)
            glass = needs_closed(materials)
        else:
            glass = self.transparency > 0.0
        if glass and (defect := geometry.closed_defect()) is not None:
            what = one_line(geometry.source, 300) if geometry.source is not None else "the mesh"
            problem = f"a transparent mesh must be closed and consistently wound, but {what}: {defect}"
            raise SceneError(f"Mesh.transparency: {problem}", key="transparency", problem=problem)

    @classmethod
    def from_arrays(cls, vertices: Any, faces: Any, normals: Any = None, **values: Any) -> Mesh:
        """A mesh of model-space vertices (n, 3), faces (m, 3) and optional vertex normals (n, 3);
        `values` are the other fields (position, scale, color, ...)."""
        return cls(geometry=MeshGeometry(vertices, faces, normals), **values)

    def with_file(self, path: str | os.PathLike[str]) -> Mesh:
        """Write the geometry to `path` (.ply or .obj, exact) and return this mesh read back from it:
        a mesh save_scene can write (it refers to a file, never embeds arrays)."""
        from .mesh import write_geometry

        write_geometry(self.geometry, path)
        return replace(self, file=os.fsdecode(path), geometry=None)

    def matrix(self) -> np.ndarray:
        """M = Rz Ry Rx diag(scale): world = position + M v."""
        return rotation_matrix(self.rotation) @ np.diag(self.scale)

    @property
    def mirrored(self) -> bool:
        """det(M) < 0: an odd number of negative scale components turns the winding, so faces flip."""
        return self.scale[0] * self.scale[1] * self.scale[2] < 0.0

    def world_vertices(self) -> np.ndarray:
        """World-space vertices (n, 3) float64."""
        return self.geometry.vertices @ self.matrix().T + np.asarray(self.position)

    def world_faces(self) -> np.ndarray:
        """Faces (m, 3) for world_vertices: (v0, v2, v1) when mirrored, so that
        normalize((v1 - v0) x (v2 - v0)) still faces outward."""
        return self.geometry.faces[:, [0, 2, 1]] if self.mirrored else self.geometry.faces

    def face_normals(self) -> np.ndarray:
        """World-space face normals normalize((v1 - v0) x (v2 - v0)) of world_faces (zero-area faces: NaN)."""
        v = self.world_vertices()[self.world_faces()]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        with np.errstate(invalid="ignore", divide="ignore"):
            return n / np.linalg.norm(n, axis=1, keepdims=True)

    def world_normals(self) -> np.ndarray:
        """World-space unit vertex normals (n, 3): the file's, by the inverse transpose n' = M^-T n, else
        area-weighted from the world faces."""
        if self.geometry.normals is None:
            return vertex_normals(self.world_vertices(), self.world_faces())
        n = self.geometry.normals @ np.linalg.inv(self.matrix())  # rows: (M^-T n)^T = n^T M^-1
        return n / np.linalg.norm(n, axis=1, keepdims=True)


@dataclass(frozen=True)
class Scene:
    camera: Camera = field(default_factory=Camera)
    render: Render = field(default_factory=Render)
    sky: Sky = field(default_factory=Sky)
    spheres: tuple[Sphere, ...] = ()
    planes: tuple[Plane, ...] = ()
    lights: tuple[Light, ...] = ()
    meshes: tuple[Mesh, ...] = ()
    source: str = field(default="<scene>", compare=False)  # the file it came from, for messages

    def __post_init__(self) -> None:
        _validate(self, _SCENE_RULES)

    def with_overrides(
        self, width: int | None = None, height: int | None = None, max_bounces: int | None = None
    ) -> Scene:
        """The scene with command-line overrides of [render] applied."""
        changes = {
            k: v for k, v in (("width", width), ("height", height), ("max_bounces", max_bounces)) if v is not None
        }
        return replace(self, render=replace(self.render, **changes)) if changes else self

    def lights_at(self, time: float) -> tuple[Vec3, ...]:
        return tuple(light.position_at(time) for light in self.lights)


def material_edits(key: str, value: Any) -> tuple:
    """[mesh.material.NAME] tables: {name: {key: value}} (or the normalised tuples) with the mesh keys' rules,
    as sorted tuples ((name, ((key, value), ...)), ...)."""
    from .mesh_materials import MATERIAL_KEYS

    own = {k: _MESH_RULES[k] for k in MATERIAL_KEYS}  # a material's keys obey the mesh's own rules
    if not isinstance(value, (dict, tuple, list)):  # a string would iterate as no tables at all
        raise rules.Invalid(key, f"must be a table of material tables, got {rules.kind(value)}")
    items = value.items() if isinstance(value, dict) else value
    try:
        items = [(name, dict(table.items() if isinstance(table, dict) else table)) for name, table in items]
    except (TypeError, ValueError, AttributeError):
        raise rules.Invalid(key, f"must be a table of material tables, got {rules.kind(value)}") from None
    out = []
    for name, table in items:
        if not isinstance(name, str):
            raise rules.Invalid(key, f"material names are strings, got {rules.kind(name)}")
        for k in table:
            if k not in own:
                raise rules.Invalid(f"{key}.{name}.{k}", f"unknown key (allowed: {', '.join(own)})")
        out.append((name, tuple(sorted((k, own[k](f"{key}.{name}.{k}", v)) for k, v in table.items()))))
    return tuple(sorted(out))


# Each field's rule (raytracer/core/rules.py); the loader's TOML keys are these field names.
# fmt: off
_CAMERA_RULES: dict[str, rules.Rule] = {
    "position": rules.vec3, "yaw": rules.number, "pitch": rules.number, "fov": rules.fov,
}
_RENDER_RULES: dict[str, rules.Rule] = {
    "width": rules.pixels, "height": rules.pixels, "max_bounces": rules.bounces,
    "ambient": rules.scalar_or_colour, "indirect": rules.boolean,
    "exposure": rules.exposure, "tone_map": rules.tone_map,
}
_SKY_RULES: dict[str, rules.Rule] = {
    "zenith": rules.colour, "horizon": rules.colour, "follow_lights": rules.boolean, "glow": rules.nonnegative,
    "glow_size": rules.glow_size, "dusk": rules.colour, "dusk_elevation": rules.dusk_elevation, "night": rules.unit,
    "image": rules.optional(rules.file_name), "intensity": rules.intensity, "rotation": rules.rotation,
    "light": rules.boolean,
}
_SPHERE_RULES: dict[str, rules.Rule] = {
    "position": rules.vec3, "radius": rules.positive, "color": rules.colour, "reflectivity": rules.unit,
    "transparency": rules.unit, "absorption": rules.scalar_or_colour, "ior": rules.positive,
}
_PLANE_RULES: dict[str, rules.Rule] = {
    "position": rules.vec3, "normal": rules.nonzero_vec3, "color": rules.colour, "reflectivity": rules.unit,
    "checker_color": rules.optional(rules.colour), "checker_size": rules.positive,
}
_LIGHT_RULES: dict[str, rules.Rule] = {
    "position": rules.vec3, "color": rules.colour, "orbit_speed": rules.number, "orbit_center": rules.vec3,
    "radius": rules.nonnegative,
}
_MESH_RULES: dict[str, rules.Rule] = {
    "file": rules.optional(rules.file_name), "position": rules.vec3, "scale": rules.scale, "rotation": rules.vec3,
    "color": rules.colour, "reflectivity": rules.unit, "transparency": rules.unit, "ior": rules.positive,
    "absorption": rules.scalar_or_colour, "smooth": rules.boolean, "materials": rules.choice("file", "scene"),
    "material": lambda key, value: material_edits(key, value),
}
_SCENE_RULES: dict[str, rules.Rule] = {
    "camera": rules.instance(Camera), "render": rules.instance(Render), "sky": rules.instance(Sky),
    "spheres": rules.objects(Sphere, rules.MAX_SPHERES), "planes": rules.objects(Plane, rules.MAX_PLANES),
    "lights": rules.objects(Light, rules.MAX_LIGHTS), "meshes": rules.objects(Mesh, rules.MAX_MESHES),
    "source": rules.text,
}
# fmt: on
