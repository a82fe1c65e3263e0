"""Run one GLSL function of shaders/kernels.frag over arrays of float32 inputs (one per fragment)."""

from __future__ import annotations

import numpy as np
from OpenGL import GL

from raytracer.gpu.objects import FullscreenQuad, RenderTarget
from raytracer.gpu.program import Uniforms, link_program
from raytracer.gpu.shader_source import assemble

# The GLSL function each kernel evaluates (shaders/kernels.frag); its float64 twin is the snake_case name.
KERNELS = {
    "frDielectric": 0,
    "frSchlick": 1,
    "refractDir": 2,
    "beerLambert": 3,
    "sphIntersect": 4,
    "plaIntersect": 5,
    "sphOccludes": 6,
    "sin2ThetaT": 7,
    "envAtan2": 8,
}
ROW = 1024  # texels per row of the input textures


def _texture(data: np.ndarray, width: int, height: int) -> int:
    tex = GL.glGenTextures(1)
    GL.glBindTexture(GL.GL_TEXTURE_2D, tex)
    GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA32F, width, height, 0, GL.GL_RGBA, GL.GL_FLOAT, data)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_NEAREST)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_NEAREST)
    return int(tex)


def run_kernel(name: str, *inputs: np.ndarray, naive: bool = False) -> np.ndarray:
    """inputs: up to three (N, 4) arrays (rounded to float32); returns (N, 4) float32 results."""
    n = len(inputs[0])
    width, height = min(n, ROW), -(-n // ROW)
    padded = []
    for k in range(3):
        block = np.zeros((width * height, 4), np.float32)
        if k < len(inputs):
            block[:n] = np.asarray(inputs[k], np.float32)
        padded.append(block)
    defines = {"KERNEL": KERNELS[name], "NAIVE_INTERSECT": int(naive)}
    program = link_program(assemble("fullscreen.vert"), assemble("kernels.frag", defines))
    uniforms = Uniforms(program, ["uIn0", "uIn1", "uIn2"], "kernels.frag", required=[])
    quad, target = FullscreenQuad(), RenderTarget(width, height)
    textures = [_texture(block, width, height) for block in padded]
    try:
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, target.fbo)
        GL.glViewport(0, 0, width, height)
        GL.glUseProgram(program)
        for unit, (tex, name_) in enumerate(zip(textures, ("uIn0", "uIn1", "uIn2"), strict=False)):
            GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
            GL.glBindTexture(GL.GL_TEXTURE_2D, tex)
            if uniforms[name_] >= 0:
                GL.glUniform1i(uniforms[name_], unit)
        quad.draw()
        GL.glUseProgram(0)
        out = target.read(channels=4)[::-1].reshape(-1, 4)  # undo read()'s flip: texel order
    finally:
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glDeleteTextures(len(textures), textures)
        target.delete()
        quad.delete()
        GL.glDeleteProgram(program)
    return out[:n]
