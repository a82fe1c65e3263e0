"""The two kinds of failure a user can see, each with its exit code."""


class UserError(Exception):
    """Bad input: a scene file, a flag or an output path.  Exit code 2."""

    exit_code = 2


class GLEnvironmentError(Exception):
    """No usable OpenGL: a missing driver, display or EGL.  Exit code 1."""

    exit_code = 1
