"""`--replay F --video out.mp4 [--fps N]`: the replayed frames as an H.264 MP4, with a progress bar.

The frames are exactly those `--output-dir` would write (every `--every`-th drawn frame, encoded
to 8-bit sRGB by image_io.to_srgb8), piped to the ffmpeg binary that the imageio-ffmpeg wheel
ships.  Even sizes are encoded as yuv420p, which every player plays; an odd width or height
cannot be 4:2:0 subsampled, so it is encoded as yuv444p (H.264 High 4:4:4) at its exact size.
A frame that was traced at reduced resolution while the camera moved (progressive.py, the motion frame
budget) is scaled up to the frame size as the window shows it: bilinear, as GL_LINEAR samples the
target in present.frag.  The video is written to a temporary file beside the target and renamed at the end: a failed or
interrupted replay leaves no partial file (and never damages an earlier video of that name).
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..core.image_io import _umask, check_output_path, to_srgb8
from ..errors import UserError, one_line

MAX_FPS = 240.0
MIN_FPS = 0.01  # imageio-ffmpeg passes the rate as a fraction of denominator <= 1e6: far below, it is 0/1
DEFAULT_FPS = 30.0  # when the recording's duration cannot give one
CRF = 18  # x264's constant-quality setting: visually lossless for renders


def check_video_path(path: str | os.PathLike[str]) -> Path:
    """Reject a --video path before anything renders: not .mp4, a folder, a missing or unwritable folder."""
    for module, package in (("imageio_ffmpeg", "imageio-ffmpeg"), ("tqdm", "tqdm")):  # the extra `video`
        try:
            __import__(module)
        except ImportError:
            raise UserError(f"--video: needs the {package} package (pip install {package})") from None
    return check_output_path(path, "--video", (".mp4",), "video")


def default_fps(count: int, duration: float) -> float:
    """The frame rate at which `count` frames last as long as the recorded flight (`duration` s)."""
    if count < 1 or duration <= 0.0:
        return DEFAULT_FPS
    return min(MAX_FPS, max(1.0, round(count / duration, 3)))


def one_size(sizes: Iterable[tuple[int, int]], source: str) -> tuple[int, int]:
    """The single frame size of a video; a recording that changes size needs --width/--height."""
    distinct = list(dict.fromkeys(sizes))
    if not distinct:
        raise UserError(f"{one_line(source)}: --video: the replay draws no frame")
    if len(distinct) > 1:
        (w0, h0), (w1, h1) = distinct[:2]
        raise UserError(
            f"{one_line(source)}: --video: the recording changes the window size ({w0}x{h0} to "
            f"{w1}x{h1}); give --width and --height to render every frame at one size"
        )
    return distinct[0]


def planned_sizes(record, every: int, size: tuple[int, int] | None, max_frames: int | None) -> list[tuple[int, int]]:
    """The sizes of the frames a headless replay will write, in order: its own ReplayFrames run dry
    (no drawing), so the count and sizes come from the same code that feeds the Application."""
    from .frame_sources import ReplayFrames

    frames, sizes, index, drawn = ReplayFrames(record, size=size), [], 0, 0
    while (frame := frames.next()) is not None and (max_frames is None or drawn < max_frames):
        if frame.size[0] and frame.size[1]:
            drawn += 1
            if index % every == 0:
                sizes.append(frame.size)
        index += 1
    return sizes


def _taps(n_out: int, n_in: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """GL_LINEAR with clamp-to-edge along one axis: the two texels and the weight of the second."""
    x = (np.arange(n_out) + 0.5) * (n_in / n_out) - 0.5
    lo = np.floor(x)
    w = x - lo
    return np.clip(lo, 0, n_in - 1).astype(int), np.clip(lo + 1, 0, n_in - 1).astype(int), w


def scale_as_shown(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """`image` (h x w x 3) at `size` (W, H), sampled as present.frag samples a smaller target."""
    (x0, x1, wx), (y0, y1, wy) = _taps(size[0], image.shape[1]), _taps(size[1], image.shape[0])
    img = np.asarray(image, np.float64)
    rows = img[y0] * (1.0 - wy)[:, None, None] + img[y1] * wy[:, None, None]
    return (rows[:, x0] * (1.0 - wx)[None, :, None] + rows[:, x1] * wx[None, :, None]).astype(np.float32)


class VideoWriter:
    """Frames in, one MP4 out: `write(image)` per frame, then `finish()` (rename) or `abort()` (delete)."""

    def __init__(
        self, path: Path, size: tuple[int, int], fps: float, total: int | None = None, progress: bool = True
    ) -> None:
        import imageio_ffmpeg

        self.path, self.size, self.fps = path, size, fps
        self.frames = 0
        folder = path.parent if str(path.parent) else Path(".")
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:80]}.", suffix=".mp4", dir=folder)
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; give the video the usual permissions
        os.close(fd)
        self._tmp: Path | None = Path(tmp)
        w, h = size
        self._writer = imageio_ffmpeg.write_frames(
            str(self._tmp),
            size,
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p" if w % 2 == 0 and h % 2 == 0 else "yuv444p",
            quality=None,
            macro_block_size=1,
            output_params=["-crf", str(CRF), "-movflags", "+faststart"],
            ffmpeg_log_level="error",
        )
        self._started = False
        self._bar = None
        if progress:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="frame", desc=f"video {path.name}", file=sys.stderr, leave=True)

    def write(self, image: np.ndarray, exposure: float = 0.0, tone_map: str = "clamp") -> None:
        """Append one linear H x W x 3 frame, encoded as the PNGs of --output-dir are (exposure, tone map)."""
        if (image.shape[1], image.shape[0]) != self.size:
            image = scale_as_shown(image, self.size)
        if not self._started:
            self._writer.send(None)  # starts ffmpeg
            self._started = True
        try:
            self._writer.send(np.ascontiguousarray(to_srgb8(image, exposure, tone_map)).tobytes())
        except (OSError, RuntimeError) as e:
            raise UserError(f"{one_line(str(self.path))}: --video: ffmpeg failed: {one_line(str(e), 300)}") from None
        self.frames += 1
        if self._bar is not None:
            self._bar.update(1)

    def finish(self) -> None:
        """Close ffmpeg and move the whole video into place."""
        try:
            self._close_writer()
            if not self.frames:
                raise UserError(f"{one_line(str(self.path))}: --video: no frame was written")
            if self._tmp.stat().st_size == 0:  # imageio-ffmpeg does not check ffmpeg's exit status
                raise UserError(f"{one_line(str(self.path))}: --video: ffmpeg wrote no video (its message is above)")
            os.replace(self._tmp, self.path)
            self._tmp = None
        except OSError as e:
            raise UserError(f"{one_line(str(self.path))}: --video: cannot write: {e.strerror or e}") from None
        finally:
            self.abort()

    def abort(self) -> None:
        """Stop ffmpeg and remove the temporary file (a no-op after finish)."""
        try:
            self._close_writer()
        except Exception:  # noqa: BLE001  (ffmpeg's own failure must not hide the one being handled)
            pass
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if self._tmp is not None:
            try:
                self._tmp.unlink()
            except OSError:
                pass
            self._tmp = None

    def _close_writer(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None and self._started:
            writer.close()


def parse_fps(text: str) -> float:
    """--fps: a frame rate in [MIN_FPS, MAX_FPS]."""
    import argparse

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of frames per second, got '{text}'") from None
    if not (math.isfinite(v) and MIN_FPS <= v <= MAX_FPS):
        raise argparse.ArgumentTypeError(f"must be in [{MIN_FPS:g}, {MAX_FPS:g}], got '{text}'")
    return v
