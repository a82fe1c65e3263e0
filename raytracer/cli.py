"""Command line: `python main.py` opens the window; `--output FILE` renders one frame headless;
`--record FILE` / `--replay FILE` record a flight and replay it (in the window, or headless into
`--output-dir` as an image sequence).

Exit codes: 0 success, 2 bad input (scene, flags, output path), 1 no usable OpenGL (or any other
failure that is not the input's fault).  Every error is one line on stderr, never a traceback
(RAYTRACER_DEBUG=1 re-raises unexpected exceptions); only a shader compile error prints more:
the driver's log mapped to shaders/ file:line.

Nothing here imports OpenGL at module level, so `--help`, flag and scene errors work even where
libEGL is missing, and a missing libEGL is reported as such (exit 1).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from .errors import GLEnvironmentError, UserError, gl_failure, one_line, report
from .gl_backends import CHOICES as GL_BACKENDS
from .input_map import help_text
from .progressive import LIGHT_MOTIONS
from .resources import DEFAULT_SCENE
from .scene_loader import MAX_BOUNCES, MAX_MAGNITUDE, MAX_PIXELS
from .shader_source import VIEWS
from .video import parse_fps


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse prints usage too)
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


def _int_in(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got '{text}'") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be in [{lo}, {hi}], got {v}")
        return v

    return parse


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
    p.add_argument("--scene", default=str(DEFAULT_SCENE), help="scene file (TOML); default: scenes/default.toml")
    p.add_argument("--output", metavar="FILE", help="render one frame headless to FILE (.png, .npy or .pfm)")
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
        "--view", choices=VIEWS, help="debug view: shaded (default), normals, id, distance, bounces, fresnel"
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
        type=_int_in(1, 1 << 16),
        default=1,
        help="headless: samples per pixel (jittered when > 1; docs/model.md, 'Sampling')",
    )
    p.add_argument("--seed", type=_int_in(0, 2**32 - 1), help="seed of the Monte Carlo samples (default 0)")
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
        type=_int_in(1, 1 << 16),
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
    return p


def parse_options(argv: list[str] | None = None) -> RunOptions:
    """The command line as RunOptions (argparse exits 2 with one line on a bad flag)."""
    return RunOptions(**vars(build_parser().parse_args(argv)))


def render_headless(opts: RunOptions, scene) -> None:
    import numpy as np

    from .image_io import check_output_path, write_image

    check_output_path(opts.output)  # fail before spending time on the render
    if opts.renderer == "reference":
        from .reference import render_reference

        if opts.view != "shaded" or opts.naive_intersect or opts.general_shader or opts.double or opts.progressive:
            raise UserError(
                "--renderer reference: --view, --naive-intersect, --double, --general-shader and "
                "--progressive are GPU-only"
            )

        image = render_reference(scene, time=opts.time, spp=opts.spp, seed=opts.seed)
    else:
        from .camera import FlyCamera
        from .gl_context import HeadlessContext, load_gl

        load_gl(opts.gl_backend, opts.gpu)

        with HeadlessContext(opts.gl_backend, opts.gpu) as ctx:
            _warn_software(ctx.software_warning())
            renderer = _make_renderer(opts, scene, opts.view)
            camera = FlyCamera.from_scene(scene.camera)
            lights, w, h = scene.lights_at(opts.time), scene.render.width, scene.render.height
            image = renderer.render(camera, lights, w, h, spp=opts.spp, seed=opts.seed, progressive=opts.progressive)
            renderer.delete()
    write_image(opts.output, np.asarray(image, dtype=np.float32))


def _reload_targets(scene: str) -> tuple[Path | None, str | None]:
    """The shader folder hot reload watches (None from an installed package) and the line that says what
    an installed package does not reload.  From a checkout: shaders/ and the scene, and nothing to say."""
    from .resources import INSTALLED, SHADER_DIR

    if not INSTALLED:
        return SHADER_DIR, None
    if Path(scene).resolve() == DEFAULT_SCENE:
        return None, (
            "note: hot reload: nothing to reload in an installed package (its shaders and default scene "
            "are part of it; edit them in a checkout of the source)"
        )
    return None, (
        "note: hot reload: watching the scene file only; the shaders are part of the installed package "
        "(edit them in a checkout of the source)"
    )


def _warn_software(line: str | None) -> None:
    """The one stderr line saying a GPU was listed but the render runs on a software rasteriser."""
    if line:
        print(one_line(line), file=sys.stderr)


def print_info(opts: RunOptions) -> None:
    """--info: one JSON object on stdout describing the context the chosen backend gives."""
    import json

    from .gl_backends import egl_device_list
    from .gl_context import HeadlessContext

    with HeadlessContext(opts.gl_backend, opts.gpu) as ctx:
        info = {
            **ctx.info(),
            "notes": list(ctx.notes),
            "hardware_listed": list(ctx.hardware_listed),
            "egl_devices": egl_device_list(),
        }
        _warn_software(ctx.software_warning())
    print(json.dumps(info))


def _make_renderer(opts: RunOptions, scene, view: str, double: bool | None = None, general: bool | None = None):
    """The GPU renderer the flags ask for; `double` / `general` (the control panel's switches) override them."""
    from .renderer import GpuRenderer

    double = opts.double if double is None else double
    general = opts.general_shader if general is None else general
    return GpuRenderer(scene, general=general, naive_intersect=opts.naive_intersect, view=view, double=double)


def _panel_control(opts: RunOptions, scene, ui=None, hint: bool = True):
    """The collaborator that applies the control panel's events (live, or from a recording)."""
    from .panel_control import PanelControl
    from .panel_model import SceneEditor

    def make(s, view: str, double: bool, general: bool):
        return _make_renderer(opts, s, view, double=double, general=general)

    return PanelControl(SceneEditor(scene, Path(opts.scene)), make, opts.double, opts.general_shader, ui, hint)


def _load(opts: RunOptions):
    """The scene as the flags make it: [render] and [camera] overrides applied."""
    from .scene_loader import load_scene

    scene = load_scene(opts.scene).with_overrides(opts.width, opts.height, opts.max_bounces)
    cam = {
        k: v for k, v in (("position", opts.camera_position), ("yaw", opts.yaw), ("pitch", opts.pitch)) if v is not None
    }
    return dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, **cam)) if cam else scene


def _headless_flags(opts: RunOptions) -> tuple[str, ...]:
    """The flags a headless render needs to draw what this window draws (the rest comes per screenshot)."""
    flags = ["--scene", str(Path(opts.scene).resolve())]
    if opts.max_bounces is not None:
        flags += ["--max-bounces", str(opts.max_bounces)]
    flags += [
        f
        for f, on in (
            ("--general-shader", opts.general_shader),
            ("--naive-intersect", opts.naive_intersect),
            ("--double", opts.double),
        )
        if on
    ]
    return tuple(flags)


def _folder(path: str, flag: str, create: bool = False) -> Path:
    p = Path(path)
    shown = one_line(path)
    if create and not p.exists():
        try:
            p.mkdir(parents=True)
        except OSError as e:
            raise UserError(f"{shown}: {flag}: cannot create the folder: {e.strerror or e}") from None
    if not p.is_dir():
        raise UserError(f"{shown}: {flag}: {'not a folder' if p.exists() else 'no such folder'}")
    if not os.access(p, os.W_OK | os.X_OK):
        raise UserError(f"{shown}: {flag}: folder is not writable")
    return p


def _open_record(path: str):
    shown = one_line(path)
    if Path(path).is_dir():
        raise UserError(f"{shown}: --record: is a directory")
    try:
        return open(path, "w", encoding="utf-8", buffering=1)  # line-buffered: a killed run keeps its frames
    except (OSError, ValueError) as e:
        raise UserError(f"{shown}: --record: cannot write: {getattr(e, 'strerror', None) or e}") from None


def _folders(opts: RunOptions) -> tuple[Path, Path | None]:
    """--screenshot-dir and --output-dir, checked (and the latter made) before anything opens."""
    shots = _folder(opts.screenshot_dir or ".", "--screenshot-dir")
    return shots, _folder(opts.output_dir, "--output-dir", create=True) if opts.output_dir else None


def _app_options(opts: RunOptions, folders: tuple[Path, Path | None], start, headless: bool):
    from .app import MAX_SAMPLES, AppOptions

    return AppOptions(
        max_samples=start.max_samples or MAX_SAMPLES,
        seed=start.seed,
        view=start.view,
        screenshot_dir=folders[0],
        headless_flags=_headless_flags(opts),
        log_state=sys.stdout if opts.log_state else None,
        present=not headless,
        output_dir=folders[1],
        every=opts.every or 1,
        motion_frame_ms=start.motion_frame_ms,
        light_motion=start.light_motion,
    )


def _start_settings(opts: RunOptions, record):
    from .recording import start_settings

    return start_settings(
        record, opts.scene, opts.time, opts.view, opts.seed, opts.max_samples, opts.motion_frame_ms, opts.light_motion
    )


def replay_headless(opts: RunOptions, scene) -> None:
    """--replay FILE --output-dir DIR / --video FILE.mp4: the recorded frames through the same Application,
    no window."""
    from .gl_context import HeadlessContext, load_gl
    from .recording import NullWindow, ReplayFrames, read_record

    record = read_record(opts.replay)
    start = _start_settings(opts, record)
    folders = _folders(opts)
    size = (scene.render.width, scene.render.height) if opts.width or opts.height else None
    video = _video_plan(opts, record, size)  # checked before any GL work
    load_gl(opts.gl_backend, opts.gpu)
    from .app import Application

    options = _app_options(opts, folders, start, headless=True)
    frames = ReplayFrames(record, size=size)
    with HeadlessContext(opts.gl_backend, opts.gpu) as ctx:
        _warn_software(ctx.software_warning())
        renderer = _make_renderer(opts, scene, start.view)
        panel = _panel_control(opts, scene)  # applies the recorded panel events
        app = Application(
            scene, NullWindow(frames.input), renderer, start.time, options=options, frames=frames, panel=panel
        )
        try:
            if video is not None:
                from .video import VideoWriter

                app.output.video = VideoWriter(*video)
            app.run(max_frames=opts.frames)
            if app.output.video is not None:
                app.output.video.finish()
        finally:
            if app.output.video is not None:
                app.output.video.abort()  # after finish() a no-op; otherwise no partial file stays
            app.close()


def _video_plan(opts: RunOptions, record, size: tuple[int, int] | None):
    """--video: (path, size, fps, frame count) of the MP4 this replay will write, checked: a writable
    .mp4 path, at least one frame, one size."""
    if not opts.video:
        return None
    from .video import check_video_path, default_fps, one_size, planned_sizes

    path = check_video_path(opts.video)
    sizes = planned_sizes(record, opts.every or 1, size, opts.frames)
    fps = opts.fps or default_fps(len(sizes), record.duration)
    return path, one_size(sizes, opts.replay), fps, len(sizes)


def run_window(opts: RunOptions, scene) -> None:
    from .recording import LiveFrames, Recorder, ReplayFrames, read_record

    record = read_record(opts.replay) if opts.replay else None
    start = _start_settings(opts, record)
    folders = _folders(opts)
    record_file = _open_record(opts.record) if opts.record else None
    try:
        from .gl_context import load_gl

        load_gl("glfw")  # the window's context is GLFW's (--gl-backend chooses headless contexts)
        try:
            import glfw  # noqa: F401
        except Exception as e:  # the wheel bundles libglfw; a broken install raises ImportError
            raise GLEnvironmentError(f"cannot load GLFW ({one_line(str(e), 300)}); pip install glfw") from None
        from .app import TITLE, Application
        from .hot_reload import Reloader
        from .window import Window

        options = _app_options(opts, folders, start, headless=False)
        width, height = scene.render.width, scene.render.height
        if record is not None and not (opts.width or opts.height):
            width, height = record.header.get("width", width), record.header.get("height", height)
        window = Window(width, height, TITLE)
        from .gl_backends import window_software_warning

        _warn_software(window_software_warning())
        frames = input_state = None
        if record is not None:
            window.grab_cursor = False  # the replay moves the camera; the cursor stays the user's
            frames = ReplayFrames(record, window=window, pace=True)
            input_state = frames.input
        elif record_file is not None:
            header = {
                "scene": str(Path(opts.scene).resolve()),
                "time": start.time,
                "view": start.view,
                "seed": start.seed,
                "max_samples": options.max_samples,
                "width": width,
                "height": height,
                "motion_frame_ms": options.motion_frame_ms or 0,
                "light_motion": options.light_motion,
            }
            frames = Recorder(LiveFrames(window), window.input, record_file, header)
            record_file = None  # the recorder closes it
        from . import panel as panel_ui

        ui = None
        if record is None and panel_ui.available():  # in a replay the input is the recording's alone
            ui = panel_ui.Panel(window)
            window.attach_gui(ui)
        panel = _panel_control(opts, scene, ui, hint=record is None)
        reloader = None
        if record is None and not opts.no_reload:
            shaders, note = _reload_targets(opts.scene)
            if note:
                print(note, file=sys.stderr)
            if shaders is not None or Path(opts.scene).resolve() != DEFAULT_SCENE:

                def remake(s, v):  # the shader switches as the panel last set them
                    return _make_renderer(opts, s, v, double=panel.double, general=panel.general)

                reloader = Reloader(opts.scene, shaders, lambda: _load(opts), remake)
        renderer = _make_renderer(opts, scene, start.view)
        app = Application(
            scene,
            window,
            renderer,
            start.time,
            options=options,
            frames=frames,
            input=input_state,
            reloader=reloader,
            panel=panel,
        )
        try:
            app.run(max_frames=opts.frames)
        finally:
            app.close()
    finally:
        if record_file is not None:
            record_file.close()


# Flags that mean nothing for a single headless render (--frames is ignored there, as it always was).
_WINDOW_ONLY = ("max_samples", "motion_frame_ms", "screenshot_dir", "no_reload", "log_state", "record", "video", "fps")
_WINDOW_ONLY += ("light_motion",)
_FLAG = lambda name: "--" + name.replace("_", "-")  # noqa: E731


def _check_combinations(opts: RunOptions) -> RunOptions:
    """Reject flags that do not go together; returns the options with the headless GL backend
    resolved and a single render's defaults filled in."""
    from .gl_backends import resolve

    choice = resolve(opts.gl_backend, opts.gpu)  # a bad RAYTRACER_GL_BACKEND / _EGL_DEVICE is a usage error too
    headless = bool(opts.output or opts.output_dir or opts.video or opts.info)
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
        for name in (*_WINDOW_ONLY, "replay", "output_dir", "every"):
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


def main(argv: list[str] | None = None) -> int:
    opts = parse_options(argv)
    try:
        opts = _check_combinations(opts)
        if opts.info:
            print_info(opts)
            return 0
        scene = _load(opts)
        if opts.output:
            render_headless(opts, scene)
        elif opts.output_dir or opts.video:
            replay_headless(opts, scene)
        else:
            run_window(opts, scene)
    except (UserError, GLEnvironmentError) as e:
        return report(e)
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        print("error: out of memory (try a smaller --width/--height)", file=sys.stderr)
        return 1
    except Exception as e:
        message = gl_failure(e)
        if message is None:
            if os.environ.get("RAYTRACER_DEBUG"):
                raise
            message = one_line(f"internal error: {type(e).__name__}: {e} (RAYTRACER_DEBUG=1 shows the traceback)")
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0
