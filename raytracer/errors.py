"""The exception family, each kind with its exit code, and the one-line message text.

    RaytracerError                 everything this package raises on purpose
    +-- UserError                  bad input: a flag, an output path, an argument   (exit 2)
    |   +-- SceneError             a scene value or file breaks a rule              (exit 2)
    +-- GLEnvironmentError         no usable OpenGL: driver, display, EGL, OSMesa   (exit 1)
        +-- ShaderCompileError     the driver rejected a shader; the mapped log     (exit 1)

The Python API raises these; the command lines turn them into `error: ...` and the exit code.
"""

from __future__ import annotations


class RaytracerError(Exception):
    """The base of every error the raytracer raises on purpose; its text is one line."""

    exit_code = 1


class UserError(RaytracerError, ValueError):
    """Bad input: a scene file, a flag, an output path or an API argument.  Exit code 2."""

    exit_code = 2


class SceneError(UserError):
    """A scene breaks a rule.  `key` names the field (`radius`, `position[1]`) or the file's key
    (`sphere[0].radius`), `problem` says what is wrong; both are None for file-level problems
    (missing file, malformed TOML)."""

    def __init__(self, message: str, *, key: str | None = None, problem: str | None = None) -> None:
        super().__init__(message)
        self.key, self.problem = key, problem


class GLEnvironmentError(RaytracerError, RuntimeError):
    """No usable OpenGL: a missing driver, display or EGL.  Exit code 1."""

    exit_code = 1


class ShaderCompileError(GLEnvironmentError):
    """A shader failed to compile or link: no program can be had.  The message carries the driver's log
    mapped to shaders/ file:line, several lines on purpose (the one exception to the one-line rule)."""


def path_argument(where: str, path: object, error: type[UserError] = UserError) -> object:
    """`path` if it is a file path (str, bytes or os.PathLike), else `error` naming `where`: the API's
    functions raise typed errors, not the TypeError that os and pathlib would."""
    import os

    if not isinstance(path, (str, bytes, os.PathLike)):
        raise error(f"{where}: path: must be a file path (str or os.PathLike), got {type(path).__name__}")
    return path


def report(e: RaytracerError) -> int:
    """Print `e` as the one-line `error: ...` on stderr; returns its exit code."""
    import sys

    print(f"error: {one_line(str(e))}", file=sys.stderr)
    return e.exit_code


def one_line(text: str, limit: int = 2000) -> str:
    """`text` as a single printable line: control characters escaped, overlong text cut in the middle.

    Every message on stderr goes through this, so a file name or TOML key holding a newline (or a
    megabyte of text) can never turn the promised one-line error into several lines.
    """
    out = []
    for ch in text:
        if ch.isprintable():
            out.append(ch)
        else:
            out.append(ch.encode("unicode_escape").decode("ascii"))
    line = "".join(out)
    if len(line) > limit:
        keep = (limit - 5) // 2
        line = f"{line[:keep]} ... {line[-keep:]}"
    return line
