"""The window's last step: a target's linear radiance drawn to the default framebuffer (or an RGBA8 target's),
tone-mapped and sRGB-encoded."""

from __future__ import annotations

from OpenGL import GL

from ..core.tonemap import TONE_MAPS, exposure_scale
from .objects import FullscreenQuad, RenderTarget
from .program import Uniforms, link_program
from .shader_source import assemble


class Presenter:
    """Draws a target's linear radiance to the window, sRGB-encoded, scaled to the window size."""

    def __init__(self, quad: FullscreenQuad) -> None:
        self.quad = quad
        self.program = link_program(assemble("fullscreen.vert"), assemble("present.frag"))
        self.uniforms = Uniforms(self.program, ["uImage", "uWindowSize", "uExposureScale", "uToneMap"], "present.frag")

    def draw(
        self,
        target: RenderTarget,
        width: int,
        height: int,
        exposure: float = 0.0,
        tone_map: str = "clamp",
        framebuffer: int = 0,
    ) -> None:
        """Draw `target` to `framebuffer` (0: the window's) as tone_map(c * 2^exposure), sRGB-encoded
        (lib/tonemap.glsl); the defaults are the plain clamp, bit for bit the image before tone mapping
        existed.  gpu/srgb8.py passes an RGBA8 target's framebuffer for the notebook's 8-bit frames."""
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, framebuffer)
        GL.glViewport(0, 0, width, height)
        GL.glUseProgram(self.program)
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, target.texture)
        GL.glUniform1i(self.uniforms["uImage"], 0)
        GL.glUniform2f(self.uniforms["uWindowSize"], width, height)
        GL.glUniform1f(self.uniforms["uExposureScale"], exposure_scale(exposure))
        GL.glUniform1i(self.uniforms["uToneMap"], TONE_MAPS.index(tone_map))
        self.quad.draw()
        GL.glUseProgram(0)

    def delete(self) -> None:
        GL.glDeleteProgram(self.program)
