"""Write renders by suffix (.png 8-bit sRGB, .npy float32 linear, .pfm, .exr float32 RGB linear), atomically.

An image is first written to a temporary file beside the target and then renamed over it,
so a failed write (a full disk, a read-only folder, Ctrl-C half-way) leaves neither a partial
file nor a damaged earlier image, and no temporary file either.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from ..errors import UserError, one_line

SUFFIXES = (".png", ".npy", ".pfm", ".exr")


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 piecewise curve of radiance clamped to [0, 1]."""
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def srgb_decode(c8: np.ndarray) -> np.ndarray:
    """8-bit sRGB codes to linear [0, 1] in float64, the inverse of srgb_encode (IEC 61966-2-1):
    c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055)^2.4 with c = code / 255."""
    c = np.asarray(c8, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def to_srgb8(linear: np.ndarray, exposure: float = 0.0, tone_map: str = "clamp") -> np.ndarray:
    """8-bit sRGB of linear radiance after exposure and the tone curve (core/tonemap.py; the defaults: the clamp)."""
    from .tonemap import display

    finite = np.nan_to_num(linear.astype(np.float64), nan=0.0)  # NaN would warn in the uint8 cast; +-inf clip
    shown = display(finite, exposure, tone_map)
    return np.floor(srgb_encode(np.nan_to_num(shown, nan=0.0)) * 255.0 + 0.5).astype(np.uint8)


def png_bytes(image: np.ndarray, exposure: float = 0.0, tone_map: str = "clamp") -> bytes:
    """The PNG of linear `image` (H, W, 3) after exposure and the tone curve, sRGB-encoded: what a .png holds."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(to_srgb8(image, exposure, tone_map), "RGB").save(buf, format="PNG")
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


def _exr_bytes(image: np.ndarray) -> bytes:
    """OpenEXR, float32 RGB, linear radiance (core/hdr_io.py)."""
    from .hdr_io import exr_bytes

    return exr_bytes(image)


_LINEAR_ENCODERS = {".npy": _npy_bytes, ".pfm": _pfm_bytes, ".exr": _exr_bytes}  # .png: png_bytes (display)


def check_output_path(
    path: str | os.PathLike[str], flag: str = "--output", suffixes: tuple[str, ...] = SUFFIXES, kind: str = "image"
) -> Path:
    """Reject an output path before rendering: unknown suffix, missing or unwritable folder, a directory,
    a name too long for the file system.  `flag` names the option in the one-line message."""
    p = Path(path)
    shown = one_line(str(p))
    if "\0" in str(p):
        raise UserError(f"{shown}: {flag}: not a valid file name")
    if p.suffix.lower() not in suffixes:
        raise UserError(f"{shown}: {flag}: unknown {kind} type '{p.suffix}' (use {', '.join(suffixes)})")
    folder = p.parent if str(p.parent) else Path(".")
    try:
        try:
            name_max = os.pathconf(folder, "PC_NAME_MAX")
        except (OSError, ValueError):
            name_max = 255
        if len(os.fsencode(p.name)) > name_max:  # checked first: stat() of such a name fails
            raise UserError(f"{shown}: {flag}: file name longer than {name_max} bytes")
        if p.is_dir():
            raise UserError(f"{shown}: {flag}: is a directory")
        if not folder.is_dir():
            raise UserError(f"{shown}: {flag}: folder '{one_line(str(folder))}' does not exist")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise UserError(f"{shown}: {flag}: folder '{one_line(str(folder))}' is not writable")
    except OSError as e:  # stat() refused: a folder we may not search, a path component too long
        raise UserError(f"{shown}: {flag}: cannot use this path: {e.strerror or e}") from None
    return p


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable; not every file system lets a folder be opened or synced."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_image(
    path: str | os.PathLike[str],
    image: np.ndarray,
    flag: str = "--output",
    exposure: float = 0.0,
    tone_map: str = "clamp",
) -> bytes:
    """Encode `image` (H, W, 3 linear radiance, row 0 = top) by suffix and write it atomically;
    `flag` names what asked for the file in a one-line error (raytracer.save_image: 'save_image').
    `exposure` and `tone_map` (display only) shape a .png; the linear formats ignore them.
    Returns the bytes written (the file is exactly these: the rename is atomic)."""
    p = check_output_path(path, flag)
    suffix = p.suffix.lower()
    data = png_bytes(image, exposure, tone_map) if suffix == ".png" else _LINEAR_ENCODERS[suffix](image)
    write_atomic(p, data, flag)
    return data


def write_atomic(path: str | os.PathLike[str], data: bytes, what: str) -> None:
    """Write `data` to a temporary file beside `path`, fsync it and rename it over `path`: readers see
    the old file or the whole new one, never a part. Failures are one-line UserErrors naming `what`
    (the flag or feature that asked for the file); the temporary file never stays behind."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    tmp = None
    try:
        # The temporary name must fit NAME_MAX (255) even when the target's name nearly does.
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name[:80]}.", suffix=".tmp", dir=folder)
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
        tmp = None
        _fsync_folder(folder)
    except OSError as e:
        raise UserError(f"{one_line(str(p))}: {what}: cannot write: {e.strerror or e}") from None
    finally:  # on any failure, Ctrl-C included, the temporary file goes
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def read_pfm(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a colour PFM back into (H, W, 3) float32 with row 0 = top."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"PF":
            raise ValueError(f"{path}: not a colour PFM")
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1].astype(np.float32)
