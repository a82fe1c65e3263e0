"""Merge sample batches of one image into its mean and a per-pixel variance of that mean.

Batch i holds the mean m_i of n_i samples (its sidecar says n_i = spp and its first sample).  The
merged image is sum(n_i m_i) / sum(n_i) in float64, summed in the order of first samples (the job
order), so any order of completion gives the same bits.  The spread of the batch means is
accumulated with Chan, Golub & LeVeque's pairwise update (Stanford CS-TR-79-773):

    n = n_a + n_b,  delta = m_b - m_a,  M2 = M2_a + M2_b + delta^2 n_a n_b / n,

each batch entering with M2 = 0 (the GPU keeps no per-sample moments).  Since Var(m_i) = s^2 / n_i,
E[M2] = (B - 1) s^2 for B batches, so M2 / (B - 1) estimates the per-sample variance s^2 and

    variance = M2 / ((B - 1) N)            (N = sum n_i)

the variance of the merged mean: its square root is the per-pixel standard error, the error bar.
It is written beside the image as `<stem>.variance<suffix>`: float32 (H, W, 3), the same format as
the image, per channel, linear radiance squared (all zeros for a single batch: no spread to measure).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.image_io import read_pfm, write_image
from ..errors import UserError, one_line
from .job import check_int, sidecar_of


@dataclass(frozen=True)
class Batch:
    """One batch: its samples' mean image, their count, the first sample's index, the image's hash."""

    mean: np.ndarray
    count: int
    first_sample: int
    image_hash: str | None = None


@dataclass(frozen=True)
class Merged:
    """The merged mean (float64), the variance of that mean (float64), the total sample count and
    how many batches went in."""

    mean: np.ndarray
    variance: np.ndarray
    count: int
    batches: int


def read_image(path: str | os.PathLike[str]) -> np.ndarray:
    """A linear float image (.npy or .pfm) as float32 (H, W, 3), row 0 at the top."""
    p = Path(path)
    try:
        if p.suffix.lower() == ".npy":
            image = np.load(p, allow_pickle=False)
        elif p.suffix.lower() == ".pfm":
            image = read_pfm(p)
        else:
            raise UserError(f"{one_line(str(p))}: a batch must be .npy or .pfm (linear float32)")
    except (OSError, ValueError) as e:
        raise UserError(f"{one_line(str(p))}: cannot read the batch: {one_line(str(e), 200)}") from None
    if image.ndim != 3 or image.shape[2] != 3:
        raise UserError(f"{one_line(str(p))}: a batch must be an (H, W, 3) image, got shape {image.shape}")
    return image.astype(np.float32, copy=False)


def read_batch(path: str | os.PathLike[str]) -> Batch:
    """A batch file and its sidecar (<file>.json: spp, first_sample, image_hash)."""
    side = sidecar_of(path)
    try:
        meta = json.loads(side.read_text(encoding="utf-8"))
        count, first = meta["spp"], meta["first_sample"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise UserError(f"{one_line(str(side))}: not a batch's sidecar ({one_line(str(e), 120)})") from None
    for name, value, lo in (("spp", count, 1), ("first_sample", first, 0)):  # 0 samples would divide by 0
        check_int(f"{one_line(str(side))}: {name}", value, lo)
    return Batch(read_image(path), count, first, meta.get("image_hash"))


def merge_arrays(batches: Sequence[Batch]) -> Merged:
    """The float64 mean of `batches` weighted by their counts, in order of first sample, and the
    variance of that mean (Chan et al.'s pairwise update; module doc).  Batches of different images
    or with overlapping samples are a UserError."""
    if not batches:
        raise UserError("merge_batches: no batches")
    ordered = sorted(batches, key=lambda b: b.first_sample)
    hashes = {b.image_hash for b in ordered}
    if len(hashes) > 1:
        raise UserError("merge_batches: the batches belong to different images (scene, camera, seed or size differ)")
    shape = ordered[0].mean.shape
    for a, b in zip(ordered, ordered[1:], strict=False):
        if b.first_sample < a.first_sample + a.count:
            raise UserError(
                f"merge_batches: batches from samples {a.first_sample} and {b.first_sample} overlap "
                f"(the first holds {a.count})"
            )
        if b.mean.shape != shape:
            raise UserError(f"merge_batches: images of shapes {shape} and {b.mean.shape}")
    total = np.zeros(shape, np.float64)
    n = 0
    mean = np.zeros(shape, np.float64)
    m2 = np.zeros(shape, np.float64)
    for b in ordered:
        x = b.mean.astype(np.float64)
        total += b.count * x  # the stated merge: sum n_i m_i in job order
        n_new = n + b.count
        delta = x - mean  # Chan et al.: the batch joins with M2_b = 0
        mean += delta * (b.count / n_new)
        m2 += delta * delta * (n * b.count / n_new)
        n = n_new
    variance = m2 / ((len(ordered) - 1) * n) if len(ordered) > 1 else np.zeros(shape)
    return Merged(total / n, variance, n, len(ordered))


def variance_path(output: str | os.PathLike[str]) -> Path:
    """big.npy -> big.variance.npy."""
    p = Path(output)
    return p.with_name(f"{p.stem}.variance{p.suffix}")


def merge_batches(paths: Sequence[str | os.PathLike[str]], output: str | os.PathLike[str] | None = None) -> np.ndarray:
    """The merged image (float32 (H, W, 3)) of the batch files `paths` (any order); with `output`
    it is written there and its variance beside it (variance_path), both atomically, by suffix."""
    merged = merge_arrays([read_batch(p) for p in paths])
    image = merged.mean.astype(np.float32)
    if output is not None:
        write_image(variance_path(output), merged.variance.astype(np.float32), flag="merge_batches")
        write_image(output, image, flag="merge_batches")
    return image
