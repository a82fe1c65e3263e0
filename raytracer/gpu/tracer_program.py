"""One compiled raytrace.frag for one ShaderConfig, and the uniforms it is fed per scene and per frame."""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np
from OpenGL import GL

from ..core.environment import STRATEGY_COSINE, rotation_cos_sin
from ..core.fly_camera import FlyCamera
from ..core.pruning import prune_weight
from ..core.rules import VIEWS
from ..core.scene import Scene, Vec3
from ..core.schedule import Sampling
from .env_upload import ENV_UNIFORMS, EnvTextureCache, EnvTextures
from .env_upload import UNITS as ENV_UNITS
from .mesh_upload import MATERIAL_TEXTURE_UNIT, MeshBufferCache, MeshBuffers
from .objects import FullscreenQuad, RenderTarget
from .program import Uniforms, link_program
from .scene_upload import SceneArrays, SphereBuffers
from .shader_source import ShaderConfig, assemble, ray_tracer_source
from .sky_upload import sky_glow_a, sky_uniforms
from .tiles import FULL, Rect, TileClass

MATERIAL_UNITS = {"uMaterialTextures": MATERIAL_TEXTURE_UNIT}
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
    "uMeshNodes", "uMeshTris", "uMeshNormals", "uMeshMaterial", "uMeshFrame", "uHasMeshes",
    "uMeshAttribs", "uMaterialTextures",
    *SKY_UNIFORMS,
    *ENV_UNIFORMS,
]
# fmt: on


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
    camera += ["uRayOrigin"] if config.spheres or config.planes or config.meshes else []  # else only directions
    bvh = ["uBvhNodes", "uSphereFrame", "uFrameToBvh", "uBoxSlack"]
    camera += ["uMeshNodes", "uMeshTris", "uMeshFrame"] if config.meshes else []  # closest hits test them
    if VIEWS[config.view] != "shaded":  # debug views need the geometry, the rest depends on the view
        geometry = (["uSphereGeom"] + ([] if config.naive_intersect else ["uSphereC"])) if config.spheres else []
        geometry = bvh if config.bvh and config.spheres else geometry
        if not (config.spheres or config.planes or config.meshes):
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
    if config.env_map:  # the map replaces the gradient's uniforms (HAS_ENV_MAP)
        gradient = ["uSkyZenith", "uSkyHorizon", *SKY_UNIFORMS]
        names = [n for n in names if n not in gradient] + ["uEnvMap", "uEnvSize", "uEnvIntensity", "uEnvRotation"]
        cosine_only = config.env_strategy == STRATEGY_COSINE
        if config.env_light and not cosine_only and (config.spheres or config.planes):  # its CDFs
            names += ["uEnvMarginal", "uEnvConditional"]
    return names


class TracerProgram:
    """The ray-tracing program compiled for one ShaderConfig, and its uniforms fed from one Scene."""

    def __init__(
        self,
        scene: Scene,
        config: ShaderConfig,
        quad: FullscreenQuad,
        prune: bool = True,
        rebase: bool = True,
        meshes: MeshBufferCache | None = None,
        env: EnvTextureCache | None = None,
    ) -> None:
        """`meshes`, `env`: the renderer's mesh buffers and environment textures, shared by its programs (None:
        this program's own)."""
        self.config = config
        self.prune = prune
        self.rebase = rebase
        self._real = np.float64 if config.double else np.float32
        self.quad = quad
        self.program = link_program(assemble("fullscreen.vert"), ray_tracer_source(config))
        self.uniforms = Uniforms(self.program, ALL_UNIFORMS, "raytrace.frag", required=_required_uniforms(config))
        self.spheres: SphereBuffers | None = None
        self._own_meshes = meshes is None
        self._mesh_cache = MeshBufferCache() if meshes is None else meshes
        GL.glUseProgram(self.program)
        for name, unit in (SphereBuffers.UNITS | MeshBuffers.UNITS | ENV_UNITS | MATERIAL_UNITS).items():
            self._set(name, GL.glUniform1i, unit)
        self._own_env = env is None
        self._env_cache = EnvTextureCache() if env is None else env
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

    @property
    def meshes(self) -> MeshBuffers | None:
        """This scene's mesh buffers, if the program traces meshes."""
        return self._mesh_cache.get(self.scene) if self.config.meshes else None

    @property
    def env(self) -> EnvTextures | None:
        """This scene's environment map textures, if the program draws the map (HAS_ENV_MAP)."""
        env = self.scene.sky.environment if self.config.env_map else None
        return self._env_cache.get(env, self.config.env_light, self.scene.source)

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
        self._set("uHasMeshes", GL.glUniform1i, int(self.meshes is not None))  # the general shader's switch
        self._floats("uPruneWeight", [prune_weight(scene, self.prune)])
        self._set_environment(scene)
        GL.glUseProgram(0)

    def _set_environment(self, scene: Scene) -> None:
        """[sky] image: the map's textures (shared by the renderer's programs, uploaded again only for another
        map; here so that a map over the GL limit fails at set_scene) and uniforms."""
        if self.env is not None:
            # float uniforms even in the float64 shader (the texture is float)
            self._set("uEnvIntensity", GL.glUniform1f, float(scene.sky.intensity))
            self._set("uEnvRotation", GL.glUniform2f, *rotation_cos_sin(scene.sky.rotation))
            self._set("uEnvSize", GL.glUniform2i, scene.sky.environment.width, scene.sky.environment.height)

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
        if self.meshes is not None:
            self._set("uMeshFrame", GL.glUniform3f, *self.meshes.frame_offset(origin))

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
        self._set("uSample", GL.glUniform1ui, (s.index + s.offset) & 0xFFFFFFFF)  # offset: first_sample
        self._set("uJitter", GL.glUniform1i, int(s.jitter))
        if self.spheres is not None:
            self.spheres.bind()
        if self.meshes is not None:
            self.meshes.bind()
        if (env := self.env) is not None:
            env.bind()
        if s.index > 0:
            GL.glEnable(GL.GL_BLEND)
            GL.glBlendColor(0.0, 0.0, 0.0, 1.0 / (s.index + 1))
            GL.glBlendFunc(GL.GL_CONSTANT_ALPHA, GL.GL_ONE_MINUS_CONSTANT_ALPHA)
        self.quad.draw(rects)
        GL.glDisable(GL.GL_BLEND)
        GL.glUseProgram(0)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)

    def delete(self) -> None:
        if self._own_env:
            self._env_cache.delete()
        if self.spheres is not None:
            self.spheres.delete()
        if self._own_meshes:
            self._mesh_cache.delete()
        GL.glDeleteProgram(self.program)
