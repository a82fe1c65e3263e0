"""F12: numbered screenshots of what the window shows, each with the state that reproduces it.

The image is the window's float target (the running mean of its samples) encoded as the window
shows it: 8-bit sRGB (image_io.to_srgb8), at the framebuffer's full size.  Beside each
screenshot-NNNN.png a screenshot-NNNN.json holds the camera state (position, yaw, pitch, light
time, view, sample count, seed, size) and `headless`: the arguments of `python main.py` that
render the same image headless (`--camera-position/--yaw/--pitch/--time ... --spp N
--progressive`): bit for bit the same PNG.  Numbers continue after the highest one in the folder;
no existing file is ever overwritten (one writer per folder assumed).  Both files are written
atomically (a temporary file renamed), the .json first.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from .errors import UserError, one_line
from .image_io import write_atomic, write_image

_NAME = re.compile(r"screenshot-(\d+)(?:-headless)?\.(?:png|json)")


def next_path(folder: Path) -> Path:
    """screenshot-NNNN.png after the highest number already in `folder` (4 digits, more if needed)."""
    try:
        names = os.listdir(folder)
    except OSError as e:
        raise UserError(f"{one_line(str(folder))}: --screenshot-dir: cannot list: {e.strerror or e}") from None
    n = max((int(m[1]) for m in map(_NAME.fullmatch, names) if m), default=0) + 1
    while (folder / f"screenshot-{n:04d}.png").exists() or (folder / f"screenshot-{n:04d}.json").exists():
        n += 1
    return folder / f"screenshot-{n:04d}.png"


def headless_argv(flags: tuple[str, ...] | list[str], state: dict[str, Any], output: str) -> list[str]:
    """Arguments of main.py that render `state` headless: `flags` (scene and shader switches) plus the
    camera, light time, size, view and the window's sampling.  Floats are written as Python's
    round-trip repr after '=', so a leading minus is never taken for an option."""
    x, y, z = (repr(float(c)) for c in state["position"])
    return [
        *flags,
        f"--camera-position={x},{y},{z}", f"--yaw={float(state['yaw'])!r}", f"--pitch={float(state['pitch'])!r}",
        f"--time={float(state['light_time'])!r}", "--width", str(state["width"]), "--height", str(state["height"]),
        "--view", state["view"], "--spp", str(state["samples"]), "--seed", str(state["seed"]), "--progressive",
        "--output", output,
    ]  # fmt: skip


def save(folder: Path, image: np.ndarray, state: dict[str, Any], flags: tuple[str, ...] = ()) -> Path:
    """Write the next screenshot-NNNN.png of `image` (linear, H x W x 3) and its .json; returns the PNG."""
    path = next_path(folder)
    headless = (folder.resolve() / f"{path.stem}-headless.png").as_posix()
    sidecar = {"image": path.name, **state, "headless": headless_argv(flags, state, headless)}
    write_atomic(path.with_suffix(".json"), (json.dumps(sidecar, indent=1) + "\n").encode(), "screenshot")
    write_image(path, image)
    return path
