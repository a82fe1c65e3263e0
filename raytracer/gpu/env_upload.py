"""The environment map as the shader reads it (shaders/lib/environment.glsl, env_light.glsl): float textures
read with texelFetch only (no filtering, no mipmaps), and its uniforms formed in float64.

- unit 9, uEnvMap: the texels, GL_RGBA32F (alpha 1, unused: 16-byte texels fetch faster), W x H, row 0 = the
  file's top row (uploaded as is: texelFetch's y = row index);
- unit 10, uEnvMarginal: the marginal CDF over rows, GL_R32F, (H + 1) x 1;
- unit 11, uEnvConditional: each row's conditional CDF, GL_R32F, (W + 1) x H.
The CDFs are built in float64 (core/environment.SamplingTables) and rounded once to float32; the pdf the
shader uses is read from the same float32 values (differences of the CDF), so sampling and pdf agree.
"""

from __future__ import annotations

import math

import numpy as np
from OpenGL import GL

from ..core.environment import EnvironmentMap
from ..errors import SceneError

UNITS = {"uEnvMap": 9, "uEnvMarginal": 10, "uEnvConditional": 11}
ENV_UNIFORMS = ["uEnvMap", "uEnvIntensity", "uEnvRotation", "uEnvMarginal", "uEnvConditional"]


def env_uniforms(sky) -> dict[str, np.ndarray]:
    """uEnvIntensity and uEnvRotation = (cos r, sin r) of [sky] rotation."""
    r = math.radians(sky.rotation)
    return {"uEnvIntensity": np.array([sky.intensity]), "uEnvRotation": np.array([math.cos(r), math.sin(r)])}


def table_texels(env: EnvironmentMap) -> dict[str, np.ndarray]:
    """The float32 texels of the two CDF textures: marginal (1, H + 1), conditional (H, W + 1)."""
    t = env.tables()
    return {
        "uEnvMarginal": t.marginal_cdf.astype(np.float32)[None, :],
        "uEnvConditional": t.conditional_cdf.astype(np.float32),
    }


def _texture(texels: np.ndarray, internal: int, fmt: int) -> int:
    tex = GL.glGenTextures(1)
    GL.glBindTexture(GL.GL_TEXTURE_2D, tex)
    for param in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
        GL.glTexParameteri(GL.GL_TEXTURE_2D, param, GL.GL_NEAREST)  # complete without mipmaps; read by texelFetch
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAX_LEVEL, 0)
    GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
    h, w = texels.shape[:2]
    GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, internal, w, h, 0, fmt, GL.GL_FLOAT, np.ascontiguousarray(texels, np.float32))
    GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
    return tex


def check_texture_limit(env: EnvironmentMap, light: bool, source: str = "<scene>") -> None:
    """The map (and with light, its (W + 1) x H conditional and (H + 1) x 1 marginal CDFs) within this
    OpenGL's GL_MAX_TEXTURE_SIZE, queried at run time (core/hdr_io's 16384 is only llvmpipe's value)."""
    limit = int(GL.glGetIntegerv(GL.GL_MAX_TEXTURE_SIZE))
    extra = 1 if light else 0  # the CDFs hold one more entry than texels along each axis
    if env.width + extra > limit or env.height + extra > limit:
        side = f"{limit - extra} per side with light = true" if light else f"{limit} per side"
        raise SceneError(
            f"{source}: sky.image: {env.width} x {env.height} texels is larger than this OpenGL's texture limit "
            f"(GL_MAX_TEXTURE_SIZE {limit}: {side}; scale the map down)",
            key="image",
            problem="larger than GL_MAX_TEXTURE_SIZE",
        )


class EnvTextures:
    """The GL textures of one environment map (and its CDFs when it lights the scene)."""

    def __init__(self, env: EnvironmentMap, light: bool, source: str = "<scene>") -> None:
        check_texture_limit(env, light, source)
        self.env, self.light = env, light
        rgba = np.concatenate([env.texels, np.ones(env.texels.shape[:2] + (1,), np.float32)], axis=2)
        self.textures = {"uEnvMap": _texture(rgba, GL.GL_RGBA32F, GL.GL_RGBA)}
        if light:
            for name, texels in table_texels(env).items():
                self.textures[name] = _texture(texels, GL.GL_R32F, GL.GL_RED)

    def bind(self) -> None:
        for name, tex in self.textures.items():
            GL.glActiveTexture(GL.GL_TEXTURE0 + UNITS[name])
            GL.glBindTexture(GL.GL_TEXTURE_2D, tex)
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def delete(self) -> None:
        GL.glDeleteTextures(len(self.textures), list(self.textures.values()))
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
