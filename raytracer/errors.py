"""The two kinds of failure a user can see, each with its exit code, and one-line message text."""

from __future__ import annotations


class UserError(Exception):
    """Bad input: a scene file, a flag or an output path.  Exit code 2."""

    exit_code = 2


class GLEnvironmentError(Exception):
    """No usable OpenGL: a missing driver, display or EGL.  Exit code 1."""

    exit_code = 1


def report(e: UserError | GLEnvironmentError) -> int:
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
