"""Write renders by suffix (.png 8-bit sRGB, .npy float32 linear, .pfm), atomically.

An image is first written to a temporary file beside the target and then renamed over it,
so a failed write leaves neither a partial file nor a damaged earlier image.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import UserError

SUFFIXES = (".png", ".npy", ".pfm")


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 piecewise curve of radiance clamped to [0, 1]."""
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    return np.floor(srgb_encode(linear.astype(np.float64)) * 255.0 + 0.5).astype(np.uint8)


def _png_bytes(image: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(to_srgb8(image), "RGB").save(buf, format="PNG")
    return buf.getvalue()


def _npy_bytes(image: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(image, dtype=np.float32))
    return buf.getvalue()


def _pfm_bytes(image: np.ndarray) -> bytes:
    """Portable float map: 'PF', size, negative scale = little-endian, rows bottom to top."""
    h, w, _ = image.shape
    header = f"PF\n{w} {h}\n-1.0\n".encode("ascii")
    return header + np.ascontiguousarray(image[::-1], dtype="<f4").tobytes()


_ENCODERS = {".png": _png_bytes, ".npy": _npy_bytes, ".pfm": _pfm_bytes}


def check_output_path(path: str | os.PathLike[str]) -> Path:
    """Reject an output path before rendering: unknown suffix, missing or unwritable folder, a directory."""
    p = Path(path)
    if p.suffix.lower() not in SUFFIXES:
        raise UserError(f"{p}: --output: unknown image type '{p.suffix}' (use {', '.join(SUFFIXES)})")
    if p.is_dir():
        raise UserError(f"{p}: --output: is a directory")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise UserError(f"{p}: --output: folder '{folder}' does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"{p}: --output: folder '{folder}' is not writable")
    return p


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_image(path: str | os.PathLike[str], image: np.ndarray) -> None:
    """Encode `image` (H, W, 3 linear radiance, row 0 = top) by suffix and write it atomically."""
    p = check_output_path(path)
    data = _ENCODERS[p.suffix.lower()](image)
    folder = p.parent if str(p.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except OSError as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise UserError(f"{p}: --output: cannot write: {e.strerror or e}") from None


def read_pfm(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a colour PFM back into (H, W, 3) float32 with row 0 = top."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"PF":
            raise ValueError(f"{path}: not a colour PFM")
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1].astype(np.float32)
