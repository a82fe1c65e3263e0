"""Compile and link GLSL programs; driver logs are mapped back to shaders/ file:line."""

from __future__ import annotations

import sys

from OpenGL import GL

from ..errors import ShaderCompileError
from .shader_source import Source


def _compile(kind: int, source: Source) -> int:
    shader = GL.glCreateShader(kind)
    GL.glShaderSource(shader, source.text)
    GL.glCompileShader(shader)
    if not GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS):
        log = GL.glGetShaderInfoLog(shader).decode(errors="replace")
        GL.glDeleteShader(shader)
        raise ShaderCompileError(f"{source.files[0]} failed to compile:\n{source.map_log(log).strip()}")
    return shader


def link_program(vertex: Source, fragment: Source) -> int:
    shaders = [_compile(GL.GL_VERTEX_SHADER, vertex)]
    try:
        shaders.append(_compile(GL.GL_FRAGMENT_SHADER, fragment))
    except ShaderCompileError:
        GL.glDeleteShader(shaders[0])
        raise
    program = GL.glCreateProgram()
    for s in shaders:
        GL.glAttachShader(program, s)
    GL.glLinkProgram(program)
    for s in shaders:
        GL.glDetachShader(program, s)
        GL.glDeleteShader(s)
    if not GL.glGetProgramiv(program, GL.GL_LINK_STATUS):
        log = GL.glGetProgramInfoLog(program).decode(errors="replace")
        GL.glDeleteProgram(program)
        raise ShaderCompileError(f"{fragment.files[0]} failed to link:\n{fragment.map_log(log).strip()}")
    return program


class Uniforms:
    """Uniform locations of one program, looked up once; required names the compiler removed are reported."""

    def __init__(self, program: int, names: list[str], context: str, required: list[str] | None = None) -> None:
        self.locations = {name: GL.glGetUniformLocation(program, name) for name in names}
        self.missing = sorted(name for name in (names if required is None else required) if self.locations[name] < 0)
        if self.missing:
            print(f"warning: {context}: uniforms not active in the shader: {', '.join(self.missing)}", file=sys.stderr)

    def __getitem__(self, name: str) -> int:
        return self.locations[name]
