"""Compare a rendered image with a reference: error statistics, FLIP, and a side-by-side picture.

No GL here, so the test suite and report tools can share it.  Images are (H, W, 3) linear
radiance (float32 or float64), row 0 = top.  Definitions (docs/accuracy.md):

- per-pixel error e = max over the three channels of |test - ref| (linear radiance);
- ``max_abs`` = max e, ``p99_abs`` = 99th percentile of e over the pixels;
- ``mean_abs`` = mean of |test - ref| over every pixel and channel, ``rmse`` = its root-mean-square;
- ``flip`` = mean of NVIDIA's FLIP (LDR) between the sRGB encodings of both images clamped to
  [0, 1], as floats (flip-evaluator silently misreads uint8 input).

A NaN or infinity in either image makes the linear statistics NaN or infinite, so it cannot hide;
FLIP, which cannot take them, sees NaN as 0 and +-inf as 1 or 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.image_io import srgb_encode, to_srgb8

# Bounds of the GPU-vs-reference tests (docs/accuracy.md), linear radiance; P99 is also the heat-map's white.
P99_BOUND = 2e-3  # on p99_abs
MEAN_BOUND = 5e-4  # on mean_abs


def _pair(test: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(test, dtype=np.float64)
    r = np.asarray(ref, dtype=np.float64)
    if t.shape != r.shape or t.ndim != 3 or t.shape[2] != 3:
        raise ValueError(f"images must both be (H, W, 3), got {t.shape} and {r.shape}")
    return t, r


def pixel_error(test: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(H, W) max over channels of |test - ref|."""
    t, r = _pair(test, ref)
    return np.abs(t - r).max(axis=2)


def flip_mean(test: np.ndarray, ref: np.ndarray) -> float:
    """Mean LDR-FLIP of the sRGB-encoded, clamped images (0 = identical)."""
    import flip_evaluator

    t, r = _pair(test, ref)
    enc = [srgb_encode(np.nan_to_num(x, nan=0.0, posinf=1.0, neginf=0.0)).astype(np.float32) for x in (r, t)]
    _, mean, _ = flip_evaluator.evaluate(enc[0], enc[1], "LDR", applyMagma=False)
    return float(mean)


def image_metrics(test: np.ndarray, ref: np.ndarray) -> dict[str, float]:
    """max_abs, mean_abs, p99_abs, rmse (linear radiance) and flip of `test` against `ref`."""
    t, r = _pair(test, ref)
    diff = t - r
    e = np.abs(diff).max(axis=2)
    return {
        "max_abs": float(e.max()),
        "mean_abs": float(np.abs(diff).mean()),
        "p99_abs": float(np.percentile(e, 99)),
        "rmse": float(np.sqrt(np.mean(diff * diff))),
        "flip": flip_mean(t, r),
    }


# Heat-map ramp: black -> blue -> magenta -> orange -> white at the bound (and beyond).
_RAMP_X = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
_RAMP_RGB = np.array([[0, 0, 0], [0, 40, 200], [200, 0, 200], [255, 150, 0], [255, 255, 255]], dtype=np.float64)


def heat_map(error: np.ndarray, bound: float = P99_BOUND) -> np.ndarray:
    """uint8 (H, W, 3) colour ramp of a (H, W) error: 0 black, `bound` and above white, NaN green."""
    x = np.clip(np.nan_to_num(error / bound, nan=0.0, posinf=1.0), 0.0, 1.0)
    rgb = np.stack([np.interp(x, _RAMP_X, _RAMP_RGB[:, c]) for c in range(3)], axis=-1)
    rgb[np.isnan(error)] = (0, 255, 0)
    return np.floor(rgb + 0.5).astype(np.uint8)


def _labelled(panels: list[tuple[str, np.ndarray]], gap: int = 4, band: int = 14):
    from PIL import Image, ImageDraw

    h, w = panels[0][1].shape[:2]
    sheet = Image.new("RGB", (len(panels) * w + (len(panels) - 1) * gap, h + band), (40, 40, 40))
    draw = ImageDraw.Draw(sheet)
    for i, (label, pixels) in enumerate(panels):
        x = i * (w + gap)
        sheet.paste(Image.fromarray(pixels, "RGB"), (x, band))
        draw.text((x + 2, 1), label, fill=(230, 230, 230))
    return sheet


def write_comparison(
    folder: str | Path, name: str, test: np.ndarray, ref: np.ndarray, bound: float = P99_BOUND
) -> Path:
    """Write <name>-compare.png (test | reference | error heat-map) and both images as .npy; return the PNG.

    The heat-map shows per-pixel max-over-channels |test - ref| with `bound` at full intensity.
    """
    t, r = _pair(test, ref)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / f"{name}-test.npy", np.asarray(test, dtype=np.float32))
    np.save(out / f"{name}-reference.npy", np.asarray(ref, dtype=np.float32))
    err = np.abs(t - r).max(axis=2)
    sheet = _labelled(
        [
            ("GPU (test)", to_srgb8(np.nan_to_num(t))),
            ("reference", to_srgb8(np.nan_to_num(r))),
            (f"|error|, white >= {bound:g}", heat_map(err, bound)),
        ]
    )
    png = out / f"{name}-compare.png"
    sheet.save(png)
    return png
