"""High-dynamic-range images: the environment map's readers (.hdr, .exr) and the .exr writer (GL-free).

- `.hdr` (Radiance RGBE) is read by the small reader below, written from the format's description (Greg
  Ward, "Real Pixels", Graphics Gems II, 1991; the Radiance file-format notes): a header of lines starting
  with `#?RADIANCE` or `#?RGBE`, `FORMAT=32-bit_rle_rgbe` (xyze is refused), a blank line, the resolution
  line `-Y H +X W` (top row first; `+Y H +X W` is bottom row first and flipped here), then each scanline
  flat or "new" run-length coded (bytes 2, 2, W >> 8, W & 255, then each of the four channels alone:
  a count > 128 is a run of count - 128 copies of one byte, else count literal bytes).  A texel is
  m * 2^(e - 136) for e > 0 and 0 for e = 0, as Walter's rgbe.c, stb_image, imagecodecs and OpenCV
  decode it (Radiance's own colr_color adds 1/2 to m).
- `.exr` through the OpenEXR package (3.x; half or float, RGB or RGBA or Y channels); written as float32
  RGB, ZIP-compressed.

Every problem is one `HdrError` line (the scene layer adds the file and the key).  Texels are returned
as float32 (H, W, 3), row 0 = the file's top row.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile

import numpy as np

HDR_SUFFIXES = (".hdr", ".exr")  # what [sky] image reads
MAX_HDR_BYTES = 1 << 30  # a 16384 x 8192 float32 RGB map is 1.5 GiB in memory, about 0.5 GiB as RGBE
_MAGIC = {  # formats people try as an environment map, by their first bytes
    b"\x89PNG": "a PNG",
    b"\xff\xd8\xff": "a JPEG",
    b"GIF8": "a GIF",
    b"BM": "a BMP",
    b"II*\x00": "a TIFF",
    b"MM\x00*": "a TIFF",
}


class HdrError(ValueError):
    """A high-dynamic-range image that cannot be read: `str(e)` is one line without the file name."""


def _openexr():
    """The OpenEXR module, or a one-line UserError saying how to install it (the `exr` extra)."""
    try:
        import OpenEXR
    except ImportError:
        from ..errors import UserError

        raise UserError("OpenEXR files need the OpenEXR package: pip install OpenEXR (or raytracer[exr])") from None
    return OpenEXR


def _not_hdr(data: bytes) -> str | None:
    for magic, what in _MAGIC.items():
        if data.startswith(magic):
            return what
    return None


def _convert_hint(what: str) -> str:
    return (
        f"is {what}, not an HDR image: an environment map is linear radiance in .hdr (Radiance RGBE) or "
        ".exr (convert it, e.g. `oiiotool in.png --colorconvert sRGB linear -o out.exr`)"
    )


def decode_rgbe(rgbe: np.ndarray) -> np.ndarray:
    """(..., 4) uint8 RGBE to float32 RGB: m * 2^(e - 136), 0 where e = 0."""
    e = rgbe[..., 3].astype(np.int32)
    m = rgbe[..., :3].astype(np.float32)
    scale = np.where(e > 0, np.ldexp(np.float32(1.0), e - 136), 0.0).astype(np.float32)
    return m * scale[..., None]


def _rle_channel(data: bytes, pos: int, out: np.ndarray) -> int:
    """Decode one channel of a new-RLE scanline into `out` (W,) from data[pos:]; returns the new pos."""
    width, i, n = len(out), 0, len(data)
    while i < width:
        if pos >= n:
            raise HdrError("truncated: the pixel data ends inside a scanline")
        count = data[pos]
        pos += 1
        if count > 128:
            count -= 128
            if count > width - i or pos >= n:
                raise HdrError("corrupt run-length data (a run past the end of a scanline)")
            out[i : i + count] = data[pos]
            pos += 1
        else:
            if count == 0 or count > width - i:
                raise HdrError("corrupt run-length data (a literal count of 0 or past the end of a scanline)")
            if pos + count > n:
                raise HdrError("truncated: the pixel data ends inside a scanline")
            out[i : i + count] = np.frombuffer(data, np.uint8, count, pos)
            pos += count
        i += count
    return pos


def parse_hdr(data: bytes) -> np.ndarray:
    """The texels (H, W, 3) float32 of a Radiance RGBE file's bytes, row 0 = the image's top row."""
    if not data.startswith(b"#?"):
        what = _not_hdr(data)
        raise HdrError(_convert_hint(what) if what else "not a Radiance .hdr file (no '#?RADIANCE' header)")
    end = data.find(b"\n\n")
    if end < 0:
        raise HdrError("truncated: the header does not end (no blank line)")
    for line in data[:end].split(b"\n")[1:]:
        if line.startswith(b"FORMAT=") and line.strip() != b"FORMAT=32-bit_rle_rgbe":
            fmt = line[7:].decode("ascii", "replace").strip()[:40]
            raise HdrError(f"unsupported pixel format '{fmt}' (only 32-bit_rle_rgbe, RGB)")
    line_end = data.find(b"\n", end + 2)
    if line_end < 0:
        raise HdrError("truncated: no resolution line after the header")
    parts = data[end + 2 : line_end].split()
    if len(parts) != 4 or parts[0] not in (b"-Y", b"+Y") or parts[2] != b"+X":
        shown = data[end + 2 : line_end][:40].decode("ascii", "replace")
        raise HdrError(f"unsupported resolution line '{shown}' (expected '-Y H +X W' or '+Y H +X W')")
    try:
        height, width = int(parts[1]), int(parts[3])
    except ValueError:
        raise HdrError("the resolution line's sizes are not integers") from None
    if height < 1 or width < 1:
        raise HdrError(f"empty image ({width} x {height})")
    check_size(width, height)
    pos = line_end + 1
    rgbe = np.empty((height, width, 4), np.uint8)
    n = len(data)
    for y in range(height):
        head = data[pos : pos + 4]
        if 8 <= width <= 0x7FFF and len(head) == 4 and head[0] == 2 and head[1] == 2 and not head[2] & 0x80:
            if (head[2] << 8 | head[3]) != width:
                raise HdrError(f"corrupt scanline {y}: its length is not the image width {width}")
            pos += 4
            for c in range(4):
                pos = _rle_channel(data, pos, rgbe[y, :, c])
        else:
            if len(head) == 4 and head[0] == 1 and head[1] == 1 and head[2] == 1:
                raise HdrError("old-style run-length scanlines are not supported (re-save the file)")
            if pos + 4 * width > n:
                raise HdrError(f"truncated: the pixel data ends at scanline {y} of {height}")
            rgbe[y] = np.frombuffer(data, np.uint8, 4 * width, pos).reshape(width, 4)
            pos += 4 * width
    texels = decode_rgbe(rgbe)
    return texels[::-1].copy() if parts[0] == b"+Y" else texels


def check_size(width: int, height: int) -> None:
    """A map worth decoding: each side at most rules.MAX_PIXELS, read from the header before the texels; the
    driver's buffer texture limit on W x H is checked at upload (gpu/env_upload.py)."""
    from .rules import MAX_PIXELS

    if width > MAX_PIXELS or height > MAX_PIXELS:
        raise HdrError(
            f"{width} x {height} texels is over the map limit of {MAX_PIXELS} texels a side, checked before "
            "decoding (scale the map down)"
        )


def _flush_c_stdio() -> None:
    """fflush(NULL): C stdio's buffers (where std::cout, synced with stdio, writes) out to their descriptors."""
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask: nothing buffered there to lose
        pass


@contextlib.contextmanager
def _library_output(into: list[str]):
    """Keep what a C library writes to file descriptors 1 and 2 off the terminal (OpenEXR prints diagnostics to
    stderr and warnings to stdout before it raises): the reader's one-line error says it instead; the lines
    are appended to `into`, stderr's first."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (2, 1)}
    sinks = {fd: tempfile.TemporaryFile() for fd in saved}
    said = io.StringIO()  # the binding's Python-level prints (pybind11 writes through sys.stdout)
    try:
        for fd, sink in sinks.items():
            os.dup2(sink.fileno(), fd)
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            yield
    finally:
        sys.stdout.flush()  # what went through Python's buffered streams goes to the sinks too
        sys.stderr.flush()
        _flush_c_stdio()
        for fd, sink in sinks.items():
            os.dup2(saved[fd], fd)
            os.close(saved[fd])
            sink.seek(0)
            into.extend(line for line in sink.read(1 << 16).decode("utf-8", "replace").splitlines() if line.strip())
            sink.close()
        into.extend(line for line in said.getvalue().splitlines() if line.strip())


def read_exr(path: str | os.PathLike[str], head: bytes | None = None) -> np.ndarray:
    """The texels (H, W, 3) float32 of an OpenEXR file (half or float; RGB, RGBA or Y); `head`: its first 8
    bytes if the caller has read them already."""
    from ..errors import UserError

    try:
        OpenEXR = _openexr()
    except UserError as e:  # a map: the scene layer names the file and the key
        raise HdrError(str(e)) from None

    if head is None:
        with open(path, "rb") as f:
            head = f.read(8)
    if not head.startswith(b"\x76\x2f\x31\x01"):
        what = _not_hdr(head)
        raise HdrError(_convert_hint(what) if what else "not an OpenEXR file (no EXR magic number)")
    said: list[str] = []
    try:
        with _library_output(said):
            # the size from the header first: a small file can claim a huge image
            (x0, y0), (x1, y1) = (np.asarray(c, np.int64) for c in OpenEXR.File(os.fspath(path), header_only=True)
                                  .header()["dataWindow"])  # fmt: skip
            check_size(int(x1 - x0 + 1), int(y1 - y0 + 1))
            with OpenEXR.File(os.fspath(path)) as f:
                channels = f.channels()
                if "RGB" in channels:
                    px = channels["RGB"].pixels
                elif "RGBA" in channels:
                    px = channels["RGBA"].pixels[..., :3]
                elif "Y" in channels:
                    y = channels["Y"].pixels
                    px = np.stack([y, y, y], axis=-1)
                else:
                    names = ", ".join(sorted(channels))[:80]
                    raise HdrError(f"no RGB, RGBA or Y channels (it has {names})")
    except HdrError:
        raise
    except Exception as e:  # OpenEXR raises RuntimeError/ValueError/... on truncated or damaged files
        name = os.fsdecode(path)  # the library's first diagnostic names the damage, less the file it names
        first = next((line.removeprefix(name + ": ") for line in said), None)
        text = " ".join((first or str(e)).split())[:200] or type(e).__name__
        raise HdrError(f"cannot read the OpenEXR file: {text}") from None
    px = np.asarray(px)
    if px.ndim != 3 or px.shape[2] != 3:
        raise HdrError(f"unexpected channel layout {px.shape}")
    return np.ascontiguousarray(px, dtype=np.float32)


def exr_bytes(image: np.ndarray) -> bytes:
    """A float32 RGB OpenEXR file (ZIP) of `image` (H, W, 3), row 0 = top, as bytes (for an atomic write)."""
    OpenEXR = _openexr()

    rgb = np.ascontiguousarray(image[..., :3], dtype=np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    fd, tmp = tempfile.mkstemp(suffix=".exr")
    os.close(fd)
    try:
        OpenEXR.File(header, {"RGB": rgb}).write(tmp)
        with open(tmp, "rb") as f:
            return f.read()
    finally:
        os.unlink(tmp)


def write_hdr_bytes(image: np.ndarray) -> bytes:
    """A flat (uncompressed) Radiance RGBE file of `image` (H, W, 3) >= 0: e = frexp exponent of the largest
    channel, m = floor(c * 256 / 2^e) (Walter's rgbe.c float2rgbe), for the map the tools ship."""
    c = np.ascontiguousarray(image[..., :3], dtype=np.float64)
    h, w, _ = c.shape
    v = c.max(axis=2)
    mant, expo = np.frexp(v)  # v = mant * 2^expo, mant in [0.5, 1)
    small = v < 1e-32
    scale = np.where(small, 0.0, mant * 256.0 / np.where(small, 1.0, v))
    rgbe = np.zeros((h, w, 4), np.uint8)
    rgbe[..., :3] = np.clip(np.floor(c * scale[..., None]), 0, 255).astype(np.uint8)
    rgbe[..., 3] = np.where(small, 0, np.clip(expo + 128, 0, 255)).astype(np.uint8)
    header = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode("ascii")
    return header + rgbe.tobytes()


def read_environment(path: str | os.PathLike[str]) -> np.ndarray:
    """An environment map's texels (H, W, 3) float32 by suffix (.hdr, .exr), checked: finite and >= 0."""
    from .files import read_capped

    suffix = os.path.splitext(os.fspath(path))[1].lower()
    name = os.fsdecode(path)
    if suffix not in HDR_SUFFIXES:
        what = {".png": "a PNG", ".jpg": "a JPEG", ".jpeg": "a JPEG", ".tif": "a TIFF", ".tiff": "a TIFF"}.get(suffix)
        if what:
            raise HdrError(_convert_hint(what))
        raise HdrError(f"unknown map type '{suffix[:20]}' (use .hdr or .exr)")
    from ..errors import SceneError

    exr = suffix == ".exr"  # OpenEXR decodes from the file itself: only its magic number is read here
    try:  # regular file, bounded; missing -> SceneError
        data = read_capped(path, name, "map", MAX_HDR_BYTES, head=8 if exr else None)
    except SceneError as e:
        text = str(e)
        raise HdrError(text[len(name) + 2 :] if text.startswith(name + ": ") else text) from None
    texels = read_exr(path, data) if exr else parse_hdr(data)
    bad = ~(np.isfinite(texels) & (texels >= 0.0))
    if bad.any():
        texel_bad = int(np.count_nonzero(bad.any(axis=2)))
        raise HdrError(f"{texel_bad} texels are NaN, infinite or negative (radiance must be finite and >= 0)")
    return texels
