"""The GPU path: upload the scene, draw the ray-tracing quad into a float target, read it back.

`GpuRenderer` owns one context's GL objects (compiled programs, the quad, the presenter, targets);
its `draw` serves the window and headless renders alike, only the target differs.  Each
`TracerProgram` is one compiled raytrace.frag for one ShaderConfig and the uniforms it is fed.
"""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np
from OpenGL import GL

from .camera import FlyCamera
from .errors import UserError
from .gl_objects import FullscreenQuad, RenderTarget
from .gl_program import Uniforms, link_program
from .pruning import prune_weight
from .sampling import Bands, Sampling, passes
from .scene import Scene, Vec3
from .scene_upload import SceneArrays, SphereBuffers
from .screen_tiles import FULL, Rect, ScreenTiles, TileClass, clip_rows, screen_tiles
from .shader_source import MAX_ARRAY_SPHERES, VIEWS, ShaderConfig, assemble, ray_tracer_source
from .sky_upload import sky_glow_a, sky_uniforms

SKY_UNIFORMS = [
    "uSkyFollow",
    "uSkyDim",
    "uSkyDuskHorizon",
    "uSkyGlowA",
    "uSkyLightDir",
    "uSkyGlowColor",
]  # shaders/lib/sky.glsl
# fmt: off
ALL_UNIFORMS = [
    "uCamForward", "uCamRight", "uCamUp", "uTanHalfFov", "uResolution", "uRayOrigin", "uSkyZenith", "uSkyHorizon",
    "uSphereCount", "uPlaneCount", "uLightCount", "uMaxBounces", "uAmbient", "uPruneWeight",
    "uSphereGeom", "uSphereC", "uSphereColor", "uSphereMedium", "uSphereTau",
    "uPlaneGeom", "uPlaneColor", "uPlaneChecker", "uPlaneTangent", "uPlaneBitangent", "uPlaneUV",
    "uLightPos", "uLightColor", "uLightRadius", "uIndirect", "uSeed", "uSample", "uJitter",
    "uBvhNodes", "uSphereFrame", "uSphereMaterial", "uFrameToBvh", "uBoxSlack",
    *SKY_UNIFORMS,
]
# fmt: on

MAX_TILE_PROGRAMS = 24  # compiled screen-tile programs kept per renderer; the least recently drawn go first


def tile_class_of(config: ShaderConfig) -> TileClass:
    """The class of screen tiles a tracer configuration is compiled for (FULL: every tile's)."""
    return TileClass(*(getattr(config, field) for field in asdict(FULL)))


def full_config(config: ShaderConfig) -> ShaderConfig:
    """The scene's full tracer of which `config` draws a class of tiles."""
    return replace(config, **asdict(FULL))


def _required_uniforms(config: ShaderConfig) -> list[str]:
    """The uniforms this configuration must have; any the compiler removed are reported."""
    if tile_class_of(config) != FULL:  # a class of screen tiles: it may use little of the scene
        return []  # (the same shader drawing the other tiles checks them)
    camera = ["uCamForward", "uCamRight", "uCamUp", "uTanHalfFov", "uResolution"]
    camera += ["uRayOrigin"] if config.spheres or config.planes else []  # an empty scene only needs directions
    bvh = ["uBvhNodes", "uSphereFrame", "uFrameToBvh", "uBoxSlack"]
    if VIEWS[config.view] != "shaded":  # debug views need the geometry, the rest depends on the view
        geometry = (["uSphereGeom"] + ([] if config.naive_intersect else ["uSphereC"])) if config.spheres else []
        geometry = bvh if config.bvh and config.spheres else geometry
        if not (config.spheres or config.planes):
            return []  # nothing to hit: the view is one constant, the camera unused
        return camera + geometry + (["uPlaneGeom"] if config.planes else [])
    follows = config.sky_lights and config.lights > 0  # HAS_SKY_LIGHTS
    names = camera + ["uSkyZenith", "uJitter"]
    names += ["uSkyHorizon"] if config.counts_are_uniforms or not follows else []  # else h' replaces it
    if config.counts_are_uniforms:
        names += ["uPlaneCount", "uLightCount", "uMaxBounces"] + ([] if config.bvh else ["uSphereCount"])
    if config.spheres or config.planes:
        names.append("uAmbient")
    if config.spheres and config.bvh:
        names += [*bvh, "uSphereMaterial"]
    elif config.spheres:
        names += ["uSphereGeom", "uSphereColor", "uSphereTau"]
        names += [] if config.naive_intersect else ["uSphereC"]
        # sigma_a (absorption in shadows or along the path) and eta (refraction): neither read without both
        names += ["uSphereMedium"] if config.transparent and (config.absorption or config.max_bounces > 0) else []
    if config.planes:
        names += ["uPlaneGeom", "uPlaneColor"]
        names += ["uPlaneChecker", "uPlaneTangent", "uPlaneBitangent", "uPlaneUV"] if config.checker else []
    if config.lights and (config.spheres or config.planes):  # lights with nothing to light: only the sky's
        names += ["uLightPos", "uLightColor"]
        names += ["uLightRadius"] if config.area_lights else []
    names += [n for n in SKY_UNIFORMS if config.counts_are_uniforms or n != "uSkyFollow"] if follows else []
    if config.indirect and (config.spheres or config.planes):
        names.append("uIndirect")
    if config.max_bounces > 0 and (config.spheres or config.planes):
        names.append("uPruneWeight")
    return names


class TracerProgram:
    """The ray-tracing program compiled for one ShaderConfig, and its uniforms fed from one Scene."""

    def __init__(
        self, scene: Scene, config: ShaderConfig, quad: FullscreenQuad, prune: bool = True, rebase: bool = True
    ) -> None:
        self.config = config
        self.prune = prune
        self.rebase = rebase
        self._real = np.float64 if config.double else np.float32
        self.quad = quad
        self.program = link_program(assemble("fullscreen.vert"), ray_tracer_source(config))
        self.uniforms = Uniforms(self.program, ALL_UNIFORMS, "raytrace.frag", required=_required_uniforms(config))
        self.spheres: SphereBuffers | None = None
        GL.glUseProgram(self.program)
        for name, unit in SphereBuffers.UNITS.items():
            self._set(name, GL.glUniform1i, unit)
        GL.glUseProgram(0)
        self.set_scene(scene)

    def _set(self, name: str, setter, *args) -> None:
        loc = self.uniforms.locations.get(name, -1)
        if loc >= 0:
            setter(loc, *args)

    def _reals(self, name: str, rows: np.ndarray, size: int) -> None:
        """An array of real (float or double, as compiled) scalars or vectors of `size` components."""
        rows = np.asarray(rows).reshape(-1, size)
        if len(rows):
            kind = "d" if self.config.double else "f"
            setter = getattr(GL, f"glUniform{size}{kind}v")
            self._set(name, setter, len(rows), np.ascontiguousarray(rows, dtype=self._real))

    def _vec4s(self, name: str, rows: np.ndarray) -> None:
        self._reals(name, rows, 4)

    def _vec3s(self, name: str, rows: np.ndarray) -> None:
        self._reals(name, rows, 3)

    def _floats(self, name: str, values: np.ndarray) -> None:
        self._reals(name, values, 1)

    def set_scene(self, scene: Scene) -> None:
        """Upload what does not change per frame: materials, colours, sky, counts."""
        self.scene = scene
        self.arrays = SceneArrays.of(scene)
        s, p = scene.spheres, scene.planes
        if self.spheres is not None:
            self.spheres.delete()
            self.spheres = None
        if self.config.bvh and s:
            self.spheres = SphereBuffers(scene, self.arrays)
        GL.glUseProgram(self.program)
        self._vec4s("uSphereColor", np.array([(*o.color, o.reflectivity) for o in s]).reshape(-1, 4))
        self._vec4s("uSphereMedium", np.array([(*o.absorption, o.ior) for o in s]).reshape(-1, 4))
        self._floats("uSphereTau", np.array([o.transparency for o in s]))
        self._vec4s("uPlaneColor", np.array([(*o.color, o.reflectivity) for o in p]).reshape(-1, 4))
        checker = [(*(o.checker_color or o.color), o.checker_size if o.checker_color else 0.0) for o in p]
        self._vec4s("uPlaneChecker", np.array(checker).reshape(-1, 4))
        self._vec3s("uPlaneTangent", self.arrays.plane_tangents)
        self._vec3s("uPlaneBitangent", self.arrays.plane_bitangents)
        self._vec3s("uLightColor", np.array([o.color for o in scene.lights]).reshape(-1, 3))
        self._floats("uLightRadius", np.array([o.radius for o in scene.lights]))
        self._set("uIndirect", GL.glUniform1i, int(scene.render.indirect))
        self._vec3s("uAmbient", scene.render.ambient)
        self._vec3s("uSkyZenith", scene.sky.zenith)
        self._vec3s("uSkyHorizon", scene.sky.horizon)
        self._set("uSkyFollow", GL.glUniform1i, int(scene.sky.follow_lights))
        if self.config.sky_lights:
            self._floats("uSkyGlowA", [sky_glow_a(scene)])
        self._set("uSphereCount", GL.glUniform1i, len(s))
        self._set("uPlaneCount", GL.glUniform1i, len(p))
        self._set("uLightCount", GL.glUniform1i, len(scene.lights))
        self._set("uMaxBounces", GL.glUniform1i, scene.render.max_bounces)
        self._floats("uPruneWeight", [prune_weight(scene, self.prune)])
        GL.glUseProgram(0)

    def _upload_frame(self, camera: FlyCamera, lights: tuple[Vec3, ...], width: int, height: int) -> None:
        """Camera and lights, with every position made camera-relative in float64 first.

        Without rebase (a debug switch for docs/stability.md) positions go up in world space.
        """
        cam = camera.position
        origin = cam if self.rebase else np.zeros(3)
        a = self.arrays
        self._vec3s("uRayOrigin", cam - origin)
        f, r, u = camera.basis()
        self._vec3s("uCamForward", f)
        self._vec3s("uCamRight", r)
        self._vec3s("uCamUp", u)
        self._floats("uTanHalfFov", [camera.tan_half_fov])
        self._reals("uResolution", [width, height], 2)
        if self.spheres is not None:
            offset, slack = self.spheres.upload(origin, cam)
            self._set("uFrameToBvh", GL.glUniform3f, *offset)
            self._set("uBoxSlack", GL.glUniform1f, slack)
        elif len(a.sphere_radii):
            rel = a.sphere_centres - origin
            dist = np.linalg.norm(a.sphere_centres - cam, axis=1)
            self._vec4s("uSphereGeom", np.column_stack([rel, a.sphere_radii]))
            self._floats("uSphereC", (dist - a.sphere_radii) * (dist + a.sphere_radii))  # |f|^2 - r^2, no cancellation
        if len(a.plane_normals):
            offset = origin - a.plane_points
            w = np.einsum("ij,ij->i", a.plane_normals, offset)
            self._vec4s("uPlaneGeom", np.column_stack([a.plane_normals, w]))
            uv = np.column_stack(
                [np.einsum("ij,ij->i", a.plane_tangents, offset), np.einsum("ij,ij->i", a.plane_bitangents, offset)]
            )
            self._reals("uPlaneUV", uv, 2)
        if lights:
            self._vec3s("uLightPos", np.array(lights, dtype=np.float64) - origin)
        if self.config.sky_lights:  # D, h' and the light directions: per frame, in float64
            for name, value in sky_uniforms(self.scene, lights).items():
                self._reals(name, value, 1 if name == "uSkyDim" else 3)

    def draw(
        self,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        target: RenderTarget,
        sampling: Sampling | None = None,
        rects: list[Rect] | None = None,
    ) -> None:
        """Trace one sample per pixel into `target` (only the pixel rectangles `rects`, if given);
        with sampling.index > 0 it is blended into the running mean of the samples already there (GL
        blending, weight 1/(index + 1))."""
        s = sampling or Sampling()
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, target.fbo)
        GL.glViewport(0, 0, target.width, target.height)
        GL.glUseProgram(self.program)
        self._upload_frame(camera, lights, target.width, target.height)
        self._set("uSeed", GL.glUniform1ui, s.seed & 0xFFFFFFFF)
        self._set("uSample", GL.glUniform1ui, s.index & 0xFFFFFFFF)
        self._set("uJitter", GL.glUniform1i, int(s.jitter))
        if self.spheres is not None:
            self.spheres.bind()
        if s.index > 0:
            GL.glEnable(GL.GL_BLEND)
            GL.glBlendColor(0.0, 0.0, 0.0, 1.0 / (s.index + 1))
            GL.glBlendFunc(GL.GL_CONSTANT_ALPHA, GL.GL_ONE_MINUS_CONSTANT_ALPHA)
        self.quad.draw(rects)
        GL.glDisable(GL.GL_BLEND)
        GL.glUseProgram(0)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)

    def delete(self) -> None:
        if self.spheres is not None:
            self.spheres.delete()
        GL.glDeleteProgram(self.program)


class Presenter:
    """Draws a target's linear radiance to the window, sRGB-encoded, scaled to the window size."""

    def __init__(self, quad: FullscreenQuad) -> None:
        self.quad = quad
        self.program = link_program(assemble("fullscreen.vert"), assemble("present.frag"))
        self.uniforms = Uniforms(self.program, ["uImage", "uWindowSize"], "present.frag")

    def draw(self, target: RenderTarget, width: int, height: int) -> None:
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        GL.glViewport(0, 0, width, height)
        GL.glUseProgram(self.program)
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, target.texture)
        GL.glUniform1i(self.uniforms["uImage"], 0)
        GL.glUniform2f(self.uniforms["uWindowSize"], width, height)
        self.quad.draw()
        GL.glUseProgram(0)

    def delete(self) -> None:
        GL.glDeleteProgram(self.program)


class GpuRenderer:
    """Owns the GL objects of one context: the quad, the tracer programs (cached per config), the
    presenter and the targets it makes; `active` is the program drawing now."""

    def __init__(
        self,
        scene: Scene,
        general: bool = False,
        naive_intersect: bool = False,
        prune: bool = True,
        rebase: bool = True,
        view: str = "shaded",
        double: bool = False,
    ) -> None:
        self.general = general
        self.double = double
        self.prune = prune
        self.rebase = rebase
        self.view = VIEWS.index(view)
        self.naive_intersect = naive_intersect
        self.quad = FullscreenQuad()
        self._programs: dict[ShaderConfig, TracerProgram] = {}
        self._presenter: Presenter | None = None
        self._tiles: tuple[Scene, tuple, ScreenTiles] | None = None  # scene, view, its tiles
        self._wanted: set[ShaderConfig] = set()  # tile programs needed once (compiled when needed again)
        self._last_tiles: ScreenTiles | None = None  # the tiles of the last draw
        self._draws = 0  # draws so far, and the last one each program drew in
        self._drawn_at: dict[ShaderConfig, int] = {}
        self.compiled_last_draw = False
        try:
            self.active = self._program_for(scene, self.view)
        except Exception:  # a failed compile must not leak the quad
            self.quad.delete()
            raise
        self.scene = scene

    def config_for(self, scene: Scene, view: int | None = None) -> ShaderConfig:
        view = self.view if view is None else view
        if self.double and len(scene.spheres) > MAX_ARRAY_SPHERES:
            raise UserError(
                f"{scene.source}: --double: the float64 shader holds at most {MAX_ARRAY_SPHERES} "
                f"spheres, the scene has {len(scene.spheres)}"
            )
        if self.general:
            return ShaderConfig.general(self.naive_intersect, view, self.double)
        return ShaderConfig.for_scene(scene, self.naive_intersect, view, self.double)

    def _program_for(self, scene: Scene, view: int) -> TracerProgram:
        return self._compiled(scene, self.config_for(scene, view))

    def _compiled(self, scene: Scene, config: ShaderConfig) -> TracerProgram:
        program = self._programs.get(config)
        if program is None:
            program = self._programs[config] = TracerProgram(scene, config, self.quad, self.prune, self.rebase)
        elif program.scene is not scene:
            program.set_scene(scene)
        return program

    def compiles_for(self, scene: Scene) -> bool:
        """Whether set_scene(scene) has to compile another shader variant (not yet in the cache)."""
        return self.config_for(scene) not in self._programs

    def set_scene(self, scene: Scene) -> None:
        """Switch scenes; a new feature set compiles once, a known one reuses its program.
        If the compile fails the renderer keeps its previous scene."""
        self.active = self._program_for(scene, self.view)
        self.scene = scene

    def set_view(self, view: str) -> None:
        """Switch the debug view (compiled once per view, then cached); a failure keeps the old view."""
        index = VIEWS.index(view)
        self.active = self._program_for(self.scene, index)
        self.view = index

    def draw(
        self,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        target: RenderTarget,
        sampling: Sampling | None = None,
        bands: Bands | None = None,
    ) -> None:
        """One sample per pixel of `target` (only the rows of `bands`, if given). Each class of screen
        tiles is drawn by the tracer compiled for it (screen_tiles.py: the same values, without the
        cost of code that cannot matter there on llvmpipe; docs/performance.md)."""
        rows = bands.rows(target.height) if bands is not None else None
        for program, rects in self._tile_draws(camera, target.width, target.height):
            rects = clip_rows(rects, rows) if rows is not None else rects
            if rects:
                program.draw(camera, lights, target, sampling, rects)

    def _tile_draws(self, camera: FlyCamera, width: int, height: int) -> list[tuple[TracerProgram, list[Rect]]]:
        """(program, rectangles) to draw. A class's own program is compiled once the class is needed
        in two draws in a row of an unchanged view (a one-off render or a moving camera compiles
        nothing more), at most one per draw; until then a compiled program whose class covers it draws
        its tiles, else the full tracer."""
        self.compiled_last_draw = False
        if self.active.config.counts_are_uniforms:  # the general shader leaves nothing out, by design
            return [(self.active, [(0, 0, width, height)])]
        tiles = self.tiles_for(camera, width, height)
        still, self._last_tiles = tiles is self._last_tiles, tiles
        draws: dict[ShaderConfig, tuple[TracerProgram, list[Rect]]] = {}
        for tile_class, rects in tiles.rects():
            program = self._tile_program(tile_class, compile_now=still and not self.compiled_last_draw)
            draws.setdefault(program.config, (program, []))[1].extend(rects)
        self._draws += 1
        for config in draws:
            self._drawn_at[config] = self._draws
        self._evict(keep=draws)
        return list(draws.values())

    def _evict(self, keep) -> None:
        """Delete the least recently drawn tile programs beyond MAX_TILE_PROGRAMS (a long session's
        still views would otherwise keep every class program they ever compiled)."""
        tile = [c for c in self._programs if tile_class_of(c) != FULL and c not in keep]
        for config in sorted(tile, key=lambda c: self._drawn_at.get(c, 0))[: max(0, len(tile) - MAX_TILE_PROGRAMS)]:
            self._programs.pop(config).delete()
            self._drawn_at.pop(config, None)
        if len(self._wanted) > 8 * MAX_TILE_PROGRAMS:  # classes seen once and never again
            self._wanted.clear()

    def _tile_program(self, tile_class: TileClass, compile_now: bool) -> TracerProgram:
        base = self.active.config
        config = replace(base, **asdict(tile_class))
        program = self._programs.get(config)
        if program is None and compile_now and config in self._wanted:
            program = self._compiled(self.scene, config)
            self.compiled_last_draw = True
        if program is None:
            self._wanted.add(config)
            covering = [
                p for c, p in self._programs.items() if full_config(c) == base and tile_class_of(c).covers(tile_class)
            ]
            program = min(covering, key=lambda p: p.config == base) if covering else self.active  # the full one last
        if program.scene is not self.scene:
            program.set_scene(self.scene)
        return program

    def prepare(self, camera: FlyCamera, width: int, height: int) -> None:
        """Compile every tile program this view needs (the benchmark calls it, so no frame it times compiles)."""
        if not self.active.config.counts_are_uniforms:
            for tile_class, _ in self.tiles_for(camera, width, height).rects():
                self._compiled(self.scene, replace(self.active.config, **asdict(tile_class)))

    def tiles_for(self, camera: FlyCamera, width: int, height: int) -> ScreenTiles:
        """The screen tiles of this scene seen from `camera`, classified (cached for an unchanged view)."""
        key = (tuple(camera.position), camera.yaw, camera.pitch, camera.fov, width, height, self.active.config.bvh)
        if self._tiles is None or self._tiles[0] is not self.scene or self._tiles[1] != key:
            tiles = screen_tiles(
                self.scene,
                self.active.arrays,
                camera.position,
                camera.basis(),
                camera.tan_half_fov,
                width,
                height,
                origin=camera.position if self.rebase else np.zeros(3),
                # a BVH tests every sphere it meets; without pruning, zero-weight children are traced too
                name_primitives=not self.active.config.bvh and self.prune,
            )
            self._tiles = (self.scene, key, tiles)
        return self._tiles[2]

    def new_target(self, width: int, height: int) -> RenderTarget:
        """A float render target of this context (the caller deletes it)."""
        return RenderTarget(width, height)

    def present(self, target: RenderTarget, width: int, height: int) -> None:
        if self._presenter is None:
            self._presenter = Presenter(self.quad)
        self._presenter.draw(target, width, height)

    def accumulate(
        self, camera: FlyCamera, lights: tuple[Vec3, ...], target: RenderTarget, samplings: list[Sampling]
    ) -> None:
        """Draw `samplings` in order into `target`: their running mean (sampling.passes makes the list)."""
        for sampling in samplings:
            self.draw(camera, lights, target, sampling)

    def render(
        self,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        width: int,
        height: int,
        spp: int = 1,
        seed: int = 0,
        jitter: bool | None = None,
        progressive: bool = False,
    ) -> np.ndarray:
        """One offscreen image as float32 (H, W, 3) linear radiance, the mean of `spp` samples per pixel
        (sampling.passes: jittered when spp > 1 unless `jitter` says otherwise; `progressive`: the
        window's scheme)."""
        target = RenderTarget(width, height)
        try:
            self.accumulate(camera, lights, target, passes(spp, seed, jitter, progressive))
            return target.read()
        finally:
            target.delete()

    def delete(self) -> None:
        for program in self._programs.values():
            program.delete()
        self._programs.clear()
        if self._presenter:
            self._presenter.delete()
        self.quad.delete()
