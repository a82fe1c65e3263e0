"""The common face of every backend: a current OpenGL 3.3 core context that owns nothing else.

Rendering always goes into framebuffer objects (renderer.RenderTarget), so no backend needs a
visible surface; a backend only makes a context current and releases it again.
"""

from __future__ import annotations

# GL_RENDERER strings of software rasterisers (lower case): Mesa's, Google's, Microsoft's, Apple's.
SOFTWARE_RENDERERS = (
    "llvmpipe",
    "softpipe",
    "swrast",
    "software rasterizer",
    "swiftshader",
    "lavapipe",
    "microsoft basic render",
    "gdi generic",
    "apple software renderer",
)


def is_software(renderer: str) -> bool:
    """Whether a GL_RENDERER string names a software rasteriser."""
    r = renderer.lower()
    return any(name in r for name in SOFTWARE_RENDERERS)


def gl_info() -> dict:
    """GL_VENDOR, GL_RENDERER, GL_VERSION, the GLSL version and whether it is a software rasteriser,
    of the current context (any backend's, or the window's)."""
    from OpenGL import GL

    def text(name: int) -> str:
        value = GL.glGetString(name)
        return value.decode(errors="replace") if value else ""

    renderer = text(GL.GL_RENDERER)
    return {
        "gl_vendor": text(GL.GL_VENDOR),
        "gl_renderer": renderer,
        "gl_version": text(GL.GL_VERSION),
        "glsl_version": text(GL.GL_SHADING_LANGUAGE_VERSION),
        "software_rasterizer": is_software(renderer),
    }


def software_warning(info: dict, hardware_listed: tuple[str, ...]) -> str | None:
    """The warning line when `info` is a software rasteriser and `hardware_listed` names a GPU, else None."""
    if not (info["software_rasterizer"] and hardware_listed):
        return None
    from .hints import install_hint

    return (
        f"warning: rendering on {info['gl_renderer']} (software, on the CPU) although a GPU is listed "
        f"({'; '.join(hardware_listed)}); {install_hint('gpu')}"
    )


class Context:
    """A current GL context.  `backend` is its backend's name, `device` says what it runs on, and
    `notes` records what `auto` tried first and why it moved on."""

    backend = "?"

    def __init__(self) -> None:
        self.device = ""
        self.notes: tuple[str, ...] = ()
        self.hardware_listed: tuple[str, ...] = ()  # GPUs the backend saw (for the software warning)

    def make_current(self) -> None:
        """Make this context current again (after another one was, e.g. a second raytracer.Renderer)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the context; never raises (it may run while another error is on its way)."""

    def info(self) -> dict:
        """backend, device and the driver's strings (the fields of --info and the benchmark rows)."""
        return {"backend": self.backend, "device": self.device, **gl_info()}

    def software_warning(self) -> str | None:
        """One line for stderr when the context is a software rasteriser although a GPU was listed."""
        return software_warning(gl_info(), self.hardware_listed)

    def __enter__(self) -> Context:
        """The context itself, closed when the block ends."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the context."""
        self.close()
