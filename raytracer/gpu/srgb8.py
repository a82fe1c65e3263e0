"""The 8-bit image on the GPU: the window's sRGB pass (presenter.py, present.frag) drawn into an RGBA8
framebuffer and read back as bytes, for a consumer that wants uint8 pixels every frame (the notebook
viewer).  At 800x500 on this project's 2-core llvmpipe machine the float32 read-back plus NumPy's clamp,
curve and cast took 111 ms a frame and this pass 24 ms (docs/performance.md, "The notebook viewer"): it
reads a quarter of the bytes and does no arithmetic on the host.

The Presenter draws into the framebuffer it is given (0, the window's, by default; a headless context has
none, so this target's here).  That keeps one sRGB pass, with the presenter's uniforms (exposure and tone
mapping included), for the window and here.
"""

from __future__ import annotations

from typing import Any

from .objects import RenderTarget
from .presenter import Presenter


class Srgb8Pass:
    """Encodes float targets to 8-bit sRGB bytes with a Presenter's program (one per context)."""

    def __init__(self, presenter: Presenter) -> None:
        self.presenter = presenter
        self._out: RenderTarget | None = None  # RGBA8

    def encode(self, target: RenderTarget, width: int | None = None, height: int | None = None, **options: Any):
        """`target` as uint8 (height, width, 3) sRGB (default: the target's own size; another size is the
        window's bilinear scaling); `options` (exposure, tone_map) go to Presenter.draw."""
        w, h = width or target.width, height or target.height
        if self._out is None or (self._out.width, self._out.height) != (w, h):
            self.delete()
            self._out = RenderTarget(w, h, bytes8=True)
        self.presenter.draw(target, w, h, framebuffer=self._out.fbo, **options)
        return self._out.read()

    def delete(self) -> None:
        if self._out is not None:
            self._out.delete()
            self._out = None
