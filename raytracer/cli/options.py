"""The command line's flags (build_parser), their parsed form (RunOptions) and the rules of which
flags go together (check_combinations).  No GL: --help and flag errors work without libEGL."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from dataclasses import dataclass

from ..app.input_map import help_text
from ..app.progressive import LIGHT_MOTIONS
from ..app.video import parse_fps
from ..core.flags import OneLineParser, int_in
from ..core.rules import (
    MAX_BOUNCES,
    MAX_EXPOSURE,
    MAX_FIRST_SAMPLE,
    MAX_MAGNITUDE,
    MAX_PIXELS,
    MAX_SEED,
    MAX_SPP,
    VIEWS,
)
from ..errors import UserError
from ..gl import CHOICES as GL_BACKENDS
from ..resources import DEFAULT_SCENE
from ..version import version as package_version

_Parser = OneLineParser
_int_in = int_in


def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got '{text}'") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got '{text}'")
    if abs(v) > MAX_MAGNITUDE:  # orbit_speed * time must stay a finite angle
        raise argparse.ArgumentTypeError(f"must be at most {MAX_MAGNITUDE:g} in magnitude, got '{text}'")
    return v


def _vec3(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"must be X,Y,Z (--camera-position=-1,2,3 for a leading minus), got '{text}'")
    return tuple(_finite(p.strip()) for p in parts)  # type: ignore[return-value]


@dataclass(frozen=True)
class RunOptions:
    """The parsed command line, converted once (build_parser's flags, None where not given)."""

    scene: str
    output: str | None
    headless: bool
    width: int | None
    height: int | None
    max_bounces: int | None
    time: float | None
    renderer: str
    general_shader: bool
    view: str | None
    double: bool
    naive_intersect: bool
    spp: int
    seed: int | None
    progressive: bool
    gl_backend: str | None
    gpu: int | None
    info: bool
    camera_position: tuple[float, float, float] | None
    yaw: float | None
    pitch: float | None
    frames: int | None
    max_samples: int | None
    motion_frame_ms: float | None
    light_motion: str | None
    screenshot_dir: str | None
    no_reload: bool
    log_state: bool
    record: str | None
    replay: str | None
    output_dir: str | None
    every: int | None
    video: str | None
    fps: float | None
    inspect: tuple[int, int] | None  # the ray inspector's two flags (check_inspect)
    json: str | None
    first_sample: int | None = None  # --first-sample (a batch of a longer render; docs/distributed.md)
    exposure: float | None = None  # display: overrides [render] exposure (EV)
    tone_map: str | None = None  # display: overrides [render] tone_map


def _prog() -> str:
    """The command as the user typed it: main.py, raytracer (the console script) or python -m raytracer."""
    name = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return "python -m raytracer" if name == "__main__.py" else name if name in ("main.py", "raytracer") else "main.py"


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=_prog(),
        description="Interactive GPU raytracer (fragment-shader ray tracing on a fullscreen quad).",
        epilog="keys in the window:\n" + help_text(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    p.add_argument("--scene", default=str(DEFAULT_SCENE), help="scene file (TOML); default: scenes/default.toml")
    p.add_argument("--output", metavar="FILE", help="render one frame headless to FILE (.png, .npy, .pfm or .exr)")
    p.add_argument("--headless", action="store_true", help="render offscreen (needs --output)")
    p.add_argument("--width", type=_int_in(1, MAX_PIXELS), help="image width, overrides [render] width")
    p.add_argument("--height", type=_int_in(1, MAX_PIXELS), help="image height, overrides [render] height")
    p.add_argument("--max-bounces", type=_int_in(0, MAX_BOUNCES), help="overrides [render] max_bounces")
    p.add_argument("--time", type=_finite, help="animation time in seconds for orbiting lights (default 0)")
    p.add_argument(
        "--renderer",
        choices=("gpu", "reference"),
        default="gpu",
        help="gpu: the GLSL shader (default); reference: the float64 CPU renderer",
    )
    p.add_argument("--general-shader", action="store_true", help="use the shader with every feature on")
    p.add_argument(
        "--view", choices=VIEWS, help="debug view: shaded (default), normals, id, distance, bounces, fresnel, albedo"
    )
    p.add_argument(
        "--double", action="store_true", help="float64 arithmetic in the shader (GLSL 4.00 doubles; up to 256 spheres)"
    )
    p.add_argument(
        "--naive-intersect",
        action="store_true",
        help="debug: the textbook ray/sphere quadratic, not the stable one (docs/stability.md)",
    )
    p.add_argument(
        "--spp",
        type=_int_in(1, MAX_SPP),
        default=1,
        help="headless: samples per pixel (jittered when > 1; docs/model.md, 'Sampling')",
    )
    p.add_argument("--seed", type=_int_in(0, MAX_SEED), help="seed of the Monte Carlo samples (default 0)")
    p.add_argument(
        "--first-sample",
        type=_int_in(0, MAX_FIRST_SAMPLE),
        metavar="S",
        help="headless: render samples S..S+spp-1 of the sequence --spp S+spp draws (a batch to merge; "
        "docs/distributed.md)",
    )
    p.add_argument(
        "--progressive",
        action="store_true",
        help="headless: sample as the window does (sample 0 through pixel centres, the rest jittered), "
        "so --spp N equals a window screenshot after N samples",
    )
    gl = p.add_argument_group("OpenGL context (docs/gpu.md)")
    gl.add_argument(
        "--gl-backend",
        choices=GL_BACKENDS,
        help="headless context: auto (default; egl-device, surfaceless, osmesa, glfw in that order on "
        "Linux, glfw elsewhere), or one of them alone; env RAYTRACER_GL_BACKEND",
    )
    gl.add_argument(
        "--gpu",
        type=_int_in(0, 1023),
        metavar="N",
        help="render on EGL device N (the numbering --info prints; implies egl-device); env RAYTRACER_EGL_DEVICE",
    )
    gl.add_argument(
        "--info",
        action="store_true",
        help="print one JSON object (backend, GL_VENDOR, GL_RENDERER, GL_VERSION, GLSL version, "
        "software rasteriser or not) and exit",
    )
    cam = p.add_argument_group("camera (overrides the scene's [camera]; the window starts there, R returns there)")
    cam.add_argument(
        "--camera-position",
        type=_vec3,
        metavar="X,Y,Z",
        help="position; write --camera-position=-1,2,3 when X is negative",
    )
    cam.add_argument("--yaw", type=_finite, metavar="DEG", help="yaw in degrees (-90 looks down -Z)")
    cam.add_argument("--pitch", type=_finite, metavar="DEG", help="pitch in degrees (clamped to +-89)")
    win = p.add_argument_group("window")
    win.add_argument("--frames", type=_int_in(1, 10**9), help="quit after this many frames")
    win.add_argument(
        "--max-samples",
        type=_int_in(1, MAX_SPP),
        help="stop progressive refinement after N samples (default 4096; 1: no accumulation)",
    )
    win.add_argument(
        "--motion-frame-ms",
        type=_finite,
        metavar="MS",
        help="while the view moves, render at reduced resolution so a frame takes about MS "
        "(default 25; 0: always full resolution; a replay uses the recorded value)",
    )
    win.add_argument(
        "--light-motion",
        choices=LIGHT_MOTIONS,
        help="while only the lights move: scaled (default), each frame one light state at the motion budget's "
        "size; bands, every k-th band of rows traced over the last lights' image (a replay uses the recorded mode)",
    )
    win.add_argument("--screenshot-dir", metavar="DIR", help="where F12 saves screenshots (default: current folder)")
    win.add_argument(
        "--no-reload",
        action="store_true",
        help="do not reload the scene and shaders when they change (an installed package has only "
        "the scene file to reload: its shaders are part of it)",
    )
    win.add_argument(
        "--log-state",
        action="store_true",
        help="print one JSON line per frame to stdout: time, camera position, yaw, pitch, fps, ... "
        "(also with --replay)",
    )
    rec = p.add_argument_group("record and replay")
    rec.add_argument("--record", metavar="FILE", help="write each frame's time and input events to FILE (JSON lines)")
    rec.add_argument(
        "--replay", metavar="FILE", help="replay a --record FILE in the window (Esc stops), or headless (--output-dir)"
    )
    rec.add_argument(
        "--output-dir",
        metavar="DIR",
        help="with --replay: render headless to DIR/frame-NNNNNN.png (N: the recorded frame)",
    )
    rec.add_argument(
        "--every", type=_int_in(1, 10**9), help="with --output-dir or --video: write every N-th frame (default 1)"
    )
    rec.add_argument(
        "--video",
        metavar="FILE.mp4",
        help="with --replay: render headless into an H.264 MP4 (the frames --output-dir writes)",
    )
    rec.add_argument(
        "--fps", type=parse_fps, help="with --video: frames per second (default: the recorded flight's duration)"
    )
    _add_inspect_flags(p)
    _add_display_flags(p)
    return p


def _exposure(text: str) -> float:
    v = _finite(text)
    if not -MAX_EXPOSURE <= v <= MAX_EXPOSURE:
        raise argparse.ArgumentTypeError(f"must be in [-{MAX_EXPOSURE:g}, {MAX_EXPOSURE:g}] EV, got '{text}'")
    return v


def _add_display_flags(parser: argparse.ArgumentParser) -> None:
    """--exposure and --tone-map: the display of the window, .png, --output-dir, --video (docs/model.md)."""
    from ..core.rules import TONE_MAPS

    g = parser.add_argument_group("display (the window, .png and video frames; .npy/.pfm/.exr stay linear)")
    g.add_argument("--exposure", type=_exposure, metavar="EV", help="overrides [render] exposure: radiance x 2^EV")
    g.add_argument("--tone-map", choices=TONE_MAPS, help="overrides [render] tone_map (default clamp)")


def parse_options(argv: list[str] | None = None) -> RunOptions:
    """The command line as RunOptions (argparse exits 2 with one line on a bad flag)."""
    return RunOptions(**vars(build_parser().parse_args(argv)))


# Flags that mean nothing for a single headless render (--frames is ignored there, as it always was).
WINDOW_ONLY = ("max_samples", "motion_frame_ms", "screenshot_dir", "no_reload", "log_state", "light_motion")
WINDOW_ONLY += ("record", "video", "fps")  # the window's, and a replay's video
_FLAG = lambda name: "--" + name.replace("_", "-")  # noqa: E731


def check_combinations(opts: RunOptions) -> RunOptions:
    """Reject flags that do not go together; returns the options with the headless GL backend
    resolved and a single render's defaults filled in."""
    from ..gl import resolve

    choice = resolve(opts.gl_backend, opts.gpu)  # a bad RAYTRACER_GL_BACKEND / _EGL_DEVICE is a usage error too
    headless = bool(opts.output or opts.output_dir or opts.video or opts.info)
    if opts.info and (opts.output or opts.output_dir or opts.video or opts.replay or opts.record):
        raise UserError("--info: prints the OpenGL context and exits; run it on its own")
    if not headless and opts.gl_backend not in (None, "auto", "glfw"):
        raise UserError(
            f"--gl-backend {opts.gl_backend}: the window's context comes from GLFW; this backend is for "
            "headless renders (--output FILE, --replay FILE --output-dir DIR or --video, --info)"
        )
    if not headless and opts.gpu is not None:
        raise UserError("--gpu: chooses an EGL device for headless renders (--output FILE, --info)")
    if opts.headless and not (opts.output or opts.output_dir):
        raise UserError("--headless: needs --output FILE (or --replay FILE --output-dir DIR)")
    if opts.output:
        for name in (*WINDOW_ONLY, "replay", "output_dir", "every"):
            if getattr(opts, name) not in (None, False):
                raise UserError(
                    f"{_FLAG(name)}: not for a single headless render (--output)"
                    + ("; replay into --output-dir DIR instead" if name == "replay" else "")
                )
    if opts.output_dir and not opts.replay:
        raise UserError("--output-dir: needs --replay FILE (a single frame is --output FILE)")
    if opts.every is not None and not (opts.output_dir or opts.video):
        raise UserError("--every: needs --replay FILE --output-dir DIR (or --video FILE.mp4)")
    if opts.video and not opts.replay:
        raise UserError("--video: needs --replay FILE (a video of a recorded flight)")
    if opts.fps is not None and not opts.video:
        raise UserError("--fps: needs --video FILE.mp4")
    if opts.progressive and not opts.output:
        raise UserError("--progressive: only for a headless render (--output FILE)")
    if opts.first_sample is not None and not opts.output:
        raise UserError("--first-sample: only for a headless render (--output FILE)")
    if opts.record and opts.replay:
        raise UserError("--record and --replay: choose one")
    if (opts.output_dir or opts.video) and opts.record:
        raise UserError("--record: only in the window")
    if not opts.output and opts.renderer != "gpu":
        raise UserError("--renderer reference: only for headless renders (add --output FILE)")
    if headless:
        opts = dataclasses.replace(opts, gl_backend=choice.backend, gpu=choice.gpu)
    if opts.output:
        opts = dataclasses.replace(opts, view=opts.view or "shaded", seed=opts.seed or 0, time=opts.time or 0.0)
    return opts


# Flags that make no sense for one pixel's tree (with the reason in the message): every window-only one,
# so a new window flag is refused here too, and the headless render's, the replay's and the shader's.
_NOT_WITH_INSPECT = {
    **dict.fromkeys(("frames", *WINDOW_ONLY), "the window"),
    **dict.fromkeys(("replay", "output_dir", "video", "every"), "a replay"),
    "fps": "a video",
    **dict.fromkeys(("output", "headless", "progressive", "first_sample"), "a headless render"),
    "info": "--info",
    **dict.fromkeys(("general_shader", "double", "naive_intersect"), "the GPU's shader choice"),
}


def parse_pixel(text: str) -> tuple[int, int]:
    """X,Y as two non-negative integers (argparse type of --inspect)."""
    parts = text.split(",")
    try:
        x, y = (int(p.strip()) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be X,Y (two integers, row 0 at the top), got '{text}'") from None
    if x < 0 or y < 0:
        raise argparse.ArgumentTypeError(f"must be X,Y with X, Y >= 0, got '{text}'")
    return x, y


def _add_inspect_flags(parser: argparse.ArgumentParser) -> None:
    """--inspect and --json, in their own group of --help."""
    g = parser.add_argument_group("ray inspector (the float64 reference's ray tree of one pixel)")
    g.add_argument(
        "--inspect",
        type=parse_pixel,
        metavar="X,Y",
        help="print the ray tree of pixel X,Y (row 0 at the top, as in .npy) with every term, and exit",
    )
    g.add_argument("--json", metavar="FILE", help="with --inspect: write the tree as JSON to FILE (- for stdout)")


def check_inspect(opts: RunOptions) -> RunOptions:
    """Reject the flags that do not go with --inspect / --json (one-line UserError, exit 2); returns
    the options with the headless GL backend resolved (as for --output)."""
    from ..gl import resolve

    if opts.inspect is None:
        raise UserError("--json: needs --inspect X,Y")
    for name, what in _NOT_WITH_INSPECT.items():
        if getattr(opts, name) not in (None, False):
            raise UserError(f"{_FLAG(name)}: not for --inspect (that is for {what})")
    if opts.view not in (None, "shaded"):
        raise UserError("--view: not for --inspect (the tree is the shaded view's)")
    if opts.spp != 1 or opts.seed not in (None, 0):
        raise UserError("--spp/--seed: not for --inspect (the tree is sample 0's, seed 0)")
    if opts.json not in (None, "-"):
        from ..core.image_io import check_output_path

        check_output_path(opts.json, "--json", (".json",), "file")
    choice = resolve(opts.gl_backend, opts.gpu)
    return dataclasses.replace(opts, gl_backend=choice.backend, gpu=choice.gpu)
