"""The window's last step: a target's linear radiance drawn to the default framebuffer, sRGB-encoded."""

from __future__ import annotations

from OpenGL import GL

from .objects import FullscreenQuad, RenderTarget
from .program import Uniforms, link_program
from .shader_source import assemble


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
