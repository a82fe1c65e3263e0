"""A linear image that a notebook cell shows: `raytracer.Image(img)` has `_repr_png_` (8-bit sRGB, the
pixels of the PNG the CLI writes), after Mitsuba's `Bitmap._repr_html_`; `raytracer.show(img)`
displays one.  `raytracer.render` keeps returning the plain float32 array: a formatter on every
ndarray would take over all arrays.  No GL, no jupyter here (IPython only inside show)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..api import _image as _linear  # the API's check of an image argument
from ..core.image_io import png_bytes, to_srgb8, write_image
from ..errors import UserError, path_argument


class Image:
    """Linear radiance (H, W, 3) that displays itself; `.array` is the float image, `.srgb8` its pixels."""

    def __init__(self, img: Any) -> None:
        self.array = _linear("Image", img)

    @property
    def srgb8(self) -> np.ndarray:
        """uint8 (H, W, 3): clamped, the IEC 61966-2-1 curve, rounded (core.image_io.to_srgb8)."""
        return to_srgb8(self.array)

    def _repr_png_(self) -> bytes:
        return png_bytes(self.array)  # the bytes of the PNG the CLI writes

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write by suffix as raytracer.save_image does (.png, .npy, .pfm, .exr), atomically."""
        write_image(path_argument("Image.save", path), self.array, flag="Image.save")

    def __repr__(self) -> str:
        h, w, _ = self.array.shape
        return f"<raytracer.Image {w}x{h} {self.array.dtype}>"


def show(img: Any) -> None:
    """Display linear radiance (H, W, 3) in the notebook cell now (returns None, so a cell's last line
    does not show it twice)."""
    image = img if isinstance(img, Image) else Image(img)
    try:
        from IPython.display import display
    except ImportError:
        raise UserError("show: needs IPython (a notebook); raytracer.save_image(img, 'x.png') writes a file") from None
    display(image)
