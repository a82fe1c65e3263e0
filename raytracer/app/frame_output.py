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
import sys
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ..core.image_io import write_atomic, write_image
from ..errors import UserError, one_line

_NAME = re.compile(r"screenshot-(\d+)(?:-headless)?\.(?:png|json|toml)")


def next_path(folder: Path) -> Path:
    """screenshot-NNNN.png after the highest number already in `folder` (4 digits, more if needed)."""
    try:
        names = os.listdir(folder)
    except OSError as e:
        raise UserError(f"{one_line(str(folder))}: --screenshot-dir: cannot list: {e.strerror or e}") from None
    n = max((int(m[1]) for m in map(_NAME.fullmatch, names) if m), default=0) + 1
    while any((folder / f"screenshot-{n:04d}.{ext}").exists() for ext in ("png", "json", "toml")):
        n += 1
    return folder / f"screenshot-{n:04d}.png"


def headless_argv(flags: tuple[str, ...] | list[str], state: dict[str, Any], output: str) -> list[str]:
    """Arguments of main.py that render `state` headless: `flags` (scene and shader switches) plus the
    camera, light time, size, view and the window's sampling.  Floats are written as Python's
    round-trip repr after '=', so a leading minus is never taken for an option."""
    x, y, z = (repr(float(c)) for c in state["position"])
    return [
        *flags,
        f"--camera-position={x},{y},{z}",
        f"--yaw={float(state['yaw'])!r}",
        f"--pitch={float(state['pitch'])!r}",
        f"--time={float(state['light_time'])!r}",
        "--width",
        str(state["width"]),
        "--height",
        str(state["height"]),
        "--view",
        state["view"],
        "--spp",
        str(state["samples"]),
        "--seed",
        str(state["seed"]),
        "--progressive",
        *_display_flags(state),
        "--output",
        output,
    ]


def _display_flags(state: dict[str, Any]) -> list[str]:
    """--exposure/--tone-map of the state (the scene's [render] values; absent: the defaults, no flags)."""
    flags = []
    if "exposure" in state:
        flags.append(f"--exposure={float(state['exposure'])!r}")
    if "tone_map" in state:
        flags += ["--tone-map", state["tone_map"]]
    return flags


def display_of(app: Any) -> tuple[float, str]:
    """The exposure and tone map the window shows `app`'s scene with ([render] exposure, tone_map)."""
    render = getattr(getattr(app, "scene", None), "render", None)
    return (getattr(render, "exposure", 0.0), getattr(render, "tone_map", "clamp"))


def save(folder: Path, image: np.ndarray, state: dict[str, Any], flags: tuple[str, ...] = (), scene=None) -> Path:
    """Write the next screenshot-NNNN.png of `image` (linear, H x W x 3) and its .json; returns the PNG.

    `scene`, when given (the control panel's edited scene), is saved beside them as screenshot-NNNN.toml
    and `--scene` in the headless arguments names that copy, so they still render the same image."""
    path = next_path(folder)
    headless = (folder.resolve() / f"{path.stem}-headless.png").as_posix()
    if scene is not None:
        from ..core.writer import save_scene

        copy = path.with_suffix(".toml")
        save_scene(scene, copy)
        flags = ("--scene", copy.resolve().as_posix(), *_without_scene(flags))
        state = {**state, "scene": copy.name}
    sidecar = {"image": path.name, **state, "headless": headless_argv(flags, state, headless)}
    write_atomic(path.with_suffix(".json"), (json.dumps(sidecar, indent=1) + "\n").encode(), "screenshot")
    write_image(path, image, exposure=float(state.get("exposure", 0.0)), tone_map=state.get("tone_map", "clamp"))
    return path


def _without_scene(flags: tuple[str, ...]) -> list[str]:
    """`flags` without their `--scene FILE`."""
    out, skip = [], False
    for f in flags:
        if skip:
            skip = False
        elif f == "--scene":
            skip = True
        else:
            out.append(f)
    return out


class FrameOutput:
    """What leaves the application as images: F12 screenshots into `screenshot_dir`, and every
    `every`-th frame as output_dir/frame-NNNNNN.png and into `video` (a video.VideoWriter)."""

    def __init__(
        self,
        screenshot_dir: Path = Path("."),
        headless_flags: tuple[str, ...] = (),
        output_dir: Path | None = None,
        video: Any = None,
        every: int = 1,
    ) -> None:
        self.screenshot_dir = screenshot_dir
        self.headless_flags = headless_flags
        self.output_dir = output_dir
        self.video = video
        self.every = every
        self.screenshot_wanted = False  # F12 was pressed: taken once this frame is drawn
        self.screenshots: list[Path] = []

    def request_screenshot(self) -> None:
        self.screenshot_wanted = True

    def take_screenshot(
        self, image: np.ndarray, state: dict[str, Any], flags: tuple[str, ...] | None = None, scene=None
    ) -> None:
        """Save the requested screenshot; a failure is reported on stderr and the window goes on.
        `flags` and `scene` (an edited scene to save beside it) replace the command line's when given."""
        self.screenshot_wanted = False
        try:
            path = save(self.screenshot_dir, image, state, self.headless_flags if flags is None else flags, scene)
        except UserError as e:
            print(f"error: {one_line(str(e))}", file=sys.stderr, flush=True)
        else:
            self.screenshots.append(path)
            print(f"saved {path}", file=sys.stderr, flush=True)

    def writes(self, frame_index: int) -> bool:
        """Whether frame `frame_index` goes to the output folder or the video."""
        return (self.output_dir is not None or self.video is not None) and frame_index % self.every == 0

    def write(self, image: np.ndarray, frame_index: int, exposure: float = 0.0, tone_map: str = "clamp") -> None:
        if self.output_dir is not None:
            path = self.output_dir / f"frame-{frame_index:06d}.png"
            write_image(path, image, exposure=exposure, tone_map=tone_map)
        if self.video is not None:
            if exposure == 0.0 and tone_map == "clamp":
                self.video.write(image)
            else:
                self.video.write(image, exposure=exposure, tone_map=tone_map)

    def after_draw(self, app: Any, target: Any) -> None:
        """Screenshot, frame output and the periodic NaN check, sharing one read-back."""
        image = None
        if self.screenshot_wanted:
            image = target.read()
            state = {**camera_state(app), "width": target.width, "height": target.height}
            exposure, tone_map = display_of(app)
            if (exposure, tone_map) != (0.0, "clamp"):
                state.update(exposure=exposure, tone_map=tone_map)
            state["nonfinite_pixels"] = _check(app, image)
            flags, edited = app.panel.screenshot_source(self.headless_flags) if app.panel else (None, None)
            self.take_screenshot(image, state, flags, edited)
        if self.writes(app.frame_index):
            if image is None:
                image = target.read()
                _check(app, image)
            self.write(image, app.frame_index, *display_of(app))
        elif image is None and app.nan.due(app.clock):
            if app.panel is not None and app.panel.shown:  # the shaded view's alpha counts each pixel's rays
                rgba = target.read(channels=4)
                p = app.progressive  # a banded frame traced only some of the target's rows
                app.panel.count_rays(rgba, app.view, app.frame_dt, p.last_fraction if p.last_scale == 1 else 1.0)
                _check(app, rgba[..., :3])
            else:
                _check(app, target.read())


def camera_state(app: Any) -> dict:
    """The camera state of this frame, as the screenshot sidecars write it."""
    cam = app.camera
    return {
        "frame": app.frame_index,
        "time": app.clock,
        "position": [float(c) for c in cam.position],
        "yaw": cam.yaw,
        "pitch": cam.pitch,
        "fov": cam.fov,
        "light_time": app.light_time,
        "view": app.view,
        "samples": app.progressive.samples,
        "seed": app.options.seed,
    }


def _check(app: Any, image: np.ndarray) -> int:
    """The NaN/Inf check of one read-back; the number of non-finite pixels."""
    context = f"view {app.view}, {app.progressive.samples} samples"
    return app.nan.check(image, app.clock, app.frame_index, context)


class StateLog:
    """--log-state: one JSON line per frame (time, camera, fps, sizes, samples, view, ...) to `file`."""

    def __init__(self, file: TextIO) -> None:
        self.file = file

    def write(self, app: Any, frame: Any) -> None:
        cam, progressive = app.camera, app.progressive
        line = {
            "time": app.clock,
            "position": [float(c) for c in cam.position],
            "yaw": cam.yaw,
            "pitch": cam.pitch,
            "fps": round(1.0 / frame.dt, 1) if frame.dt > 0 else None,
            "frame": app.frame_index,
            "dt": frame.dt,
            "size": list(frame.size),
            "render_size": list(app.render_size),
            "samples": progressive.samples,
            "view": app.view,
            "light_time": app.light_time,
            "paused": app.paused,
            "speed": app.move_speed,
            "captured": app.window.mouse_captured,
            "held": sorted(app.input.held),
            "nonfinite": app.nan.total,
            "nan_checks": app.nan.checks,
        }
        if app.panel is not None:
            line.update(app.panel.log_fields())
        self.file.write(json.dumps(line) + "\n")
        self.file.flush()
