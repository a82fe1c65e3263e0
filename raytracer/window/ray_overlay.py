"""The ray inspector's overlay: the inspected tree's rays and hit points drawn over the window's image.

An Overlay (raytracer/app/protocols.py) of the window only: it draws into framebuffer 0 after the traced
image is presented, like the panel, so F12 screenshots, --output-dir and --video frames and the NaN
check (which read the float target) never contain it.  The world points are projected each frame with
the current camera by the model's pinhole (docs/model.md, "Camera and primary rays"), so the overlay
stays on the same world points while the camera flies.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any

import numpy as np
from OpenGL import GL

from ..app.inspection import COLOURS, Inspection
from ..gpu.program import link_program
from ..gpu.shader_source import Source

_VERTEX = """#version 330 core
layout(location = 0) in vec3 aPos;   // world space
layout(location = 1) in vec3 aColour;
uniform vec3 uEye, uForward, uRight, uUp;
uniform vec2 uScale;   // 1 / (tan(fov/2) * aspect), 1 / tan(fov/2)
uniform vec2 uOffset;  // clip-space shift of this pass (lines a few pixels wide)
out vec3 vColour;
void main() {
    vec3 v = aPos - uEye;
    float z = dot(v, uForward);
    // w = z: the pinhole's division; clip z = z - 2 near keeps points with z >= near (0.01)
    gl_Position = vec4(vec2(dot(v, uRight), dot(v, uUp)) * uScale + uOffset * z, z - 0.02, z);
    gl_PointSize = 9.0;
    vColour = aColour;
}
"""
_FRAGMENT = """#version 330 core
in vec3 vColour;
out vec4 fragColour;
void main() { fragColour = vec4(vColour, 1.0); }
"""
_PASSES = ((0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))  # pixel offsets: 3-pixel lines


class RayOverlay:
    """Draws `inspection`'s geometry with the application's camera (bind the application first)."""

    def __init__(self, inspection: Inspection) -> None:
        self.inspection = inspection
        self.app: Any = None
        self.program = link_program(Source(_VERTEX, ("ray_overlay.vert",)), Source(_FRAGMENT, ("ray_overlay.frag",)))
        self.names = ("uEye", "uForward", "uRight", "uUp", "uScale", "uOffset")
        self.loc = {n: GL.glGetUniformLocation(self.program, n) for n in self.names}
        self.vao = GL.glGenVertexArrays(1)
        self.vbo = GL.glGenBuffers(1)
        GL.glBindVertexArray(self.vao)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 3, GL.GL_FLOAT, GL.GL_FALSE, 24, ctypes.c_void_p(0))
        GL.glEnableVertexAttribArray(1)
        GL.glVertexAttribPointer(1, 3, GL.GL_FLOAT, GL.GL_FALSE, 24, ctypes.c_void_p(12))
        GL.glBindVertexArray(0)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        self._serial = -1
        self._lines = self._points = 0

    def bind(self, app: Any) -> None:
        self.app = app

    def _upload(self) -> None:
        segments, points = self.inspection.geometry or ([], [])
        rows = []
        for s in segments:
            rows += [(*s.start, *COLOURS[s.kind]), (*s.end, *COLOURS[s.kind])]
        rows += [(*p, *COLOURS["hit"]) for p in points]
        data = np.array(rows, np.float32).reshape(-1, 6)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, max(data.nbytes, 24), data if len(data) else None, GL.GL_DYNAMIC_DRAW)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        self._lines, self._points = 2 * len(segments), len(points)
        self._serial = self.inspection.serial

    def draw(self, size: tuple[int, int]) -> None:
        """The segments, then the hit points, over framebuffer 0 of `size` (an Overlay)."""
        if self.app is None or self.inspection.geometry is None:
            return
        if self._serial != self.inspection.serial:
            self._upload()
        width, height = size
        cam = self.app.camera
        f, r, u = cam.basis()
        focal = math.tan(math.radians(cam.fov) / 2.0)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        GL.glViewport(0, 0, width, height)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_BLEND)
        GL.glEnable(GL.GL_PROGRAM_POINT_SIZE)
        GL.glUseProgram(self.program)
        for name, v in (("uEye", cam.position), ("uForward", f), ("uRight", r), ("uUp", u)):
            GL.glUniform3f(self.loc[name], *(float(c) for c in v))
        GL.glUniform2f(self.loc["uScale"], 1.0 / (focal * width / height), 1.0 / focal)
        GL.glBindVertexArray(self.vao)
        for dx, dy in _PASSES:
            GL.glUniform2f(self.loc["uOffset"], 2.0 * dx / width, 2.0 * dy / height)
            GL.glDrawArrays(GL.GL_LINES, 0, self._lines)
        GL.glUniform2f(self.loc["uOffset"], 0.0, 0.0)
        GL.glDrawArrays(GL.GL_POINTS, self._lines, self._points)
        GL.glBindVertexArray(0)
        GL.glUseProgram(0)
        GL.glDisable(GL.GL_PROGRAM_POINT_SIZE)

    def close(self) -> None:
        GL.glDeleteBuffers(1, [self.vbo])
        GL.glDeleteVertexArrays(1, [self.vao])
        GL.glDeleteProgram(self.program)
