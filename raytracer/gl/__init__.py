"""Headless OpenGL contexts, one small module per backend, all with the face of base.Context.

    egl-device   EGL on an enumerated device, hardware first (egl_device.py)   Linux
    surfaceless  EGL on Mesa's surfaceless platform (surfaceless.py)            Linux
    osmesa       Mesa's off-screen library (osmesa.py)                          Linux with Mesa < 25.1
    glfw         a hidden GLFW window (glfw_context.py)                         any desktop

`--gl-backend NAME` or RAYTRACER_GL_BACKEND=NAME picks one; `auto` (the default) tries egl-device,
surfaceless, osmesa and glfw in that order on Linux, and glfw elsewhere.  PyOpenGL's platform is
fixed at its first import, so before it `auto` asks EGL through ctypes (probe.py) whether it can
give a display at all; if not it puts PyOpenGL on OSMesa, and failing that on GLX for the window.
`--gpu N` / RAYTRACER_EGL_DEVICE=N chooses EGL device N (and with it egl-device).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib import import_module

from ..errors import GLEnvironmentError, UserError
from .base import Context, gl_info, is_software, software_warning
from .hints import install_hint, system

__all__ = [
    "BACKENDS",
    "CHOICES",
    "Choice",
    "GL_FIELDS",
    "add_gl_flags",
    "Context",
    "auto_order",
    "egl_device_list",
    "gl_info",
    "hardware_listed",
    "is_software",
    "load_gl",
    "open_context",
    "resolve",
    "window_software_warning",
]

BACKENDS = ("egl-device", "surfaceless", "osmesa", "glfw")
CHOICES = ("auto", *BACKENDS)
ENV_BACKEND, ENV_DEVICE = "RAYTRACER_GL_BACKEND", "RAYTRACER_EGL_DEVICE"
_MODULES = {"egl-device": "egl_device", "surfaceless": "surfaceless", "osmesa": "osmesa", "glfw": "glfw_context"}
# The PyOpenGL platform each backend needs on Linux (glfw also runs on GLX, when EGL is broken).
_PLATFORM = {"egl-device": "egl", "surfaceless": "egl", "osmesa": "osmesa", "glfw": "egl"}


# What --info prints, and every benchmark row and report.md records, about the context.
GL_FIELDS = ("backend", "device", "gl_vendor", "gl_renderer", "gl_version", "glsl_version", "software_rasterizer")


def add_gl_flags(parser) -> None:
    """--gl-backend and --gpu for the benchmark and the report (the main command line has its own help)."""
    parser.add_argument(
        "--gl-backend", choices=CHOICES, help="OpenGL context (default: RAYTRACER_GL_BACKEND, else auto)"
    )
    parser.add_argument("--gpu", type=int, metavar="N", help="EGL device N (default: RAYTRACER_EGL_DEVICE)")


@dataclass(frozen=True)
class Choice:
    """A backend name (or 'auto') and an EGL device index (or None)."""

    backend: str = "auto"
    gpu: int | None = None


def resolve(backend: str | None = None, gpu: int | None = None, environ: dict | None = None) -> Choice:
    """The flags, else the environment, else auto; a bad value is a UserError naming where it came from."""
    env = os.environ if environ is None else environ
    if backend is None:
        backend = env.get(ENV_BACKEND) or "auto"
        if backend not in CHOICES:
            raise UserError(f"{ENV_BACKEND}={backend!r}: must be one of {', '.join(CHOICES)}")
    elif backend not in CHOICES:
        raise UserError(f"--gl-backend {backend!r}: must be one of {', '.join(CHOICES)}")
    if gpu is None and env.get(ENV_DEVICE):
        text = env[ENV_DEVICE]
        if not text.isdigit():
            raise UserError(f"{ENV_DEVICE}={text!r}: must be a device number (0, 1, ...; --info lists them)")
        gpu = int(text)
    if gpu is not None:
        if gpu < 0:
            raise UserError(f"--gpu {gpu}: must be >= 0")
        if backend == "auto":
            backend = "egl-device"  # a device number only means something there
        elif backend != "egl-device":
            raise UserError(
                f"--gpu / {ENV_DEVICE}: chooses an EGL device, so it needs --gl-backend egl-device "
                f"(or auto), not {backend}"
            )
    return Choice(backend, gpu)


def auto_order() -> tuple[str, ...]:
    """What auto tries, in order, on this system."""
    return BACKENDS if system() == "linux" else ("glfw",)


def _platform_for(backend: str) -> str | None:
    """The PyOpenGL platform `backend` needs here (None: PyOpenGL's native one, Windows and macOS)."""
    from . import platform

    if system() != "linux":
        if backend != "glfw":
            raise GLEnvironmentError(f"{backend}: {install_hint('egl' if backend != 'osmesa' else 'osmesa')}")
        return None
    if backend == "glfw" and platform.current() == "glx":
        return "glx"  # OpenGL was imported on GLX first: GLFW's native context matches it
    return _PLATFORM[backend]


_probe_notes: list[str] = []  # what auto's probe found, kept for the context's notes


def _auto_platform() -> str | None:
    """The platform auto puts PyOpenGL on (Linux): EGL if a display initialises, else OSMesa, else GLX."""
    from . import platform
    from .preflight import egl_problem, osmesa_problem

    if system() != "linux":
        return None
    have = platform.current()
    if have is not None:
        return have
    egl = egl_problem()
    if egl is None:
        return "egl"
    _probe_notes[:] = [f"egl-device, surfaceless: {egl}"]
    osmesa = osmesa_problem()
    if osmesa is None:
        return "osmesa"
    _probe_notes.append(f"osmesa: {osmesa}")
    return "glx"


def _compatible(backend: str, pyopengl_platform: str | None) -> bool:
    """Whether `backend` can run on PyOpenGL's platform `pyopengl_platform` here."""
    if system() != "linux":
        return backend == "glfw"
    if pyopengl_platform == "glx":
        return backend == "glfw"
    return _PLATFORM[backend] == pyopengl_platform


def load_gl(backend: str | None = None, gpu: int | None = None) -> Choice:
    """Put PyOpenGL on the platform the backend needs and import its GL (and EGL) modules.

    Everything that draws imports OpenGL.GL, so callers run this first.  Without a loadable libEGL,
    PyOpenGL fails inside `import OpenGL.GL`; that and any other failure is a GLEnvironmentError.
    """
    from . import platform

    choice = resolve(backend, gpu)
    wanted = _auto_platform() if choice.backend == "auto" else _platform_for(choice.backend)
    if wanted is not None:
        platform.choose(wanted)
    try:
        from OpenGL import GL  # noqa: F401

        if platform.effective() == "egl":
            from OpenGL import EGL  # noqa: F401
    except Exception as e:
        from .egl import describe

        what = "osmesa" if platform.effective() == "osmesa" else "egl"
        raise GLEnvironmentError(
            f"cannot load the EGL or OpenGL library ({describe(e)}); {install_hint(what)}"
        ) from None
    return choice


def hardware_listed(known: tuple[str, ...] = ()) -> tuple[str, ...]:
    """GPUs this machine shows, for the software-fallback warning: EGL's hardware devices, NVIDIA's node."""
    from . import platform

    found: list[str] = list(known)
    if not found and platform.effective() == "egl":
        try:
            from .egl_device import enumerate_devices

            found = [d.describe() for d in enumerate_devices() if not d.software]
        except GLEnvironmentError:
            pass
    if not found and system() == "linux" and os.path.exists("/dev/nvidiactl"):
        found = ["NVIDIA driver (/dev/nvidiactl)"]
    return tuple(found)


def egl_device_list() -> list[str]:
    """EGL's devices as `--gpu N` numbers them ('EGL device 0 (software)', ...); [] where PyOpenGL is not on EGL."""
    from . import platform

    if platform.effective() != "egl":
        return []
    from .egl_device import enumerate_devices

    try:
        return [d.describe() for d in enumerate_devices()]
    except GLEnvironmentError:
        return []


def window_software_warning() -> str | None:
    """The software-fallback line for the interactive window's own (current) context, or None."""
    return software_warning(gl_info(), hardware_listed())


def open_context(backend: str | None = None, gpu: int | None = None) -> Context:
    """A current OpenGL 3.3 core context from `backend` (None: RAYTRACER_GL_BACKEND, else auto).

    An explicit backend is tried alone; auto tries auto_order() and keeps what it skipped or saw
    fail in `notes`.  When nothing works the GLEnvironmentError names every backend's reason.
    """
    from . import platform

    choice = load_gl(backend, gpu)
    if choice.backend == "auto":
        on = platform.effective()
        candidates = [b for b in auto_order() if _compatible(b, on)]
        notes = list(_probe_notes)
        skipped = [
            f"{b}: skipped, PyOpenGL is on its '{on}' platform (fixed at its first import)"
            for b in auto_order()
            if b not in candidates and not _probe_notes
        ]
    else:
        candidates, notes, skipped = [choice.backend], [], []
    for name in candidates:
        module = import_module(f".{_MODULES[name]}", __name__)
        try:
            ctx = module.open_context(choice.gpu)
        except GLEnvironmentError as e:
            if choice.backend != "auto":
                raise
            notes.append(f"{name}: {e}")
            continue
        ctx.notes = (*notes, *ctx.notes)
        ctx.hardware_listed = hardware_listed(ctx.hardware_listed)
        return ctx
    raise GLEnvironmentError("no OpenGL context from --gl-backend auto: " + "; ".join(notes + skipped))
