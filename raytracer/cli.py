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
from pathlib import Path

from .errors import GLEnvironmentError, UserError, one_line, report
from .gl_backends import CHOICES as GL_BACKENDS
from .resources import DEFAULT_SCENE
from .input_map import help_text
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


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="main.py",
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
    p.add_argument("--renderer", choices=("gpu", "reference"), default="gpu",
                   help="gpu: the GLSL shader (default); reference: the float64 CPU renderer")  # fmt: skip
    p.add_argument("--general-shader", action="store_true", help="use the shader with every feature on")
    p.add_argument("--view", choices=VIEWS,
                   help="debug view: shaded (default), normals, id, distance, bounces, fresnel")  # fmt: skip
    p.add_argument("--double", action="store_true",
                   help="float64 arithmetic in the shader (GLSL 4.00 doubles; up to 256 spheres)")  # fmt: skip
    p.add_argument("--naive-intersect", action="store_true",
                   help="debug: the textbook ray/sphere quadratic, not the stable one (docs/stability.md)")  # fmt: skip
    p.add_argument("--spp", type=_int_in(1, 1 << 16), default=1,
                   help="headless: samples per pixel (jittered when > 1; docs/model.md, 'Sampling')")  # fmt: skip
    p.add_argument("--seed", type=_int_in(0, 2**32 - 1), help="seed of the Monte Carlo samples (default 0)")
    p.add_argument("--progressive", action="store_true",
                   help="headless: sample as the window does (sample 0 through pixel centres, the rest jittered), "
                        "so --spp N equals a window screenshot after N samples")  # fmt: skip
    gl = p.add_argument_group("OpenGL context (docs/gpu.md)")
    gl.add_argument("--gl-backend", choices=GL_BACKENDS,
                    help="headless context: auto (default; egl-device, surfaceless, osmesa, glfw in that order on "
                         "Linux, glfw elsewhere), or one of them alone; env RAYTRACER_GL_BACKEND")  # fmt: skip
    gl.add_argument("--gpu", type=_int_in(0, 1023), metavar="N",
                    help="render on EGL device N (the numbering --info prints; implies egl-device); "
                         "env RAYTRACER_EGL_DEVICE")  # fmt: skip
    gl.add_argument("--info", action="store_true",
                    help="print one JSON object (backend, GL_VENDOR, GL_RENDERER, GL_VERSION, GLSL version, "
                         "software rasteriser or not) and exit")  # fmt: skip
    cam = p.add_argument_group("camera (overrides the scene's [camera]; the window starts there, R returns there)")
    cam.add_argument("--camera-position", type=_vec3, metavar="X,Y,Z",
                     help="position; write --camera-position=-1,2,3 when X is negative")  # fmt: skip
    cam.add_argument("--yaw", type=_finite, metavar="DEG", help="yaw in degrees (-90 looks down -Z)")
    cam.add_argument("--pitch", type=_finite, metavar="DEG", help="pitch in degrees (clamped to +-89)")
    win = p.add_argument_group("window")
    win.add_argument("--frames", type=_int_in(1, 10**9), help="quit after this many frames")
    win.add_argument("--max-samples", type=_int_in(1, 1 << 16),
                     help="stop progressive refinement after N samples (default 4096; 1: no accumulation)")  # fmt: skip
    win.add_argument("--motion-frame-ms", type=_finite, metavar="MS",
                     help="while the view moves, render at reduced resolution so a frame takes about MS "
                          "(default 25; 0: always full resolution; a replay uses the recorded value)")  # fmt: skip
    win.add_argument("--screenshot-dir", metavar="DIR", help="where F12 saves screenshots (default: current folder)")
    win.add_argument("--no-reload", action="store_true",
                     help="do not reload the scene and shaders when they change (an installed package has only "
                          "the scene file to reload: its shaders are part of it)")  # fmt: skip
    win.add_argument("--log-state", action="store_true",
                     help="print one JSON line per frame to stdout: time, camera position, yaw, pitch, fps, ... "
                          "(also with --replay)")  # fmt: skip
    rec = p.add_argument_group("record and replay")
    rec.add_argument("--record", metavar="FILE", help="write each frame's time and input events to FILE (JSON lines)")
    rec.add_argument("--replay", metavar="FILE",
                     help="replay a --record FILE in the window (Esc stops), or headless (--output-dir)")  # fmt: skip
    rec.add_argument("--output-dir", metavar="DIR",
                     help="with --replay: render headless to DIR/frame-NNNNNN.png (N: the recorded frame)")  # fmt: skip
    rec.add_argument("--every", type=_int_in(1, 10**9),
                     help="with --output-dir or --video: write every N-th frame (default 1)")  # fmt: skip
    rec.add_argument("--video", metavar="FILE.mp4",
                     help="with --replay: render headless into an H.264 MP4 (the frames --output-dir writes)")
    rec.add_argument("--fps", type=parse_fps,
                     help="with --video: frames per second (default: the recorded flight's duration)")  # fmt: skip
    return p


def render_headless(args: argparse.Namespace, scene) -> None:
    import numpy as np

    from .image_io import check_output_path, write_image

    check_output_path(args.output)  # fail before spending time on the render
    if args.renderer == "reference":
        from .reference import render_reference

        if args.view != "shaded" or args.naive_intersect or args.general_shader or args.double or args.progressive:
            raise UserError("--renderer reference: --view, --naive-intersect, --double, --general-shader and "
                            "--progressive are GPU-only")  # fmt: skip

        image = render_reference(scene, time=args.time, spp=args.spp, seed=args.seed)
    else:
        from .camera import FlyCamera
        from .gl_context import HeadlessContext, load_gl

        load_gl(args.gl_backend, args.gpu)
        from .gl_objects import RenderTarget
        from .sampling import Sampling

        with HeadlessContext(args.gl_backend, args.gpu) as ctx:
            _warn_software(ctx.software_warning())
            renderer = _make_renderer(args, scene, args.view)
            camera = FlyCamera.from_scene(scene.camera)
            lights, w, h = scene.lights_at(args.time), scene.render.width, scene.render.height
            if args.progressive:  # the window's scheme: Application.draw_frame
                target = RenderTarget(w, h)
                for i in range(args.spp):
                    renderer.draw(camera, lights, target, Sampling(i, args.seed, jitter=i > 0))
                image = target.read()
                target.delete()
            else:
                image = renderer.render(camera, lights, w, h, spp=args.spp, seed=args.seed)
            renderer.delete()
    write_image(args.output, np.asarray(image, dtype=np.float32))


def _reload_targets(scene: str) -> tuple[Path | None, str | None]:
    """The shader folder hot reload watches (None from an installed package) and the line that says what
    an installed package does not reload.  From a checkout: shaders/ and the scene, and nothing to say."""
    from .resources import INSTALLED, SHADER_DIR

    if not INSTALLED:
        return SHADER_DIR, None
    if Path(scene).resolve() == DEFAULT_SCENE:
        return None, ("note: hot reload: nothing to reload in an installed package (its shaders and default scene "
                      "are part of it; edit them in a checkout of the source)")  # fmt: skip
    return None, ("note: hot reload: watching the scene file only; the shaders are part of the installed package "
                  "(edit them in a checkout of the source)")  # fmt: skip


def _warn_software(line: str | None) -> None:
    """The one stderr line saying a GPU was listed but the render runs on a software rasteriser."""
    if line:
        print(one_line(line), file=sys.stderr)


def print_info(args: argparse.Namespace) -> None:
    """--info: one JSON object on stdout describing the context the chosen backend gives."""
    import json

    from .gl_context import HeadlessContext

    with HeadlessContext(args.gl_backend, args.gpu) as ctx:
        info = {**ctx.info(), "notes": list(ctx.notes), "hardware_listed": list(ctx.hardware_listed)}
        _warn_software(ctx.software_warning())
    print(json.dumps(info))


def _make_renderer(args: argparse.Namespace, scene, view: str):
    from .renderer import GpuRenderer

    return GpuRenderer(scene, general=args.general_shader, naive_intersect=args.naive_intersect, view=view,
                    double=args.double)  # fmt: skip


def _load(args: argparse.Namespace):
    """The scene as the flags make it: [render] and [camera] overrides applied."""
    from .scene_loader import load_scene

    scene = load_scene(args.scene).with_overrides(args.width, args.height, args.max_bounces)
    cam = {k: v for k, v in (("position", args.camera_position), ("yaw", args.yaw), ("pitch", args.pitch))
           if v is not None}  # fmt: skip
    return dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, **cam)) if cam else scene


def _headless_flags(args: argparse.Namespace) -> tuple[str, ...]:
    """The flags a headless render needs to draw what this window draws (the rest comes per screenshot)."""
    flags = ["--scene", str(Path(args.scene).resolve())]
    if args.max_bounces is not None:
        flags += ["--max-bounces", str(args.max_bounces)]
    flags += [f for f, on in (("--general-shader", args.general_shader), ("--naive-intersect", args.naive_intersect),
                              ("--double", args.double)) if on]  # fmt: skip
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


def _folders(args: argparse.Namespace) -> tuple[Path, Path | None]:
    """--screenshot-dir and --output-dir, checked (and the latter made) before anything opens."""
    shots = _folder(args.screenshot_dir or ".", "--screenshot-dir")
    return shots, _folder(args.output_dir, "--output-dir", create=True) if args.output_dir else None


def _app_options(args: argparse.Namespace, folders, view: str, seed: int, max_samples: int | None, headless: bool):
    from .app import MAX_SAMPLES, AppOptions

    return AppOptions(
        max_samples=max_samples or MAX_SAMPLES, seed=seed, view=view, screenshot_dir=folders[0],
        headless_flags=_headless_flags(args), log_state=sys.stdout if args.log_state else None,
        present=not headless, output_dir=folders[1], every=args.every or 1,
    )  # fmt: skip


def _motion_frame_ms(args: argparse.Namespace, record) -> float | None:
    """Reduced-resolution motion frames: the flag, else the recording's value, else the default.
    The scale follows from the frame times alone, so a replay reproduces it frame by frame."""
    from .app import MOTION_FRAME_MS

    h = record.header if record is not None else {}
    ms = args.motion_frame_ms if args.motion_frame_ms is not None else h.get("motion_frame_ms", MOTION_FRAME_MS)
    return float(ms) if isinstance(ms, (int, float)) and ms > 0 else None


def _settings(args: argparse.Namespace, record) -> tuple[float, str, int, int | None]:
    """Start time, view, seed and sample cap (None: the default): from the flags, and for a replay
    the recorded run's where no flag says otherwise."""
    h = record.header if record is not None else {}
    scene = h.get("scene")
    if isinstance(scene, str) and Path(scene).resolve() != Path(args.scene).resolve():
        print(f"warning: --replay: recorded with --scene {one_line(scene)}, replaying on {one_line(args.scene)}",
              file=sys.stderr)  # fmt: skip
    pick = lambda flag, key, default: flag if flag is not None else h.get(key, default)  # noqa: E731
    return (float(pick(args.time, "time", 0.0)), pick(args.view, "view", "shaded"), pick(args.seed, "seed", 0),
            pick(args.max_samples, "max_samples", None))  # fmt: skip


def replay_headless(args: argparse.Namespace, scene) -> None:
    """--replay FILE --output-dir DIR / --video FILE.mp4: the recorded frames through the same Application,
    no window."""
    from .gl_context import HeadlessContext, load_gl
    from .recording import NullWindow, ReplayFrames, read_record

    record = read_record(args.replay)
    start, view, seed, max_samples = _settings(args, record)
    folders = _folders(args)
    size = (scene.render.width, scene.render.height) if args.width or args.height else None
    video = _video_plan(args, record, size)  # checked before any GL work
    load_gl(args.gl_backend, args.gpu)
    from .app import Application

    options = _app_options(args, folders, view, seed, max_samples, headless=True)
    options.motion_frame_ms = _motion_frame_ms(args, record)
    frames = ReplayFrames(record, size=size)
    with HeadlessContext(args.gl_backend, args.gpu) as ctx:
        _warn_software(ctx.software_warning())
        app = Application(scene, NullWindow(frames.input), _make_renderer(args, scene, view), start_time=start,
                          options=options, frames=frames)  # fmt: skip
        try:
            if video is not None:
                from .video import VideoWriter

                app.output.video = VideoWriter(*video)
            app.run(max_frames=args.frames)
            if app.output.video is not None:
                app.output.video.finish()
        finally:
            if app.output.video is not None:
                app.output.video.abort()  # after finish() a no-op; otherwise no partial file stays
            app.close()


def _video_plan(args: argparse.Namespace, record, size: tuple[int, int] | None):
    """--video: (path, size, fps, frame count) of the MP4 this replay will write, checked: a writable
    .mp4 path, at least one frame, one size."""
    if not args.video:
        return None
    from .video import check_video_path, default_fps, one_size, planned_sizes

    path = check_video_path(args.video)
    sizes = planned_sizes(record, args.every or 1, size, args.frames)
    fps = args.fps or default_fps(len(sizes), record.duration)
    return path, one_size(sizes, args.replay), fps, len(sizes)


def run_window(args: argparse.Namespace, scene) -> None:
    from .recording import LiveFrames, Recorder, ReplayFrames, read_record

    record = read_record(args.replay) if args.replay else None
    start, view, seed, max_samples = _settings(args, record)
    folders = _folders(args)
    record_file = _open_record(args.record) if args.record else None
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

        options = _app_options(args, folders, view, seed, max_samples, headless=False)
        options.motion_frame_ms = _motion_frame_ms(args, record)
        width, height = scene.render.width, scene.render.height
        if record is not None and not (args.width or args.height):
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
            header = {"scene": str(Path(args.scene).resolve()), "time": start, "view": view, "seed": seed,
                      "max_samples": options.max_samples, "width": width, "height": height,
                      "motion_frame_ms": options.motion_frame_ms or 0}  # fmt: skip
            frames = Recorder(LiveFrames(window), window.input, record_file, header)
            record_file = None  # the recorder closes it
        reloader = None
        if record is None and not args.no_reload:
            shaders, note = _reload_targets(args.scene)
            if note:
                print(note, file=sys.stderr)
            if shaders is not None or Path(args.scene).resolve() != DEFAULT_SCENE:
                reloader = Reloader(args.scene, shaders, lambda: _load(args),
                                    lambda s, v: _make_renderer(args, s, v))  # fmt: skip
        app = Application(scene, window, _make_renderer(args, scene, view), start_time=start, options=options,
                          frames=frames, input=input_state, reloader=reloader)  # fmt: skip
        try:
            app.run(max_frames=args.frames)
        finally:
            app.close()
    finally:
        if record_file is not None:
            record_file.close()


# Flags that mean nothing for a single headless render (--frames is ignored there, as it always was).
_WINDOW_ONLY = ("max_samples", "motion_frame_ms", "screenshot_dir", "no_reload", "log_state", "record", "video",
                "fps")
_FLAG = lambda name: "--" + name.replace("_", "-")  # noqa: E731


def _check_combinations(args: argparse.Namespace) -> None:
    from .gl_backends import resolve

    choice = resolve(args.gl_backend, args.gpu)  # a bad RAYTRACER_GL_BACKEND / _EGL_DEVICE is a usage error too
    headless = bool(args.output or args.output_dir or args.video or args.info)
    if not headless and args.gl_backend not in (None, "auto", "glfw"):
        raise UserError(f"--gl-backend {args.gl_backend}: the window's context comes from GLFW; this backend is for "
                        "headless renders (--output FILE, --replay FILE --output-dir DIR or --video, --info)")  # fmt: skip
    if not headless and args.gpu is not None:
        raise UserError("--gpu: chooses an EGL device for headless renders (--output FILE, --info)")
    if headless:
        args.gl_backend, args.gpu = choice.backend, choice.gpu
    if args.headless and not (args.output or args.output_dir):
        raise UserError("--headless: needs --output FILE (or --replay FILE --output-dir DIR)")
    if args.output:
        for name in (*_WINDOW_ONLY, "replay", "output_dir", "every"):
            if getattr(args, name) not in (None, False):
                raise UserError(f"{_FLAG(name)}: not for a single headless render (--output)"
                                + ("; replay into --output-dir DIR instead" if name == "replay" else ""))  # fmt: skip
    if args.output_dir and not args.replay:
        raise UserError("--output-dir: needs --replay FILE (a single frame is --output FILE)")
    if args.every is not None and not (args.output_dir or args.video):
        raise UserError("--every: needs --replay FILE --output-dir DIR (or --video FILE.mp4)")
    if args.video and not args.replay:
        raise UserError("--video: needs --replay FILE (a video of a recorded flight)")
    if args.fps is not None and not args.video:
        raise UserError("--fps: needs --video FILE.mp4")
    if args.progressive and not args.output:
        raise UserError("--progressive: only for a headless render (--output FILE)")
    if args.record and args.replay:
        raise UserError("--record and --replay: choose one")
    if (args.output_dir or args.video) and args.record:
        raise UserError("--record: only in the window")
    if not args.output and args.renderer != "gpu":
        raise UserError("--renderer reference: only for headless renders (add --output FILE)")


_GL_ERRORS = {0x500: "GL_INVALID_ENUM", 0x501: "GL_INVALID_VALUE", 0x502: "GL_INVALID_OPERATION",
              0x505: "GL_OUT_OF_MEMORY", 0x506: "GL_INVALID_FRAMEBUFFER_OPERATION"}  # fmt: skip


def _gl_failure(e: BaseException) -> str | None:
    """A one-line message for an error raised by PyOpenGL or the GL code, or None if it is not one."""
    gl_program = sys.modules.get("raytracer.gl_program")  # imported only once GL is loaded
    if gl_program is not None and isinstance(e, gl_program.ShaderCompileError):
        return str(e)  # the mapped driver log: several lines on purpose
    platform = getattr(sys.modules.get("OpenGL.platform"), "PLATFORM", None)
    if platform is not None and (getattr(platform, "EGL", 0) is None or getattr(platform, "GL", 0) is None):
        # PyOpenGL could not load libEGL/libGL and failed later, wherever OpenGL was first imported.
        from .gl_context import INSTALL_HINT

        return one_line(f"cannot load the EGL or OpenGL library ({type(e).__name__}: {e}); {INSTALL_HINT}")
    gl_error = getattr(sys.modules.get("OpenGL.error"), "Error", None)
    if gl_error is not None and isinstance(e, gl_error):
        op = getattr(getattr(e, "baseOperation", None), "__name__", "a GL call")
        err = getattr(e, "err", None)
        what = _GL_ERRORS.get(err, repr(err)) if isinstance(err, int) else str(err or type(e).__name__)
        hint = " (the image is too large for this driver: use a smaller --width/--height)" if err == 0x505 else ""
        return one_line(f"OpenGL error in {op}: {what}{hint}")
    return None


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        _check_combinations(args)
        if args.info:
            print_info(args)
            return 0
        scene = _load(args)
        if args.output:
            args.view, args.seed, args.time = args.view or "shaded", args.seed or 0, args.time or 0.0
            render_headless(args, scene)
        elif args.output_dir or args.video:
            replay_headless(args, scene)
        else:
            run_window(args, scene)
    except (UserError, GLEnvironmentError) as e:
        return report(e)
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        print("error: out of memory (try a smaller --width/--height)", file=sys.stderr)
        return 1
    except Exception as e:
        message = _gl_failure(e)
        if message is None:
            if os.environ.get("RAYTRACER_DEBUG"):
                raise
            message = one_line(f"internal error: {type(e).__name__}: {e} (RAYTRACER_DEBUG=1 shows the traceback)")
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0
