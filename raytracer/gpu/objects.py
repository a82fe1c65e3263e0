"""The GL objects the renderer is built from: the fullscreen quad, float render targets, buffer textures."""

from __future__ import annotations

import ctypes

import numpy as np
from OpenGL import GL

from ..errors import GLEnvironmentError

_F32 = np.float32


class FullscreenQuad:
    """Two triangles covering clip space, given as 2D corners (the paper's fullscreen quad)."""

    def __init__(self) -> None:
        corners = np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype=_F32)
        self.vao = GL.glGenVertexArrays(1)
        self.vbo = GL.glGenBuffers(1)
        GL.glBindVertexArray(self.vao)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, corners.nbytes, corners, GL.GL_STATIC_DRAW)
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 2, GL.GL_FLOAT, GL.GL_FALSE, 0, ctypes.c_void_p(0))
        GL.glBindVertexArray(0)

    def draw(self, rects: list[tuple[int, int, int, int]] | None = None) -> None:
        """The whole quad, or only the pixel rectangles (x, y, width, height) of `rects`: one draw
        per rectangle, cut by the scissor, so the rasteriser never starts the other fragments."""
        GL.glBindVertexArray(self.vao)
        if rects is None:
            GL.glDrawArrays(GL.GL_TRIANGLE_STRIP, 0, 4)
        else:
            GL.glEnable(GL.GL_SCISSOR_TEST)
            for x, y, w, h in rects:
                GL.glScissor(x, y, w, h)
                GL.glDrawArrays(GL.GL_TRIANGLE_STRIP, 0, 4)
            GL.glDisable(GL.GL_SCISSOR_TEST)
        GL.glBindVertexArray(0)

    def delete(self) -> None:
        GL.glDeleteBuffers(1, [self.vbo])
        GL.glDeleteVertexArrays(1, [self.vao])


class RenderTarget:
    """An offscreen framebuffer: RGBA32F holding linear radiance, or with `bytes8` RGBA8 holding the presenter's
    8-bit sRGB output (gpu/srgb8.py, for the notebook's frames)."""

    def __init__(self, width: int, height: int, bytes8: bool = False) -> None:
        self.width, self.height = width, height
        self.bytes8 = bytes8
        if bytes8:
            internal, kind, filt = GL.GL_RGBA8, GL.GL_UNSIGNED_BYTE, GL.GL_NEAREST
        else:  # LINEAR: the window may show it scaled
            internal, kind, filt = GL.GL_RGBA32F, GL.GL_FLOAT, GL.GL_LINEAR
        self.texture = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.texture)
        GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, internal, width, height, 0, GL.GL_RGBA, kind, None)
        for param in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
            GL.glTexParameteri(GL.GL_TEXTURE_2D, param, filt)
        for param in (GL.GL_TEXTURE_WRAP_S, GL.GL_TEXTURE_WRAP_T):
            GL.glTexParameteri(GL.GL_TEXTURE_2D, param, GL.GL_CLAMP_TO_EDGE)
        self.fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo)
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_TEXTURE_2D, self.texture, 0)
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            self.delete()
            name = "RGBA8" if bytes8 else "RGBA32F"
            raise GLEnvironmentError(
                f"this OpenGL cannot render into a {width}x{height} {name} framebuffer (status 0x{status:x})"
            )

    def read(self, channels: int = 3) -> np.ndarray:
        """Float32 (H, W, channels), row 0 = top (GL rows run bottom-up: flipped once here); uint8 sRGB for a
        `bytes8` target.

        RGB is the linear radiance; alpha (channels=4) the number of rays each pixel traced.
        """
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        fmt = GL.GL_RGBA if channels == 4 else GL.GL_RGB
        kind, dtype = (GL.GL_UNSIGNED_BYTE, np.uint8) if self.bytes8 else (GL.GL_FLOAT, _F32)
        data = GL.glReadPixels(0, 0, self.width, self.height, fmt, kind)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        image = np.frombuffer(data, dtype=dtype).reshape(self.height, self.width, channels)
        return np.ascontiguousarray(image[::-1])

    def delete(self) -> None:
        GL.glDeleteFramebuffers(1, [self.fbo])
        GL.glDeleteTextures(1, [self.texture])


class BufferTexture:
    """A buffer texture (GL 3.1) of float texels, RGBA32F unless `channels` is 1 (R32F), read in GLSL with
    texelFetch(samplerBuffer, i): one index, no filtering, no mip level or second coordinate to form."""

    FORMATS = {4: GL.GL_RGBA32F, 1: GL.GL_R32F}

    def __init__(self, texels: np.ndarray, dynamic: bool = False, channels: int = 4) -> None:
        self.channels = channels
        data = np.ascontiguousarray(texels, dtype=np.float32).reshape(-1, channels)
        self.size = len(data)
        self.buffer = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_TEXTURE_BUFFER, self.buffer)
        GL.glBufferData(GL.GL_TEXTURE_BUFFER, data.nbytes, data, GL.GL_DYNAMIC_DRAW if dynamic else GL.GL_STATIC_DRAW)
        self.texture = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_BUFFER, self.texture)
        GL.glTexBuffer(GL.GL_TEXTURE_BUFFER, self.FORMATS[channels], self.buffer)
        GL.glBindTexture(GL.GL_TEXTURE_BUFFER, 0)
        GL.glBindBuffer(GL.GL_TEXTURE_BUFFER, 0)

    def update(self, texels: np.ndarray) -> None:
        data = np.ascontiguousarray(texels, dtype=np.float32).reshape(-1, self.channels)
        GL.glBindBuffer(GL.GL_TEXTURE_BUFFER, self.buffer)
        GL.glBufferSubData(GL.GL_TEXTURE_BUFFER, 0, data.nbytes, data)
        GL.glBindBuffer(GL.GL_TEXTURE_BUFFER, 0)

    def bind(self, unit: int) -> None:
        GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
        GL.glBindTexture(GL.GL_TEXTURE_BUFFER, self.texture)
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def delete(self) -> None:
        GL.glDeleteTextures(1, [self.texture])
        GL.glDeleteBuffers(1, [self.buffer])
