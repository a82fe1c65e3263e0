"""The composition roots of the command line: a headless render (through api.Renderer, the API's
own object), --info, a headless replay, and the window.  OpenGL is imported inside them only."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path

from ..errors import GLEnvironmentError, UserError, one_line
from ..resources import DEFAULT_SCENE
from .options import RunOptions


def render_headless(opts: RunOptions, scene) -> None:
    """--output FILE: one image through api.Renderer, the object the Python API renders with."""
    from ..api import Renderer
    from ..core.image_io import check_output_path, write_image

    check_output_path(opts.output)  # fail before spending time on the render
    if opts.renderer == "reference" and (
        opts.view != "shaded" or opts.naive_intersect or opts.general_shader or opts.double or opts.progressive
    ):
        raise UserError(
            "--renderer reference: --view, --naive-intersect, --double, --general-shader and --progressive are GPU-only"
        )
    switches = {"general_shader": opts.general_shader, "naive_intersect": opts.naive_intersect, "double": opts.double}
    with Renderer(
        scene, view=opts.view, renderer=opts.renderer, gl_backend=opts.gl_backend, gpu=opts.gpu, **switches
    ) as renderer:
        _warn_software(renderer.software_warning())
        image = renderer.render(
            time=opts.time,
            spp=opts.spp,
            seed=opts.seed,
            progressive=opts.progressive,
            first_sample=opts.first_sample or 0,
        )
    write_image(opts.output, image, exposure=scene.render.exposure, tone_map=scene.render.tone_map)


def _reload_targets(scene: str) -> tuple[Path | None, str | None]:
    """The shader folder hot reload watches (None from an installed package) and the line that says what
    an installed package does not reload.  From a checkout: shaders/ and the scene, and nothing to say."""
    from ..resources import INSTALLED, SHADER_DIR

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

    from ..gl import egl_device_list, open_context, pyopengl_info

    with open_context(opts.gl_backend, opts.gpu) as ctx:
        info = {
            **ctx.info(),
            "notes": list(ctx.notes),
            "hardware_listed": list(ctx.hardware_listed),
            "egl_devices": egl_device_list(),
            "pyopengl": pyopengl_info(),
        }
        _warn_software(ctx.software_warning())
    print(json.dumps(info))


def _make_renderer(opts: RunOptions, scene, view: str, double: bool | None = None, general: bool | None = None):
    """The GPU renderer the flags ask for; `double` / `general` (the control panel's switches) override them."""
    from ..gpu.renderer import GpuRenderer

    double = opts.double if double is None else double
    general = opts.general_shader if general is None else general
    return GpuRenderer(scene, general=general, naive_intersect=opts.naive_intersect, view=view, double=double)


def _panel_control(opts: RunOptions, scene, ui=None, hint: bool = True):
    """The collaborator that applies the control panel's events (live, or from a recording)."""
    from ..app.panel_control import PanelControl
    from ..app.panel_model import SceneEditor

    def make(s, view: str, double: bool, general: bool):
        return _make_renderer(opts, s, view, double=double, general=general)

    return PanelControl(SceneEditor(scene, Path(opts.scene)), make, opts.double, opts.general_shader, ui, hint)


def load(opts: RunOptions):
    """The scene as the flags make it: [render] and [camera] overrides applied."""
    from ..core.loader import load_scene

    scene = load_scene(opts.scene).with_overrides(opts.width, opts.height, opts.max_bounces)
    display = {k: v for k, v in (("exposure", opts.exposure), ("tone_map", opts.tone_map)) if v is not None}
    if display:
        scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, **display))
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
    from ..app import MAX_SAMPLES, AppOptions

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
    from ..app.record_file import start_settings

    return start_settings(
        record, opts.scene, opts.time, opts.view, opts.seed, opts.max_samples, opts.motion_frame_ms, opts.light_motion
    )


def replay_headless(opts: RunOptions, scene) -> None:
    """--replay FILE --output-dir DIR / --video FILE.mp4: the recorded frames through the same Application,
    no window."""
    from ..app.frame_sources import ReplayFrames
    from ..app.record_file import read_record
    from ..gl import load_gl, open_context
    from ..window.null import NullWindow

    record = read_record(opts.replay)
    start = _start_settings(opts, record)
    folders = _folders(opts)
    size = (scene.render.width, scene.render.height) if opts.width or opts.height else None
    video = _video_plan(opts, record, size)  # checked before any GL work
    load_gl(opts.gl_backend, opts.gpu)
    from ..app import Application

    options = _app_options(opts, folders, start, headless=True)
    frames = ReplayFrames(record, size=size)
    with open_context(opts.gl_backend, opts.gpu) as ctx:
        _warn_software(ctx.software_warning())
        renderer = _make_renderer(opts, scene, start.view)
        panel = _panel_control(opts, scene)  # applies the recorded panel events
        app = Application(
            scene, NullWindow(frames.input), renderer, start.time, options=options, frames=frames, panel=panel
        )
        try:
            if video is not None:
                from ..app.video import VideoWriter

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
    from ..app.video import check_video_path, default_fps, one_size, planned_sizes

    path = check_video_path(opts.video)
    sizes = planned_sizes(record, opts.every or 1, size, opts.frames)
    fps = opts.fps or default_fps(len(sizes), record.duration)
    return path, one_size(sizes, opts.replay), fps, len(sizes)


def run_window(opts: RunOptions, scene) -> None:
    from ..app.frame_sources import LiveFrames, Recorder, ReplayFrames
    from ..app.record_file import header_for, read_record

    record = read_record(opts.replay) if opts.replay else None
    start = _start_settings(opts, record)
    folders = _folders(opts)
    record_file = _open_record(opts.record) if opts.record else None
    try:
        from ..gl import load_gl

        load_gl("glfw")  # the window's context is GLFW's (--gl-backend chooses headless contexts)
        try:
            import glfw  # noqa: F401
        except Exception as e:  # the wheel bundles libglfw; a broken install raises ImportError
            raise GLEnvironmentError(f"cannot load GLFW ({one_line(str(e), 300)}); pip install glfw") from None
        from ..app import TITLE, Application
        from ..app.hot_reload import Reloader
        from ..window.glfw_window import Window

        options = _app_options(opts, folders, start, headless=False)
        width, height = scene.render.width, scene.render.height
        if record is not None and not (opts.width or opts.height):
            width, height = record.header.get("width", width), record.header.get("height", height)
        window = Window(width, height, TITLE)
        from ..gl import window_software_warning

        _warn_software(window_software_warning())
        frames = input_state = None
        if record is not None:
            window.grab_cursor = False  # the replay moves the camera; the cursor stays the user's
            frames = ReplayFrames(record, window=window, pace=True)
            input_state = frames.input
        elif record_file is not None:
            header = header_for(opts.scene, start, options.max_samples, (width, height))
            frames = Recorder(LiveFrames(window), window.input, record_file, header)
            record_file = None  # the recorder closes it
        from ..window import panel as panel_ui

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

                reloader = Reloader(opts.scene, shaders, lambda: load(opts), remake)
        renderer = _make_renderer(opts, scene, start.view)
        from ..window.ray_overlay import RayOverlay

        rays = RayOverlay(panel.inspection)  # the inspector's rays: drawn before the panel, never in the target
        app = Application(
            scene,
            window,
            renderer,
            start.time,
            options=options,
            frames=frames,
            input=input_state,
            reloader=reloader,
            overlays=(rays,),
            panel=panel,
        )
        rays.bind(app)
        try:
            app.run(max_frames=opts.frames)
        finally:
            app.close()
    finally:
        if record_file is not None:
            record_file.close()
