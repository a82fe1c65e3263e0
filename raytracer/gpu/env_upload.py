"""The environment map as the shader reads it (shaders/lib/environment.glsl, env_light.glsl): float buffer
textures (samplerBuffer) read with texelFetch only, and its uniforms formed in float64. A buffer texture's
texelFetch takes one index and forms no mip level or second coordinate: on llvmpipe the map's four fetches per
lookup cost about half those of a 2D texture's (docs/performance.md, "The environment map").

- unit 9, uEnvMap: the texels, RGBA32F (alpha 1, unused: 16-byte texels fetch faster), W x H row by row,
  row 0 = the file's top row: texel (x, y) at index y W + x; uEnvSize = (W, H);
- unit 10, uEnvMarginal: the marginal CDF over rows, R32F, H + 1 entries;
- unit 11, uEnvConditional: each row's conditional CDF, R32F, (W + 1) H entries, row j's at j (W + 1).
The CDFs are built in float64 (core/environment.SamplingTables) and rounded once to float32; the pdf the
shader uses is read from the same float32 values (differences of the CDF), so sampling and pdf agree.
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

from ..core.environment import EnvironmentMap
from ..errors import SceneError
from .objects import BufferTexture

UNITS = {"uEnvMap": 9, "uEnvMarginal": 10, "uEnvConditional": 11}
ENV_UNIFORMS = ["uEnvMap", "uEnvSize", "uEnvIntensity", "uEnvRotation", "uEnvMarginal", "uEnvConditional"]


def table_texels(env: EnvironmentMap) -> dict[str, np.ndarray]:
    """The float32 texels of the two CDF textures: marginal (1, H + 1), conditional (H, W + 1)."""
    t = env.tables()
    return {
        "uEnvMarginal": t.marginal_cdf.astype(np.float32)[None, :],
        "uEnvConditional": t.conditional_cdf.astype(np.float32),
    }


def check_texture_limit(env: EnvironmentMap, light: bool, source: str = "<scene>") -> None:
    """The map (and with light, its (W + 1) x H conditional CDF) within this OpenGL's
    GL_MAX_TEXTURE_BUFFER_SIZE, queried at run time (134217728 texels on llvmpipe: 16384 x 8192)."""
    limit = int(GL.glGetIntegerv(GL.GL_MAX_TEXTURE_BUFFER_SIZE))
    extra = 1 if light else 0  # the conditional CDFs hold one more entry than texels per row
    texels = (env.width + extra) * env.height
    if texels > limit:
        what = f"{env.width} x {env.height} texels" + (" (its CDFs (W + 1) x H with light = true)" if light else "")
        raise SceneError(
            f"{source}: sky.image: {what} is larger than this OpenGL's buffer texture limit "
            f"(GL_MAX_TEXTURE_BUFFER_SIZE {limit} texels; scale the map down)",
            key="image",
            problem="larger than GL_MAX_TEXTURE_BUFFER_SIZE",
        )


class EnvTextures:
    """The GL buffer textures of one environment map (and its CDFs when it lights the scene)."""

    def __init__(self, env: EnvironmentMap, light: bool, source: str = "<scene>") -> None:
        check_texture_limit(env, light, source)
        self.env, self.light = env, light
        rgba = np.concatenate([env.texels, np.ones(env.texels.shape[:2] + (1,), np.float32)], axis=2)
        self.textures = {"uEnvMap": BufferTexture(rgba)}
        if light:
            for name, texels in table_texels(env).items():
                self.textures[name] = BufferTexture(texels, channels=1)

    def bind(self) -> None:
        for name, tex in self.textures.items():
            tex.bind(UNITS[name])

    def delete(self) -> None:
        for tex in self.textures.values():
            tex.delete()
        self.textures.clear()


class EnvTextureCache:
    """The environment map's textures, shared by all the programs of a renderer as MeshBufferCache shares the
    meshes (each tile class's program would otherwise upload its own copy of the map and its CDFs).
    Uploaded again only for another map, or when a program first needs the sampling tables."""

    def __init__(self) -> None:
        self.textures: EnvTextures | None = None

    def get(self, env: EnvironmentMap | None, light: bool, source: str = "<scene>") -> EnvTextures | None:
        """The textures of `env` (with its CDFs if `light`); None without a map. The map drawn last costs an
        identity test."""
        t = self.textures
        if env is None:
            return None
        if t is None or t.env is not env or (light and not t.light):
            self.delete()
            self.textures = EnvTextures(env, light, source)
        return self.textures

    def delete(self) -> None:
        if self.textures is not None:
            self.textures.delete()
            self.textures = None
